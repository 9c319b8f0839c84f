"""GoldenReference: the compact, committed reference of one lab (pydantic models, strict loader).

A golden reference is not a record. It keeps what a rerun must reproduce, and only that:

* the resolved spec (the run's ``config``: rerunning it reproduces), provenance, robot, metric
  definitions and the seed;
* the whole-run results: ``summary`` (extremes and their ticks), ``outcomes``, ``events``,
  ``ellipses``, the failure labels that come from measurements (never the wall-clock latency
  label), the closed-loop section without its per-tick trace (``servo``: events, force duals,
  ellipses, outcome) and the cross-check verdicts (``crosscheck``: per method pair the largest
  error, its tolerance and whether they agree; not the panel postures);
* ``whole_run``: per per-tick column, statistics over every tick (per component min, max, mean
  and null count; true counts for booleans; value counts for strings);
* ``samples``: every per-tick column (``traces`` and ``servo.trace``) at the ticks listed in
  ``ticks`` only: row ``i`` of a sample column is tick ``ticks[i]`` of the run;
* ``tolerance``: the closeness rule a check applies, stated in the file.

The file is strict JSON (no NaN, no Infinity), its first key is ``format`` (so a reader can tell
it from a record by its first bytes, :func:`is_golden_reference`), and unknown keys are errors.
Building and comparing goldens is :mod:`jacolab.compare.golden`, rerunning and refreshing them
:mod:`jacolab.rerun.golden`; this module only describes and reads them, so ``jacolab validate``
can check one without running anything.
"""

from __future__ import annotations

import re
from datetime import datetime
from itertools import pairwise
from pathlib import Path
from typing import Annotated, Literal

from pydantic import Field, ValidationError, model_validator

from jacolab.base import StrictModel
from jacolab.errors import RecordError
from jacolab.record.crosscheck import MethodName, WorkedExample
from jacolab.record.io import load_json
from jacolab.record.models import (
    CrossingEvent,
    FailureLabel,
    FullExtension,
    JointLimitDistance,
    KindSummary,
    MetricsInfo,
    Provenance,
    RobotInfo,
    ThresholdOutcome,
    Traces,
    VelocityEllipse,
)
from jacolab.record.servo import ControllerEvent, DualEllipse, ForceDual, ServoOutcome, ServoTrace
from jacolab.spec.lab import ResolvedSpec

GOLDEN_FORMAT = "jacolab-golden-reference"
GOLDEN_FORMAT_VERSION = 2
"""2: tolerance classes (the ``tolerance`` section states them; ``closed_loop_ill_tick``), the
ticks around each refined minimum stored. Version 1 files are refused with a refresh hint."""
MAX_GOLDEN_BYTES = 8 * 1024 * 1024
"""A golden reference larger than this is refused before it is read (today's are ~0.1 MB)."""
SNIFF_BYTES = 512

Finite = Annotated[float, Field(allow_inf_nan=False)]
_MARKER = re.compile(rb'^\s*\{\s*"format"\s*:\s*"' + GOLDEN_FORMAT.encode() + rb'"')


class GoldenTolerance(StrictModel):
    """The closeness rule of a check: the tight tolerance ``|x - ref| <= atol + rtol |ref|`` of
    well-conditioned values, and the tolerance classes that widen it where the conditioning of a
    value justifies (:mod:`jacolab.record.columns`)."""

    rtol: Finite = Field(ge=0)
    atol: Finite = Field(ge=0)
    rule: str
    note: str = Field(description="Why these tolerances.")
    classes: dict[str, str] = Field(
        description="Every tolerance class and why it compares as it does.")
    constants: dict[str, Finite] = Field(
        description="The constants the classes use (noise floor, closed-loop tolerance, "
        "the condition number from which a closed loop is not compared tick by tick).")


class ColumnStats(StrictModel):
    """One per-tick column over every tick of the run (vectors: one entry per component)."""

    nulls: int = Field(0, description="Ticks holding null (an unbounded kappa or demand).")
    min: list[Finite] | None = None
    max: list[Finite] | None = None
    mean: list[Finite] | None = Field(None, description="Arithmetic mean over non-null ticks.")
    true_count: list[int] | None = Field(None, description="Booleans: ticks holding true.")
    counts: dict[str, int] | None = Field(None, description="Strings: ticks per value.")


