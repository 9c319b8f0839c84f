"""--rows and identically-zero task rows, on planar arms given as URDF files (custom arms).

A three-link planar arm's 3 x 3 position Jacobian has a zero v_z row, so its sigma_min is 0 at
every tick: that is explained, not reported as "below from start". A two-link arm's 3 x 2
position Jacobian has the same zero row but still rank 2, so nothing is flagged there; with
--rows vx,vy its monitored w is the planar closed form l1 l2 |sin q2|."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from jacolab.api import run_lab
from jacolab.cli.app import app
from jacolab.errors import SpecError
from jacolab.robot.planar import PLANAR_JOINTS, PLANAR_TOOL_LINK, planar_urdf_text
from tests.run.cli_runner import CliRunner

L1, L2 = 0.45, 0.35  # not the preset's lengths: the closed form is computed from these


@pytest.fixture
def planar(tmp_path: Path) -> Path:
    path = tmp_path / "my_planar.urdf"
    path.write_text(planar_urdf_text(L1, L2))
    return path


def _three_link_urdf(lengths: tuple[float, float, float]) -> str:
    """A planar arm of three revolute z joints with links along x; tool at the last tip."""
    links, joints, parent = ['<link name="base"/>'], [], "base"
    inertial = ('<inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" '
                'iyz="0" izz="0.01"/></inertial>')
    offsets = (0.0, *lengths[:2])
    for i, x in enumerate(offsets, start=1):
        links.append(f'<link name="l{i}">{inertial}</link>')
        joints.append(f'<joint name="q{i}" type="revolute"><parent link="{parent}"/><child '
                      f'link="l{i}"/><origin xyz="{x} 0 0"/><axis xyz="0 0 1"/><limit '
                      'lower="-3" upper="3" effort="10" velocity="2"/></joint>')
        parent = f"l{i}"
    links.append(f'<link name="tip">{inertial}</link>')
    joints.append(f'<joint name="tip_fixed" type="fixed"><parent link="l3"/><child link="tip"/>'
                  f'<origin xyz="{lengths[2]} 0 0"/></joint>')
    return '<?xml version="1.0"?>\n<robot name="planar3">\n' + "\n".join(links + joints) + \
        "\n</robot>\n"


@pytest.fixture
def planar3(tmp_path: Path) -> Path:
    path = tmp_path / "my_planar3.urdf"
    path.write_text(_three_link_urdf((0.4, 0.3, 0.2)))
    return path


def _run3(urdf: Path, **kw):
    return run_lab(None, out=None, plots=False, urdf=str(urdf), tool_link="tip",
                   elbow_joint="q2", posture=[0.6, 0.0, 0.3], duration_s=0.2, rate_hz=250, **kw)


def _run(urdf: Path, **kw):
    return run_lab(None, out=None, plots=False, urdf=str(urdf), tool_link=PLANAR_TOOL_LINK,
                   elbow_joint=PLANAR_JOINTS[1], posture=[0.6, 0.0], duration_s=0.2,
                   rate_hz=250, **kw)


def test_zero_rows_are_explained_not_below_from_start(planar3: Path) -> None:
    rec = _run3(planar3)
    position = {o.outcome for o in rec.outcomes if o.kind == "position"}
    assert position == {"zero_rows"}  # 3 x 3 with v_z = 0: rank at most 2 at every tick
    assert {o.outcome for o in rec.outcomes if o.kind == "full"} <= {"crossed", "never_crossed"}
    [label] = [f for f in rec.failures if f.code == "zero_task_rows"]
    assert label.kind == "position"  # the 6 x 3 full Jacobian keeps v_x, v_y, omega_z: rank 3
    assert "v_z" in label.message and "--rows vx,vy,wz" in label.message
    assert not [f for f in rec.failures if f.kind == "position"
                and f.code in ("rank_deficient", "joint_speed_over_limit")]


def test_a_zero_row_that_leaves_full_rank_is_not_flagged(planar: Path) -> None:
    rec = _run(planar)  # two links: the 3 x 2 position rows keep rank 2 despite v_z = 0
    assert not [f for f in rec.failures if f.code == "zero_task_rows"]
    assert "zero_rows" not in {o.outcome for o in rec.outcomes}
    assert rec.traces.kinds["position"].sigma_min[0] > 1e-2  # healthy at the start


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


def test_rows_with_a_zero_row_chosen_are_explained_too(planar3: Path) -> None:
    rec = _run3(planar3, rows=["vx", "vy", "vz"])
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


def test_rows_are_named_in_every_table_label_and_figure() -> None:
    """Issue 18 item 8: a --rows run is labelled by its rows, never "6xN = full"."""
    from jacolab.report.figure_style import kind_label
    from tests.text import prose

    result = CliRunner(env={"COLUMNS": "200"}).invoke(
        app, ["run", "lab-planar", "--rows", "vx,vy", "--duration", "0.3", "--no-save"])
    print(result.output)
    assert result.exit_code == 0
    text = prose(result.output)
    assert "6xN" not in text and "full 6xN" not in text
    assert "J: v_x,v_y = rows v_x,v_y of the full Jacobian" in text
    table_rows = [line.split() for line in result.output.splitlines()
                  if line.strip().startswith(("v_x,v_y", "6xN", "3xN"))]
    assert table_rows and all(r[0] == "v_x,v_y" for r in table_rows)
    rec = run_lab("lab-planar", out=None, plots=False, rows=["vx", "vy"], duration_s=0.3)
    ranked = [f for f in rec.failures if f.kind == "full"]
    assert ranked and all("rows vx,vy (2xN of the full)" in f.message for f in ranked)
    assert kind_label(rec, "full") == "full rows v_x,v_y (2xN)"
