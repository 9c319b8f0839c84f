"""Issue 18 item 6: every dip of sigma_min below a threshold or towards a rank loss is refined,
not only the deepest: a UR5 motion through the wrist singularity and, 2.5 s later, the elbow
singularity gets two rank-loss labels, each with its refined time and sub-tick value."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from jacolab.api import run_motion
from jacolab.run.refine import BETWEEN_TICKS_CODE

UR5_JOINTS = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
              "wrist_2_joint", "wrist_3_joint")
RATE_HZ = 100.0
T_WRIST_S = 1.0004
"""wrist_2 = 0.8 (t - T_WRIST_S) rad: sin q5 = 0 (the wrist singularity) 0.04 of a tick after
tick 100."""
T_ELBOW_S = 3.5035
"""elbow = 0.5 (T_ELBOW_S - t) rad: sin q3 = 0 (the elbow singularity) midway between ticks 350
and 351. The shoulder factor of det J stays near -0.5 m throughout (FACTS.md's UR5 det)."""


def _two_singularities_csv(path: Path) -> Path:
    t = np.arange(451) / RATE_HZ
    q = np.zeros((t.size, 6))
    q[:, 1], q[:, 3] = -1.0, -1.2
    q[:, 2] = 0.5 * (T_ELBOW_S - t)
    q[:, 4] = 0.8 * (t - T_WRIST_S)
    lines = ["t," + ",".join(UR5_JOINTS)]
    lines += [",".join(repr(float(v)) for v in (t[k], *q[k])) for k in range(t.size)]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def record(tmp_path_factory: pytest.TempPathFactory):
    csv = _two_singularities_csv(tmp_path_factory.mktemp("dips") / "wrist_then_elbow.csv")
    return run_motion(csv, out=None, robot="ur5")


def test_the_wrist_dip_is_the_deeper_sampled_one(record) -> None:
    full = next(s for s in record.summary if s.kind == "full")
    assert full.min_sigma_min_tick == 100 and full.min_rank == 6
    sigma_min = np.array(record.traces.kinds["full"].sigma_min)
    assert sigma_min[350] > sigma_min[100]  # the elbow's sampled dip is shallower


def test_both_singularities_are_refined_with_their_time_and_value(record) -> None:
    full = next(s for s in record.summary if s.kind == "full")
    assert [m.tick for m in full.minima] == [100, 350]
    wrist, elbow = full.minima
    assert wrist.t_s == pytest.approx(T_WRIST_S, abs=1e-9)
    assert elbow.t_s == pytest.approx(T_ELBOW_S, abs=1e-9)
    assert elbow.elbow_deg == pytest.approx(0.0, abs=1e-6)
    for m in full.minima:
        assert m.rank == 5 and m.sampled_rank == 6
        assert m.sigma_min < 1e-12 < m.sampled_sigma_min
    assert full.refined == wrist  # the global search is the deepest sampled dip's


def test_each_rank_loss_gets_its_own_label(record) -> None:
    labels = [f for f in record.failures if f.code == BETWEEN_TICKS_CODE and f.kind == "full"]
    assert [f.tick for f in labels] == [100, 350]
    for label, t in zip(labels, ("t = 1.0004 s", "t = 3.5035 s"), strict=True):
        assert t in label.message
        assert label.value is not None and label.value < 1e-12


def test_a_golden_of_the_motion_holds_its_refined_dips(record) -> None:
    """Every dip's search ticks are stored in a golden, so its location compares by its class."""
    from jacolab.compare.golden import select_ticks

    ticks = set(select_ticks(record))
    assert {99, 100, 101, 349, 350, 351} <= ticks


def test_dip_ticks_separates_dips_and_ignores_jitter() -> None:
    from jacolab.run.refine import dip_ticks

    x = np.abs(np.linspace(-1.0, 1.0, 41)) * 0.2 + 0.001   # a V to 0.001 at tick 20
    x = np.concatenate([x, x[1:] + 0.003])                 # a second V to 0.004 at tick 60
    x[5] -= 1e-4                                           # jitter: a shallow local minimum
    assert dip_ticks(x, [0.01], 0.0) == [20, 60]
    smooth = 0.5 + (np.linspace(-1, 1, 21) ** 2)           # a smooth dip far above thresholds
    assert dip_ticks(smooth, [0.01], 0.0) == []
    plateau = np.array([0.3, 0.005, 0.004, 0.0045, 0.004, 0.3])  # one dip, not three
    assert dip_ticks(plateau, [0.01], 0.0) == [2]
