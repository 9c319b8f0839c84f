"""The cross-check and provenance prepared in a forked process give the record the run's own
process gives, and the process never outlives the run.

No timing is asserted (the speed is the benchmark's business). Compared field by field: every
field but the ones two runs never share (record id and time, wall-clock latency, the
cross-check's own wall time).
"""

from __future__ import annotations

import os
import signal
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from jacolab.crosscheck.cross_check import (
    build_panel,
    cross_check,
    lab_panel_parts,
    prepare_check,
)
from jacolab.robot.engines import open_model
from jacolab.robot.sources import PRESETS, resolve_urdf
from jacolab.run import crosscheck_worker as cw
from jacolab.run.lab import run_lab
from jacolab.run.modes import get_mode
from jacolab.run.monitor import HELPER_SHARE_EIGHTHS
from jacolab.run.provenance import collect_provenance, static_provenance
from tests.processes import child_pids

pytestmark = pytest.mark.skipif(not cw.available(), reason="the worker forks on Linux, 2+ CPUs")

VOLATILE = {"record_id", "created_at", "latency", "wall_time_s"}
SHORT = {"duration_s": 0.5}  # 501 ticks: still through every threshold of lab-ur5


def _differences(a: Any, b: Any, path: str = "") -> list[str]:
    """Paths where two dumped records differ, the volatile fields skipped."""
    if isinstance(a, dict) and isinstance(b, dict):
        out = [f"{path}.{k} (missing on one side)" for k in set(a) ^ set(b)]
        for k in set(a) & set(b):
            if k not in VOLATILE:
                out += _differences(a[k], b[k], f"{path}.{k}")
        return out
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{path} (length {len(a)} vs {len(b)})"]
        return [d for i, (x, y) in enumerate(zip(a, b, strict=True))
                for d in _differences(x, y, f"{path}[{i}]")]
    return [] if (type(a), a) == (type(b), b) else [f"{path}: {a!r} vs {b!r}"]


@pytest.fixture
def answers(monkeypatch: pytest.MonkeyPatch) -> list[Any]:
    """Every answer a worker gave in this test (None where the run computed it itself)."""
    seen: list[Any] = []
    original = cw.CrossCheckWorker.answer

    def spy(self: cw.CrossCheckWorker) -> Any:
        got = original(self)
        seen.append(got)
        return got

    monkeypatch.setattr(cw.CrossCheckWorker, "answer", spy)
    return seen


@pytest.fixture
def sweeps(monkeypatch: pytest.MonkeyPatch) -> list[Any]:
    """Every half sweep a worker measured in this test (None where it could not)."""
    seen: list[Any] = []
    original = cw.CrossCheckWorker.swept

    def spy(self: cw.CrossCheckWorker) -> Any:
        got = original(self)
        seen.append(got)
        return got

    monkeypatch.setattr(cw.CrossCheckWorker, "swept", spy)
    return seen


@pytest.mark.parametrize("lab", ["lab-ur5", "lab-planar"])
def test_the_record_is_the_same_with_the_worker(lab: str, answers: list[Any],
                                                sweeps: list[Any]) -> None:
    before = child_pids()
    ticks: list[tuple[int, int]] = []
    there = run_lab(lab, out=None, crosscheck_process=True,
                    progress=lambda done, total: ticks.append((done, total)), **SHORT)
    here = run_lab(lab, out=None, crosscheck_process=False, **SHORT)
    section, provenance = answers[0]
    assert section is not None and provenance is not None, "the worker did not answer"
    assert len(answers) == 1  # the in-process run started no worker
    n = len(there.traces.t_s)
    assert len(sweeps) == 1 and sweeps[0] is not None  # it measured the second half
    assert len(sweeps[0].latency_ns) == (n * HELPER_SHARE_EIGHTHS) // 8
    assert ticks[0] == (1, n) and ticks[-1] == (n, n)
    assert there.crosscheck.n_crossing > 0  # the crossing postures came after the fork
    assert _differences(there.model_dump(mode="json"), here.model_dump(mode="json")) == []
    assert there.crosscheck.verdict == "agree"
    assert (there.crosscheck.worked_example is None) == (lab != "lab-planar")
    assert child_pids() == before


def test_a_killed_worker_leaves_the_same_record(monkeypatch: pytest.MonkeyPatch,
                                                answers: list[Any], tmp_path: Path) -> None:
    """SIGKILL the worker as soon as it is forked: the run cross-checks and collects the
    provenance itself, saves the same record and leaves no process behind."""
    original = cw.CrossCheckWorker.__init__
    pids: list[int] = []

    def fork_then_kill(self: cw.CrossCheckWorker, *args: Any, **kwargs: Any) -> None:
        original(self, *args, **kwargs)
        assert self.pid is not None
        pids.append(self.pid)
        os.kill(self.pid, signal.SIGKILL)

    monkeypatch.setattr(cw.CrossCheckWorker, "__init__", fork_then_kill)
    before = child_pids()
    there = run_lab("lab-ur5", out=tmp_path, crosscheck_process=True, **SHORT)
    here = run_lab("lab-ur5", out=None, crosscheck_process=False, **SHORT)
    assert pids and answers == [(None, None)]
    assert _differences(there.model_dump(mode="json", exclude={"artifacts"}),
                        here.model_dump(mode="json", exclude={"artifacts"})) == []
    assert len(list(tmp_path.rglob("record.json"))) == 1
    assert child_pids() == before
    with pytest.raises(ChildProcessError):
        os.waitpid(pids[0], os.WNOHANG)  # reaped, not a zombie


