"""The Plant seam: a plant written here, outside the package, drives the real closed loop.

:class:`IntegratorPlant` is an ideal drive: each step integrates ``q += qd_cmd * dt`` exactly,
and its tool pose is forward kinematics of a kinematic model. With it the loop's measured joint
velocity is the previous tick's command, which the tests check tick by tick.
"""

from __future__ import annotations

import numpy as np

from jacolab.robot.engines import KinematicModel, open_model
from jacolab.robot.plant import Plant
from jacolab.robot.sources import PRESETS, resolve_urdf
from jacolab.run.monitor import monitor
from jacolab.servo.control import ControlParams
from jacolab.servo.loop import ClosedLoop, LoopConfig

DT_S = 0.002


class IntegratorPlant:
    """Joint velocities follow the command instantly; positions integrate it (explicit Euler)."""

    def __init__(self, model: KinematicModel, time_step_s: float) -> None:
        self._model = model
        self.time_step_s = time_step_s
        self._q = np.zeros(model.dof)
        self._qd = np.zeros(model.dof)
        self._steps = 0

    @property
    def dof(self) -> int:
        return self._model.dof

    @property
    def time_s(self) -> float:
        return self._steps * self.time_step_s

    def reset(self, q_rad: np.ndarray) -> None:
        self._q = np.array(q_rad, dtype=np.float64)
        self._qd = np.zeros(self.dof)
        self._steps = 0

    def measure(self) -> tuple[np.ndarray, np.ndarray]:
        return self._q.copy(), self._qd.copy()

    def tool_pose(self) -> tuple[np.ndarray, np.ndarray]:
        self._model.set_q(self._q)
        return self._model.tool_pose()

    def command_velocity(self, qd_rad_s: np.ndarray) -> None:
        self._qd = np.array(qd_rad_s, dtype=np.float64)

    def step(self) -> None:
        self._q = self._q + self._qd * self.time_step_s
        self._steps += 1


def test_a_kinematic_integrator_plant_drives_the_closed_loop() -> None:
    preset = PRESETS["ur5"]
    urdf = resolve_urdf(preset.urdf)
    with open_model("pybullet", urdf, preset.tool_link) as plant_model, \
            open_model("pybullet", urdf, preset.tool_link) as controller_model:
        plant: Plant = IntegratorPlant(plant_model, DT_S)
        limits = controller_model.limits.velocity_rad_s
        cfg = LoopConfig(
            controller="pinv", params=ControlParams(), control_kind="position",
            direction=np.array([1.0, 0.0, 0.0]), speed_mps=0.05, n_ticks=6, dt_s=DT_S,
            velocity_limits=limits, window_ticks=50, kinds=("full", "position"),
            rank_rtol=1e-10,
        )
        q0 = np.array([0.0, -1.2, 1.5, -1.9, -1.5708, 0.0])
        loop = ClosedLoop(plant, controller_model, q0, cfg)
        measured = monitor(controller_model, loop, cfg.kinds, task_speed=cfg.speed_mps,
                           velocity_limits_rad_s=limits, rank_rtol=cfg.rank_rtol)
        run = loop.result(measured.jacobians, measured.kinds, measured.latency_ns)
    assert plant.time_s == cfg.n_ticks * DT_S
    np.testing.assert_array_equal(run.q_rad[0], q0)
    for k in range(1, cfg.n_ticks):  # the measured state is the integrated command
        np.testing.assert_array_equal(run.qd_rad_s[k], run.qd_sent[k - 1])
        np.testing.assert_allclose(run.q_rad[k], run.q_rad[k - 1] + run.qd_sent[k - 1] * DT_S,
                                   rtol=0, atol=1e-15)
    assert run.fault_tick is None and not run.saturated.any()
    # away from a singularity the pseudoinverse's command, integrated, moves the tool at the
    # commanded 5 cm/s along x (to first order in the step: J changes over one tick)
    np.testing.assert_allclose(run.twist_cmd, np.tile([0.05, 0.0, 0.0], (cfg.n_ticks, 1)))
    np.testing.assert_allclose(run.twist_achieved[1:], run.twist_cmd[:-1], atol=1e-4)
    np.testing.assert_allclose(run.twist_fk[2:], run.twist_cmd[1:-1], atol=1e-3)


def test_the_loop_depends_on_the_protocols_not_on_pybullet() -> None:
    import ast
    import inspect

    import jacolab.servo.loop as loop_module

    tree = ast.parse(inspect.getsource(loop_module))
    imported = {node.module for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)}
    assert {"jacolab.robot.plant", "jacolab.robot.engines"} <= imported
    assert not imported & {"jacolab.robot.physics", "jacolab.robot.kinematic"}
