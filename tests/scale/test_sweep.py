"""``jacolab sweep``: grids, local processes, a real Dask LocalCluster, resume, summary, plot."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import jacolab.cli  # noqa: F401  (registers every command)
from jacolab.cli.app import app
from jacolab.errors import SpecError
from jacolab.record.io import load_record
from jacolab.record.sweep import load_summary
from jacolab.report.sweep_plot import plot_sweep
from jacolab.run.lab import run_lab
from jacolab.scale.grid import config_hash, expand, parse_grid, resolve_grid
from jacolab.scale.sweep import run_grid
from tests.run.cli_runner import CliRunner
from tests.text import prose

GRID = {"elbow_to_deg": [0.0, 5.0], "seed": [0, 1], "duration_s": [0.05]}


def test_grid_items_parse_into_lists_and_ranges() -> None:
    grid = parse_grid(["elbow_to_deg=0,2.5,upper_limit", "seed=0:3", "rate_hz=100:400:100"])
    assert grid == {"elbow_to_deg": [0, 2.5, "upper_limit"], "seed": [0, 1, 2],
                    "rate_hz": [100, 200, 300]}
    assert parse_grid(["task_speed_mps=0.1:0.3:0.1"])["task_speed_mps"] == pytest.approx(
        [0.1, 0.2])
    points = expand({"a": [1, 2], "b": ["x", "y", "z"]})
    assert len(points) == 6 and points[0] == {"a": 1, "b": "x"} and points[1]["b"] == "y"


@pytest.mark.parametrize("item, says", [
    ("foo=1", "valid keys"), ("robot=kuka", "cannot be swept"), ("seed", "key=v1,v2"),
    ("seed=5:2", "empty range"), ("seed=0:4:0", "step > 0"), ("seed=a:b", "a range is"),
])
def test_bad_grid_items_name_the_item(item: str, says: str) -> None:
    with pytest.raises(SpecError, match=says):
        parse_grid([item])


def test_bad_grid_value_exits_2_without_a_traceback(tmp_path: Path) -> None:
    result = CliRunner().invoke(app, ["sweep", "lab-ur5", "--grid", "elbow_to_deg=500",
                                      "--out", str(tmp_path)])
    assert result.exit_code == 2
    assert "elbow_to_deg=500" in result.output and "Traceback" not in result.output


def _records(out: Path, summary_path: Path) -> dict[str, object]:
    summary = load_summary(summary_path)
    return {run.config_sha256: load_record(out / str(run.record)) for run in summary.runs}


@pytest.fixture(scope="module")
def local_sweep(tmp_path_factory: pytest.TempPathFactory):
    """The grid on 2 local worker processes, with its summary plot."""
    out = tmp_path_factory.mktemp("local") / "records"
    summary, path = run_grid("lab-ur5", GRID, out=out, workers=2, write_plot=plot_sweep)
    return out, summary, path


def test_local_sweep_records_every_point_and_resumes(local_sweep) -> None:
    out, summary, path = local_sweep
    assert load_summary(path) == summary
    assert [r.status for r in summary.runs] == ["ran"] * 4
    assert [r.params for r in summary.runs] == expand(GRID)
    assert path.with_name("sweep.png").stat().st_size > 0
    records = _records(out, path)
    for run in summary.runs:  # the hash is the record's own resolved config
        assert config_hash(records[run.config_sha256].config) == run.config_sha256
    # deterministic: a point's record is what running its resolved spec in-process gives
    point = resolve_grid("lab-ur5", GRID)[3]
    direct = run_lab(point.spec, out=None)
    swept = records[point.config_sha256]
    for kind, trace in direct.traces.kinds.items():
        assert swept.traces.kinds[kind].sigma == trace.sigma
    assert swept.outcomes == direct.outcomes
    # an interrupted sweep resumes: existing records are skipped, not rerun
    again, _ = run_grid("lab-ur5", GRID, out=out, workers=1)
    assert [r.status for r in again.runs] == ["skipped"] * 4
    assert [r.record for r in again.runs] == [r.record for r in summary.runs]
    assert [r.crossings for r in again.runs] == [r.crossings for r in summary.runs]
    assert len(list(out.glob("lab-ur5/*/record.json"))) == 4


def test_dask_local_cluster_gives_the_same_records(local_sweep, tmp_path: Path) -> None:
    import dask
    import distributed  # in the dev extra: the test must run, not skip

    # Dask's 30 s connect/comm timeouts are wall-clock limits a loaded 2-core CI machine can
    # reach while two worker processes start and run; here they are only hang guards
    slow_ok = {"distributed.comm.timeouts.connect": "600s", "distributed.comm.timeouts.tcp": "600s"}
    with dask.config.set(slow_ok), \
            distributed.LocalCluster(processes=True, n_workers=2, threads_per_worker=1,
                                     dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        client.wait_for_workers(2)  # both workers registered before the count is read
        submitted: list[int] = []
        summary, path = run_grid("lab-ur5", GRID, out=tmp_path / "dask", scheduler=client,
                                 progress=lambda done, total, entry: submitted.append(done),
                                 submitted=lambda: submitted.append(0))
        # the command over the same cluster: its summary plot's import waits for submission
        result = CliRunner().invoke(app, ["sweep", "lab-ur5", "--grid", "duration_s=0.05",
                                          "--scheduler", cluster.scheduler_address, "-q",
                                          "--out", str(tmp_path / "cli")])
    assert submitted == [0, 1, 2, 3, 4]  # once, before the first result
    assert summary.engine.startswith("dask tcp://") and summary.workers == 2
    assert result.exit_code == 0, result.output
    cli_path = Path(result.output.strip())
    assert load_summary(cli_path).counts["ran"] == 1 and (cli_path.parent / "sweep.png").is_file()
    assert [r.status for r in summary.runs] == ["ran"] * 4
    out, local, _ = local_sweep
    assert [r.config_sha256 for r in local.runs] == [r.config_sha256 for r in summary.runs]
    dask_records = _records(tmp_path / "dask", path)
    for run in local.runs:
        theirs = dask_records[run.config_sha256]
        mine = load_record(out / str(run.record))
        for kind, trace in mine.traces.kinds.items():
            np.testing.assert_array_equal(theirs.traces.kinds[kind].sigma, trace.sigma)


def test_sweep_command_prints_the_summary_path(tmp_path: Path) -> None:
    result = CliRunner().invoke(app, ["sweep", "lab-ur5", "--grid", "duration_s=0.05",
                                      "--grid", "seed=0:2", "--workers", "1", "-q",
                                      "--out", str(tmp_path)])
    assert result.exit_code == 0, result.output
    summary = load_summary(Path(result.output.strip()))
    assert [r.params["seed"] for r in summary.runs] == [0, 1]


def test_a_lab_file_sweep_is_filed_under_the_lab_name(tmp_path: Path,
                                                      monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "my-lab.toml").write_text('robot = "planar"\nduration_s = 0.05\n',
                                                   encoding="utf-8")
    result = CliRunner().invoke(app, ["sweep", "./mine/my-lab.toml", "--grid", "seed=0:2",
                                      "--workers", "1", "-q", "--out", str(tmp_path / "out")])
    assert result.exit_code == 0, result.output
    folder = Path(result.output.strip()).parent
    assert folder.parent == tmp_path / "out" / "sweeps"
    assert folder.name.startswith("my-lab-") and ".toml" not in folder.name


def test_validate_checks_a_sweep_and_the_records_it_lists(local_sweep, tmp_path: Path) -> None:
    import shutil

    out, _summary, path = local_sweep
    copy = tmp_path / "records"
    shutil.copytree(out, copy)
    summary = load_summary(copy / path.relative_to(out))  # as on disk (the resume rewrote it)
    counts = ", ".join(f"{n} {status}" for status, n in summary.counts.items())
    ok = CliRunner().invoke(app, ["validate", str(copy)])
    assert ok.exit_code == 0, ok.output
    assert f"(sweep of lab-ur5, 4 runs: {counts}; every listed record present)" in prose(
        ok.output)
    run = summary.runs[1]
    gone = copy / str(run.record)
    shutil.rmtree(gone.parent)
    bad = CliRunner().invoke(app, ["validate", str(copy / "sweeps")])
    assert bad.exit_code == 2
    assert f"run 1 ({run.status})'s record ({gone}) is missing" in prose(bad.output)


def test_sweep_figure_is_drawn_from_the_summary(local_sweep) -> None:
    """Log y for the minimum, one line per (kind, seed) at the summary's (refined) minima,
    crossings at the interpolated angles, one legend entry per value of the second key."""
    from jacolab.report.sweep_plot import crossing_deg, draw_sweep, run_minimum

    _, summary, _ = local_sweep
    fig = draw_sweep(summary)
    ax_s = fig.axes[-1]
    assert ax_s.get_yscale() == "log"
    low = ax_s.get_ylim()[0]
    xs = [float(v) for v in GRID["elbow_to_deg"]]
    by_params = {(r.params["elbow_to_deg"], r.params["seed"]): r for r in summary.runs}
    minima = [a for a in ax_s.get_lines() if a.get_gid() == "minimum"]
    kinds = list(summary.runs[0].min_sigma_min)
    assert len(minima) == len(kinds) * len(GRID["seed"])
    expected = {tuple(max(run_minimum(by_params[(x, s)], k)[0], low) for x in GRID["elbow_to_deg"])
                for k in kinds for s in GRID["seed"]}
    assert {tuple(line.get_ydata()) for line in minima} == expected
    assert all(list(line.get_xdata()) == xs for line in minima)
    assert all(r.minima[k].refined_sigma_min is not None for r in summary.runs for k in kinds)
    thresholds = [a.get_ydata()[0] for a in ax_s.get_lines() if a.get_gid() == "threshold"]
    assert thresholds == sorted({c.threshold for r in summary.runs for c in r.crossings},
                                reverse=True)
    drawn = sorted(tuple(line.get_ydata()) for ax in fig.axes[:-1] for line in ax.get_lines()
                   if line.get_gid() == "crossing")
    crossings = sorted({(c.kind, c.threshold) for r in summary.runs for c in r.crossings
                        if c.first_down_elbow_deg is not None})
    want = sorted(tuple(y for x in GRID["elbow_to_deg"]
                        if (y := crossing_deg(by_params[(x, s)], k, t)) is not None)
                  for k, t in crossings for s in GRID["seed"])
    assert drawn == want
    assert any(c.first_down_elbow_deg_interpolated != c.first_down_elbow_deg
               for r in summary.runs for c in r.crossings if c.first_down_elbow_deg is not None)
    legend = fig.axes[0].get_legend()
    labels = [t.get_text() for t in legend.get_texts()]
    assert [lab for lab in labels if lab.startswith("seed =")] == ["seed = 0", "seed = 1"]


def test_the_summary_hashes_every_listed_record(local_sweep, tmp_path: Path) -> None:
    """Ran and skipped runs alike carry their record.json's SHA-256 (issue 21 item 3)."""
    import shutil

    from jacolab.files import file_sha256
    from jacolab.record.validate import validate_sweep

    first_out, first, first_path = local_sweep
    for run in first.runs:  # as the sweep ran them
        assert run.status == "ran" and run.record_sha256 == file_sha256(first_out / str(run.record))
    out = tmp_path / "resumed"  # resumed here, on a copy: no reliance on another test's resume
    shutil.copytree(first_out, out)
    _again, path = run_grid("lab-ur5", GRID, out=out, workers=1)
    summary = load_summary(path)
    listed = [run for run in summary.runs if run.record is not None]
    assert listed and {run.status for run in listed} == {"skipped"}
    for run in listed:
        assert run.record_sha256 == file_sha256(out / str(run.record))
    assert path.relative_to(out) == first_path.relative_to(first_out)
    copy = tmp_path / "records"
    shutil.copytree(out, copy)
    target = copy / str(listed[0].record)
    target.write_bytes(target.read_bytes() + b"\n")
    result = validate_sweep(copy / path.relative_to(out))
    assert not result.ok
    assert f"run {listed[0].index} ({listed[0].status})'s record ({target}) was modified" in (
        result.problems[0])


