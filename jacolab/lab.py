"""run_lab: spec -> arm -> sweep -> events and failures -> EvidenceRecord (-> saved with plots).

This is the Python API behind ``jacolab run``::

    import jacolab
    record = jacolab.run_lab("lab-ur5", thresholds=[0.05, 0.02], out=None)  # out=None: no save
    record.outcomes[0].first_down_elbow_deg
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from jacolab.events import find_events, kind_failures, summarize
from jacolab.metrics import JacobianMetrics, velocity_ellipse_axes
from jacolab.monitor import ROW_NAMES, Progress, SweepResult, run_sweep
from jacolab.provenance import collect_provenance
from jacolab.record import (
    EvidenceRecord,
    FailureLabel,
    KindTrace,
    Latency,
    MetricDefinition,
    MetricsInfo,
    RobotInfo,
    Traces,
    VelocityEllipse,
    new_record_id,
    save_record,
)
from jacolab.robots import file_sha256, resolve_urdf
from jacolab.sim import KinematicArm
from jacolab.spec import (
    LabSpec,
    build_spec,
    custom_spec,
    load_lab,
    resolve_spec,
    robot_source,
)
from jacolab.trajectory import sweep_positions

DEFAULT_OUT = Path("records")


def _metric_definitions(spec: LabSpec) -> list[MetricDefinition]:
    speed = spec.task_speed_mps
    return [
        MetricDefinition(name="sigma", unit="task unit/s per rad/s",
                         definition="Singular values of J (m x n), descending (numpy SVD)."),
        MetricDefinition(name="sigma_min", unit="task unit/s per rad/s",
                         definition="Smallest singular value, sigma_{min(m,n)}."),
        MetricDefinition(name="w", unit="product of sigma units",
                         definition="Manipulability sqrt(det(J J^T)), computed as prod(sigma)."),
        MetricDefinition(name="kappa", unit="1",
                         definition="sigma_max / sigma_min; null when the numerical rank is below "
                         "min(m, n), i.e. sigma_min is zero to working precision (unbounded)."),
        MetricDefinition(name="rank", unit="1",
                         definition=f"Count of sigma_i > rank_rtol * sigma_max, rank_rtol = "
                         f"{spec.rank_rtol:g}."),
        MetricDefinition(name="u_min", unit="1",
                         definition="Last left singular vector (task rows order): the least-"
                         "responsive task direction; sign: largest-magnitude entry positive."),
        MetricDefinition(name="v_min", unit="1",
                         definition="Last right singular vector (joint order), J v_min = "
                         "sigma_min u_min; same sign flip as u_min."),
        MetricDefinition(name="demand_rad_s", unit="rad/s",
                         definition=f"Norm of the minimum-norm joint speed J^+ ({speed:g} u_min) "
                         f"= {speed:g} / sigma_min; null when unbounded (rank loss)."),
        MetricDefinition(name="saturated", unit="bool",
                         definition="Some joint of (demand * v_min) exceeds its URDF velocity "
                         "limit; true when the demand is unbounded."),
        MetricDefinition(name="elbow_deg", unit="deg", definition="Elbow joint angle at the tick."),
        MetricDefinition(name="t_s", unit="s", definition="Tick time k / rate_hz."),
    ]


def _metrics_info(spec: LabSpec, joint_names: Sequence[str]) -> MetricsInfo:
    return MetricsInfo(
        point=f"origin of the URDF frame of link {spec.tool_link!r}",
        frame="world-aligned axes (PyBullet calculateJacobian; Pinocchio LOCAL_WORLD_ALIGNED)",
        row_order={k: ROW_NAMES[k] for k in spec.kinds},
        column_order=list(joint_names),
        rank_rtol=spec.rank_rtol,
        rank_rule="rank = #{sigma_i > rank_rtol * sigma_max}",
        units_note="Rows of the full 6xN Jacobian mix m/s (linear) and rad/s (angular) per rad/s "
        "of joint speed, so its singular values, kappa and any threshold on them depend on the "
        "length unit (metres here); the position-only 3xN rows are all m/s. A command along a "
        "full-Jacobian u_min of magnitude task_speed mixes m/s and rad/s the same way.",
        definitions=_metric_definitions(spec),
    )


def _latency(samples_ns: np.ndarray, budget_s: float, kinds: Sequence[str]) -> Latency:
    s = samples_ns.astype(np.float64) * 1e-9
    return Latency(
        measured="per tick: set arm state + calculateJacobian + SVD metrics of "
        + " and ".join(kinds),
        budget_s=budget_s, n_samples=int(s.size),
        p50_s=float(np.percentile(s, 50)), p95_s=float(np.percentile(s, 95)),
        max_s=float(s.max()), mean_s=float(s.mean()),
        over_budget=int(np.count_nonzero(s > budget_s)),
    )


def _kind_trace(metrics: Sequence[JacobianMetrics], rows: int) -> KindTrace:
    return KindTrace(
        rows=rows,
        sigma=[m.sigma.tolist() for m in metrics],
        sigma_min=[m.sigma_min for m in metrics],
        w=[m.w for m in metrics],
        kappa=[m.kappa for m in metrics],
        rank=[m.rank for m in metrics],
        u_min=[m.u_min.tolist() for m in metrics],
        demand_rad_s=[m.demand_rad_s for m in metrics],
        saturated=[m.saturated for m in metrics],
    )


def _ellipses(sweep: SweepResult, elbow_deg: np.ndarray, primary: str) -> list[VelocityEllipse]:
    sigma_min = np.array([m.sigma_min for m in sweep.kinds[primary]])
    ticks = [("healthy (start of sweep)", 0),
             (f"near-singular (min {primary} sigma_min)", int(sigma_min.argmin()))]
    out = []
    for label, k in ticks:
        s, u = velocity_ellipse_axes(sweep.linear_jacobians[k])
        out.append(VelocityEllipse(label=label, tick=k, elbow_deg=float(elbow_deg[k]),
                                   semi_axes_mps=s.tolist(), directions=u.T.tolist()))
    return out


def _limit_failure(spec: LabSpec, arm: KinematicArm) -> list[FailureLabel]:
    """planning: the joint limit keeps the elbow from reaching full extension."""
    e = arm.joint_index(str(spec.elbow_joint))
    lo, hi = (math.degrees(x) for x in (arm.limits.lower_rad[e], arm.limits.upper_rad[e]))
    straight = spec.straight_elbow_deg
    if lo < hi and not lo <= straight <= hi:
        end = float(spec.elbow_to_deg)  # resolved
        return [FailureLabel(
            category="planning", code="joint_limit_before_straight",
            tick=None,
            message=f"{spec.elbow_joint}'s URDF limits [{lo:.4g}, {hi:.4g}] deg exclude the "
            f"straight elbow ({straight:g} deg): the sweep ends at {end:.4g} deg, "
            f"{abs(straight - end):.3g} deg short of it. Where the arm actually loses rank "
            "along the way is in the sigma_min trace and events, not at the straight angle.",
        )]
    return []


def run_lab(
    lab: str | LabSpec | None = None,
    *,
    out: str | Path | None = DEFAULT_OUT,
    plots: bool = True,
    posture: Sequence[float] | None = None,
    progress: Progress | None = None,
    command: str | None = None,
    servo: Mapping[str, Any] | None = None,
    **overrides: Any,
) -> EvidenceRecord:
    """Run a lab and return its EvidenceRecord; saved under ``out`` unless ``out`` is None.

    ``lab`` is a lab name (``labs/<name>.toml``), a :class:`LabSpec`, or None for a custom arm
    given by ``urdf=``, ``tool_link=``, ``elbow_joint=`` overrides. ``overrides`` are LabSpec
    fields (``thresholds``, ``jacobian``, ``elbow_from_deg`` ...). ``posture`` gives every arm
    joint's value (rad, chain order) for a custom arm. ``plots`` writes the PNG figures beside
    the record.
    """
    started = datetime.now(UTC)
    spec = _initial_spec(lab, overrides)
    if spec.mode == "servo" or servo:
        from jacolab.servo_lab import run_servo_lab  # closed loop; ``servo``: ServoSpec overrides

        return run_servo_lab(spec, servo, out=out, plots=plots, posture=posture,
                             progress=progress, command=command or _api_command(lab, overrides))
    urdf_source, tool_link = robot_source(spec)
    urdf_path = resolve_urdf(urdf_source)
    with KinematicArm(urdf_path, tool_link) as arm:
        spec = resolve_spec(spec, arm.joint_names, arm.limits.lower_rad.tolist(),
                            arm.limits.upper_rad.tolist(), posture)
        t_s, q_rad = sweep_positions(spec, arm.joint_names)
        primary = spec.kinds[0]
        running_min = [math.inf]

        def keep(k: int, tick: Mapping[str, JacobianMetrics]) -> bool:
            s = tick[primary].sigma_min
            if k == 0 or s < running_min[0]:
                running_min[0] = min(running_min[0], s)
                return True
            return False

        sweep = run_sweep(arm, q_rad, spec.kinds, task_speed=spec.task_speed_mps,
                          rank_rtol=spec.rank_rtol, keep_linear_at=keep, progress=progress)
        record = _assemble(spec, arm, urdf_source, urdf_path, t_s, q_rad, sweep, started,
                           command or _api_command(lab, overrides))
    if out is not None:
        writer = None
        if plots:
            from jacolab.plots import write_plots

            writer = write_plots
        save_record(record, Path(out), writer)
    return record


def _initial_spec(lab: str | LabSpec | None, overrides: Mapping[str, Any]) -> LabSpec:
    if isinstance(lab, LabSpec):
        return build_spec(lab.model_dump(exclude_unset=False), overrides, f"lab {lab.name}")
    if lab is None:
        return custom_spec(overrides)
    return load_lab(lab, overrides)


def _api_command(lab: str | LabSpec | None, overrides: Mapping[str, Any]) -> str:
    name = lab.name if isinstance(lab, LabSpec) else lab
    args = ", ".join([repr(name)] + [f"{k}={v!r}" for k, v in overrides.items() if v is not None])
    return f"jacolab.run_lab({args})"


def _assemble(
    spec: LabSpec,
    arm: KinematicArm,
    urdf_source: str,
    urdf_path: Path,
    t_s: np.ndarray,
    q_rad: np.ndarray,
    sweep: SweepResult,
    started: datetime,
    command: str,
) -> EvidenceRecord:
    elbow_deg = np.degrees(q_rad[:, arm.joint_index(str(spec.elbow_joint))])
    events, outcomes, summary = [], [], []
    failures = _limit_failure(spec, arm)
    for kind in spec.kinds:
        ev, oc = find_events(kind, sweep.kinds[kind], spec.thresholds, t_s, elbow_deg)
        events += ev
        outcomes += oc
        summary.append(summarize(kind, sweep.kinds[kind]))
        failures += kind_failures(kind, sweep.kinds[kind], arm.joint_names,
                                  arm.limits.velocity_rad_s, spec.task_speed_mps, elbow_deg)
    latency = _latency(sweep.latency_ns, float(spec.latency_budget_s or 0.0), spec.kinds)
    if latency.p95_s > latency.budget_s:
        failures.append(FailureLabel(
            category="control", code="latency_over_budget",
            message=f"The per-tick diagnostic's p95 latency {latency.p95_s * 1e3:.3g} ms exceeds "
            f"the {latency.budget_s * 1e3:.3g} ms budget.",
        ))
    events.sort(key=lambda e: (e.tick, e.kind, -e.threshold))
    from jacolab.crosscheck import crosscheck_for_lab

    crosscheck, check_failures = crosscheck_for_lab(
        arm, q_rad, events, seed=spec.seed, task_speed_mps=spec.task_speed_mps,
        rank_rtol=spec.rank_rtol, elbow_joint=str(spec.elbow_joint),
    )
    failures += check_failures
    return EvidenceRecord(
        record_id=new_record_id(started),
        lab=spec.name,
        created_at=started,
        seed=spec.seed,
        provenance=collect_provenance(command),
        robot=RobotInfo(
            name=spec.robot or urdf_path.stem, urdf_source=urdf_source,
            urdf_sha256=file_sha256(urdf_path), tool_link=arm.tool_link,
            elbow_joint=str(spec.elbow_joint), joint_names=list(arm.joint_names),
            lower_rad=arm.limits.lower_rad.tolist(), upper_rad=arm.limits.upper_rad.tolist(),
            velocity_limit_rad_s=arm.limits.velocity_rad_s.tolist(),
            effort_limit_nm=arm.limits.effort_nm.tolist(),
        ),
        config=spec,
        metrics=_metrics_info(spec, arm.joint_names),
        latency=latency,
        traces=Traces(
            t_s=t_s.tolist(), q_rad=q_rad.tolist(), elbow_deg=elbow_deg.tolist(),
            kinds={k: _kind_trace(sweep.kinds[k], len(ROW_NAMES[k])) for k in spec.kinds},
        ),
        summary=summary,
        outcomes=outcomes,
        events=events,
        ellipses=_ellipses(sweep, elbow_deg, spec.kinds[0]),
        failures=failures,
        failures_note=(f"{len(failures)} failure label(s), each raised by a measurement."
                       if failures else "Clean run: no failure label was raised."),
        crosscheck=crosscheck,
    )
