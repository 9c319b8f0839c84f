"""The parts of an EvidenceRecord every lab shares, open-loop sweep and closed-loop servo alike.

A lab runner measures (per-tick Jacobian metrics, latency samples, its own failure labels and
sections) and hands the measurements to :func:`assemble_record`, which derives the threshold
events, outcomes and extremes, runs the cross-check on the same arm, and fills in provenance,
robot, metric definitions and traces. :func:`save_with_plots` then writes it atomically.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from jacolab.files import file_sha256
from jacolab.kinematics.metrics import MetricColumns, velocity_ellipse_axes
from jacolab.kinematics.rows import ROW_NAMES
from jacolab.record.models import (
    CrossingEvent,
    EvidenceRecord,
    FailureLabel,
    KindSummary,
    KindTrace,
    Latency,
    MetricDefinition,
    MetricsInfo,
    RobotInfo,
    ThresholdOutcome,
    Traces,
    VelocityEllipse,
    finite_or_none,
    new_record_id,
    record_model,
)
from jacolab.robot.engines import KinematicModel
from jacolab.robot.kinematic import KinematicArm
from jacolab.robot.sources import get_preset
from jacolab.run.crosscheck_worker import CrossCheckWorker
from jacolab.run.custom_arm import full_extension, prismatic_note
from jacolab.run.events import failures_note, find_events, summarize
from jacolab.run.limits import add_limit_distance
from jacolab.run.monitor import Measurements
from jacolab.run.provenance import GitQuery, collect_provenance
from jacolab.run.refine import between_ticks_failures, refine_summaries
from jacolab.run.task_rows import apply_task_rows
from jacolab.spec.lab import ResolvedSpec

FloatArray = NDArray[np.float64]
MetricsByKind = Mapping[str, MetricColumns]


@dataclass(frozen=True)
class RunContext:
    """What every record of one run states about its inputs: resolved spec, arm, source, time."""

    spec: ResolvedSpec
    arm: KinematicArm
    urdf_source: str
    urdf_path: Path
    started: datetime
    command: str
    model: KinematicModel | None = None
    """The model the monitor loop evaluated, when it is not ``arm`` (``engine = "pinocchio"``);
    the refined minimum searches on it."""
    model_name: str = "PyBullet calculateJacobian"
    crosscheck_models: Mapping[str, KinematicModel] = field(default_factory=dict)
    """Other engines' models the cross-check compares with Pinocchio (``{"mujoco": ...}``)."""
    git: GitQuery | None = None
    """The checkout's git state, asked when the run started (None: asked at assembly)."""
    worker: CrossCheckWorker | None = None
    """The forked process preparing the cross-check and the provenance since the run started
    (None: both done at assembly in this process)."""

    def elbow_deg(self, q_rad: FloatArray) -> FloatArray:
        """Elbow angle (deg) per tick of ``q_rad`` (ticks x joints)."""
        return np.degrees(q_rad[:, self.arm.joint_index(self.spec.elbow_joint)])