def test_validate_reuses_the_records_it_already_validated(local_sweep) -> None:
    """``jacolab validate records/`` finds each listed record.json itself; the sweep summary's
    check takes those results instead of validating every record a second time."""
    from jacolab.record.validate import (
        SWEEP_CHECKS,
        ValidationResult,
        run_checks,
        validate_paths,
    )

    out, summary, path = local_sweep
    listed = out / str(summary.runs[0].record)
    marked = ValidationResult(listed, None, ["marked as already checked"])
    result = run_checks(ValidationResult(path, validated={listed.resolve(): marked}),
                        SWEEP_CHECKS)
    assert any("marked as already checked" in p for p in result.problems), result.problems
    results = validate_paths([out])  # the records and the summary, each record validated once
    assert all(r.ok for r in results) and {r.path.name for r in results} == {
        "record.json", "sweep.json"}


def _freeze_count(_: object) -> int:
    """In a pool worker: how many objects the forkserver froze before forking it."""
    import gc

    return gc.get_freeze_count()


def test_local_workers_fork_from_a_frozen_warm_heap() -> None:
    from jacolab.scale.engines import run_tasks

    events: list[object] = []
    for _, result, error in run_tasks(_freeze_count, [0, 1], workers=1,
                                      submitted=lambda: events.append("submitted")):
        assert error is None
        events.append(result)
    assert events[0] == "submitted" and len(events) == 3  # once, before the first result
    # jacolab.scale.warm froze the forkserver's heap (imports and the warm-up lab's caches)
    assert all(isinstance(n, int) and n > 10_000 for n in events[1:]), events


