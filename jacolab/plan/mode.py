"""The ``plan`` lab mode: plan plain and manipulability-aware paths, monitor them, one record.

``run_plan("ur5", start=..., goal=...)`` (``jacolab plan``) plans twice with OMPL
(:mod:`jacolab.plan.planner`), profiles both paths densely (:mod:`jacolab.plan.profile`), runs
each through the monitor loop (:func:`jacolab.run.monitor.run_sweep`) as a timed motion, and
writes a :class:`~jacolab.record.plan.PlanRecord`: its traces, events, refined minima and failure
labels are the manipulability path's, as for a recorded motion; its ``plan`` section holds both
paths, each with its profile and its monitored summary::

    from jacolab.plan.mode import run_plan
    record = run_plan("ur5", start=[...], goal=[...], seed=3, out=None)
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from jacolab.errors import PlanError, SpecError
from jacolab.plan.evaluator import SingularityEvaluator
from jacolab.plan.planner import (
    DEFAULT_PLANNER,
    MANIP_COST,
    PLAIN_COST,
    PlanResult,
    check_iterations,
    check_planner,
    iteration_unit,
    plan,
)
from jacolab.plan.profile import DEFAULT_RATE_HZ, DEFAULT_SPEED_FRACTION, timed_path
from jacolab.plan.profile import path_profile as profile_of
from jacolab.record.io import ArtifactWriter
from jacolab.record.models import EvidenceRecord, FailureLabel
from jacolab.record.plan import PlannedPath, PlanSection
from jacolab.robot.kinematic import KinematicArm
from jacolab.run.assemble import latency_summary, threshold_sections, velocity_ellipses
from jacolab.run.custom_arm import straight_elbow_findings, straight_elbow_setup
from jacolab.run.events import kind_failures
from jacolab.run.modes import MONITOR_FIGURES, LabSession, Measured, execute, register_mode
from jacolab.run.monitor import LOOP_NOTE, Measurements, run_sweep
from jacolab.run.motion_files import limit_labels, looks_like_degrees
from jacolab.run.motion_lab import timed_motion_spec
from jacolab.run.task_rows import check_rows_spec
from jacolab.spec.lab import LabSpec, ResolvedSpec, build_spec

FloatArray = NDArray[np.float64]

DEFAULT_OUT = Path("records")
DEFAULT_ITERATIONS = 500
"""Default iteration budget per path: the same work, so the same path, on every machine (UR5,
BIT*: about 0.4 s for the manipulability path on this project's 2-core machine)."""
DEFAULT_BUDGET_S = 30.0
"""Wall-clock cap per path (s): a safety net behind the iteration budget, or the whole budget
when ``iterations`` is None."""
DEFAULT_WEIGHT = 2.0
"""Weight of the singularity penalty: the manipulability cost is
``integral (1 + weight * w_ref / w) ds``; 0 makes it the plain length."""
DEFAULT_SEED = 0

VALIDITY = ("every state inside the joint limits is valid (no obstacles, no self-collision "
            "check): the paths differ only by their cost")


def check_joint_vector(what: str, values: Sequence[float], joint_names: Sequence[str],
                       lower: FloatArray, upper: FloatArray, *, degrees: bool) -> FloatArray:
    """``values`` (rad) as an array, or a PlanError naming the joint, value and limit: wrong
    length, not finite, outside the limits (saying so when the values look like degrees)."""
    q = np.asarray([float(v) for v in values], dtype=np.float64)
    flag = "--start" if what == "start" else "--goal"
    if q.shape[0] != len(joint_names):
        raise PlanError(f"{flag} has {q.shape[0]} value(s); the arm has {len(joint_names)} "
                        f"joints: {', '.join(joint_names)} (comma-separated, in that order).")
    bad = [i for i in range(q.shape[0]) if not math.isfinite(q[i])]
    if bad:
        raise PlanError(f"{flag}: {joint_names[bad[0]]} = {values[bad[0]]!r} is not a finite "
                        "number.")
    limited = lower < upper
    outside = [i for i in range(q.shape[0])
               if limited[i] and not lower[i] <= q[i] <= upper[i]]
    if not outside:
        return q
    i = outside[0]
    unit = "deg" if degrees else "rad"
    shown = math.degrees(q[i]) if degrees else q[i]
    lo, hi = (math.degrees(lower[i]), math.degrees(upper[i])) if degrees else (lower[i], upper[i])
    hint = ""
    if not degrees and looks_like_degrees(q[None, :], lower, upper):
        hint = (" The values look like degrees (read as degrees every joint is inside its "
                "limits): jacolab plan reads radians; add --degrees.")
    raise PlanError(f"{flag}: {joint_names[i]} = {shown:g} {unit} is outside its limits "
                    f"[{lo:g}, {hi:g}] {unit} (from the URDF).{hint}")


def run_plan(
    robot: str | None = None,
    *,
    start: Sequence[float],
    goal: Sequence[float],
    urdf: str | None = None,
    tool_link: str | None = None,
    elbow_joint: str | None = None,
    degrees: bool = False,
    planner: str = DEFAULT_PLANNER,
    budget_s: float = DEFAULT_BUDGET_S,
    iterations: int | None = DEFAULT_ITERATIONS,
    weight: float = DEFAULT_WEIGHT,
    seed: int = DEFAULT_SEED,
    name: str | None = None,
    out: str | Path | None = DEFAULT_OUT,
    write_artifacts: ArtifactWriter | None = None,
    command: str | None = None,
    **overrides: Any,
) -> EvidenceRecord:
    """Plan from ``start`` to ``goal`` (rad, or deg with ``degrees``) on a preset ``robot`` or
    ``urdf`` + ``tool_link`` + ``elbow_joint``; return (and with ``out``, save) the plan record.

    ``iterations`` is each planning run's iteration budget (None: ``budget_s`` alone),
    ``budget_s`` its wall-clock cap (s); ``weight`` the penalty weight
    (:data:`DEFAULT_WEIGHT`); ``seed`` seeds OMPL's generator for each run; ``overrides`` are
    LabSpec fields (``thresholds=``, ``task_speed_mps=`` ...).
    """
    check_planner(planner)
    if not (math.isfinite(budget_s) and budget_s > 0):
        raise PlanError(f"--time {budget_s!r} must be a positive number of seconds.")
    check_iterations(iterations)
    if not (math.isfinite(weight) and weight >= 0):
        raise PlanError(f"--weight {weight!r} must be a number >= 0 (0: the plain length).")
    label = name or f"plan-{robot or Path(str(urdf)).stem}"
    spec = build_spec({"name": label, "robot": robot, "urdf": urdf, "tool_link": tool_link,
                       "elbow_joint": elbow_joint, "seed": seed}, overrides, "the command line")
    scale = math.pi / 180.0 if degrees else 1.0
    options = {"start": [float(v) * scale for v in start], "goal": [float(v) * scale for v in goal],
               "degrees": degrees, "planner": planner, "budget_s": float(budget_s),
               "iterations": None if iterations is None else int(iterations),
               "weight": float(weight), "seed": int(seed)}
    return execute("plan", spec, options=options, out=out, write_artifacts=write_artifacts,
                   command=command or f"jacolab.plan.run_plan({robot!r}, ...)")


RERUN_FIELDS = ("thresholds", "jacobian", "task_speed_mps", "rank_rtol",
                "characteristic_length_m", "description", "straight_elbow_deg", "rows")
"""LabSpec fields of a plan record's config passed again by :func:`rerun_plan` (the timing
fields come from the path, as in the original run)."""


def rerun_plan(record: EvidenceRecord, *, out: str | Path | None = None,
               write_artifacts: ArtifactWriter | None = None,
               command: str | None = None) -> EvidenceRecord:
    """Plan again what a plan record planned (``jacolab reproduce``): its start, goal, planner,
    budget, weight and seed from its ``plan`` section, its arm and monitor fields from its
    config. With an iteration budget (``plan.budget_kind == "iterations"``) the paths come out
    the same; with a time budget they may not."""
    section = getattr(record, "plan", None)
    if not isinstance(section, PlanSection):
        raise PlanError(f"{record.record_id} is not a plan record.")
    cfg = record.config
    kept = {k: getattr(cfg, k) for k in RERUN_FIELDS}
    return run_plan(
        cfg.robot, start=section.start_q_rad, goal=section.goal_q_rad,
        urdf=None if cfg.robot else cfg.urdf, tool_link=None if cfg.robot else cfg.tool_link,
        elbow_joint=None if cfg.robot else cfg.elbow_joint, planner=section.planner,
        budget_s=section.budget_s,
        iterations=section.iterations if section.budget_kind == "iterations" else None,
        weight=section.weight, seed=section.seed, name=cfg.name, out=out,
        write_artifacts=write_artifacts, command=command, **kept)


class PlanMode:
    """Two OMPL paths (plain, manipulability) profiled and monitored as timed motions."""

    name: str = "plan"
    record_kind: str = "plan"
    spec_section: str | None = None
    record_sections: tuple[str, ...] = ("plan",)
    figures: tuple[str, ...] = (*MONITOR_FIGURES, "plan_paths")

    def check(self, spec: LabSpec, options: Mapping[str, Any]) -> None:
        """A plan needs its start and goal."""
        missing = [k for k in ("start", "goal") if k not in options]
        if missing:
            raise SpecError(f"The plan mode needs {' and '.join(missing)} (options start=..., "
                            f"goal=...) for {spec.name}.")

    def measure(self, session: LabSession) -> Measured:
        """Plan both paths, profile them, run each through the monitor loop (module docs)."""
        opts, arm = session.options, session.arm
        spec, straight = straight_elbow_setup(session.spec, arm)
        evaluator = SingularityEvaluator(session.urdf_path, arm.tool_link, seed=int(opts["seed"]),
                                         rank_rtol=spec.rank_rtol)
        try:
            return self._measure(session, spec, straight, evaluator)
        finally:
            evaluator.close()

    def _measure(self, session: LabSession, spec: LabSpec, straight: Any,
                 evaluator: SingularityEvaluator) -> Measured:
        opts, arm = session.options, session.arm
        if evaluator.joint_names != arm.joint_names:
            raise PlanError(f"Pinocchio's arm joints {evaluator.joint_names} differ from "
                            f"PyBullet's {arm.joint_names} for {session.urdf_path}.")
        lower, upper = evaluator.lower_rad, evaluator.upper_rad
        q_start, q_goal = (
            check_joint_vector(what, opts[what], arm.joint_names, arm.limits.lower_rad,
                               arm.limits.upper_rad, degrees=bool(opts["degrees"]))
            for what in ("start", "goal"))
        for what, q in (("start", q_start), ("goal", q_goal)):
            if ((q < lower) | (q > upper)).any():
                j = int(np.flatnonzero((q < lower) | (q > upper))[0])
                raise PlanError(f"--{what}: {arm.joint_names[j]} = {q[j]:g} rad is outside "
                                f"the planning bounds [{lower[j]:g}, {upper[j]:g}] rad (a "
                                "continuous joint is planned within +-pi).")
        planner, budget, seed, weight = (str(opts["planner"]), float(opts["budget_s"]),
                                         int(opts["seed"]), float(opts["weight"]))
        iterations = opts.get("iterations")
        results = {obj: plan(evaluator, q_start, q_goal, objective=obj, planner=planner,
                             budget_s=budget, seed=seed, weight=weight, iterations=iterations)
                   for obj in ("plain", "manipulability")}
        runs = {name: self._monitor(session, spec, res, q_goal)
                for name, res in results.items()}
        traced = "manipulability"
        resolved, t_s, meas, failures, crossings = runs[traced]
        paths = [self._path(name, results[name], runs[name], evaluator, q_goal, weight)
                 for name in ("plain", "manipulability")]
        section = PlanSection(
            start_q_rad=q_start.tolist(), goal_q_rad=q_goal.tolist(), lower_rad=lower.tolist(),
            upper_rad=upper.tolist(),
            straight_length_rad=float(np.linalg.norm(q_goal - q_start)), planner=planner,
            budget_s=budget, iterations=iterations,
            iteration_unit=None if iterations is None else iteration_unit(planner),
            budget_kind="time" if iterations is None else "iterations",
            seed=seed, weight=weight, w_ref=evaluator.w_ref,
            penalty="p(q) = w_ref / max(w_full(q), 1e-9 w_ref), w_full = product of the full "
            "Jacobian's singular values (Pinocchio, LOCAL_WORLD_ALIGNED at the tool link)",
            validity=VALIDITY,
            timing=(f"each edge takes max_j |dq_j| / ({DEFAULT_SPEED_FRACTION:g} v_j) s (v_j the "
                    f"URDF velocity limit), sampled at {DEFAULT_RATE_HZ:g} Hz, replayed "
                    "kinematically through the monitor loop"),
            traced=traced, paths=paths)
        failures = failures + straight_elbow_findings(straight, resolved, crossings[0], None)
        elbow_deg = session.elbow_deg(resolved, meas.q_rad)
        latency = latency_summary(
            meas.latency_ns, resolved.latency_budget_s,
            "set arm state + calculateJacobian + singular values of "
            f"{' and '.join(resolved.kinds)}; {LOOP_NOTE}")
        return Measured(
            spec=resolved, t_s=t_s, q_rad=meas.q_rad, metrics=meas.kinds, crossings=crossings,
            latency=latency,
            ellipses=velocity_ellipses(meas, elbow_deg, resolved.kinds[0], "start of path"),
            failures=failures, jacobians=meas.jacobians, rows=resolved.rows,
            sections={"plan": section}, straight_elbow=straight)

    def _monitor(self, session: LabSession, spec: LabSpec, result: PlanResult,
                 q_goal: FloatArray) -> tuple[ResolvedSpec, FloatArray, Measurements,
                                              list[FailureLabel], Any]:
        arm: KinematicArm = session.arm
        t_s, q_rad = timed_path(result.waypoints_q_rad, arm.limits.velocity_rad_s)
        resolved = timed_motion_spec(spec, arm, q_rad, rate_hz=DEFAULT_RATE_HZ,
                                     duration_s=float(t_s[-1]), step_s=1.0 / DEFAULT_RATE_HZ)
        check_rows_spec(resolved)
        meas = run_sweep(arm, q_rad, resolved.kinds, task_speed=resolved.task_speed_mps,
                         rank_rtol=resolved.rank_rtol,
                         characteristic_length_m=resolved.characteristic_length_m)
        elbow_deg = session.elbow_deg(resolved, q_rad)
        failures = list(limit_labels(q_rad, arm.joint_names, arm.limits.lower_rad,
                                     arm.limits.upper_rad, t_s))
        gap = float(np.linalg.norm(result.waypoints_q_rad[-1] - q_goal))
        opts = session.options
        budget = (f"{opts['budget_s']:g} s budget" if opts.get("iterations") is None else
                  f"{opts['iterations']} iterations, {opts['budget_s']:g} s cap; ended by "
                  f"{result.ended_by}")
        if not result.exact:
            failures.insert(0, FailureLabel(
                category="planning", code="goal_not_reached",
                message=f"The {result.objective} planner ({session.options['planner']}, "
                f"{budget}) did not reach the goal: its best "
                f"path ends {gap:.6g} rad from it (OMPL status: {result.status}).",
                value=gap, quantity="goal_distance_rad"))
        for kind in resolved.kinds:
            failures += kind_failures(kind, meas.kinds[kind], arm.joint_names,
                                      arm.limits.velocity_rad_s, resolved.task_speed_mps,
                                      elbow_deg)
        crossings = threshold_sections(resolved, meas.kinds, t_s, elbow_deg)
        return resolved, t_s, meas, failures, crossings

    def _path(self, name: str, result: PlanResult, run: tuple[Any, ...],
              evaluator: SingularityEvaluator, q_goal: FloatArray, weight: float
              ) -> PlannedPath:
        _, t_s, _, failures, crossings = run
        wp = result.waypoints_q_rad
        return PlannedPath(
            name=name,
            objective=PLAIN_COST if name == "plain" else f"{MANIP_COST}; weight {weight:g}",
            waypoints_q_rad=wp.tolist(),
            length_rad=float(np.linalg.norm(np.diff(wp, axis=0), axis=1).sum()),
            planning_time_s=result.planning_time_s, iterations_run=result.iterations_run,
            ended_by=result.ended_by, status=result.status, reached=result.exact,
            goal_distance_rad=float(np.linalg.norm(wp[-1] - q_goal)),
            cost_value=result.cost_value, cost_evaluations=result.cost_evaluations,
            states_checked=result.states_checked, profile=profile_of(evaluator, wp),
            duration_s=float(t_s[-1]), monitored=crossings[2], monitored_failures=failures)


register_mode(PlanMode())
