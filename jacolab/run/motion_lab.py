"""run_motion: a recorded joint trajectory -> the per-tick monitor -> the same EvidenceRecord.

A recorded motion (:mod:`jacolab.run.motion_files`) is one more source of ``(t_s, q_rad)``: it is
replayed kinematically by the same loop as a scripted sweep (:func:`jacolab.run.monitor.run_sweep`)
and assembled by the same :func:`jacolab.run.assemble.assemble_record`, so its traces, crossings
(both ways), saturation, failure labels and cross-check mean what they mean for ``jacolab run``.
The record adds a ``motion`` section (file, format, sha256, rate statistics) so that
``jacolab reproduce`` reruns it from the same file and refuses a file that changed::

    from jacolab.run.motion_lab import run_motion
    record = run_motion("demo.csv", robot="ur5", out=None)
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from jacolab.errors import MotionError, SpecError
from jacolab.record.io import ArtifactWriter
from jacolab.record.models import EvidenceRecord
from jacolab.robot.kinematic import KinematicArm
from jacolab.robot.sources import get_preset
from jacolab.robot.straight_elbow import check_elbow_joint
from jacolab.run.assemble import (
    latency_summary,
    threshold_sections,
    velocity_ellipses,
)
from jacolab.run.custom_arm import straight_elbow_findings, straight_elbow_setup
from jacolab.run.events import kind_failures
from jacolab.run.modes import MONITOR_FIGURES, LabSession, Measured, execute, register_mode
from jacolab.run.monitor import LOOP_NOTE, FloatArray, Progress, run_sweep
from jacolab.run.motion_files import (
    DEFAULT_MAX_GAP_FACTOR,
    RecordedMotion,
    degrees_refusal,
    gap_labels,
    limit_labels,
    looks_like_degrees,
    motion_sha256,
    read_motion,
)
from jacolab.run.task_rows import check_rows_spec, select_rows
from jacolab.spec.choices import BYTES_PER_TICK, DEFAULT_MAX_TICKS
from jacolab.spec.lab import LabSpec, ResolvedSpec, build_spec, robot_source

DEFAULT_OUT = Path("records")

#: LabSpec fields a monitored motion takes from the caller (the rest come from the motion).
MONITOR_FIELDS = ("thresholds", "jacobian", "task_speed_mps", "seed", "rank_rtol",
                  "characteristic_length_m", "latency_budget_s", "description",
                  "straight_elbow_deg", "rows")


def _motion_spec(spec: LabSpec, arm: KinematicArm, motion: RecordedMotion) -> ResolvedSpec:
    """The resolved spec of a monitored motion: robot fields explicit, timing from the file.

    ``posture_rad`` is the first sample; ``elbow_from_deg``/``elbow_to_deg`` the elbow's first and
    last sample; ``rate_hz`` is 1 / median step and ``duration_s`` the motion's length, so the
    record's config states the motion's timing (the samples themselves are in ``traces``).
    """
    src = motion.source
    return timed_motion_spec(spec, arm, motion.q_rad, rate_hz=src.rate_hz,
                             duration_s=src.duration_s, step_s=src.median_step_s)


def timed_motion_spec(spec: LabSpec, arm: KinematicArm, q_rad: FloatArray, *, rate_hz: float,
                      duration_s: float, step_s: float) -> ResolvedSpec:
    """The resolved spec of any timed motion ``q_rad`` (ticks x joints) on ``arm`` (a recorded
    one, a planned path), as :func:`_motion_spec` states it; the latency budget defaults to
    ``step_s``."""
    preset = get_preset(spec.robot) if spec.robot else None
    elbow = spec.elbow_joint or (preset.elbow_joint if preset else None)
    e = arm.joint_index(str(elbow))
    check_elbow_joint(arm, str(elbow))
    q0, q1 = q_rad[0], q_rad[-1]
    straight = spec.straight_elbow_deg
    if preset is not None and "straight_elbow_deg" not in spec.model_fields_set:
        straight = math.degrees(preset.straight_elbow_rad)
    urdf, tool = robot_source(spec)
    data = spec.model_dump()
    data.update(
        urdf=urdf, tool_link=tool, elbow_joint=elbow,
        posture_rad={n: float(q0[i]) for i, n in enumerate(arm.joint_names) if i != e},
        elbow_from_deg=math.degrees(q0[e]), elbow_to_deg=math.degrees(q1[e]),
        straight_elbow_deg=straight, rate_hz=rate_hz, duration_s=duration_s,
        latency_budget_s=spec.latency_budget_s or step_s,
    )
    return ResolvedSpec.model_validate(data)


def run_motion(
    motion: str | Path,
    *,
    robot: str | None = None,
    urdf: str | None = None,
    tool_link: str | None = None,
    elbow_joint: str | None = None,
    name: str | None = None,
    topic: str | None = None,
    rate_hz: float | None = None,
    max_gap_factor: float = DEFAULT_MAX_GAP_FACTOR,
    expect_sha256: str | None = None,
    max_ticks: int = DEFAULT_MAX_TICKS,
    degrees: bool = False,
    out: str | Path | None = DEFAULT_OUT,
    write_artifacts: ArtifactWriter | None = None,
    progress: Progress | None = None,
    command: str | None = None,
    **overrides: Any,
) -> EvidenceRecord:
    """Monitor the recorded trajectory ``motion`` on an arm; return (and maybe save) its record.

    The arm is a preset (``robot="ur5"``) or ``urdf`` + ``tool_link`` + ``elbow_joint``. The lab
    name is the file's stem unless ``name``. ``overrides`` are the LabSpec fields in
    :data:`MONITOR_FIELDS`. ``max_gap_factor``: a step longer than that x the median step is a
    ``sample_gap`` label. ``expect_sha256`` (reproduce): refuse a file whose hash differs.
    ``max_ticks``: refuse a motion of more samples than that (each costs about
    ``BYTES_PER_TICK["sweep"]`` of memory). ``degrees``: the file's revolute joint positions
    are degrees (converted to radians); without it a motion that looks like degrees is refused.
    """
    unknown = sorted(set(overrides) - set(MONITOR_FIELDS))
    if unknown:
        raise TypeError(f"run_motion got unexpected LabSpec field(s) {unknown}; "
                        f"valid: {', '.join(MONITOR_FIELDS)}")
    if not (math.isfinite(max_gap_factor) and max_gap_factor > 1):
        raise MotionError(f"--max-gap-factor {max_gap_factor!r} must be a number above 1 (a step "
                          "longer than that many median steps is labelled a gap).")
    path = Path(motion)
    if expect_sha256 is not None and path.exists():
        found = motion_sha256(path)
        if found != expect_sha256:
            raise MotionError(
                f"The motion file {path} has changed since the record was made: its sha256 is "
                f"{found}, the record's is {expect_sha256}. Reproduce from the original file.")
    stem = path.stem if not path.is_dir() and path.suffix not in (".db3", ".mcap") else (
        path.name if path.is_dir() else path.parent.name)
    spec = build_spec({"name": name or stem, "robot": robot, "urdf": urdf,
                       "tool_link": tool_link, "elbow_joint": elbow_joint},
                      overrides, "the command line")
    return execute(
        "motion", spec,
        options={"path": path, "topic": topic, "rate_hz": rate_hz,
                 "max_gap_factor": max_gap_factor, "max_ticks": max_ticks,
                 "degrees": bool(degrees)},
        out=out, write_artifacts=write_artifacts, progress=progress,
        command=command or f"jacolab.run_motion({str(motion)!r}, robot={robot!r})")


class MotionMode:
    """A recorded joint trajectory (:mod:`jacolab.run.motion_files`) through the monitor loop."""

    name: str = "motion"
    record_kind: str = "motion"
    spec_section: str | None = None
    record_sections: tuple[str, ...] = ("motion",)
    figures: tuple[str, ...] = MONITOR_FIGURES

    def check(self, spec: LabSpec, options: Mapping[str, Any]) -> None:
        """A motion needs its file."""
        if "path" not in options:
            raise SpecError(f"The motion mode monitors a recorded trajectory: give its file "
                            f"(options path=...) for {spec.name}.")

    def measure(self, session: LabSession) -> Measured:
        """Read the file's joints by name, replay them on the arm and measure every sample."""
        opts, arm = session.options, session.arm
        path, max_ticks = Path(opts["path"]), int(opts["max_ticks"])
        max_gap_factor = float(opts["max_gap_factor"])
        recorded = read_motion(path, arm.joint_names, topic=opts["topic"],
                               rate_hz=opts["rate_hz"])
        n = int(recorded.q_rad.shape[0])
        if n > max_ticks:
            per = BYTES_PER_TICK["sweep"]
            raise MotionError(
                f"The motion {path} has {n:,} samples, above the cap of {max_ticks:,} ticks. At "
                f"about {per // 1000} kB per tick it would need about {n * per / 1e9:.3g} GB. "
                "Monitor a shorter stretch, or raise the cap with --max-ticks (max_ticks= in "
                f"Python) to at least {n:,} if the machine has that memory.")
        recorded = _in_radians(recorded, arm, path, bool(opts.get("degrees", False)))
        source = recorded.source.model_copy(update={"max_gap_factor": max_gap_factor})
        spec, straight = straight_elbow_setup(session.spec, arm)
        resolved = _motion_spec(spec, arm, recorded)
        check_rows_spec(resolved)
        t_s, q_rad = recorded.t_s, recorded.q_rad
        primary = resolved.kinds[0]
        meas = run_sweep(arm, q_rad, resolved.kinds, task_speed=resolved.task_speed_mps,
                         rank_rtol=resolved.rank_rtol, progress=session.progress,
                         characteristic_length_m=resolved.characteristic_length_m)
        select_rows(meas, resolved, arm)
        elbow_deg = session.elbow_deg(resolved, q_rad)
        failures = [*limit_labels(q_rad, arm.joint_names, arm.limits.lower_rad,
                                  arm.limits.upper_rad, t_s),
                    *gap_labels(t_s, max_gap_factor)]
        for kind in resolved.kinds:
            failures += kind_failures(kind, meas.kinds[kind], arm.joint_names,
                                      arm.limits.velocity_rad_s, resolved.task_speed_mps, elbow_deg,
                                      resolved.rows)
        latency = latency_summary(
            meas.latency_ns, resolved.latency_budget_s,
            "set arm state + calculateJacobian + singular values of "
            f"{' and '.join(resolved.kinds)}; {LOOP_NOTE}",
        )
        crossings = threshold_sections(resolved, meas.kinds, t_s, elbow_deg)
        failures += straight_elbow_findings(straight, resolved, crossings[0], None)
        return Measured(
            spec=resolved, t_s=t_s, q_rad=q_rad, metrics=meas.kinds, crossings=crossings,
            latency=latency,
            ellipses=velocity_ellipses(meas, elbow_deg, primary, "start of motion"),
            failures=failures, jacobians=meas.jacobians, rows=resolved.rows,
            sections={"motion": source}, straight_elbow=straight)