@pytest.mark.parametrize(("argv", "early"), [
    (["sweep", "lab-ur5", "--grid", "seed=0:8"], True),
    (["sweep", "lab-ur5", "--grid", "seed=0:8", "--workers", "2"], True),
    (["sweep", "lab-ur5", "--grid", "seed=0:8", "--scheduler", "tcp://127.0.0.1:8786"], False),
    (["sweep", "lab-ur5", "--scheduler=tcp://127.0.0.1:8786", "--grid", "seed=0:8"], False),
    (["sweep", "--help"], False),
    (["run", "lab-ur5"], False),
    ([], False),
])
def test_only_a_local_sweep_starts_its_forkserver_before_the_cli_imports(
        argv: list[str], early: bool) -> None:
    from jacolab.__main__ import _local_sweep

    assert _local_sweep(argv) is early


def test_a_worker_result_is_saved_as_save_record_saves_the_record(ur5_record,
                                                                   tmp_path: Path) -> None:
    """The compact result (:class:`RunResult`) of a record: its bytes are ``save_record``'s,
    its summary fields are those read from the record, and a result whose bytes do not match
    its hash is refused after writing, never listed."""
    import hashlib

    from jacolab.errors import OutputError
    from jacolab.record.io import save_record, save_record_json, to_json
    from jacolab.scale.sweep import RunResult, _outcome, _saved_entry

    data = to_json(ur5_record).encode("utf-8")
    by_record = save_record(ur5_record, tmp_path / "a")
    by_bytes = save_record_json(data, tmp_path / "b", ur5_record.lab, ur5_record.record_id,
                                len(ur5_record.traces.t_s))
    assert by_bytes.read_bytes() == by_record.read_bytes()
    assert by_bytes.relative_to(tmp_path / "b") == by_record.relative_to(tmp_path / "a")
    assert [p.name for p in by_bytes.parent.parent.iterdir()] == [ur5_record.record_id]
    with pytest.raises(OutputError, match="never replaced"):  # never over an existing record
        save_record_json(data, tmp_path / "b", ur5_record.lab, ur5_record.record_id, 1)
    assert by_bytes.read_bytes() == data

    point = resolve_grid("lab-ur5", {"seed": [0]})[0]
    result = RunResult(lab=ur5_record.lab, record_id=ur5_record.record_id,
                       n_ticks=len(ur5_record.traces.t_s), data=data,
                       sha256=hashlib.sha256(data).hexdigest(), outcome=_outcome(ur5_record))
    entry = _saved_entry(point, result, tmp_path / "c", None)
    from_record = _saved_entry(point, ur5_record, tmp_path / "d", None)
    assert entry == from_record and entry.record_sha256 == result.sha256
    assert entry.minima and entry.crossings and entry.min_sigma_min
    bad = RunResult(lab=result.lab, record_id=result.record_id, n_ticks=result.n_ticks,
                    data=data, sha256="0" * 64, outcome=result.outcome)
    with pytest.raises(OutputError, match="is not that of the record the worker sent"):
        _saved_entry(point, bad, tmp_path / "e", None)


