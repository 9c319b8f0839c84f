"""The MuJoCo engine and plant: mj_jacSite in the project's convention, a plant that tracks."""

from __future__ import annotations

import numpy as np
import pytest

from jacolab.errors import UnknownNameError
from jacolab.robot.engines import open_model
from jacolab.robot.mujoco_model import TOOL_SITE, mujoco_version
from jacolab.robot.plant import Plant, open_plant
from jacolab.robot.sources import PRESETS, resolve_urdf

PANDA = PRESETS["panda"]


def _bounds(lower: np.ndarray, upper: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    limited = lower <= upper  # continuous joints are reported with lower > upper
    return np.where(limited, lower, -np.pi), np.where(limited, upper, np.pi)


@pytest.mark.parametrize("robot", ["panda", "ur5", "kuka"])
def test_mj_jac_site_matches_pinocchio_over_random_postures(robot: str) -> None:
    preset = PRESETS[robot]
    urdf = resolve_urdf(preset.urdf)
    with open_model("mujoco", urdf, preset.tool_link) as mj, \
            open_model("pinocchio", urdf, preset.tool_link) as pin:
        assert mj.joint_names == pin.joint_names
        lo, hi = _bounds(mj.limits.lower_rad, mj.limits.upper_rad)
        worst = pose = 0.0
        for q in np.random.default_rng(5).uniform(lo, hi, size=(200, mj.dof)):
            mj.set_q(q)
            pin.set_q(q)
            worst = max(worst, float(np.abs(mj.jacobian() - pin.jacobian()).max()))
            p_mj, r_mj = mj.tool_pose()
            p_pin, r_pin = pin.tool_pose()
            pose = max(pose, float(np.abs(p_mj - p_pin).max()), float(np.abs(r_mj - r_pin).max()))
    assert worst < 1e-12  # measured 1.7e-15 (Panda)
    assert pose < 1e-12


def test_the_mujoco_model_has_pybullets_joints_and_urdf_limits() -> None:
    urdf = resolve_urdf(PANDA.urdf)
    with open_model("mujoco", urdf, PANDA.tool_link) as mj, \
            open_model("pybullet", urdf, PANDA.tool_link) as pb:
        assert mj.joint_names == pb.joint_names  # fingers are not arm joints
        for field in ("lower_rad", "upper_rad", "velocity_rad_s", "effort_nm"):
            np.testing.assert_array_equal(getattr(mj.limits, field), getattr(pb.limits, field))


def test_an_unknown_tool_link_names_the_bodies() -> None:
    with pytest.raises(UnknownNameError) as caught:
        open_model("mujoco", resolve_urdf(PANDA.urdf), "panda_no_such_link")
    assert "panda_hand_tcp" in str(caught.value)


def _run(plant: Plant, q0: np.ndarray, cmd: np.ndarray, steps: int) -> np.ndarray:
    plant.reset(q0)
    plant.command_velocity(cmd)
    out = []
    for _ in range(steps):
        plant.step()
        q, qd = plant.measure()
        out.append(np.concatenate([q, qd, plant.tool_pose()[0]]))
    return np.array(out)


def test_the_plant_tracks_a_velocity_command_deterministically() -> None:
    urdf = resolve_urdf(PANDA.urdf)
    q0 = np.array([0.0, 0.0, 0.0, -1.3, 0.0, 1.57, 0.785])
    cmd = np.array([0.1, -0.2, 0.3, 0.4, -0.5, 0.6, -0.7])
    with open_plant("mujoco", urdf, PANDA.tool_link, time_step_s=0.001,
                    gravity_mps2=9.81) as plant:
        assert plant.dof == 7 and plant.version == mujoco_version()
        first = _run(plant, q0, cmd, 300)
        assert plant.time_s == pytest.approx(0.3)
        second = _run(plant, q0, cmd, 300)
        qd = first[:, 7:14]
        assert np.abs(qd[50:] - cmd).max() < 0.05  # measured 0.03 (joint 2, coupling)
        assert np.abs(qd[-1] - cmd).max() < 0.005
        with pytest.raises(ValueError, match="clamp it"):
            plant.command_velocity(plant.limits.velocity_rad_s * 1.01)
        assert plant.contacts() == 0
    np.testing.assert_array_equal(first, second)  # bit-identical


def test_the_tool_site_is_at_the_tool_link_origin() -> None:
    urdf = resolve_urdf(PANDA.urdf)
    with open_plant("mujoco", urdf, PANDA.tool_link, time_step_s=0.001,
                    gravity_mps2=9.81) as plant, \
            open_model("pinocchio", urdf, PANDA.tool_link) as pin:
        q0 = np.array([0.2, -0.3, 0.1, -1.9, 0.4, 1.2, 0.3])
        plant.reset(q0)
        pin.set_q(q0)
        np.testing.assert_allclose(plant.tool_pose()[0], pin.tool_pose()[0], atol=1e-12)
    assert TOOL_SITE == "jacolab_tool"
