"""The servo mode: a servo LabSpec -> plant + model -> closed loop -> a ``servo`` record.

Registered in :data:`jacolab.run.modes.MODES`; :func:`jacolab.run.lab.run_lab` runs it for specs
with ``mode = "servo"``::

    import jacolab.run.lab
    record = jacolab.run.lab.run_lab("lab-ur5-servo", servo={"controller": "pinv"}, out=None)
    record.servo.outcome.faulted

The record (:class:`~jacolab.record.models.ServoRecord`) has every section a sweep's has:
``traces`` holds the Jacobian diagnostics of the **measured** states (same columns as a sweep, so
plots and compare work unchanged), ``events``/``outcomes``/``summary`` their sigma_min crossings,
and ``servo`` the closed-loop trace, controller events, force duals and measured outcome.
"""

from __future__ import annotations

import importlib.metadata
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from jacolab.errors import SpecError
from jacolab.record.models import (
    FailureLabel,
    MetricDefinition,
    VelocityEllipse,
    finite_or_none,
)
from jacolab.record.servo import ServoSection
from jacolab.robot.engines import engine
from jacolab.robot.plant import open_plant
from jacolab.run.assemble import (
    latency_summary,
    threshold_sections,
    use_lab_velocity_limits,
)
from jacolab.run.modes import MONITOR_FIGURES, LabSession, Measured, engine_model, register_mode
from jacolab.run.monitor import LOOP_NOTE, monitor
from jacolab.servo.analysis import (
    controller_events,
    dual_ellipses,
    force_duals,
    servo_outcome,
    servo_trace,
)
from jacolab.servo.control import ControlParams
from jacolab.servo.loop import ClosedLoop, LoopConfig, ServoRun
from jacolab.spec.catalog import lab_names
from jacolab.spec.lab import FLAG_NAMES, LabSpec, ResolvedSpec, resolve_spec
from jacolab.spec.servo import ServoSpec, merge_servo, window_ticks

PHYSICS_NOTE = (
    "PyBullet {version} DIRECT, fixed time step {dt:g} s (one step per control tick), gravity "
    "{g:g} m/s^2 along -z, URDF inertias; arm joints in VELOCITY_CONTROL with the URDF effort "
    "limit as maximum motor force, target = the clamped command; URDF joint position limits "
    "enforced by the simulator."
)
MUJOCO_PHYSICS_NOTE = (
    "MuJoCo {version} (URDF compiled through MjSpec: collision meshes, visual meshes discarded, "
    "every link its own body), mj_step with the implicitfast integrator, fixed time step {dt:g} s "
    "(one step per control tick), gravity {g:g} m/s^2 along -z with gravity compensation on every "
    "body (gravcomp = 1), URDF inertias plus armature {armature:g} kg m^2 per joint (rotor "
    "inertia, mujoco_menagerie's Panda value; the URDF states none); one velocity actuator per "
    "joint, force kv (target - qd) "
    "with kv = {kv:g} N m s/rad clipped to the URDF effort limit, target = the clamped command; "
    "finger joints held (target 0); URDF joint position limits enforced by the simulator."
)
MODEL_NOTES = {
    "pybullet": "a kinematic model of the same URDF (a second PyBullet client)",
    "mujoco": "MuJoCo's kinematic model of the same URDF (mj_jacSite at a site on the tool "
              "link origin, a second MjData)",
}
CONVENTION_NOTE = (
    "Jacobian at the tool link origin, world-aligned axes, rows [v; omega]; the controller uses "
    "{model} at the state it sees. scale "
    "follows MoveIt Servo's law with the leaving threshold lower + multiplier (hard - lower) as "
    "both the slope and the halt limit when moving away (MoveIt 2 main halts at hard_stop in "
    "both directions)."
)


def servo_lab_names() -> list[str]:
    """Labs whose TOML sets ``mode = "servo"``."""
    from jacolab.spec.lab import load_lab

    return [n for n in lab_names() if load_lab(n).mode == "servo"]


def outward_line(physics: Any) -> np.ndarray:
    """Shoulder pivot (the origin of the second joint's link) -> tool at ``physics``'s current
    state (world, m; not normalised): the line a servo lab drives along by default."""
    return np.asarray(physics.tool_pose()[0] - physics.joint_link_origin(min(1, physics.dof - 1)))


