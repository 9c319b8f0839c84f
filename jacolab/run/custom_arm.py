"""What a run states about its arm: a custom arm's joint types in the units note, the straight
elbow.

Presets state their straight-elbow angle (and how it follows from their geometry:
:func:`full_extension`); a custom arm's is found on its model
(:mod:`jacolab.robot.straight_elbow`) unless ``--straight-elbow DEG`` gives it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

from jacolab.errors import RobotModelError
from jacolab.record.models import (
    CrossingEvent,
    FailureLabel,
    FullExtension,
    KindSummary,
    StraightElbowInfo,
    finite_or_none,
)
from jacolab.robot.kinematic import KinematicArm
from jacolab.robot.sources import PRESETS, RobotPreset, file_sha256, resolve_urdf
from jacolab.robot.straight_elbow import check_elbow_joint, find_straight_elbow
from jacolab.spec.lab import LabSpec, ResolvedSpec, SpecBase


def prismatic_note(joint_names: Sequence[str], joint_types: Sequence[str]) -> str:
    """The units-note sentence for prismatic arm joints; empty when every joint is revolute."""
    prismatic = [n for n, t in zip(joint_names, joint_types, strict=True) if t == "prismatic"]
    if not prismatic:
        return ""
    return (f" Prismatic arm joint(s) {', '.join(prismatic)}: their positions (q_rad, limits, "
            "limit distance) are in m, their velocity limits in m/s, and their Jacobian columns "
            "in m/s per m/s (linear rows; the angular rows are rad/s per m/s, zero for a pure "
            "slide); v_min and joint speeds mix rad/s and m/s accordingly.")


FAR_FROM_GEOMETRY_DEG = 1.0
"""A given straight elbow farther than this from the model's geometry gets a warning label."""

ELBOW_MARGIN_DEG = 10.0
"""A crossing whose elbow angle is within this of the straight angle is named ``elbow``."""

UNCLASSIFIED = "unclassified"


def straight_elbow_setup(
    spec: LabSpec, arm: KinematicArm
) -> tuple[LabSpec, StraightElbowInfo | None]:
    """A custom arm's spec with its straight elbow, and the record's account of it.

    Presets (``spec.robot``) keep their stated angle: ``(spec, None)``. Otherwise, unless
    ``straight_elbow_deg`` is given, the angle is found on the model
    (:func:`~jacolab.robot.straight_elbow.find_straight_elbow`); an unset ``elbow_to_deg`` then
    defaults to it, and an unset ``elbow_from_deg`` to 90 deg from it (on the side inside the
    limits), so the default sweep ends at full extension; a given angle sets the same defaults
    (the sweep ends at the angle the user says is straight, and the record says how far that
    is from the model's own).
    """
    if spec.robot is not None or spec.elbow_joint is None:
        return spec, None
    elbow = spec.elbow_joint
    check_elbow_joint(arm, elbow)
    found = find_straight_elbow(arm, elbow)
    straight = math.degrees(found.angle_rad)
    given = "straight_elbow_deg" in spec.model_fields_set and spec.straight_elbow_deg != straight
    # given (a rerun states the found value, and so stays "found"): the sweep's defaults follow
    # the given angle, as they follow a found one
    angle = spec.straight_elbow_deg if given else straight
    update: dict[str, object] = {} if given else {"straight_elbow_deg": straight}
    e = arm.joint_index(elbow)
    lo, hi = (math.degrees(x) for x in (arm.limits.lower_rad[e], arm.limits.upper_rad[e]))
    if "elbow_to_deg" not in spec.model_fields_set:
        update["elbow_to_deg"] = angle
    if "elbow_from_deg" not in spec.model_fields_set:
        candidates = [angle + 90.0, angle - 90.0]
        inside = [c for c in candidates if not lo < hi or lo <= c <= hi]
        update["elbow_from_deg"] = inside[0] if inside else (hi if hi - angle > angle - lo
                                                             else lo)
    if given:
        info = StraightElbowInfo(
            angle_deg=spec.straight_elbow_deg, source="given", method="given by "
            f"--straight-elbow / straight_elbow_deg (the model's own: {straight:.6g} deg, "
            f"{found.method})", shoulder_frame=None, wrist_frame=None, distance_m=None,
            margin_deg=ELBOW_MARGIN_DEG, model_angle_deg=straight)
    else:
        info = StraightElbowInfo(
            angle_deg=straight, source="found", method=found.method,
            shoulder_frame=found.shoulder_frame, wrist_frame=found.wrist_frame,
            distance_m=found.distance_m, margin_deg=ELBOW_MARGIN_DEG)
    return spec.model_copy(update=update), info


def straight_elbow_findings(
    info: StraightElbowInfo | None, spec: SpecBase, events: Sequence[CrossingEvent],
    swept_deg: tuple[float, float] | None, limits_deg: tuple[float, float] | None = None,
) -> list[FailureLabel]:
    """Name each crossing's singularity kind (in place) and label a sweep short of straight.

    An event within ``info.margin_deg`` of the straight angle is ``elbow``, else
    ``unclassified`` (a closed form, where the cross-check has one, overrides this later).
    ``swept_deg`` = (start, end) of a scripted sweep; None for a recorded motion. A straight
    angle outside ``limits_deg`` is not labelled here (``joint_limit_before_straight`` says it).
    """
    if info is None:
        return []
    for ev in events:
        near = abs(ev.elbow_deg - info.angle_deg) <= info.margin_deg
        ev.singularity_kind = "elbow" if near else UNCLASSIFIED
    labels = off_geometry_labels(info, spec)
    if swept_deg is None:
        return labels
    start, end = swept_deg
    if min(start, end) - 1e-9 <= info.angle_deg <= max(start, end) + 1e-9:
        return labels
    if limits_deg is not None and limits_deg[0] < limits_deg[1] and not (
            limits_deg[0] <= info.angle_deg <= limits_deg[1]):
        return labels
    gap = abs(end - info.angle_deg)
    return [*labels, FailureLabel(
        category="planning", code="sweep_short_of_straight", tick=None, kind=None,
        message=f"The sweep of {spec.elbow_joint} ends at {end:.4g} deg, {gap:.3g} deg short of "
        f"its straight angle {info.angle_deg:.4g} deg ({info.source}): the elbow singularity is "
        "not reached, so sigma_min at the end is not its minimum.",
        value=finite_or_none(gap), quantity="elbow_gap_deg",
    )]