class GoldenPairVerdict(StrictModel):
    """One method pair of the cross-check: largest errors over the panel, tolerances, verdict."""

    pair: str
    method_a: MethodName
    method_b: MethodName
    quantity: Literal["jacobian", "determinant"]
    max_abs_linear: Finite | None = None
    max_abs_angular: Finite | None = None
    max_abs_det: Finite | None = None
    worst_posture: int
    tolerance_linear: Finite | None = None
    tolerance_angular: Finite | None = None
    tolerance_det: Finite | None = None
    agree: bool
    diagnosis: str | None = None


class GoldenCrossCheck(StrictModel):
    """The cross-check's verdicts (the record's ``crosscheck`` without panel postures or times)."""

    verdict: Literal["agree", "disagree"]
    summary: str
    point: str
    seed: int
    panel_size: int
    n_random: int
    n_trajectory: int
    n_crossing: int
    fd_step_rad: Finite
    closed_form: str | None
    tool_com_offset_m: Finite
    pairs: list[GoldenPairVerdict]
    diagnoses: list[str]
    worked_example: WorkedExample | None = None


class GoldenServo(StrictModel):
    """The record's ``servo`` section without its per-tick trace (that is sampled)."""

    controller: str
    control_kind: Literal["full", "position"]
    direction: list[Finite]
    line_origin_m: list[Finite]
    speed_mps: Finite
    dt_s: Finite
    velocity_limit_rad_s: list[Finite]
    window_ticks: int
    physics: str
    measurement: str
    convention_note: str
    events: list[ControllerEvent]
    events_omitted: int
    force_duals: list[ForceDual]
    ellipses: list[DualEllipse]
    outcome: ServoOutcome


class GoldenSamples(StrictModel):
    """Every per-tick column at the stored ticks: row ``i`` is tick ``ticks[i]``."""

    traces: Traces
    servo: ServoTrace | None = None
    joint_limits: JointLimitDistance | None = Field(
        None, description="Distance to the joint limits at the stored ticks, and the closest "
        "approach over the whole run.")


class GoldenReference(StrictModel):
    """The compact reference of one lab; see the module docstring for what each part holds."""

    format: Literal["jacolab-golden-reference"]
    format_version: Literal[2]
    lab: str
    kind: str = Field(description="The record kind of the run it was written from "
                      "('sweep', 'motion', 'servo', ...).")
    record_schema_version: int = Field(description="Schema of the record it was written from.")
    created_at: datetime = Field(description="UTC start of the run it was written from.")
    seed: int
    provenance: Provenance
    tolerance: GoldenTolerance
    config: ResolvedSpec = Field(
        description="The fully resolved lab spec; rerunning it reproduces.")
    robot: RobotInfo
    metrics: MetricsInfo
    summary: list[KindSummary]
    outcomes: list[ThresholdOutcome]
    events: list[CrossingEvent]
    ellipses: list[VelocityEllipse]
    failures: list[FailureLabel] = Field(description="Measured failure labels (no timing ones).")
    failures_note: str
    full_extension: FullExtension | None = Field(
        None, description="The record's full_extension (presets: the straight elbow's "
        "geometry, its rank-loss condition and the minimum reached); null for other arms.")
    servo: GoldenServo | None = None
    crosscheck: GoldenCrossCheck | None = None
    closed_loop_ill_tick: int | None = Field(
        None, description="Servo runs: the first tick whose control condition number exceeds "
        "tolerance.constants.kappa_ill_conditioned (or is unbounded); closed-loop samples from "
        "it on, and closed-loop whole-run statistics, are not compared (the outcome is). Null: "
        "well conditioned throughout, or not a closed loop.")
    n_ticks: int = Field(ge=1, description="Ticks in the whole run.")
    tick_rule: str = Field(description="How the stored ticks were chosen.")
    ticks: list[int] = Field(description="Stored ticks, increasing.")
    full_trace_sha256: str = Field(
        description="SHA-256 of the whole per-tick trace (compact JSON): shows a bit-exact "
        "rerun; informational, never decides (the tolerance does).")
    whole_run: dict[str, ColumnStats]
    samples: GoldenSamples

    @model_validator(mode="after")
    def _consistent(self) -> GoldenReference:
        problems = []
        if self.lab != self.config.name:
            problems.append(f"lab {self.lab!r} is not config.name {self.config.name!r}")
        if self.seed != self.config.seed:
            problems.append(f"seed {self.seed} is not config.seed {self.config.seed}")
        t = self.ticks
        if not t:
            problems.append("ticks is empty")
        if any(b <= a for a, b in pairwise(t)):
            problems.append("ticks are not strictly increasing")
        if t and (t[0] < 0 or t[-1] >= self.n_ticks):
            problems.append(f"ticks must lie in [0, n_ticks) = [0, {self.n_ticks})")
        for path, length in sample_lengths(self.samples).items():
            if length != len(t):
                problems.append(f"samples.{path} has {length} rows but ticks has {len(t)}")
        if problems:
            raise ValueError("; ".join(problems))
        return self


