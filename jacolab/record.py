"""EvidenceRecord: the saved, validated account of one run, and its atomic save and load.

A record is strict JSON (no NaN or Infinity: an unbounded value is ``null`` and the metric
definitions say why), round-trips ``load -> validate -> equal``, and is written to
``<out>/<lab>/<record_id>/record.json`` with its plots beside it. The whole folder is assembled in
a hidden staging folder and renamed into place in one step, so an interrupted run leaves nothing
half-written and an existing record is never overwritten.
"""

from __future__ import annotations

import contextlib
import json
import os
import secrets
import shutil
from collections.abc import Callable, Iterator
from datetime import UTC, datetime
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from jacolab.crosscheck_models import CrossCheckSection
from jacolab.errors import OutputError, RecordError
from jacolab.servo_record import ServoSection
from jacolab.spec import LabSpec

SCHEMA_VERSION = 1
RECORD_FILE = "record.json"

FailureCategory = Literal["perception", "state", "planning", "control", "evaluation"]
Kind = Literal["full", "position"]
Finite = Annotated[float, Field(allow_inf_nan=False)]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=False)


class FailureLabel(_Model):
    """A structured failure case raised by a measurement, never by construction."""

    category: FailureCategory
    code: str = Field(description="Stable machine-readable code, e.g. joint_speed_over_limit.")
    message: str = Field(description="One sentence with the measured figures.")
    tick: int | None = Field(None, description="First tick where it was measured, if any.")
    kind: Kind | None = Field(None, description="Jacobian kind it concerns, if any.")


class Provenance(_Model):
    """Where and with what the record was produced."""

    jacolab: str
    python: str
    numpy: str
    pybullet: str
    pydantic: str
    platform: str
    git_commit: str | None = Field(None, description="HEAD of the checkout jacolab ran from.")
    git_dirty: bool | None = Field(None, description="Uncommitted changes in that checkout.")
    command: str = Field(description="The command line, or the Python call, that made the run.")


class RobotInfo(_Model):
    """The arm as loaded from its URDF; joint arrays follow ``joint_names``."""

    name: str
    urdf_source: str = Field(description="URDF source string as given in the spec.")
    urdf_sha256: str
    tool_link: str
    elbow_joint: str
    joint_names: list[str]
    lower_rad: list[Finite]
    upper_rad: list[Finite]
    velocity_limit_rad_s: list[Finite | None] = Field(
        description="URDF velocity limits; null where the URDF states none (never exceeded).")
    effort_limit_nm: list[Finite]


class MetricDefinition(_Model):
    name: str
    unit: str
    definition: str


class MetricsInfo(_Model):
    """What every number in the traces means: frame, point, row and column order, tolerances."""

    point: str
    frame: str
    row_order: dict[Kind, list[str]]
    column_order: list[str]
    rank_rtol: Finite
    rank_rule: str
    units_note: str
    definitions: list[MetricDefinition]


class Latency(_Model):
    """Wall-clock cost of the per-tick diagnostic, measured with ``time.perf_counter_ns``."""

    measured: str = Field(description="What one sample times.")
    budget_s: Finite
    n_samples: int
    p50_s: Finite
    p95_s: Finite
    max_s: Finite
    mean_s: Finite
    over_budget: int = Field(description="Number of ticks whose diagnostic exceeded the budget.")


class KindTrace(_Model):
    """Per-tick columns for one Jacobian kind; row ``k`` of each is tick ``k``."""

    rows: int = Field(description="Task rows m: 6 (full) or 3 (position).")
    sigma: list[list[Finite]] = Field(description="All singular values, descending, per tick.")
    sigma_min: list[Finite]
    w: list[Finite]
    kappa: list[Finite | None]
    rank: list[int]
    u_min: list[list[Finite]]
    demand_rad_s: list[Finite | None]
    saturated: list[bool]


class Traces(_Model):
    """Per-tick columns shared by all kinds, then one :class:`KindTrace` per monitored kind."""

    t_s: list[Finite]
    q_rad: list[list[Finite]] = Field(description="Arm joint positions per tick (joint_names).")
    elbow_deg: list[Finite]
    kinds: dict[Kind, KindTrace]


