"""The closed loop: measure, diagnose, control, clamp, guard, step, once per control tick.

Tick ``k`` (time ``k * dt``) runs, in this order:

1. **measure**: joint positions and velocities from the physics (:class:`~jacolab.robot.physics.
   PhysicsArm`), plus Gaussian encoder noise on the positions when perturbed; the tool pose comes
   from the physics state;
2. **diagnose**: the Jacobian of the controller's kinematic model at the measured positions and
   its SVD metrics for every monitored kind (the ``traces`` of the record); the achieved twist
   ``J(q) q_dot``;
3. **control**: the controller sees the measurement of tick ``max(k - latency, 0)`` and turns the
   nominal twist ``speed * [d; 0]`` into joint velocities (:mod:`jacolab.servo.control`);
4. **guard**: a joint whose commanded ``|q_dot_i|`` exceeds its limit is *saturated*; when some
   joint has been saturated for more than ``window_ticks`` consecutive ticks the safety monitor
   halts the arm at this tick (every later command is zero, status ``safety_stop``);
5. **clamp and send**: each command is clipped to ``[-limit_i, limit_i]`` and sent to the drive;
   then the physics advances one step of ``dt``.

The per-tick cost of steps 2 and 3 (model Jacobians, SVDs, controller) is timed with
``time.perf_counter_ns``: it is what a real controller would have to fit in one period.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from jacolab.kinematics.metrics import JacobianMetrics, jacobian_metrics
from jacolab.kinematics.rows import ROWS
from jacolab.kinematics.so3 import so3_log
from jacolab.robot.kinematic import KinematicArm
from jacolab.robot.physics import PhysicsArm
from jacolab.servo.control import ControlParams, control

FloatArray = NDArray[np.float64]
Progress = Callable[[int, int], None]

SAFETY_STOP = "safety_stop"


@dataclass(frozen=True)
class LoopConfig:
    """Everything the loop needs, already resolved (see :mod:`jacolab.run.servo_lab`)."""

    controller: str
    params: ControlParams
    control_kind: str
    direction: FloatArray
    speed_mps: float
    n_ticks: int
    dt_s: float
    velocity_limits: FloatArray
    window_ticks: int
    kinds: tuple[str, ...]
    rank_rtol: float
    encoder_noise_rad: float = 0.0
    latency_ticks: int = 0
    seed: int = 0

    @property
    def twist(self) -> FloatArray:
        """Nominal commanded twist: ``speed * d`` linear, zero angular (full kind)."""
        lin = self.speed_mps * self.direction
        return lin if self.control_kind == "position" else np.concatenate([lin, np.zeros(3)])


@dataclass
class ServoRun:
    """Per-tick arrays of one closed-loop run; row ``k`` is tick ``k``."""

    t_s: FloatArray
    q_rad: FloatArray
    qd_rad_s: FloatArray
    tool_pos_m: FloatArray
    twist_cmd: FloatArray
    twist_achieved: FloatArray
    twist_fk: FloatArray
    qd_cmd: FloatArray
    qd_sent: FloatArray
    saturated: NDArray[np.bool_]
    control_sigma_min: FloatArray
    control_kappa: list[float | None]
    damping: FloatArray
    scale: FloatArray
    status: list[str]
    residual_cmd: FloatArray
    residual_sent: FloatArray
    jacobians: FloatArray
    """Full 6 x n Jacobian at each measured state (kept in memory, not in the record)."""
    metrics: dict[str, list[JacobianMetrics]]
    latency_ns: NDArray[np.int64]
    fault_tick: int | None = None
    line_origin_m: FloatArray = field(default_factory=lambda: np.zeros(3))


def safety_trips(over: Sequence[bool], window_ticks: int) -> int | None:
    """Return the first tick where the over-limit streak is longer than ``window_ticks``.

    ``over[k]`` says some commanded joint speed exceeded its limit at tick ``k``. The streak at
    tick ``k`` counts consecutive over-limit ticks ending at ``k``; the monitor trips when it
    reaches ``window_ticks + 1`` (e.g. 51 ticks = 51 ms at 1 kHz for a 50 ms window).
    """
    streak = 0
    for k, flag in enumerate(over):
        streak = streak + 1 if flag else 0
        if streak > window_ticks:
            return k
    return None


def run_servo_loop(
    physics: PhysicsArm,
    model: KinematicArm,
    q0_rad: FloatArray,
    cfg: LoopConfig,
    progress: Progress | None = None,
) -> ServoRun:
    """Run the closed loop from rest at ``q0_rad`` for ``cfg.n_ticks`` ticks (module docstring)."""
    n, dof = cfg.n_ticks, physics.dof
    rows = ROWS[cfg.control_kind]
    m = rows.stop - rows.start
    limits = np.asarray(cfg.velocity_limits, dtype=np.float64)
    rng = np.random.default_rng(cfg.seed)
    nominal = cfg.twist

    run = ServoRun(
        t_s=np.arange(n, dtype=np.float64) * cfg.dt_s,
        q_rad=np.empty((n, dof)), qd_rad_s=np.empty((n, dof)), tool_pos_m=np.empty((n, 3)),
        twist_cmd=np.empty((n, m)), twist_achieved=np.empty((n, m)), twist_fk=np.zeros((n, m)),
        qd_cmd=np.empty((n, dof)), qd_sent=np.empty((n, dof)),
        saturated=np.zeros((n, dof), dtype=bool), control_sigma_min=np.empty(n),
        control_kappa=[], damping=np.empty(n), scale=np.empty(n), status=[],
        residual_cmd=np.empty(n), residual_sent=np.empty(n), jacobians=np.empty((n, 6, dof)),
        metrics={k: [] for k in cfg.kinds}, latency_ns=np.empty(n, dtype=np.int64),
    )

    def jacobian_at(q: FloatArray) -> FloatArray:
        model.set_q(q)
        return model.jacobian()

    physics.reset(q0_rad)
    streak = 0
    halted = False
    prev_pos = prev_rot = None
    clock = time.perf_counter_ns
    for k in range(n):
        q_true, qd = physics.measure()
        pos, rot = physics.tool_pose()
        q = q_true + rng.normal(0.0, cfg.encoder_noise_rad, dof) if cfg.encoder_noise_rad \
            else q_true
        run.q_rad[k], run.qd_rad_s[k], run.tool_pos_m[k] = q, qd, pos
        if prev_pos is not None and prev_rot is not None:
            fk = np.concatenate([(pos - prev_pos) / cfg.dt_s,
                                 so3_log(rot @ prev_rot.T) / cfg.dt_s])
            run.twist_fk[k] = fk[rows]
        prev_pos, prev_rot = pos, rot

        start = clock()
        jac = jacobian_at(q)
        tick_metrics = {
            kind: jacobian_metrics(jac[ROWS[kind]], task_speed=cfg.speed_mps,
                                   velocity_limits_rad_s=limits, rank_rtol=cfg.rank_rtol)
            for kind in cfg.kinds
        }
        k_obs = max(k - cfg.latency_ticks, 0)
        jac_c = jac if k_obs == k else jacobian_at(run.q_rad[k_obs])
        q_obs = run.q_rad[k_obs]
        out = control(cfg.controller, jac_c[rows], nominal, cfg.params,
                      next_jacobian=lambda dq, q_obs=q_obs: jacobian_at(q_obs + dq)[rows])
        run.latency_ns[k] = clock() - start

        for kind, metric in tick_metrics.items():
            run.metrics[kind].append(metric)
        run.jacobians[k] = jac
        run.twist_achieved[k] = jac[rows] @ qd

        if halted:
            twist_cmd, qd_cmd, status = np.zeros(m), np.zeros(dof), SAFETY_STOP
            over = np.zeros(dof, dtype=bool)
            sent = np.zeros(dof)
        else:
            twist_cmd, qd_cmd, status = out.twist, out.qd_rad_s, out.status
            over = np.abs(qd_cmd) > limits
            streak = streak + 1 if over.any() else 0
            if streak > cfg.window_ticks:
                halted, run.fault_tick, status = True, k, SAFETY_STOP
                sent = np.zeros(dof)
            else:
                sent = np.clip(qd_cmd, -limits, limits)
        physics.command_velocity(sent)
        physics.step()

        run.twist_cmd[k], run.qd_cmd[k], run.qd_sent[k] = twist_cmd, qd_cmd, sent
        run.saturated[k] = over
        run.control_sigma_min[k] = out.sigma_min
        run.control_kappa.append(out.kappa)
        run.damping[k], run.scale[k] = out.damping, out.scale
        run.status.append(status)
        run.residual_cmd[k] = float(np.linalg.norm(twist_cmd - jac_c[rows] @ qd_cmd))
        run.residual_sent[k] = float(np.linalg.norm(twist_cmd - jac_c[rows] @ sent))
        if progress is not None and (k % 100 == 0 or k == n - 1):
            progress(k + 1, n)
    run.line_origin_m = run.tool_pos_m[0].copy()
    return run