def test_a_worker_killed_mid_sweep_leaves_the_same_record(monkeypatch: pytest.MonkeyPatch,
                                                          sweeps: list[Any]) -> None:
    """SIGKILL the worker once it has the second half of the sweep: this process measures
    those ticks, cross-checks and collects the provenance itself; the same record."""
    original = cw.CrossCheckWorker.sweep

    def sweep_then_kill(self: cw.CrossCheckWorker, *args: Any) -> bool:
        started = original(self, *args)
        assert started and self.pid is not None
        os.kill(self.pid, signal.SIGKILL)
        return started

    monkeypatch.setattr(cw.CrossCheckWorker, "sweep", sweep_then_kill)
    before = child_pids()
    there = run_lab("lab-ur5", out=None, crosscheck_process=True, **SHORT)
    here = run_lab("lab-ur5", out=None, crosscheck_process=False, **SHORT)
    assert sweeps == [None]
    assert len(there.traces.t_s) == len(here.traces.t_s)
    assert _differences(there.model_dump(mode="json"), here.model_dump(mode="json")) == []
    assert child_pids() == before


def test_an_interrupt_mid_run_stops_and_reaps_the_worker(monkeypatch: pytest.MonkeyPatch,
                                                         tmp_path: Path) -> None:
    mode = get_mode("sweep")
    original = cw.CrossCheckWorker.__init__
    pids: list[int] = []

    def remember(self: cw.CrossCheckWorker, *args: Any, **kwargs: Any) -> None:
        original(self, *args, **kwargs)
        assert self.pid is not None
        pids.append(self.pid)

    def interrupted(session: Any) -> Any:
        raise KeyboardInterrupt

    monkeypatch.setattr(cw.CrossCheckWorker, "__init__", remember)
    monkeypatch.setattr(mode, "measure", interrupted)
    before = child_pids()
    with pytest.raises(KeyboardInterrupt):
        run_lab("lab-ur5", out=tmp_path, crosscheck_process=True, **SHORT)
    assert pids, "no worker was started"
    assert child_pids() == before
    assert not list(tmp_path.rglob("record.json"))


def test_an_unused_worker_is_stopped_and_reaped() -> None:
    with open_model("pybullet", resolve_urdf(PRESETS["ur5"].urdf), "tool0") as arm:
        before = child_pids()
        with cw.CrossCheckWorker(arm, seed=0) as worker:
            assert worker.pid in child_pids()
        assert child_pids() == before
        worker.submit(None)  # after close: nothing to send to, nothing raised
        assert worker.answer() == (None, None)


def test_provenance_only_when_the_run_checks_in_process() -> None:
    """A run with other engines' models (MuJoCo) asks the worker for the provenance only."""
    with (open_model("pybullet", resolve_urdf(PRESETS["ur5"].urdf), "tool0") as arm,
          cw.CrossCheckWorker(arm, seed=0) as worker):
        worker.submit(None)
        section, static = worker.answer()
    assert section is None and static == static_provenance()
    mine = collect_provenance("x").model_dump()
    theirs = collect_provenance("x", static=static).model_dump()
    assert mine == theirs


def test_a_prepared_check_is_the_plain_check_and_falls_back_on_other_postures() -> None:
    with open_model("pybullet", resolve_urdf(PRESETS["ur5"].urdf), "tool0") as arm:
        q = np.tile(np.array([0.0, -1.2, 0.0, -1.6, 1.6, 0.0]), (21, 1))
        q[:, 2] = np.linspace(np.pi / 2, 0.0, 21)
        trajectory, crossings = lab_panel_parts(q, [])
        for seed, prepared_seed in ((3, 3), (3, 4)):  # 4: no posture matches, all evaluated
            panel = build_panel(arm, seed, trajectory=trajectory, crossings=crossings)
            prepared = prepare_check(arm, prepared_seed)
            plain = cross_check(arm, panel, seed=seed).model_dump(exclude={"wall_time_s"})
            got = cross_check(arm, panel, seed=seed, prepared=prepared)
            assert got.model_dump(exclude={"wall_time_s"}) == plain
            assert got.wall_time_s >= prepared.elapsed_s
        with pytest.raises(ValueError, match="default methods"):
            cross_check(arm, panel, seed=3, prepared=prepared, pybullet_point="com")