def _resolve_direction(servo: ServoSpec, physics: Any) -> np.ndarray:
    """Unit direction: the spec's vector, or shoulder pivot -> tool at the start state."""
    if isinstance(servo.direction, list):
        d = np.array(servo.direction, dtype=np.float64)
    else:
        d = outward_line(physics)
    return d / np.linalg.norm(d)


class ServoMode:
    """A closed loop in physics: a Cartesian line command through a controller into the plant."""

    name: str = "servo"
    record_kind: str = "servo"
    spec_section: str | None = "servo"
    record_sections: tuple[str, ...] = ("servo",)
    figures: tuple[str, ...] = (
        *MONITOR_FIGURES, "servo_speed",
        "servo_joint_speeds", "servo_sigma", "servo_path", "servo_dual_ellipses")

    def check(self, spec: LabSpec, options: Mapping[str, Any]) -> None:
        """Servo options apply to servo labs only; the engine is the physics'; no length
        scale."""
        if spec.mode != "servo":
            raise SpecError(
                f"--controller, --damping, --margin, --damping-max, --stop and --perturb apply "
                f"to servo labs only, and {spec.name!r} is a sweep lab. Servo labs: "
                f"{', '.join(servo_lab_names()) or '(none)'}.")
        physics = spec.servo.physics if spec.servo is not None else "pybullet"
        if spec.engine != physics:
            raise SpecError(
                f"engine = {spec.engine!r} applies to sweep labs only, or to a servo lab whose "
                f"physics it is: a servo lab's controller sees its physics' own Jacobian, and "
                f"{spec.name} runs in {physics} physics ([servo] physics = {physics!r}). Use "
                f"engine = {physics!r}, or set both engine and [servo] physics to 'mujoco' (or "
                "both to 'pybullet').")
        if spec.characteristic_length_m is not None:
            raise SpecError(
                f"--length-scale (characteristic_length_m = {spec.characteristic_length_m:g} m) "
                "applies to sweep labs only; the servo controllers work on the unscaled Jacobian.")

    def measure(self, session: LabSession) -> Measured:
        """Run the closed loop on the plant, the controller seeing the session's arm model."""
        spec = session.spec
        overrides = session.options.get("servo") or {}
        servo = merge_servo(spec.servo, overrides, spec.origin("servo"), FLAG_NAMES)
        dt = 1.0 / spec.rate_hz
        with open_plant(servo.physics, session.urdf_path, session.arm.tool_link, time_step_s=dt,
                        gravity_mps2=servo.gravity_mps2) as phys, \
                engine_model(servo.physics, session.arm) as model:
            resolved = resolve_spec(spec, phys.joint_names, phys.limits.lower_rad.tolist(),
                                    phys.limits.upper_rad.tolist(), session.posture)
            use_lab_velocity_limits(resolved, phys, model)
            e = phys.joint_index(resolved.elbow_joint)
            q0 = np.array([math.radians(resolved.elbow_from_deg) if i == e
                           else resolved.posture_rad[n] for i, n in enumerate(phys.joint_names)])
            phys.reset(q0)
            direction = _resolve_direction(servo, phys)
            servo = servo.model_copy(update={"direction": direction.tolist()})
            resolved = resolved.model_copy(update={"servo": servo})
            unlimited = [n for n, v in zip(phys.joint_names, phys.limits.velocity_rad_s,
                                           strict=True) if not math.isfinite(v)]
            if unlimited:
                raise SpecError(
                    f"A servo lab clamps every joint to its URDF velocity limit, but the URDF "
                    f"states none for {', '.join(unlimited)}; add <limit velocity=...> to those "
                    "joints.")
            limits = phys.limits.velocity_rad_s * servo.perturb.velocity_limit_scale
            cfg = LoopConfig(
                controller=servo.controller,
                params=ControlParams.from_servo(servo),
                control_kind=servo.control_jacobian, direction=direction,
                speed_mps=spec.task_speed_mps, n_ticks=spec.n_ticks, dt_s=dt,
                velocity_limits=limits,
                window_ticks=window_ticks(servo.safety_window_s, spec.rate_hz),
                kinds=spec.kinds, rank_rtol=spec.rank_rtol,
                encoder_noise_rad=servo.perturb.encoder_noise_rad,
                latency_ticks=servo.perturb.latency_ticks, seed=spec.seed,
                stop_mode=servo.stop, stop_ramp_s=servo.stop_ramp_s,
            )
            loop = ClosedLoop(phys, model, q0, cfg)
            measured = monitor(model, loop, cfg.kinds, task_speed=cfg.speed_mps,
                               velocity_limits_rad_s=limits, rank_rtol=cfg.rank_rtol,
                               progress=session.progress)
            run = loop.result(measured.jacobians, measured.kinds, measured.latency_ns)
            out = _measured(session, resolved, servo, cfg, run, phys)
            if servo.physics != "pybullet":
                out.model, out.model_name = model, engine(servo.physics).jacobian_call
                out.crosscheck_models = {servo.physics: model}
        return out


