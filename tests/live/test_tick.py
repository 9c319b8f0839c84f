"""The node's allocation-free controller tick is control() bit for bit, on the MuJoCo Panda."""

from __future__ import annotations

import numpy as np
import pytest

from jacolab.live.node import control_params, start_posture
from jacolab.live.tick import ControllerTick
from jacolab.robot.engines import open_model
from jacolab.robot.plant import open_plant
from jacolab.robot.sources import PRESETS, resolve_urdf
from jacolab.servo.control import CONTROLLERS, control

pytest.importorskip("mujoco")


@pytest.fixture(scope="module")
def arms():  # type: ignore[no-untyped-def]
    preset = PRESETS["panda"]
    urdf = resolve_urdf(preset.urdf)
    with open_plant("mujoco", urdf, preset.tool_link, time_step_s=0.002,
                    gravity_mps2=9.81) as plant, \
            open_model("mujoco", urdf, preset.tool_link) as model, \
            open_model("mujoco", urdf, preset.tool_link) as reference:
        yield plant, model, reference


def test_jacobian_into_is_set_q_then_jacobian(arms) -> None:  # type: ignore[no-untyped-def]
    _, model, reference = arms
    rng = np.random.default_rng(3)
    out = np.zeros((6, model.dof))
    for _ in range(50):
        q = rng.uniform(-2.0, 2.0, model.dof)
        model.jacobian_into(q, out)
        reference.set_q(q)
        assert np.array_equal(out, reference.jacobian())


def test_jacobian_into_without_consecutive_addresses(arms) -> None:  # type: ignore[no-untyped-def]
    """The fallback for an arm whose joints are not consecutive in MjData (fancy indexing)."""
    preset = PRESETS["panda"]
    with open_model("mujoco", resolve_urdf(preset.urdf), preset.tool_link) as model:
        model._qpos_arm = model._jac_arm = None  # as for non-consecutive addresses
        _, _, reference = arms
        out = np.zeros((6, model.dof), order="F")
        q = np.linspace(-1.0, 1.0, model.dof)
        model.jacobian_into(q, out)
        reference.set_q(q)
        assert np.array_equal(out, reference.jacobian())


@pytest.mark.parametrize("linalg", ["private gufuncs", "public fallback"])
@pytest.mark.parametrize("name", CONTROLLERS)
def test_every_controller_matches_control_bit_for_bit(  # type: ignore[no-untyped-def]
        arms, name: str, linalg: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """Both of the tick's linear-algebra paths: numpy's private gufuncs and the public wrappers
    it falls back to where a numpy release lacks them."""
    import jacolab.live.tick as tick_module

    if linalg == "public fallback":
        monkeypatch.setattr(tick_module, "_gufuncs", lambda: (tick_module._public_svd,
                                                              tick_module._public_solve))
    plant, model, reference = arms
    params = control_params()
    tick = ControllerTick(plant, model, name, params, plant.limits.velocity_rad_s)
    rng = np.random.default_rng(11)
    q0 = start_posture(plant.joint_names)
    statuses = set()
    with tick.errstate():
        for i in range(120):
            q = q0 + rng.normal(scale=0.3, size=len(q0))
            if i % 4 == 0:
                q[3] = -0.05 * rng.random()  # the elbow nearly straight: damped / decelerating
            plant.reset(q)
            tick.twist[:] = rng.normal(scale=0.2, size=6)
            tick.run()
            tick.measure_rates()

            def shifted(dq, q=q):  # type: ignore[no-untyped-def]
                reference.set_q(q + dq)
                return reference.jacobian()

            reference.set_q(q)
            jac = reference.jacobian()
            out = control(name, jac, tick.twist.copy(), params, next_jacobian=shifted)
            sent = np.clip(out.qd_rad_s, -plant.limits.velocity_rad_s,
                           plant.limits.velocity_rad_s)
            assert np.array_equal(tick.jac, jac)
            assert np.array_equal(tick.qd_cmd, out.qd_rad_s), (i, out.status)
            assert np.array_equal(tick.sent, sent)
            assert out.sigma is not None and np.array_equal(tick.sigma, out.sigma)
            assert (tick.status, tick.damping, tick.scale, tick.s_min, tick.kappa) == (
                out.status, out.damping, out.scale, out.sigma_min, out.kappa)
            measured_q, measured_qd = plant.measure()
            assert np.array_equal(tick.q, measured_q) and np.array_equal(tick.qd, measured_qd)
            statuses.add(out.status)
    if name == "dls-adaptive":
        assert statuses == {"pinv", "damped"}  # both branches checked