def test_a_successful_sweep_process_ends_without_teardown_and_stops_its_forkserver(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """``jacolab sweep`` asks for the teardown-free exit (``skip_teardown``, as ``run``), and
    its early forkserver is stopped by an exit handler, which that exit runs too: the whole
    process, its output read through pipes, ends with its summary path printed, its summary and
    plot written."""
    import os
    import subprocess
    import sys

    cli_app = sys.modules["jacolab.cli.app"]  # the module (jacolab.cli.app is the Typer app)
    monkeypatch.setattr(cli_app, "_skip_teardown", [])
    result = CliRunner().invoke(app, ["sweep", "lab-ur5", "--grid", "duration_s=0.05", "-q",
                                      "--workers", "1", "--out", str(tmp_path / "in")])
    assert result.exit_code == 0, result.output
    assert cli_app.teardown_skipped()
    env = {k: v for k, v in os.environ.items() if not k.startswith("JACOLAB_TEST")}
    done = subprocess.run([sys.executable, "-m", "jacolab", "sweep", "lab-ur5", "--grid",
                           "duration_s=0.05", "-q", "--workers", "1", "--out",
                           str(tmp_path / "out")], capture_output=True, text=True, env=env,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    summary = load_summary(Path(done.stdout.strip()))
    assert [r.status for r in summary.runs] == ["ran"]
    assert (Path(done.stdout.strip()).parent / "sweep.png").stat().st_size > 0