def _physics_note(servo: ServoSpec, dt: float, phys: Any) -> str:
    if servo.physics == "mujoco":
        return MUJOCO_PHYSICS_NOTE.format(version=phys.version, dt=dt, g=servo.gravity_mps2,
                                          kv=phys.kv, armature=phys.armature)
    return PHYSICS_NOTE.format(version=importlib.metadata.version("pybullet"), dt=dt,
                               g=servo.gravity_mps2)


def _servo_definitions() -> list[MetricDefinition]:
    return [
        MetricDefinition(name="tool_speed", unit="m/s",
                         definition="|v| of a twist's linear part (commanded, achieved, FK)."),
        MetricDefinition(name="line_deviation_m", unit="m",
                         definition="Distance of the tool from the commanded line through its "
                         "start point along servo.direction."),
        MetricDefinition(name="saturated (servo)", unit="bool",
                         definition="Per joint: |commanded q_dot| > velocity limit in force; "
                         "the command of the run's controller (servo.controller)."),
        MetricDefinition(name="peak_joint_speed_ratio / peak_command_ratio", unit="1",
                         definition="servo.outcome: the largest |q_dot_i| / limit_i over the "
                         "run of the joint speeds measured / of the command the run's "
                         "controller (servo.controller) sent, before the drive's clamp. They "
                         "belong to that controller; traces.kinds.*.demand_rad_s and "
                         "saturated, and the crossing events' 'over limit', belong to an "
                         "undamped J^+ command along u_min that no controller sent."),
        MetricDefinition(name="force_ratio", unit="N (or N m) per N m",
                         definition="Task force along u_min per unit joint-torque norm: "
                         "1/sigma_min (square J) or |(J^+)^T v_min|."),
        MetricDefinition(name="time_to_stop_s", unit="s",
                         definition="From the safety stop (or controller halt) to the first tick "
                         "where every |q_dot| < stop_speed_ratio * limit."),
        MetricDefinition(name="at rest", unit="-",
                         definition="The first tick at or after the safety stop with every "
                         "|q_dot_i| < stop_speed_ratio * limit_i (servo.outcome.safety_stop."
                         "rest_tick); the last tick if the run ends first (at_rest false)."),
        MetricDefinition(name="deviation_at_stop_m / deviation_at_rest_m", unit="m",
                         definition="line_deviation_m at the safety stop tick / at rest; their "
                         "difference deviation_after_stop_m is what the stop itself added."),
        MetricDefinition(name="stopping_distance_m", unit="m",
                         definition="Tool path length from the safety stop tick to rest, "
                         "sum of |p_{k+1} - p_k| over the physics tool positions."),
        MetricDefinition(name="stop mode", unit="-",
                         definition="config.servo.stop: coordinated (every joint's velocity "
                         "target = one common factor s_k, ramping to 0, times the joint velocity "
                         "measured at the stop) or per-joint (every target 0; each drive brakes "
                         "alone); servo.outcome.safety_stop.rule states the rule in force."),
    ]