class CrossingEvent(_Model):
    """sigma_min of one kind crossing one threshold between tick-1 and tick (values at tick)."""

    kind: Kind
    threshold: Finite
    direction: Literal["down", "up"]
    tick: int
    t_s: Finite
    elbow_deg: Finite
    sigma_min: Finite
    w: Finite
    kappa: Finite | None
    demand_rad_s: Finite | None
    saturated: bool
    joint_speed_rad_s: list[Finite] | None = Field(
        description="Minimum-norm joint speeds for task_speed along u_min, joint_names order."
    )
    u_min: list[Finite]
    v_min: list[Finite] = Field(description="Joint-space direction that produces u_min.")
    singularity_kind: str | None = Field(
        None, description="Which singularity the closed form names here, where one exists."
    )


class ThresholdOutcome(_Model):
    """What happened to one (kind, threshold) pair over the whole sweep."""

    kind: Kind
    threshold: Finite
    outcome: Literal["crossed", "never_crossed", "below_from_start"]
    downward: int
    upward: int
    first_down_elbow_deg: Finite | None = Field(
        description="Elbow angle where a DLS fallback on this threshold would first engage."
    )
    first_down_tick: int | None


class KindSummary(_Model):
    """Extremes of one kind over the sweep, with the tick where each occurred."""

    kind: Kind
    min_sigma_min: Finite
    min_sigma_min_tick: int
    min_w: Finite
    min_w_tick: int
    max_kappa: Finite | None = Field(description="null when the rank dropped (kappa unbounded).")
    max_kappa_tick: int
    min_rank: int
    min_rank_tick: int
    max_demand_rad_s: Finite | None
    first_saturated_tick: int | None


class VelocityEllipse(_Model):
    """The linear velocity ellipsoid {J_v q_dot : |q_dot| <= 1} at one tick."""

    label: str
    tick: int
    elbow_deg: Finite
    semi_axes_mps: list[Finite] = Field(description="Singular values of the 3xN linear block.")
    directions: list[list[Finite]] = Field(description="Matching unit axes (world), as rows.")


class Artifact(_Model):
    name: str
    path: str = Field(description="Relative to the record's folder.")
    sha256: str
    description: str


class EvidenceRecord(_Model):
    """One run of a lab, with everything needed to read, trust and rerun it."""

    schema_version: int = Field(SCHEMA_VERSION)
    record_id: str
    lab: str
    created_at: datetime = Field(description="UTC time the run started.")
    seed: int
    provenance: Provenance
    robot: RobotInfo
    config: LabSpec = Field(description="The fully resolved lab spec; rerunning it reproduces.")
    metrics: MetricsInfo
    latency: Latency
    traces: Traces
    summary: list[KindSummary]
    outcomes: list[ThresholdOutcome]
    events: list[CrossingEvent]
    ellipses: list[VelocityEllipse]
    failures: list[FailureLabel]
    failures_note: str = Field(description="Says explicitly when the run is clean.")
    artifacts: list[Artifact] = Field(default_factory=list)
    servo: ServoSection | None = Field(
        None, description="Closed-loop trace, events and outcome (servo labs only)."
    )
    crosscheck: CrossCheckSection | None = Field(
        None, description="Independent Jacobians (PyBullet, finite differences, Pinocchio, "
        "closed form) compared on a panel of postures, with tolerances and a verdict."
    )


def new_record_id(now: datetime | None = None) -> str:
    """A unique, sortable id: UTC time to the second plus 6 random hex digits."""
    stamp = (now or datetime.now(UTC)).strftime("%Y%m%dT%H%M%SZ")
    return f"{stamp}-{secrets.token_hex(3)}"


def record_dir(out: Path, record: EvidenceRecord) -> Path:
    """``<out>/<lab>/<record_id>``: where :func:`save_record` puts a record."""
    return Path(out) / record.lab / record.record_id


def to_json(record: EvidenceRecord) -> str:
    """Strict, compact JSON of ``record`` (floats in shortest round-trip form)."""
    return record.model_dump_json()


