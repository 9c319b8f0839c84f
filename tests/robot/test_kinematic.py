"""The PyBullet arm: joint selection by name, and the Jacobian's point and frame proven by FD.

PyBullet's forward kinematics is single precision (positions and quaternions carry ~1e-7 of
rounding), so the central difference (f(q+h) - f(q-h)) / 2h has a rounding error of order
1e-7 / h and a truncation error of order h^2 |f'''|. Measured over 5 random postures per robot
(max over both blocks): h = 1e-4 -> 1.9e-3, 1e-3 -> 2.7e-4, 5e-3 -> 3.4e-5, 1e-2 -> 2.5e-5.
h = 5e-3 rad with a tolerance of 1e-4 leaves a factor of 3 of margin. A Jacobian at any other
point (e.g. the link's centre of mass, centimetres away) or in other axes differs by 1e-2 or
more, so this test tells them apart.
"""

from __future__ import annotations

import numpy as np
import pytest

from jacolab.crosscheck.finite_diff import fd_jacobian
from jacolab.errors import RobotModelError, UnknownNameError
from jacolab.robot.kinematic import KinematicArm
from jacolab.robot.sources import PRESETS, resolve_urdf

FD_STEP_RAD = 5e-3
FD_TOL = 1e-4


def _random_postures(arm: KinematicArm, count: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    lo = np.maximum(arm.limits.lower_rad, -np.pi)
    hi = np.minimum(arm.limits.upper_rad, np.pi)
    return lo + (hi - lo) * rng.uniform(0.05, 0.95, size=(count, arm.dof))


def test_jacobian_matches_finite_differences_of_fk(preset_arm: tuple[str, KinematicArm]) -> None:
    name, arm = preset_arm
    for q in _random_postures(arm, 5, seed=11):
        arm.set_q(q)
        analytic = arm.jacobian()
        fd = fd_jacobian(arm, q, FD_STEP_RAD)
        err_lin = np.max(np.abs(analytic[:3] - fd[:3]))
        err_ang = np.max(np.abs(analytic[3:] - fd[3:]))
        assert err_lin < FD_TOL, f"{name}: linear block differs from FD by {err_lin:.2e}"
        assert err_ang < FD_TOL, f"{name}: angular block differs from FD by {err_ang:.2e}"


def test_fd_tells_the_frame_origin_from_other_points(preset_arm: tuple[str, KinematicArm]) -> None:
    """The FD check can fail: a Jacobian at a point 5 cm off the frame origin is rejected."""
    name, arm = preset_arm
    q = _random_postures(arm, 1, seed=12)[0]
    arm.set_q(q)
    jac = arm.jacobian()
    offset = np.array([0.05, 0.0, 0.0])
    shifted = jac[:3] - np.cross(offset, jac[3:].T).T  # v_p = v_o + omega x r
    fd = fd_jacobian(arm, q, FD_STEP_RAD)
    assert np.max(np.abs(shifted - fd[:3])) > 100 * FD_TOL, name


def test_arm_joints_are_the_chain_to_the_tool_in_order() -> None:
    panda = PRESETS["panda"]
    with KinematicArm(resolve_urdf(panda.urdf), panda.tool_link) as arm:
        assert arm.joint_names == [f"panda_joint{i}" for i in range(1, 8)]
        assert "panda_finger_joint1" in arm.all_joint_names  # movable, but not in the chain
        assert arm.jacobian().shape == (6, 7)
        assert arm.limits.upper_rad[3] == pytest.approx(-0.0698)
    ur5 = PRESETS["ur5"]
    with KinematicArm(resolve_urdf(ur5.urdf), ur5.tool_link) as arm:
        assert arm.joint_names[2] == "elbow_joint"
        np.testing.assert_allclose(arm.limits.velocity_rad_s, [3.15, 3.15, 3.15, 3.2, 3.2, 3.2])


def test_unknown_tool_link_lists_the_valid_links() -> None:
    ur5 = PRESETS["ur5"]
    with pytest.raises(UnknownNameError) as info:
        KinematicArm(resolve_urdf(ur5.urdf), "tool9")
    message = str(info.value)
    assert "'tool9'" in message
    assert "tool0" in message and "wrist_3_link" in message


def test_unknown_joint_lists_the_arm_joints(preset_arm: tuple[str, KinematicArm]) -> None:
    _, arm = preset_arm
    with pytest.raises(UnknownNameError) as info:
        arm.joint_index("knee")
    assert arm.joint_names[0] in str(info.value)


def test_missing_and_broken_urdf_files_are_clear(tmp_path) -> None:
    with pytest.raises(RobotModelError, match="does not exist"):
        resolve_urdf(str(tmp_path / "nope.urdf"))
    broken = tmp_path / "broken.urdf"
    broken.write_text("<robot name='x'><link name='a'>")
    with pytest.raises(RobotModelError, match="could not parse"):
        KinematicArm(broken, "a")