def _failures(run: ServoRun, cfg: LoopConfig, names: Sequence[str], elbow_deg: np.ndarray,
              servo: ServoSpec) -> list[FailureLabel]:
    labels = []
    sat = np.flatnonzero(run.saturated.any(axis=1))
    if sat.size:
        k = int(sat[0])
        j = int(np.argmax(np.abs(run.qd_cmd[k]) / cfg.velocity_limits))
        labels.append(FailureLabel(
            category="control", code="joint_speed_saturated", tick=k, kind=cfg.control_kind,
            message=f"From tick {k} (elbow {elbow_deg[k]:.4g} deg) the {cfg.controller} command "
            f"asks {abs(run.qd_cmd[k, j]):.3g} rad/s of {names[j]} (limit "
            f"{cfg.velocity_limits[j]:.3g} rad/s); the drive clamps it ({sat.size} saturated "
            "ticks in all).",
            value=finite_or_none(abs(float(run.qd_cmd[k, j]))), quantity="qd_cmd_rad_s",
        ))
    if run.fault_tick is not None:
        k = run.fault_tick
        ratio = float(np.max(np.abs(run.qd_cmd[k]) / cfg.velocity_limits))
        labels.append(FailureLabel(
            category="control", code="safety_stop", tick=k, kind=cfg.control_kind,
            message=f"The safety monitor halted the arm at tick {k} (t = {run.t_s[k]:.3f} s, elbow "
            f"{elbow_deg[k]:.4g} deg): a commanded joint speed stayed above its limit for more "
            f"than {servo.safety_window_s * 1e3:g} ms ({cfg.window_ticks} ticks; {ratio:.3g} x "
            f"its limit at the halt); {servo.stop} "
            "stop (servo.outcome.safety_stop: deviation at the stop and at rest).",
            value=finite_or_none(ratio), quantity="joint_speed_ratio",
        ))
    return labels


def _measured(
    session: LabSession, spec: ResolvedSpec, servo: ServoSpec, cfg: LoopConfig, run: ServoRun,
    phys: Any,
) -> Measured:
    """The closed loop's measurements and its ``servo`` section, ready to assemble."""
    names = list(session.arm.joint_names)
    elbow_deg = session.elbow_deg(spec, run.q_rad)
    crossings = threshold_sections(spec, run.metrics, run.t_s, elbow_deg)
    events = crossings[0]
    failures = _failures(run, cfg, names, elbow_deg, servo)
    latency = latency_summary(
        run.latency_ns, spec.latency_budget_s,
        "model Jacobian at the measured state + singular values of "
        f"{' and '.join(spec.kinds)} + the {cfg.controller} controller (its delayed-state "
        f"Jacobian and direction probe included) + sending the clamped command; {LOOP_NOTE}",
    )
    c_events, omitted = controller_events(run, elbow_deg)
    duals = dual_ellipses(run, elbow_deg, spec.kinds[0])
    section = ServoSection(
        controller=cfg.controller, control_kind=cfg.control_kind,
        direction=cfg.direction.tolist(), line_origin_m=run.tool_pos_m[0].tolist(),
        speed_mps=cfg.speed_mps, dt_s=cfg.dt_s, velocity_limit_rad_s=cfg.velocity_limits.tolist(),
        window_ticks=cfg.window_ticks,
        physics=_physics_note(servo, cfg.dt_s, phys),
        measurement=(
            "Joint positions and velocities as integrated by the physics at the start of each "
            f"tick; encoder noise std {servo.perturb.encoder_noise_rad:g} rad on positions "
            f"(seed {spec.seed}); the controller sees tick k - {servo.perturb.latency_ticks}; "
            f"velocity limits x {servo.perturb.velocity_limit_scale:g}. traces.q_rad holds the "
            "measured (noisy) positions; tool_pos_m the physics truth."),
        convention_note=CONVENTION_NOTE.format(model=MODEL_NOTES[servo.physics]),
        trace=servo_trace(run, cfg.direction), events=c_events, events_omitted=omitted,
        force_duals=force_duals(run, events, cfg.control_kind), ellipses=duals,
        outcome=servo_outcome(run, cfg, names, elbow_deg, servo.stop_speed_ratio),
    )
    return Measured(
        spec=spec, t_s=run.t_s, q_rad=run.q_rad, metrics=run.metrics, crossings=crossings,
        latency=latency,
        ellipses=[VelocityEllipse(label=d.label, tick=d.tick, elbow_deg=d.elbow_deg,
                                  semi_axes_mps=d.velocity_semi_axes_mps,
                                  directions=d.directions) for d in duals],
        failures=failures, definitions=_servo_definitions(), sections={"servo": section},
    )


register_mode(ServoMode())