ArtifactWriter = Callable[[EvidenceRecord, Path], list[Artifact]]


def save_record(
    record: EvidenceRecord, out: Path, write_artifacts: ArtifactWriter | None = None
) -> Path:
    """Write ``record`` (and its artifacts) under ``out`` atomically; return the record.json path.

    The folder is built as ``<out>/<lab>/.<record_id>.partial`` and renamed into place only when
    complete; on any error or interrupt the staging folder is removed. An existing record folder
    is never replaced.
    """
    final = record_dir(out, record)
    staging = final.with_name(f".{record.record_id}.partial")
    try:
        final.parent.mkdir(parents=True, exist_ok=True)
        staging.mkdir()
    except OSError as exc:
        raise OutputError(
            f"Cannot write records under {Path(out)}: {exc.strerror} ({exc.filename}). "
            "Choose a writable folder with --out."
        ) from None
    try:
        if write_artifacts is not None:
            record.artifacts = write_artifacts(record, staging)
        target = staging / RECORD_FILE
        with open(target, "w", encoding="utf-8") as fh:
            fh.write(to_json(record))
            fh.flush()
            os.fsync(fh.fileno())
        if final.exists():
            raise OutputError(f"A record already exists at {final}; records are never replaced.")
        os.rename(staging, final)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    return final / RECORD_FILE


def _migrate(data: dict[str, Any], source: str) -> dict[str, Any]:
    """Upgrade an older record's JSON to :data:`SCHEMA_VERSION`, or fail naming both versions.

    The steps live in :mod:`jacolab.migrations` (a registry of one-version migrations).
    """
    from jacolab.migrations import migrate

    return migrate(data, source, SCHEMA_VERSION)[0]


def describe_validation_error(error: ValidationError, source: str) -> str:
    """One paragraph naming the file and each bad field."""
    parts = []
    for item in error.errors()[:8]:
        loc = ".".join(str(x) for x in item["loc"]) or "(top level)"
        parts.append(f"field {loc!r}: {item['msg']}")
    more = len(error.errors()) - 8
    tail = f"; and {more} more" if more > 0 else ""
    return f"{source} is not a valid EvidenceRecord: " + "; ".join(parts) + tail + "."


def parse_record(text: str, source: str = "record") -> EvidenceRecord:
    """Validate JSON text into an :class:`EvidenceRecord` (migrating older schema versions)."""
    try:
        data = json.loads(text, parse_constant=_reject_constant)
    except (json.JSONDecodeError, ValueError) as exc:
        raise RecordError(f"{source} is not valid strict JSON: {exc}.") from None
    if not isinstance(data, dict):
        raise RecordError(f"{source} does not hold a JSON object.")
    data = _migrate(data, source)
    try:
        return EvidenceRecord.model_validate(data)
    except ValidationError as exc:
        raise RecordError(describe_validation_error(exc, source)) from None


def _reject_constant(name: str) -> Any:
    raise ValueError(f"non-standard JSON constant {name}")


def read_record_text(path: str | Path) -> tuple[Path, str]:
    """Return ``(file, text)`` of a record file, or of ``record.json`` in a record folder."""
    path = Path(path)
    if path.is_dir():
        path = path / RECORD_FILE
    try:
        return path, path.read_text(encoding="utf-8")
    except OSError as exc:
        raise RecordError(f"Cannot read the record {path}: {exc.strerror}.") from None
    except UnicodeDecodeError as exc:
        raise RecordError(f"{path} is not UTF-8 text: {exc.reason} at byte {exc.start}.") from None


def load_record(path: str | Path) -> EvidenceRecord:
    """Load and validate a record file (or a record folder holding ``record.json``)."""
    path, text = read_record_text(path)
    return parse_record(text, str(path))


@contextlib.contextmanager
def atomic_write(path: Path) -> Iterator[Path]:
    """Yield a temporary sibling of ``path``; on success it is renamed onto ``path``."""
    tmp = path.with_name(f".{path.name}.{secrets.token_hex(4)}.tmp")
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
