"""Figures drawn by the forked plot worker are the files the calling process would draw.

No timing is asserted (the speed is the benchmark's business): the worker must write the same
bytes, report the same artifacts in the same order, raise what drawing raised, leave no process
behind, and a saved run must list the same artifacts with or without it.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from jacolab.processes import available
from jacolab.record.models import EvidenceRecord
from jacolab.report.plot_worker import PlotWorker, split_jobs
from jacolab.report.plots import plot_jobs, write_plots
from tests.processes import child_pids

pytestmark = pytest.mark.skipif(not available(), reason="the plot worker forks on Linux, 2+ CPUs")


def test_worker_writes_the_same_files_and_artifacts_as_this_process(
    ur5_record: EvidenceRecord, tmp_path: Path
) -> None:
    here, there = tmp_path / "here", tmp_path / "there"
    here.mkdir()
    there.mkdir()
    expected = write_plots(ur5_record, here)
    before = child_pids()
    with PlotWorker() as worker:
        got = worker.write(ur5_record, there)
    assert got == expected  # names, paths, sha256, descriptions, order
    assert len(got) == len(plot_jobs(ur5_record)) == 4
    for artifact in got:
        assert (there / artifact.path).read_bytes() == (here / artifact.path).read_bytes()
    assert sorted(p.name for p in there.iterdir()) == sorted(p.name for p in here.iterdir())
    assert child_pids() == before


def test_a_drawing_error_in_the_worker_is_raised_here(
    ur5_record: EvidenceRecord, tmp_path: Path
) -> None:
    missing = tmp_path / "not-there"
    before = child_pids()
    with pytest.raises(FileNotFoundError) as caught, PlotWorker() as worker:
        worker.write(ur5_record, missing)
    assert str(missing) in str(caught.value)
    assert child_pids() == before


def test_an_unused_worker_is_stopped_and_reaped() -> None:
    worker = PlotWorker()
    pid = worker.pid
    assert pid is not None
    worker.close()
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)  # reaped: not even a zombie
    worker.close()  # idempotent


def test_jobs_split_into_two_even_sides_in_job_order() -> None:
    assert split_jobs([2.0, 1.0, 1.5, 4.5]) == ([3], [0, 1, 2])
    assert split_jobs([1.0]) == ([0], [])
    mine, theirs = split_jobs([1.0] * 5)
    assert sorted(mine + theirs) == list(range(5)) and abs(len(mine) - len(theirs)) == 1


_RUN = """
import json, sys
from jacolab.api import run_lab
seen = {}
for parallel in ("1", "0"):  # the worker first: then nothing here has imported matplotlib yet
    record = run_lab("lab-planar", out=f"{sys.argv[1]}/{parallel}", rate_hz=200.0,
                     parallel_plots=parallel == "1")
    seen[parallel] = {"matplotlib": "matplotlib" in sys.modules,
                      "artifacts": [[a.name, a.path, a.sha256] for a in record.artifacts]}
print(json.dumps(seen))
"""


def test_a_saved_run_draws_in_the_worker_and_lists_the_same_artifacts(tmp_path: Path) -> None:
    """The run's own process never imports matplotlib when the worker draws; the artifacts
    (names, paths, hashes) are those of a run that draws in its own process. Both runs are made
    in one fresh interpreter, the worker's first: ``matplotlib`` is read from ``sys.modules``
    after each run, so after the worker's run it shows that nothing in the run's process
    imported it, and after the in-process run that drawing here does."""
    import json
    import subprocess
    import sys

    root = Path(__file__).resolve().parents[2]
    done = subprocess.run([sys.executable, "-c", _RUN, str(tmp_path)],
                          capture_output=True, text=True, cwd=root, check=False, timeout=300)
    assert done.returncode == 0, done.stderr
    seen = json.loads(done.stdout.strip().splitlines()[-1])
    assert seen["1"]["matplotlib"] is False  # drawn in the forked worker
    assert seen["0"]["matplotlib"] is True
    assert seen["1"]["artifacts"] == seen["0"]["artifacts"] and len(seen["1"]["artifacts"]) >= 3