def metric_definitions(spec: ResolvedSpec) -> list[MetricDefinition]:
    """Definition and unit of every per-tick metric in ``traces``."""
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
        MetricDefinition(
            name="demand and saturated: whose command", unit="-",
            definition=f"demand_rad_s and saturated (and an event's 'over limit') are what an "
            f"undamped pseudo-inverse command of {speed:g} task units/s along the tick's u_min "
            "would need: a property of the Jacobian at the tick, not a command any controller "
            "sent. In a servo record the controller's own command is servo.trace.qd_cmd_rad_s, "
            "its saturation servo.trace.saturated, and its peaks over the limits "
            "servo.outcome.peak_command_ratio and peak_joint_speed_ratio."),
        MetricDefinition(name="elbow_deg", unit="deg", definition="Elbow joint angle at the tick."),
        MetricDefinition(name="t_s", unit="s", definition="Tick time k / rate_hz."),
        MetricDefinition(
            name="crossing, tick value", unit="deg, s",
            definition="An event's tick, t_s and elbow_deg (and an outcome's first_down_tick and "
            "first_down_elbow_deg) are those of the first tick on the new side of the threshold: "
            "quantised to the tick, up to one tick's elbow step past the crossing."),
        MetricDefinition(
            name="crossing, interpolated", unit="deg, s",
            definition="elbow_deg_interpolated, t_s_interpolated (and first_down_elbow_deg_"
            "interpolated): sigma_min taken as linear between tick-1 and tick reaches the "
            "threshold c at f = (sigma_min[tick-1] - c) / (sigma_min[tick-1] - sigma_min[tick]) of "
            "the step; elbow angle and time are interpolated with the same f. Exact when "
            "sigma_min is linear between the two ticks; no model evaluation."),
        MetricDefinition(
            name="minimum, sampled", unit="task unit/s per rad/s",
            definition="summary min_sigma_min, min_rank (and their ticks): the smallest sigma_min "
            "and rank over the ticks only. An exact rank loss between two ticks shows there as "
            "a small sigma_min with full rank."),
        MetricDefinition(
            name="minimum, refined", unit="task unit/s per rad/s",
            definition="summary refined: golden-section search on the arm model (refined.model) "
            "along q(s), s in [-1, 1], the path from q[tick-1] through the sampled minimum's "
            "tick q[tick] to q[tick+1] (straight between ticks; one side at the first or last "
            "tick), minimising sigma_min of the kind's Jacobian taken as the monitor takes it. It "
            "starts from the tick itself, so refined.sigma_min <= min_sigma_min; it stops when "
            "the bracket moves q by about one unit in the last place; refined.rank applies the "
            "rank rule there. refined.rank below min_rank: an exact rank loss between ticks "
            "(failure label rank_deficient_between_ticks). Between the ticks of a recorded or "
            "servo motion the straight line is the search's assumption, not a measured state."),
    ]


def _units_note(length_m: float | None) -> str:
    if length_m is None:
        return ("Rows of the full 6xN Jacobian mix m/s (linear) and rad/s (angular) per rad/s "
                "of joint speed, so its singular values, kappa and any threshold on them depend on "
                "the length unit (metres here); the position-only 3xN rows are all m/s. A command "
                "along a full-Jacobian u_min of magnitude task_speed mixes m/s and rad/s the same "
                "way. The usual remedy, a characteristic length L that turns the angular rows into "
                "m/s (L * omega; --length-scale), is not applied: these are the unscaled "
                "Jacobian's numbers.")
    return (f"The full Jacobian's angular rows are multiplied by the characteristic length "
            f"L = {length_m:g} m, so all its rows are m/s per rad/s (an angular rate omega counts "
            "as the speed L * omega): its singular values, kappa and thresholds are unit-"
            "consistent but depend on L. [J_v; L J_omega] = L [J_v / L; J_omega], so kappa is the "
            "same as with the linear rows divided by L. The position-only 3xN rows are "
            "unchanged (m/s).")


def metrics_info(spec: ResolvedSpec, joint_names: Sequence[str]) -> MetricsInfo:
    """Point, frame, row and column order, rank rule and units of the record's Jacobians."""
    rows = {k: list(ROW_NAMES[k]) for k in spec.kinds}
    if spec.characteristic_length_m is not None and "full" in rows:
        rows["full"] = rows["full"][:3] + [f"L*{r}" for r in rows["full"][3:]]
    return MetricsInfo(
        point=f"origin of the URDF frame of link {spec.tool_link!r}",
        frame="world-aligned axes (PyBullet calculateJacobian; Pinocchio LOCAL_WORLD_ALIGNED)",
        row_order=rows,
        column_order=list(joint_names),
        rank_rtol=spec.rank_rtol,
        rank_rule="rank = #{sigma_i > rank_rtol * sigma_max}",
        units_note=_units_note(spec.characteristic_length_m),
        definitions=metric_definitions(spec),
    )


