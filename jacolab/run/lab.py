"""run_lab: spec -> arm -> sweep -> events and failures -> EvidenceRecord (-> saved with plots).

The public :func:`jacolab.run_lab` (:mod:`jacolab.api`) adds the plots; this layer never
imports matplotlib::

    from jacolab.run.lab import run_lab
    record = run_lab("lab-ur5", thresholds=[0.05, 0.02], out=None)  # out=None: no save
    record.outcomes[0].first_down_elbow_deg
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from jacolab.errors import SpecError
from jacolab.files import SAFE_NAME_RULE, unsafe_name_reason
from jacolab.record.io import ArtifactWriter, save_record
from jacolab.record.models import (
    EvidenceRecord,
    FailureLabel,
    StraightElbowInfo,
    finite_or_none,
)
from jacolab.robot.engines import KinematicModel, engine, open_model
from jacolab.robot.kinematic import KinematicArm
from jacolab.robot.sources import resolve_urdf
from jacolab.run.assemble import (
    RunContext,
    assemble_record,
    latency_summary,
    threshold_sections,
    use_lab_velocity_limits,
    velocity_ellipses,
)
from jacolab.run.custom_arm import straight_elbow_findings, straight_elbow_setup
from jacolab.run.events import kind_failures
from jacolab.run.monitor import LOOP_NOTE, Measurements, Progress, run_sweep
from jacolab.run.portable import attach_urdf_copy
from jacolab.run.sweep import sweep_positions
from jacolab.run.task_rows import check_rows_spec, select_rows
from jacolab.spec.lab import (
    DEFAULT_MAX_TICKS,
    LabSpec,
    ResolvedSpec,
    SpecBase,
    build_spec,
    custom_spec,
    load_lab,
    resolve_spec,
    robot_source,
)

DEFAULT_OUT = Path("records")


def _limit_failure(spec: ResolvedSpec, arm: KinematicArm) -> list[FailureLabel]:
    """planning: the joint limit keeps the elbow from reaching full extension."""
    e = arm.joint_index(spec.elbow_joint)
    lo, hi = (math.degrees(x) for x in (arm.limits.lower_rad[e], arm.limits.upper_rad[e]))
    straight = spec.straight_elbow_deg
    if lo < hi and not lo <= straight <= hi:
        end = spec.elbow_to_deg
        return [FailureLabel(
            category="planning", code="joint_limit_before_straight",
            tick=None,
            message=f"{spec.elbow_joint}'s URDF limits [{lo:.4g}, {hi:.4g}] deg exclude the "
            f"straight elbow ({straight:g} deg): the sweep ends at {end:.4g} deg, "
            f"{abs(straight - end):.3g} deg short of it. Where the arm actually loses rank "
            "along the way is in the sigma_min trace and events, not at the straight angle.",
            value=finite_or_none(abs(straight - end)), quantity="elbow_gap_deg",
        )]
    return []


def run_lab(
    lab: str | LabSpec | ResolvedSpec | None = None,
    *,
    out: str | Path | None = DEFAULT_OUT,
    write_artifacts: ArtifactWriter | None = None,
    posture: Sequence[float] | None = None,
    progress: Progress | None = None,
    command: str | None = None,
    servo: Mapping[str, Any] | None = None,
    max_ticks: int = DEFAULT_MAX_TICKS,
    **overrides: Any,
) -> EvidenceRecord:
    """Run a lab and return its EvidenceRecord; saved under ``out`` unless ``out`` is None.

    ``lab`` is a lab name (``labs/<name>.toml``), a :class:`LabSpec`, a :class:`ResolvedSpec`
    (a record's ``config``: ``jacolab reproduce``), or None for a custom arm given by ``urdf=``,
    ``tool_link=``, ``elbow_joint=`` overrides. ``overrides`` are LabSpec fields (``thresholds``,
    ``jacobian``, ``elbow_from_deg`` ...). ``posture`` gives every arm joint's value (rad, chain
    order) for a custom arm. ``max_ticks`` caps the tick count before anything is allocated
    (see :data:`jacolab.spec.lab.DEFAULT_MAX_TICKS`). ``write_artifacts`` writes files (the
    plots) into the record folder before it is renamed into place.
    """
    started = datetime.now(UTC)
    spec = _initial_spec(lab, overrides, max_ticks)
    if spec.engine != "pybullet" and (spec.mode == "servo" or servo):
        raise SpecError(
            f"engine = {spec.engine!r} applies to sweep labs only; {spec.name} is closed-loop and "
            "runs in PyBullet physics. Use engine = 'pybullet' (the default) for it."
        )
    if spec.mode == "servo" or servo:
        from jacolab.run.servo_lab import (
            run_servo_lab,  # closed loop; ``servo``: ServoSpec overrides
        )

        return run_servo_lab(spec, servo, out=out, write_artifacts=write_artifacts, posture=posture,
                             progress=progress, command=command or _api_command(lab, overrides))
    urdf_source, tool_link = robot_source(spec)
    urdf_path = resolve_urdf(urdf_source)
    with open_model("pybullet", urdf_path, tool_link) as arm:
        spec, straight = straight_elbow_setup(spec, arm)  # custom arms: found on the model
        resolved = resolve_spec(spec, arm.joint_names, arm.limits.lower_rad.tolist(),
                                arm.limits.upper_rad.tolist(), posture)
        check_rows_spec(resolved)
        use_lab_velocity_limits(resolved, arm)
        t_s, q_rad = sweep_positions(resolved, arm.joint_names)
        monitored = arm if spec.engine == "pybullet" else _engine_model(spec.engine, arm)
        monitored.limits = arm.limits  # the lab's cited velocity limits, if any, on either engine
        sweep = run_sweep(monitored, q_rad, spec.kinds, task_speed=spec.task_speed_mps,
                          rank_rtol=spec.rank_rtol, progress=progress,
                          characteristic_length_m=spec.characteristic_length_m)
        select_rows(sweep, resolved, arm)  # --rows: the selected rows' metrics
        ctx = RunContext(resolved, arm, urdf_source, urdf_path, started,
                         command or _api_command(lab, overrides),
                         model=None if monitored is arm else monitored,
                         model_name=engine(spec.engine).jacobian_call)
        record = _assemble(ctx, t_s, q_rad, sweep, straight)
        if spec.robot is None:  # a custom URDF travels with its record
            write_artifacts = attach_urdf_copy(record, urdf_path, write_artifacts)
    if out is not None:
        save_record(record, Path(out), write_artifacts)
    return record


def _engine_model(engine_name: str, arm: KinematicArm) -> KinematicModel:
    """The ``engine_name`` model of the arm PyBullet loaded (``engine = "pinocchio"``), which
    the monitor loop evaluates; its joints must be PyBullet's."""
    from jacolab.errors import RobotModelError

    model = open_model(engine_name, arm.urdf_path, arm.tool_link)
    if model.joint_names != arm.joint_names:
        raise RobotModelError(
            f"{engine_name.capitalize()} and PyBullet find different arm joints in "
            f"{arm.urdf_path}: "
            f"{model.joint_names} vs {arm.joint_names}; use engine = 'pybullet'."
        )
    return model


