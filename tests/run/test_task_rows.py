"""--rows and identically-zero task rows, on a planar two-link arm given as a URDF file (a
custom arm): without --rows the zero rows are explained; with --rows vx,vy the monitored w is
the planar closed form l1 l2 |sin q2|."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from jacolab.api import run_lab
from jacolab.cli.app import app
from jacolab.errors import SpecError
from jacolab.robot.planar import PLANAR_JOINTS, PLANAR_TOOL_LINK, planar_urdf_text

L1, L2 = 0.45, 0.35  # not the preset's lengths: the closed form is computed from these


@pytest.fixture
def planar(tmp_path: Path) -> Path:
    path = tmp_path / "my_planar.urdf"
    path.write_text(planar_urdf_text(L1, L2))
    return path


def _run(urdf: Path, **kw):
    return run_lab(None, out=None, plots=False, urdf=str(urdf), tool_link=PLANAR_TOOL_LINK,
                   elbow_joint=PLANAR_JOINTS[1], posture=[0.6, 0.0], duration_s=0.2,
                   rate_hz=250, **kw)


def test_zero_rows_are_explained_not_below_from_start(planar: Path) -> None:
    rec = _run(planar)
    assert {o.outcome for o in rec.outcomes} == {"zero_rows"}
    labels = [f for f in rec.failures if f.code == "zero_task_rows"]
    assert {f.kind for f in labels} == {"full", "position"}
    full = next(f for f in labels if f.kind == "full")
    assert "v_z, omega_x, omega_y" in full.message and "--rows vx,vy,wz" in full.message
    assert not [f for f in rec.failures if f.code in ("rank_deficient", "joint_speed_over_limit")]


def test_rows_vx_vy_give_the_planar_closed_form(planar: Path) -> None:
    rec = _run(planar, rows=["vy", "vx"])
    assert rec.config.rows == ["vx", "vy"] and list(rec.traces.kinds) == ["full"]
    assert rec.metrics.row_order["full"] == ["v_x", "v_y"]
    trace = rec.traces.kinds["full"]
    assert trace.rows == 2 and all(len(s) == 2 for s in trace.sigma)
    q2 = np.array(rec.traces.q_rad)[:, 1]
    assert np.allclose(trace.w, L1 * L2 * np.abs(np.sin(q2)), rtol=0, atol=1e-12)
    assert not [f for f in rec.failures if f.code == "zero_task_rows"]
    assert {o.outcome for o in rec.outcomes} <= {"crossed", "never_crossed"}
    for e in rec.ellipses:  # J_v's ellipse; its zero v_z row adds nothing to the 2 x 2 block
        assert len(e.directions[0]) == 3
        assert np.allclose(e.semi_axes_mps, trace.sigma[e.tick], atol=1e-12)
    assert rec.straight_elbow is not None and abs(rec.straight_elbow.angle_deg) < 1e-3


def test_rows_with_a_zero_row_chosen_are_explained_too(planar: Path) -> None:
    rec = _run(planar, rows=["vx", "vy", "vz"])
    [label] = [f for f in rec.failures if f.code == "zero_task_rows"]
    assert "v_z" in label.message and "--rows vx,vy,wz" in label.message


def test_bad_rows_are_refused(planar: Path) -> None:
    with pytest.raises(SpecError, match="--length-scale"):
        _run(planar, rows=["vx", "vy"], characteristic_length_m=0.5)
    result = CliRunner().invoke(app, ["run", "--urdf", str(planar), "--tool-link",
                                      PLANAR_TOOL_LINK, "--elbow-joint", PLANAR_JOINTS[1],
                                      "--rows", "vx,vq", "--no-save"])
    print(result.output)
    assert result.exit_code == 2 and "--rows" in result.output and "'vq'" in result.output
