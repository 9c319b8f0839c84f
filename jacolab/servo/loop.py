"""The closed loop: measure, diagnose, control, clamp, guard, step, once per control tick.

Tick ``k`` (time ``k * dt``) runs, in this order:

1. **measure**: joint positions and velocities from the plant (a :class:`~jacolab.robot.plant.
   Plant`: PyBullet physics, :class:`~jacolab.robot.physics.PhysicsArm`, in the labs), plus
   Gaussian encoder noise on the positions when perturbed; the tool pose comes from the plant's
   state;
2. **diagnose** (done by the one monitor loop, :func:`jacolab.run.monitor.monitor`, which drives
   :class:`ClosedLoop` as a motion source): the Jacobian of the controller's kinematic model at
   the measured positions and its SVD metrics for every monitored kind (the ``traces`` of the
   record); the achieved twist ``J(q) q_dot``;
3. **control**: the controller sees the measurement of tick ``max(k - latency, 0)`` and turns the
   nominal twist ``speed * [d; 0]`` into joint velocities (:mod:`jacolab.servo.control`);
4. **guard**: a joint whose commanded ``|q_dot_i|`` exceeds its limit is *saturated*; when some
   joint has been saturated for more than ``window_ticks`` consecutive ticks the safety monitor
   trips at this tick: from it on the controller's output is discarded (status ``safety_stop``)
   and the stop of :mod:`jacolab.servo.stop` sends the targets (``coordinated``: the measured
   joint velocity at the trip times a common factor ramping to 0; ``per-joint``: zeros);
5. **clamp and send**: each command is clipped to ``[-limit_i, limit_i]`` and sent to the drive;
   then the plant advances one step of ``dt``.

The per-tick cost of steps 2 to 5 without the plant step (model Jacobians, singular values,
controller, guard, send) is timed with ``time.perf_counter_ns``: it is what a real controller
would have to fit in one period.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from jacolab.kinematics.metrics import MetricColumns
from jacolab.kinematics.rows import ROWS
from jacolab.kinematics.so3 import so3_log
from jacolab.robot.engines import KinematicModel
from jacolab.robot.plant import Plant
from jacolab.servo.control import ControlParams, control
from jacolab.servo.stop import Stop
from jacolab.spec.choices import StopMode

FloatArray = NDArray[np.float64]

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
    stop_mode: StopMode = "coordinated"
    """After a safety stop: ``coordinated`` or ``per-joint`` (:mod:`jacolab.servo.stop`)."""
    stop_ramp_s: float = 0.005
    """Shortest coordinated stop (s): the common factor's step is at most ``dt / stop_ramp_s``."""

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
    metrics: dict[str, MetricColumns]
    latency_ns: NDArray[np.int64]
    fault_tick: int | None = None
    stop_reference_rad_s: FloatArray | None = None
    """The stop's reference joint velocity (None: no safety stop)."""
    line_origin_m: FloatArray = field(default_factory=lambda: np.zeros(3))


class SafetyMonitor:
    """Halts the arm when a commanded joint speed stays over its limit too long.

    ``update(over)`` is called once per tick with "some commanded joint speed exceeds its limit";
    the streak counts consecutive such ticks, and the monitor trips at the tick where the streak
    exceeds ``window_ticks`` (e.g. the 51st tick = 51 ms at 1 kHz for a 50 ms window).
    """

    def __init__(self, window_ticks: int) -> None:
        self.window_ticks = window_ticks
        self.streak = 0

    def update(self, over_limit: bool) -> bool:
        """Count tick ``over_limit``; return True when the arm must halt now."""
        self.streak = self.streak + 1 if over_limit else 0
        return self.streak > self.window_ticks