def _initial_spec(
    lab: str | SpecBase | None, overrides: Mapping[str, Any], max_ticks: int
) -> LabSpec:
    if isinstance(lab, SpecBase):
        spec = build_spec(lab.model_dump(exclude_unset=False), overrides, f"lab {lab.name}",
                          max_ticks=max_ticks)
    elif lab is None:
        spec = custom_spec(overrides, max_ticks=max_ticks)
    else:
        spec = load_lab(lab, overrides, max_ticks=max_ticks)
    reason = unsafe_name_reason(spec.name)
    if reason is not None:  # the name becomes <out>/<name>/: refuse it before running
        raise SpecError(f"The lab name {spec.name[:120]!r} is not a safe folder name ({reason}); "
                        f"allowed: {SAFE_NAME_RULE}. Records go to <out>/<name>/, so fix the "
                        "lab's `name` key (or its file name).")
    return spec


def _api_command(lab: str | SpecBase | None, overrides: Mapping[str, Any]) -> str:
    name = lab.name if isinstance(lab, SpecBase) else lab
    args = ", ".join([repr(name)] + [f"{k}={v!r}" for k, v in overrides.items() if v is not None])
    return f"jacolab.run_lab({args})"


def _assemble(
    ctx: RunContext, t_s: np.ndarray, q_rad: np.ndarray, sweep: Measurements,
    straight: StraightElbowInfo | None = None,
) -> EvidenceRecord:
    spec, arm = ctx.spec, ctx.arm
    elbow_deg = ctx.elbow_deg(q_rad)
    failures = _limit_failure(spec, arm)
    for kind in spec.kinds:
        failures += kind_failures(kind, sweep.kinds[kind], arm.joint_names,
                                  arm.limits.velocity_rad_s, spec.task_speed_mps, elbow_deg)
    latency = latency_summary(
        sweep.latency_ns, spec.latency_budget_s,
        f"set arm state + {engine(spec.engine).jacobian_call} + singular values of "
        f"{' and '.join(spec.kinds)}; "
        f"{LOOP_NOTE}",
    )
    crossings = threshold_sections(spec, sweep.kinds, t_s, elbow_deg)
    e = arm.joint_index(spec.elbow_joint)
    failures += straight_elbow_findings(
        straight, spec, crossings[0], (spec.elbow_from_deg, spec.elbow_to_deg),
        (math.degrees(arm.limits.lower_rad[e]), math.degrees(arm.limits.upper_rad[e])))
    return assemble_record(
        ctx, t_s=t_s, q_rad=q_rad, metrics=sweep.kinds, crossings=crossings, latency=latency,
        ellipses=velocity_ellipses(sweep, elbow_deg, spec.kinds[0], "healthy (start of sweep)"),
        failures=failures, jacobians=sweep.jacobians, rows=spec.rows,
        straight_elbow=straight,
    )
