"""Custom arms: joint types (a prismatic elbow is refused; prismatic joints elsewhere work and
the units note says so) and the straight elbow found on the model."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from jacolab.api import run_lab
from jacolab.errors import RobotModelError
from jacolab.robot.kinematic import KinematicArm

_INERTIA = ('<inertial><mass value="1"/><inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" '
            'iyz="0" izz="1e-3"/></inertial>')


def _joint(name: str, kind: str, parent: str, child: str, xyz: str, axis: str,
           limits: str) -> str:
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz}"/><axis xyz="{axis}"/><limit {limits} effort="10"/></joint>')


SLIDER_URDF = "\n".join([
    '<?xml version="1.0"?>', '<robot name="slider_arm">', '<link name="base"/>',
    *(f'<link name="{n}">{_INERTIA}</link>' for n in ("l1", "l2", "l3", "l4")),
    '<link name="tip"/>',
    _joint("turn", "revolute", "base", "l1", "0 0 0.1", "0 0 1",
           'lower="-3" upper="3" velocity="2"'),
    _joint("slide", "prismatic", "l1", "l2", "0 0 0.1", "0 0 1",
           'lower="0" upper="0.5" velocity="0.4"'),
    _joint("bend", "revolute", "l2", "l3", "0.3 0 0", "0 1 0",
           'lower="-2.5" upper="2.5" velocity="2"'),
    _joint("flex", "revolute", "l3", "l4", "0.3 0 0", "0 1 0",
           'lower="-2.5" upper="2.5" velocity="2"'),
    '<joint name="tool" type="fixed"><parent link="l4"/><child link="tip"/>'
    '<origin xyz="0.2 0 0"/></joint>',
    "</robot>",
])


@pytest.fixture
def slider(tmp_path: Path) -> Path:
    path = tmp_path / "slider_arm.urdf"
    path.write_text(SLIDER_URDF)
    return path


def test_a_prismatic_elbow_is_refused_naming_its_type(slider: Path) -> None:
    with pytest.raises(RobotModelError) as err:
        run_lab(None, out=None, plots=False, urdf=str(slider), tool_link="tip",
                elbow_joint="slide")
    text = str(err.value)
    assert "'slide' is prismatic" in text and "bend" in text and "flex" in text


def test_prismatic_joints_elsewhere_work_and_the_units_note_says_so(slider: Path) -> None:
    rec = run_lab(None, out=None, plots=False, urdf=str(slider), tool_link="tip",
                  elbow_joint="flex", posture=[0.2, 0.25, 0.4, 0.0], elbow_from_deg=60,
                  elbow_to_deg=-10, duration_s=0.2, rate_hz=200, jacobian="position")
    note = rec.metrics.units_note
    assert "Prismatic arm joint(s) slide" in note and "m/s per m/s" in note
    assert rec.robot.joint_names == ["turn", "slide", "bend", "flex"]
    assert rec.crosscheck is not None and rec.crosscheck.verdict == "agree"
    with KinematicArm(slider, "tip") as arm:  # the slide's column: its axis, world z, in m/s/(m/s)
        assert arm.joint_types == ["revolute", "prismatic", "revolute", "revolute"]
        arm.set_q(np.array([0.2, 0.25, 0.4, 0.0]))
        assert np.allclose(arm.jacobian()[:, 1], [0, 0, 1, 0, 0, 0], atol=1e-12)