def percentiles(values: NDArray[np.float64], qs: Sequence[float]) -> list[float]:
    """``np.percentile(values, q)`` for each ``q`` (its default, linear method), the same
    floats bit for bit, from one sort. ``np.percentile`` imports ``numpy.ma`` on first use
    (through ``np.unique``: 10-15 ms of CPU, a run's only use of it)."""
    a = np.sort(np.asarray(values, dtype=np.float64).ravel())
    n = a.size
    if n == 0:
        raise IndexError("percentiles of an empty array")
    out: list[float] = []
    for q in qs:
        if np.isnan(a[-1]):  # NaN sorts last; numpy's result is NaN then
            out.append(float("nan"))
            continue
        virtual = (n - 1) * (float(q) / 100.0)
        if virtual >= n - 1:  # numpy interpolates the last value with itself
            below, lo, hi = -1, a[-1], a[-1]
        else:
            below = math.floor(virtual)
            lo, hi = a[below], a[below + 1]
        t = np.float64(virtual - below)
        diff = hi - lo  # numpy's _lerp: from the nearer end, so a weight of 1 gives hi exactly
        out.append(float(hi - diff * (1 - t) if t >= 0.5 else lo + diff * t))
    return out


def latency_summary(samples_ns: NDArray[np.int64], budget_s: float, measured: str, *,
                    cpu_ns: NDArray[np.int64] | None = None,
                    late_ticks: int | None = None) -> Latency:
    """p50 / p95 / max / mean (s) of per-tick samples (ns) against ``budget_s``; with
    ``cpu_ns`` (the same ticks' CPU time, ns) also the p99 and the CPU p50 / p99 (the live
    node's timing), and ``late_ticks`` as given."""
    s = samples_ns.astype(np.float64) * 1e-9
    extra: dict[str, float | int | None] = {"late_ticks": late_ticks}
    if cpu_ns is not None:
        cpu = np.asarray(cpu_ns, dtype=np.float64) * 1e-9
        cpu_p50, cpu_p99 = percentiles(cpu, (50, 99))
        extra.update(p99_s=percentiles(s, (99,))[0], cpu_p50_s=cpu_p50, cpu_p99_s=cpu_p99)
    p50, p95 = percentiles(s, (50, 95))
    return Latency(
        measured=measured, budget_s=budget_s, n_samples=int(s.size),
        p50_s=p50, p95_s=p95,
        max_s=float(s.max()), mean_s=float(s.mean()),
        over_budget=int(np.count_nonzero(s > budget_s)), **extra,
    )


def latency_failures(latency: Latency) -> list[FailureLabel]:
    """``control/latency_over_budget`` when the p95 of the per-tick work exceeds its budget."""
    if latency.p95_s <= latency.budget_s:
        return []
    return [FailureLabel(
        category="control", code="latency_over_budget",
        message=f"The p95 latency {latency.p95_s * 1e3:.3g} ms of the per-tick work "
        f"({latency.measured}) exceeds the {latency.budget_s * 1e3:.3g} ms budget.",
        value=finite_or_none(latency.p95_s), quantity="latency_s",
    )]


def kind_trace(metrics: MetricColumns, rows: int) -> KindTrace:
    """The per-tick columns of one Jacobian kind."""
    return KindTrace(
        rows=rows,
        sigma=metrics.sigma.tolist(),
        sigma_min=metrics.sigma_min.tolist(),
        w=metrics.w.tolist(),
        kappa=metrics.kappa_or_none(),
        rank=metrics.rank.tolist(),
        u_min=metrics.u_min.tolist(),
        demand_rad_s=metrics.demand_or_none(),
        saturated=metrics.saturated.tolist(),
    )


def use_lab_velocity_limits(spec: ResolvedSpec, *arms: Any) -> None:
    """Give every arm the lab's ``velocity_limits_deg_s`` (converted to rad/s), if it has them."""
    if spec.velocity_limits_deg_s is None:
        return
    limits = np.radians(np.array(spec.velocity_limits_deg_s, dtype=np.float64))
    for arm in arms:
        arm.set_velocity_limits(limits)