class ClosedLoop:
    """The closed loop as a motion source for :func:`jacolab.run.monitor.monitor`.

    ``state(k)`` measures the plant (step 1 of the module docstring), ``act(k, J)`` runs steps
    3 to 5 on the monitor's Jacobian ``J`` of the measured state (step 2 is the monitor's), and
    ``advance(k)`` steps the plant. :meth:`result` joins the loop's arrays with the monitor's
    :class:`~jacolab.run.monitor.Measurements` into a :class:`ServoRun`.
    """

    def __init__(
        self, plant: Plant, model: KinematicModel, q0_rad: FloatArray, cfg: LoopConfig
    ) -> None:
        n, dof = cfg.n_ticks, plant.dof
        self.n_ticks = n
        self._plant, self._model, self._cfg = plant, model, cfg
        self._rows = ROWS[cfg.control_kind]
        m = self._rows.stop - self._rows.start
        self._limits = np.asarray(cfg.velocity_limits, dtype=np.float64)
        self._rng = np.random.default_rng(cfg.seed)
        self._nominal = cfg.twist
        self._safety = SafetyMonitor(cfg.window_ticks)
        self._halted = False
        self._stop = Stop(cfg.stop_mode, self._limits, cfg.dt_s, cfg.stop_ramp_s)
        self._prev: tuple[FloatArray, FloatArray] | None = None
        self._qd = np.zeros(dof)
        self.q_rad = np.empty((n, dof))
        self.qd_rad_s = np.empty((n, dof))
        self.tool_pos_m = np.empty((n, 3))
        self.twist_cmd = np.empty((n, m))
        self.twist_achieved = np.empty((n, m))
        self.twist_fk = np.zeros((n, m))
        self.qd_cmd = np.empty((n, dof))
        self.qd_sent = np.empty((n, dof))
        self.saturated = np.zeros((n, dof), dtype=bool)
        self.control_sigma_min = np.empty(n)
        self.control_kappa: list[float | None] = []
        self.damping = np.empty(n)
        self.scale = np.empty(n)
        self.status: list[str] = []
        self.residual_cmd = np.empty(n)
        self.residual_sent = np.empty(n)
        self.fault_tick: int | None = None
        plant.reset(q0_rad)

    def _jacobian_at(self, q: FloatArray) -> FloatArray:
        self._model.set_q(q)
        return self._model.jacobian()

    def state(self, k: int) -> FloatArray:
        """Step 1: the measured joint positions (plus encoder noise) at tick ``k``."""
        cfg = self._cfg
        q_true, qd = self._plant.measure()
        pos, rot = self._plant.tool_pose()
        q = q_true + self._rng.normal(0.0, cfg.encoder_noise_rad, q_true.shape[0]) \
            if cfg.encoder_noise_rad else q_true
        self.q_rad[k], self.qd_rad_s[k], self.tool_pos_m[k] = q, qd, pos
        self._qd = qd
        if self._prev is not None:
            prev_pos, prev_rot = self._prev
            fk = np.concatenate([(pos - prev_pos) / cfg.dt_s,
                                 so3_log(rot @ prev_rot.T) / cfg.dt_s])
            self.twist_fk[k] = fk[self._rows]
        self._prev = (pos, rot)
        return q

    def act(self, k: int, jacobian: FloatArray) -> None:
        """Steps 3 to 5: control on the (possibly delayed) state, guard, clamp and send."""
        cfg, rows, dof = self._cfg, self._rows, self._limits.shape[0]
        k_obs = max(k - cfg.latency_ticks, 0)
        jac_c = jacobian if k_obs == k else self._jacobian_at(self.q_rad[k_obs])
        q_obs = self.q_rad[k_obs]
        out = control(cfg.controller, jac_c[rows], self._nominal, cfg.params,
                      next_jacobian=lambda dq: self._jacobian_at(q_obs + dq)[rows])
        self.twist_achieved[k] = jacobian[rows] @ self._qd
        m = rows.stop - rows.start
        if self._halted:
            twist_cmd, qd_cmd, status = np.zeros(m), np.zeros(dof), SAFETY_STOP
            over = np.zeros(dof, dtype=bool)
            sent = self._stop.command(self._qd)
        else:
            twist_cmd, qd_cmd, status = out.twist, out.qd_rad_s, out.status
            over = np.abs(qd_cmd) > self._limits
            if self._safety.update(bool(over.any())):
                self._halted, self.fault_tick, status = True, k, SAFETY_STOP
                sent = self._stop.start(self._qd)
            else:
                sent = np.clip(qd_cmd, -self._limits, self._limits)
        self._plant.command_velocity(sent)
        self.twist_cmd[k], self.qd_cmd[k], self.qd_sent[k] = twist_cmd, qd_cmd, sent
        self.saturated[k] = over
        self.control_sigma_min[k] = out.sigma_min
        self.control_kappa.append(out.kappa)
        self.damping[k], self.scale[k] = out.damping, out.scale
        self.status.append(status)
        self.residual_cmd[k] = float(np.linalg.norm(twist_cmd - jac_c[rows] @ qd_cmd))
        self.residual_sent[k] = float(np.linalg.norm(twist_cmd - jac_c[rows] @ sent))

    def advance(self, k: int) -> None:
        """Advance the plant one time step."""
        self._plant.step()

    def result(
        self,
        jacobians: FloatArray,
        metrics: dict[str, MetricColumns],
        latency_ns: NDArray[np.int64],
    ) -> ServoRun:
        """The run's per-tick arrays, with the monitor's Jacobians, metrics and latency samples
        (:class:`jacolab.run.monitor.Measurements`)."""
        return ServoRun(
            t_s=np.arange(self.n_ticks, dtype=np.float64) * self._cfg.dt_s,
            q_rad=self.q_rad, qd_rad_s=self.qd_rad_s, tool_pos_m=self.tool_pos_m,
            twist_cmd=self.twist_cmd, twist_achieved=self.twist_achieved, twist_fk=self.twist_fk,
            qd_cmd=self.qd_cmd, qd_sent=self.qd_sent, saturated=self.saturated,
            control_sigma_min=self.control_sigma_min, control_kappa=self.control_kappa,
            damping=self.damping, scale=self.scale, status=self.status,
            residual_cmd=self.residual_cmd, residual_sent=self.residual_sent,
            jacobians=jacobians, metrics=metrics, latency_ns=latency_ns,
            fault_tick=self.fault_tick,
            stop_reference_rad_s=None if self.fault_tick is None else self._stop.reference.copy(),
            line_origin_m=self.tool_pos_m[0].copy(),
        )
