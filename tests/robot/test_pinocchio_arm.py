"""PinocchioArm stands in for the PyBullet arm: same joints, limits, Jacobian and tool pose."""

from __future__ import annotations

import numpy as np

from jacolab.robot.kinematic import KinematicArm
from jacolab.robot.pinocchio_model import PinocchioArm


def _postures(arm: KinematicArm, count: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    lo = np.maximum(arm.limits.lower_rad, -np.pi)
    hi = np.minimum(arm.limits.upper_rad, np.pi)
    return lo + (hi - lo) * rng.uniform(0.05, 0.95, size=(count, arm.dof))


def test_same_joints_limits_and_jacobian_as_pybullet(preset_arm: tuple[str, KinematicArm]) -> None:
    name, arm = preset_arm
    model = PinocchioArm(arm.urdf_path, arm.tool_link)
    assert model.joint_names == arm.joint_names, name
    for field in ("lower_rad", "upper_rad", "velocity_rad_s", "effort_nm"):
        np.testing.assert_array_equal(getattr(model.limits, field), getattr(arm.limits, field))
    for q in _postures(arm, 5, seed=3):
        arm.set_q(q)
        model.set_q(q)
        jac = model.jacobian()
        assert jac.shape == (6, arm.dof)
        np.testing.assert_allclose(jac, arm.jacobian(), rtol=0, atol=1e-12, err_msg=name)
        pos, rot = model.tool_pose()
        pb_pos, pb_rot = arm.tool_pose()  # PyBullet poses are float32
        np.testing.assert_allclose(pos, pb_pos, atol=1e-6)
        np.testing.assert_allclose(rot, pb_rot, atol=1e-6)


def test_each_jacobian_is_a_new_array(preset_arm: tuple[str, KinematicArm]) -> None:
    """The monitor scales rows in place (--length-scale): a returned Jacobian must not alias."""
    _, arm = preset_arm
    model = PinocchioArm(arm.urdf_path, arm.tool_link)
    model.set_q(_postures(arm, 1, seed=4)[0])
    first = model.jacobian()
    first *= 0.0
    assert np.abs(model.jacobian()).max() > 0.0