def velocity_limit_provenance(ctx: RunContext) -> tuple[str, str]:
    """``(source, note)`` of the velocity limits the run used: the lab's citation, or the URDF."""
    spec = ctx.spec
    if spec.velocity_limits_deg_s is not None:
        shown = ", ".join(f"{v:g}" for v in spec.velocity_limits_deg_s)
        return "lab", (f"velocity_limits_deg_s of the lab ({shown} deg/s): "
                       f"{spec.velocity_limits_source}")
    note = f"<limit velocity> of each joint in the URDF {ctx.urdf_path.name}"
    values = ctx.arm.limits.velocity_rad_s
    if values.size > 1 and np.all(np.isfinite(values)) and np.all(values == values[0]):
        note += f", the same {values[0]:g} rad/s on every joint"
    preset = get_preset(spec.robot) if spec.robot else None
    if preset is not None and preset.velocity_limit_note:
        note += f"; {preset.velocity_limit_note}"
    return "urdf", note


def robot_info(ctx: RunContext) -> RobotInfo:
    """The arm as loaded: URDF source and hash, names, limits (and where the limits came from)."""
    arm, spec = ctx.arm, ctx.spec
    source, note = velocity_limit_provenance(ctx)
    return RobotInfo(
        name=spec.robot or ctx.urdf_path.stem, urdf_source=ctx.urdf_source,
        urdf_sha256=file_sha256(ctx.urdf_path), tool_link=arm.tool_link,
        elbow_joint=spec.elbow_joint, joint_names=list(arm.joint_names),
        lower_rad=arm.limits.lower_rad.tolist(), upper_rad=arm.limits.upper_rad.tolist(),
        velocity_limit_rad_s=[v if math.isfinite(v) else None
                              for v in arm.limits.velocity_rad_s.tolist()],
        velocity_limit_source=source, velocity_limit_note=note,
        effort_limit_nm=arm.limits.effort_nm.tolist(),
        geometry_note=arm.geometry_note,
    )


def threshold_sections(
    spec: ResolvedSpec, metrics: MetricsByKind, t_s: FloatArray, elbow_deg: FloatArray
) -> tuple[list[CrossingEvent], list[ThresholdOutcome], list[KindSummary]]:
    """Crossing events (tick order), per-threshold outcomes and extremes of every kind."""
    events: list[CrossingEvent] = []
    outcomes: list[ThresholdOutcome] = []
    summary: list[KindSummary] = []
    for kind in spec.kinds:
        ev, oc = find_events(kind, metrics[kind], spec.thresholds, t_s, elbow_deg)
        events += ev
        outcomes += oc
        summary.append(summarize(kind, metrics[kind]))
    events.sort(key=lambda e: (e.tick, e.kind, -e.threshold))
    return events, outcomes, summary


