"""The URDF checker accepts every real arm jacolab ships a preset for, and agrees with PyBullet.

The refusals (duplicate names, zero axes, NaN origins, lower > upper, 300 joints, one-joint arm,
XML bombs) are rows of the failure catalogue (tests/catalogue_cases.py); here the checker must not
refuse a real model, and what it reads must match what PyBullet loads from the same file.
"""

from __future__ import annotations

import pytest

from jacolab.robot.kinematic import KinematicArm
from jacolab.robot.sources import PRESETS, resolve_urdf
from jacolab.robot.urdf_check import MAX_JOINTS, MOVABLE, check_urdf

MORE_ARMS = [
    "pybullet_data:franka_panda/panda.urdf",
    "pybullet_data:xarm/xarm6_robot.urdf",
    "example-robot-data:ur_description/urdf/ur10_robot.urdf",
]


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_every_preset_passes_and_matches_pybullet(name: str) -> None:
    preset = PRESETS[name]
    path = resolve_urdf(preset.urdf)
    summary = check_urdf(path, preset.tool_link)
    with KinematicArm(path, preset.tool_link) as arm:
        assert sorted(j.name for j in summary.joints) == sorted(arm.all_joint_names)
        movable = [j.name for j in summary.joints if j.type in MOVABLE]
        assert set(arm.joint_names) <= set(movable)
    assert len(summary.joints) <= MAX_JOINTS


@pytest.mark.parametrize("source", MORE_ARMS)
def test_other_real_arms_pass(source: str) -> None:
    summary = check_urdf(resolve_urdf(source))
    assert summary.links and summary.joints


@pytest.mark.parametrize("source", [
    "example-robot-data:icub_description/robots/icub.urdf",  # ixx = iyy = -5.4e-20: a zero
    "example-robot-data:romeo_description/urdf/romeo_laas_small.urdf",  # indefinite products
    "example-robot-data:tiago_description/robots/tiago.urdf",
])
def test_real_inertias_that_are_not_quite_physical_pass(source: str) -> None:
    """Negative masses and moments are refused (catalogue rows); these real models, whose
    inertias are rounding-level negative or indefinite off the diagonal, are not."""
    check_urdf(resolve_urdf(source))