register_mode(MotionMode())


def _in_radians(recorded: RecordedMotion, arm: KinematicArm, path: Path,
                degrees: bool) -> RecordedMotion:
    """``recorded`` with its revolute columns converted from degrees when ``degrees``; without
    it, a MotionError naming ``--degrees`` when the motion looks like degrees."""
    revolute = [t != "prismatic" for t in arm.joint_types]
    lower, upper = arm.limits.lower_rad, arm.limits.upper_rad
    if not degrees:
        if looks_like_degrees(recorded.q_rad, lower, upper, revolute):
            raise degrees_refusal(recorded.source.path, recorded.q_rad, arm.joint_names,
                                  lower, upper)
        return recorded
    q = np.where(np.asarray(revolute), np.radians(recorded.q_rad), recorded.q_rad)
    source = recorded.source.model_copy(update={"angle_unit": "deg"})
    return dataclasses.replace(recorded, q_rad=np.ascontiguousarray(q), source=source)


def motion_file_for_rerun(record: EvidenceRecord, record_file: Path | None = None) -> Path:
    """The motion file a rerun of ``record`` reads (MotionError if there is none).

    ``motion.path`` is relative to the folder the record was made in. It is looked for from the
    working folder, then from the folder that holds the record's output folder
    (``<there>/records/<lab>/<id>/record.json``: where a run with the default ``--out`` was
    made). The one that exists is taken; when both do, the first holding the recorded bytes
    (sha256), else the first (the rerun then refuses it as changed)."""
    source = record.motion
    if source is None:
        raise MotionError(f"Record {record.record_id} has no motion section to rerun.")
    given = Path(source.path)
    candidates = [given]
    if record_file is not None and not given.is_absolute() and len(record_file.parents) > 3:
        candidates.append(record_file.resolve().parents[3] / given)
    existing = [c for c in dict.fromkeys(candidates) if c.exists()]
    if len(existing) == 1:
        return existing[0]  # the rerun checks its sha256 (hashing it here too would read it twice)
    for c in existing:
        if motion_sha256(c) == source.sha256:
            return c
    if existing:
        return existing[0]
    folders = [Path.cwd()] + [c.resolve().parent for c in candidates[1:]]
    looked = " or from ".join(dict.fromkeys(str(f) for f in folders))
    raise MotionError(
        f"The motion file {source.path} of record {record.record_id} is not found from "
        f"{looked}; run reproduce from the folder the record was made in (its path is relative "
        f"to it), or restore the file (sha256 {source.sha256}).")


def rerun_motion(
    record: EvidenceRecord,
    *,
    out: str | Path | None,
    write_artifacts: ArtifactWriter | None = None,
    command: str | None = None,
    record_file: Path | None = None,
) -> EvidenceRecord:
    """Rerun a monitored record from its motion file (:func:`motion_file_for_rerun`, given the
    record's own file ``record_file``); refuse (MotionError) if the file changed."""
    path = motion_file_for_rerun(record, record_file)
    source = record.motion
    assert source is not None  # checked by motion_file_for_rerun
    cfg = record.config
    kept = {k: getattr(cfg, k) for k in MONITOR_FIELDS}
    return run_motion(
        path, robot=cfg.robot, urdf=None if cfg.robot else cfg.urdf,
        tool_link=None if cfg.robot else cfg.tool_link,
        elbow_joint=None if cfg.robot else cfg.elbow_joint, name=cfg.name,
        topic=source.topic, rate_hz=source.rate_hz_given,
        max_gap_factor=source.max_gap_factor or DEFAULT_MAX_GAP_FACTOR,
        expect_sha256=source.sha256, degrees=source.angle_unit == "deg", out=out,
        write_artifacts=write_artifacts, command=command,
        **kept,
    )