def assemble_record(
    ctx: RunContext,
    *,
    kind: str,
    t_s: FloatArray,
    q_rad: FloatArray,
    metrics: MetricsByKind,
    crossings: tuple[list[CrossingEvent], list[ThresholdOutcome], list[KindSummary]],
    latency: Latency,
    ellipses: list[VelocityEllipse],
    failures: list[FailureLabel],
    definitions: Sequence[MetricDefinition] = (),
    jacobians: FloatArray | None = None,
    rows: Sequence[str] | None = None,
    **sections: Any,
) -> EvidenceRecord:
    """Build the record of one run from its measurements.

    ``kind`` is the record kind (its model: :func:`jacolab.record.models.record_model`).
    ``crossings`` is :func:`threshold_sections` of ``metrics``. ``failures`` are the runner's own
    labels; the latency and cross-check labels are added here. ``definitions`` extend the metric
    definitions; ``sections`` are extra record fields (such as ``servo=...``). The cross-check
    runs on ``ctx.arm`` (which it re-poses), over a panel built from the seed, ``q_rad`` and the
    crossing ticks, and names each event's singularity kind where a closed form exists.

    With the monitored ``jacobians`` (ticks x 6 x n) the record states the task ``rows``
    (``--rows``) and explains rows that are zero at every tick
    (:func:`jacolab.run.task_rows.apply_task_rows`); every record gets the per-tick distance to
    the joint limits (:func:`jacolab.run.limits.add_limit_distance`).
    """
    from jacolab.crosscheck.cross_check import (
        N_RANDOM,
        build_panel,
        cross_check,
        crosscheck_failures,
        lab_panel,
    )

    spec = ctx.spec
    elbow_deg = ctx.elbow_deg(q_rad)
    events, outcomes, summary = crossings
    parts = lab_panel(ctx.arm, q_rad, events, task_speed_mps=spec.task_speed_mps,
                      rank_rtol=spec.rank_rtol, elbow_joint=spec.elbow_joint)
    remote = ctx.worker is not None and not ctx.crosscheck_models
    if ctx.worker is not None:  # it checks the panel while this process refines
        ctx.worker.submit(parts if remote else None, spec.seed)
    refine_summaries(summary, metrics, ctx.model or ctx.arm, ctx.model_name, q_rad, t_s,
                     ctx.arm.joint_index(spec.elbow_joint), spec)
    if "full_extension" not in sections:
        sections["full_extension"] = full_extension(spec, ctx.urdf_path, ctx.arm.joint_names,
                                                    summary)
    checked, static = (None, None) if ctx.worker is None else ctx.worker.answer()
    if remote and checked is not None:
        crosscheck = checked
    else:
        trajectory, crossing_postures, worked = parts
        panel = build_panel(ctx.arm, spec.seed, N_RANDOM, trajectory, crossing_postures)
        crosscheck = cross_check(ctx.arm, panel, seed=spec.seed, worked=worked,
                                 extra=ctx.crosscheck_models)
    check_failures = crosscheck_failures(crosscheck)
    full_ranks = {k: int(metrics[k].sigma.shape[1]) for k in spec.kinds}
    failures = [*failures, *between_ticks_failures(summary, full_ranks, spec.rows),
                *latency_failures(latency), *check_failures]
    info = metrics_info(spec, ctx.arm.joint_names)
    info.units_note += prismatic_note(ctx.arm.joint_names, ctx.arm.joint_types)
    info.definitions += list(definitions)
    record = record_model(kind)(
        kind=kind,
        record_id=new_record_id(ctx.started),
        lab=spec.name,
        created_at=ctx.started,
        seed=spec.seed,
        provenance=collect_provenance(ctx.command, ctx.git, static),
        robot=robot_info(ctx),
        config=spec,
        metrics=info,
        latency=latency,
        traces=Traces(
            t_s=t_s.tolist(), q_rad=q_rad.tolist(), elbow_deg=elbow_deg.tolist(),
            kinds={k: kind_trace(metrics[k], len(ROW_NAMES[k])) for k in spec.kinds},
        ),
        summary=summary,
        outcomes=outcomes,
        events=events,
        ellipses=ellipses,
        failures=failures,
        failures_note=failures_note(failures),
        crosscheck=crosscheck,
        **sections,
    )
    if jacobians is not None:
        record = apply_task_rows(record, jacobians, rows)
    return add_limit_distance(record, q_rad, ctx.arm)


def velocity_ellipses(
    measured: Measurements, elbow_deg: FloatArray, primary: str, start_label: str
) -> list[VelocityEllipse]:
    """The linear velocity ellipse at tick 0 and at the first minimum of ``primary``'s sigma_min.

    Semi-axes (m/s per rad/s) and world-axis directions of the 3 x n linear block
    (:func:`jacolab.kinematics.metrics.velocity_ellipse_axes`), from the stored Jacobians.
    """
    ticks = [(start_label, 0), (f"near-singular (min {primary} sigma_min)",
                                int(measured.kinds[primary].sigma_min.argmin()))]
    out = []
    for label, k in ticks:
        s, u = velocity_ellipse_axes(measured.jacobians[k, :3])
        out.append(VelocityEllipse(label=label, tick=k, elbow_deg=float(elbow_deg[k]),
                                   semi_axes_mps=s.tolist(), directions=u.T.tolist()))
    return out