def off_geometry_labels(info: StraightElbowInfo, spec: SpecBase) -> list[FailureLabel]:
    """``planning/straight_elbow_off_geometry`` when a given straight elbow lies more than
    :data:`FAR_FROM_GEOMETRY_DEG` from the full extension the model's geometry gives."""
    model = info.model_angle_deg
    if info.source != "given" or model is None:
        return []
    gap = abs(info.angle_deg - model)
    if gap <= FAR_FROM_GEOMETRY_DEG:
        return []
    return [FailureLabel(
        category="planning", code="straight_elbow_off_geometry", tick=None, kind=None,
        message=f"Warning: the given straight elbow {info.angle_deg:.6g} deg of "
        f"{spec.elbow_joint} is {gap:.4g} deg from the full extension the model's geometry "
        f"gives, {model:.6g} deg (shoulder, elbow and wrist centre in line): crossings are "
        "named elbow singularities against the given angle, and the default sweep ends there. "
        f"Use --straight-elbow auto (or {model:.6g}) unless the given angle is meant.",
        value=finite_or_none(gap), quantity="elbow_gap_deg",
    )]


CONDITION_ATOL_RAD = 1e-9
"""A run meets a rank-loss condition (``panda_joint5 = 0``) when its joint is within this."""


def _preset_of(spec: SpecBase, urdf_path: Path) -> RobotPreset | None:
    """The preset of a run: ``spec.robot``, or the preset (not a generated URDF) whose URDF file
    has the same SHA-256 and whose elbow joint is the run's (a custom run of the same model)."""
    if spec.robot is not None:
        return PRESETS.get(spec.robot)
    digest: str | None = None
    for preset in PRESETS.values():
        if preset.urdf.startswith("generated:") or preset.elbow_joint != spec.elbow_joint:
            continue
        try:
            path = resolve_urdf(preset.urdf)
        except RobotModelError:
            continue
        digest = digest or file_sha256(urdf_path)
        if path == urdf_path or file_sha256(path) == digest:
            return preset
    return None


def full_extension(
    spec: ResolvedSpec, urdf_path: Path, joint_names: Sequence[str], summary: Sequence[KindSummary],
) -> FullExtension | None:
    """A preset's straight elbow, how it follows from the geometry and, when full extension is
    an exact rank loss only in some postures, whether this run meets that condition and the
    minimum of the full Jacobian's sigma_min it reached (its refined minimum); None for a
    custom arm that is no preset's model."""
    preset = _preset_of(spec, urdf_path)
    if preset is None:
        return None
    angle = math.degrees(preset.straight_elbow_rad)
    full = next((s for s in summary if s.kind == "full" and s.refined is not None), None)
    if full is not None and (spec.rows is not None or len(joint_names) < 6):
        full = None  # --rows or a planar arm: not the full 6xN rank the condition is about
    cond = preset.rank_loss_condition
    r = None if full is None else full.refined
    run_rad = met = None
    if cond is not None and r is not None and cond.joint in joint_names:
        run_rad = float(r.q_rad[list(joint_names).index(cond.joint)])
        met = abs(run_rad - cond.value_rad) <= CONDITION_ATOL_RAD
    statement = None
    if cond is not None:
        statement = (f"Full extension ({angle:.4f} deg) is an exact rank loss of the full "
                     f"Jacobian only with {cond.joint} = {cond.value_rad:g} rad: {cond.reason}.")
        if r is not None and run_rad is not None:
            n = min(6, len(joint_names))
            lost = (f"rank {r.rank} of {n}, an exact rank loss" if r.rank < n
                    else f"rank {r.rank} of {n}: no exact rank loss")
            gap = abs(r.elbow_deg - angle)
            statement += (f" This run has {cond.joint} = {run_rad:.6g} rad at its minimum "
                          f"({'meets' if met else 'does not meet'} the condition): the smallest "
                          f"full-Jacobian sigma_min it reached is {r.sigma_min:.3g} ({lost}) at "
                          f"elbow {r.elbow_deg:.4f} deg, t = {r.t_s:.4g} s, "
                          + ("at full extension" if gap < 1e-4 else
                             f"{gap:.3g} deg from full extension") + ".")
    return FullExtension(
        angle_deg=angle, preset=preset.name, note=preset.straight_elbow_note,
        condition=None if cond is None else f"{cond.joint} = {cond.value_rad:g} rad: {cond.reason}",
        condition_joint=None if cond is None else cond.joint,
        condition_rad=None if cond is None else cond.value_rad,
        run_rad=run_rad, condition_met=met,
        reached_sigma_min=None if r is None else r.sigma_min,
        reached_rank=None if r is None else r.rank,
        reached_elbow_deg=None if r is None else r.elbow_deg,
        reached_t_s=None if r is None else r.t_s,
        statement=statement,
    )