def sample_lengths(samples: GoldenSamples) -> dict[str, int]:
    """``{column: rows}`` of every sample column (``traces.kinds.full.w``, ``servo.tool_pos_m``)."""
    tr = samples.traces
    out = {"traces.t_s": len(tr.t_s), "traces.q_rad": len(tr.q_rad),
           "traces.elbow_deg": len(tr.elbow_deg)}
    for kind, k in tr.kinds.items():
        for name in ("sigma", "sigma_min", "w", "kappa", "rank", "u_min", "demand_rad_s",
                     "saturated"):
            out[f"traces.kinds.{kind}.{name}"] = len(getattr(k, name))
    if samples.servo is not None:
        for name in ServoTrace.model_fields:
            out[f"servo.{name}"] = len(getattr(samples.servo, name))
    if samples.joint_limits is not None:
        out["joint_limits.distance"] = len(samples.joint_limits.distance)
        out["joint_limits.joint"] = len(samples.joint_limits.joint)
    return out


def is_golden_reference(path: Path) -> bool:
    """True when ``path`` is a regular file whose first bytes open a golden reference."""
    try:
        if not path.is_file():
            return False
        with open(path, "rb") as fh:
            head = fh.read(SNIFF_BYTES)
    except OSError:
        return False
    return _MARKER.match(head) is not None


def load_golden(path: str | Path) -> GoldenReference:
    """Read and validate a golden reference; RecordError (exit 2) naming the file and field."""
    path = Path(path)
    try:
        size = path.stat().st_size
        if not path.is_file():
            raise RecordError(f"{path} is not a regular file, so it is not a golden reference.")
        if size > MAX_GOLDEN_BYTES:
            raise RecordError(f"{path} is {size} bytes; a golden reference is at most "
                              f"{MAX_GOLDEN_BYTES} bytes, so it is refused unread.")
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise RecordError(f"Cannot read the golden reference {path}: {exc.strerror}.") from None
    except UnicodeDecodeError as exc:
        raise RecordError(f"{path} is not UTF-8 text: {exc.reason} at byte {exc.start}.") from None
    return parse_golden(text, str(path))


def parse_golden(text: str, source: str) -> GoldenReference:
    """Validate golden-reference JSON text (strict JSON, unknown keys refused)."""
    try:
        data = load_json(text, source)
    except RecursionError:
        raise RecordError(f"{source} nests JSON too deeply to be a golden reference.") from None
    if data.get("format") != GOLDEN_FORMAT and "record_id" in data:
        raise RecordError(f"{source} is a full EvidenceRecord (the golden format before compact "
                          f"golden references), not a golden reference ('format' "
                          f"{GOLDEN_FORMAT!r}).")
    if data.get("format") != GOLDEN_FORMAT:
        raise RecordError(f"{source} is not a golden reference: its 'format' is "
                          f"{data.get('format')!r}, expected {GOLDEN_FORMAT!r}.")
    version = data.get("format_version")
    if version != GOLDEN_FORMAT_VERSION:
        raise RecordError(f"{source} is a golden reference of format_version {version!r}; this "
                          f"jacolab reads format_version {GOLDEN_FORMAT_VERSION} (tolerance "
                          f"classes). Rewrite it with `jacolab golden --update`.")
    try:
        return GoldenReference.model_validate(data)
    except ValidationError as exc:
        parts = []
        for item in exc.errors()[:8]:
            loc = ".".join(str(x) for x in item["loc"]) or "(top level)"
            parts.append(f"field {loc!r}: {item['msg']}")
        more = len(exc.errors()) - 8
        raise RecordError(f"{source} is not a valid GoldenReference: " + "; ".join(parts)
                          + (f"; and {more} more" if more > 0 else "") + ".") from None
