"""EvidenceRecord: the saved, validated account of one run (pydantic models only).

A record is strict JSON (no NaN or Infinity: an unbounded value is ``null`` and the metric
definitions say why) and round-trips ``load -> validate -> equal``; writing and reading it is
:mod:`jacolab.record.io`.
"""

from __future__ import annotations

import math
import secrets
from collections.abc import Iterator
from datetime import UTC, datetime
from typing import TYPE_CHECKING, Annotated, Any, Literal, Union

from pydantic import ConfigDict, Field, field_validator

from jacolab.base import StrictModel
from jacolab.files import SAFE_NAME_RULE, unsafe_name_reason
from jacolab.record.crosscheck import CrossCheckSection
from jacolab.record.servo import ServoSection
from jacolab.spec.lab import ResolvedSpec

if TYPE_CHECKING:
    import pandas as pd

SCHEMA_VERSION = 5
RECORD_FILE = "record.json"

FailureCategory = Literal["perception", "state", "planning", "control", "evaluation"]
Kind = Literal["full", "position"]
Finite = Annotated[float, Field(allow_inf_nan=False)]
MotionFormat = Literal["csv", "npz", "npy", "rosbag2-sqlite3", "rosbag2-mcap"]


def finite_or_none(x: float | None) -> float | None:
    """``float(x)`` when finite, else None: a label's ``value`` stays strict JSON."""
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


class FailureLabel(StrictModel):
    """A structured failure case raised by a measurement, never by construction."""

    category: FailureCategory
    code: str = Field(description="Stable machine-readable code, e.g. joint_speed_over_limit.")
    message: str = Field(description="One sentence with the measured figures.")
    tick: int | None = Field(None, description="First tick where it was measured, if any.")
    kind: Kind | None = Field(None, description="Jacobian kind it concerns, if any.")
    value: Finite | None = Field(
        None, description="The measured figure the label is about, the number its message "
        "prints (in the unit of `quantity`); compare checks it by that quantity's tolerance, "
        "never the message text. Null when the figure is not finite (an unbounded demand) or "
        "in records migrated from schema v2.")
    quantity: str | None = Field(
        None, description="What `value` is: a metric name of metrics.definitions where one "
        "exists (sigma_min, demand_rad_s, latency_s, joint_speed_ratio, ...), with its unit "
        "there; null when the label states no figure, or in records migrated from schema v2.")


class Provenance(StrictModel):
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
    pinocchio: str | None = Field(
        None, description="Version of Pinocchio (the `pin` distribution) beside PyBullet's; "
        "null in records migrated from schema v2.")
    cpu_model: str | None = Field(
        None, description="The CPU the run was computed on: /proc/cpuinfo 'model name' "
        "(platform.processor() where there is none); null when unknown or migrated.")
    cpu_features: list[str] | None = Field(
        None, description="The CPU's vector extensions as numpy detected them at load time "
        "(the true entries of numpy's __cpu_features__, e.g. SSE42, AVX2, AVX512F; what "
        "numpy.show_runtime() lists); null when unknown or migrated.")
    blas: str | None = Field(
        None, description="The BLAS/LAPACK library numpy calls (threadpoolctl's internal_api, "
        "e.g. openblas, or numpy's build config); null when unknown or migrated.")
    blas_version: str | None = Field(
        None, description="That library's version, e.g. 0.3.31.188.0; null when unknown.")
    blas_kernel: str | None = Field(
        None, description="The kernel OpenBLAS selected for this CPU when numpy loaded "
        "(threadpoolctl's architecture, e.g. Haswell, SkylakeX; OPENBLAS_CORETYPE forces one): "
        "SVDs differ in their last bits between kernels. Null for other libraries or unknown.")


class RobotInfo(StrictModel):
    """The arm as loaded from its URDF; joint arrays follow ``joint_names``."""

    name: str
    urdf_source: str = Field(description="URDF source string as given in the spec.")
    urdf_sha256: str
    urdf_file: str | None = Field(
        None, description="Custom URDF files: the file's name (the source path may not exist on "
        "another machine).")
    urdf_copy: str | None = Field(
        None, description="Custom URDF files under 1 MB: a gzip copy, relative to the record's "
        "folder (written when the record is saved), which reproduce uses when the source path is "
        "missing; null for presets, package sources and larger files.")
    geometry_note: str | None = Field(
        None, description="Set when the URDF's mesh files were not found and it was loaded "
        "without its visual and collision geometry (kinematics and Jacobians unchanged).")
    tool_link: str
    elbow_joint: str
    joint_names: list[str]
    lower_rad: list[Finite]
    upper_rad: list[Finite]
    velocity_limit_rad_s: list[Finite | None] = Field(
        description="Joint velocity limits the run used (rad/s): the URDF's, or the lab's "
        "velocity_limits_deg_s (see velocity_limit_source); null where neither states one "
        "(never exceeded).")
    velocity_limit_source: Literal["urdf", "lab"] = Field(
        "urdf", description="urdf: the <limit velocity> of the URDF file; lab: the lab's "
        "velocity_limits_deg_s, with its citation in velocity_limit_note.")
    velocity_limit_note: str | None = Field(
        None, description="Where the limits come from: the URDF file (and what is known of its "
        "values, e.g. a placeholder), or the lab's citation.")
    effort_limit_nm: list[Finite]


class MetricDefinition(StrictModel):
    name: str
    unit: str
    definition: str


class MetricsInfo(StrictModel):
    """What every number in the traces means: frame, point, row and column order, tolerances."""

    point: str
    frame: str
    row_order: dict[Kind, list[str]]
    column_order: list[str]
    rank_rtol: Finite
    rank_rule: str
    units_note: str
    definitions: list[MetricDefinition]


class Latency(StrictModel):
    """Wall-clock cost of the per-tick diagnostic, measured with ``time.perf_counter_ns``."""

    measured: str = Field(description="What one sample times.")
    budget_s: Finite
    n_samples: int
    p50_s: Finite
    p95_s: Finite
    max_s: Finite
    mean_s: Finite
    over_budget: int = Field(description="Number of ticks whose diagnostic exceeded the budget.")
    p99_s: Finite | None = Field(default=None, description="p99 of the samples (s); set by "
                                 "`jacolab node`, None in other records.")
    cpu_p50_s: Finite | None = Field(
        default=None, description="`jacolab node`: p50 of the tick's own CPU time "
        "(`time.thread_time_ns`, s), which preemption on a loaded machine does not inflate.")
    cpu_p99_s: Finite | None = Field(default=None, description="`jacolab node`: p99 of the "
                                     "tick's CPU time (s).")
    late_ticks: int | None = Field(
        default=None, description="`jacolab node`: control periods whose work (tick, plant "
        "step, publishing, bag) ended after the period's deadline.")


class KindTrace(StrictModel):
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


class Traces(StrictModel):
    """Per-tick columns shared by all kinds, then one :class:`KindTrace` per monitored kind."""

    t_s: list[Finite]
    q_rad: list[list[Finite]] = Field(description="Arm joint positions per tick (joint_names).")
    elbow_deg: list[Finite]
    kinds: dict[Kind, KindTrace]


class LimitApproach(StrictModel):
    """The tick where the arm came closest to a joint position limit."""

    distance: Finite = Field(description="rad (m for a prismatic joint); negative outside.")
    joint: str
    side: Literal["lower", "upper"]
    tick: int
    t_s: Finite


class JointLimitDistance(StrictModel):
    """Distance to the joint position limits per tick (row ``k`` is tick ``k`` of ``traces``)."""

    distance: list[Finite] = Field(
        description="Smallest distance to a joint position limit per tick (rad; m for a "
        "prismatic joint): min over limited joints of min(q - lower, upper - q); negative "
        "outside the limits.")
    joint: list[int] = Field(description="Index (joint_names) of the joint it belongs to.")
    closest: LimitApproach


class CrossingEvent(StrictModel):
    """sigma_min of one kind crossing one threshold between tick-1 and tick (values at tick)."""

    kind: Kind
    threshold: Finite
    direction: Literal["down", "up"]
    tick: int
    t_s: Finite = Field(description="Time of the tick (the first tick on the new side).")
    elbow_deg: Finite = Field(description="Elbow angle at the tick (tick-quantised).")
    t_s_interpolated: Finite | None = Field(
        None, description="Time where sigma_min, linear between tick-1 and tick, equals the "
        "threshold (metrics.definitions: crossing, interpolated); null in older records.")
    elbow_deg_interpolated: Finite | None = Field(
        None, description="Elbow angle at that sub-tick point (same interpolation fraction).")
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


class ThresholdOutcome(StrictModel):
    """What happened to one (kind, threshold) pair over the whole sweep."""

    kind: Kind
    threshold: Finite
    outcome: Literal["crossed", "never_crossed", "below_from_start", "zero_rows"] = Field(
        description="zero_rows: the kind holds a Jacobian row that is zero at every tick (see "
        "the zero_task_rows label), so sigma_min is 0 throughout and says nothing.")
    downward: int
    upward: int
    first_down_elbow_deg: Finite | None = Field(
        description="Elbow angle at the first tick below the threshold (tick-quantised): where a "
        "DLS fallback on this threshold would first engage."
    )
    first_down_tick: int | None
    first_down_elbow_deg_interpolated: Finite | None = Field(
        None, description="Elbow angle of that first downward crossing, interpolated between "
        "its two ticks (the event's elbow_deg_interpolated).")


class RefinedMinimum(StrictModel):
    """sigma_min minimised on the arm model between the ticks around the sampled minimum.

    A golden-section search along ``q(s)``, the path from ``q[from_tick]`` through the sampled
    minimum's tick to ``q[to_tick]`` (metrics.definitions: refined minimum).
    """

    sigma_min: Finite = Field(description="Smallest sigma_min found (task unit/s per rad/s).")
    rank: int = Field(description="Numerical rank there (metrics.rank_rule).")
    elbow_deg: Finite = Field(description="Elbow angle where it occurs (deg).")
    t_s: Finite = Field(description="Time interpolated with the same path parameter (s).")
    q_rad: list[Finite] = Field(description="Joint positions where it occurs (joint_names).")
    s: Finite = Field(description="Path parameter: 0 the sampled tick, -1 from_tick, +1 to_tick.")
    from_tick: int
    to_tick: int
    bracket_elbow_deg: list[Finite] = Field(
        description="Elbow angles at the ends of the search's final bracket, ascending: the "
        "minimiser of a unimodal sigma_min(s) lies between them.")
    evaluations: int = Field(description="Model evaluations (Jacobian + SVD) the search made.")
    model: str = Field(description="The model the search evaluated.")
    tick: int | None = Field(
        None, description="The sampled tick the search started from (s = 0); null in older "
        "records (then summary.min_sigma_min_tick).")
    sampled_sigma_min: Finite | None = Field(None, description="sigma_min sampled at tick.")
    sampled_rank: int | None = Field(None, description="The rank sampled at tick.")


class KindSummary(StrictModel):
    """Extremes of one kind over the sweep, with the tick where each occurred.

    ``min_sigma_min`` and ``min_rank`` are sampled (the ticks only); ``refined`` is the search
    between the ticks around the sampled minimum, ``minima`` the same search at every dip.
    """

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
    refined: RefinedMinimum | None = Field(
        None, description="The refined minimum of sigma_min between ticks; null in older records "
        "and for kinds whose rows are zero at every tick.")
    minima: list[RefinedMinimum] = Field(
        default_factory=list, description="Every distinct dip of the sampled sigma_min below a "
        "threshold or towards a rank loss, refined the same way, in tick order; kept when the "
        "refined value is below the largest threshold or loses rank (metrics.definitions: "
        "minima, refined). Empty in older records.")


class VelocityEllipse(StrictModel):
    """The linear velocity ellipsoid {J_v q_dot : |q_dot| <= 1} at one tick."""

    label: str
    tick: int
    elbow_deg: Finite
    semi_axes_mps: list[Finite] = Field(description="Singular values of the 3xN linear block.")
    directions: list[list[Finite]] = Field(description="Matching unit axes (world), as rows.")


class Artifact(StrictModel):
    name: str
    path: str = Field(description="Relative to the record's folder.")
    sha256: str
    description: str


class MotionSource(StrictModel):
    """Where a monitored joint trajectory came from (``jacolab monitor``), to rerun and trust it."""

    format: MotionFormat
    path: str = Field(description="The motion file (or bag folder) relative to the folder the "
                      "command ran in, POSIX separators; absolute when outside it.")
    sha256: str = Field(description="SHA-256 of the file's bytes; of a bag, of its storage files "
                        "(.db3 / .mcap) in name order. reproduce refuses a file that differs.")
    topic: str | None = Field(None, description="Bag topic the JointState messages came from.")
    time_source: str = Field(description="Where t_s came from: a t column, header.stamp, --rate.")
    rate_hz_given: Finite | None = Field(None, description="--rate, when it set the times.")
    joint_names: list[str] = Field(description="Arm joints taken from the file, by name.")
    ignored_joints: list[str] = Field(description="Names in the file that are not arm joints.")
    n_ticks: int
    duration_s: Finite
    median_step_s: Finite
    min_step_s: Finite
    max_step_s: Finite
    rate_hz: Finite = Field(description="1 / median_step_s.")
    max_gap_factor: Finite | None = Field(
        None, description="A step longer than this x median_step_s is a sample_gap label.")
    angle_unit: Literal["rad", "deg"] = Field(
        "rad", description="Unit of the file's revolute joint positions: rad, or deg "
        "(--degrees: converted to rad on reading; the traces are rad either way).")


class StraightElbowInfo(StrictModel):
    """A custom arm's straight-elbow angle: the value used, and how it was found or given."""

    angle_deg: Finite = Field(description="Elbow angle of full extension used by the run (deg).")
    source: Literal["found", "given"] = Field(
        description="found: computed on the model (--straight-elbow auto); given: "
        "--straight-elbow DEG / straight_elbow_deg.")
    method: str = Field(description="How it was found, or that it was given.")
    shoulder_frame: str | None = Field(None, description="Joint whose frame is the shoulder.")
    wrist_frame: str | None = Field(None, description="Joint whose frame is the wrist.")
    distance_m: Finite | None = Field(None, description="Shoulder-to-wrist distance there (m).")
    margin_deg: Finite = Field(
        description="A crossing within this of angle_deg is named an elbow singularity; "
        "farther, 'unclassified' (no closed form for a custom arm says more).")
    model_angle_deg: Finite | None = Field(
        None, description="source given: the full extension the model's geometry gives (deg), "
        "to compare with the given angle_deg; null when found (then it is angle_deg).")


class FullExtension(StrictModel):
    """A preset arm's straight elbow (full extension), where it comes from, and, when it is an
    exact rank loss only in some postures (the Panda: panda_joint5 = 0), that condition and the
    minimum this run actually reached."""

    angle_deg: Finite = Field(description="The preset's straight elbow (deg), from its "
                              "geometry; config.straight_elbow_deg is the angle the run used "
                              "(the same unless given).")
    preset: str = Field(description="The preset whose model this is (config.robot, or the "
                        "preset whose URDF file and elbow joint a custom run uses).")
    note: str = Field(description="How the preset's angle follows from its geometry.")
    condition: str | None = Field(
        None, description="The joint value without which full extension is not an exact rank "
        "loss of the full Jacobian, and why; null when it is one in every posture.")
    condition_joint: str | None = None
    condition_rad: Finite | None = Field(None, description="The value condition_joint needs.")
    run_rad: Finite | None = Field(
        None, description="condition_joint's value in this run at the full Jacobian's refined "
        "minimum (summary[full].refined.q_rad).")
    condition_met: bool | None = Field(
        None, description="|run_rad - condition_rad| <= 1e-9 rad; null without a condition or "
        "without the full kind.")
    reached_sigma_min: Finite | None = Field(
        None, description="The smallest full-Jacobian sigma_min this run reached: "
        "summary[full].refined.sigma_min (restated; compared there).")
    reached_rank: int | None = None
    reached_elbow_deg: Finite | None = None
    reached_t_s: Finite | None = None
    statement: str | None = Field(
        None, description="What the run summary prints of the condition and the minimum "
        "reached; null without a condition.")


class EvidenceRecord(StrictModel):
    """One run of a lab, with everything needed to read, trust and rerun it.

    The fields every kind of run has; each kind is a subclass that fixes ``kind`` and the
    sections it adds (:class:`SweepRecord`, :class:`MotionRecord`, :class:`ServoRecord`, and any
    registered with :func:`register_record_kind`): the loader picks the model by ``kind``
    (:func:`record_model`), a discriminated union. A record is frozen once built: assigning a
    field raises; derive a changed record with ``model_copy(update=...)``.
    """

    model_config = ConfigDict(frozen=True)

    schema_version: int = Field(SCHEMA_VERSION)
    kind: str = Field(description="What kind of run made the record: 'sweep' (a scripted "
                      "elbow sweep), 'motion' (a recorded trajectory, jacolab monitor), 'servo' "
                      "(a closed loop in physics), or a registered lab mode's kind. It decides "
                      "which sections the record has.")
    record_id: str = Field(description=f"Folder name of the record: {SAFE_NAME_RULE}.")
    lab: str = Field(description=f"Lab name, the record's parent folder: {SAFE_NAME_RULE}.")
    created_at: datetime = Field(description="UTC time the run started.")
    seed: int
    provenance: Provenance
    robot: RobotInfo
    config: ResolvedSpec = Field(
        description="The fully resolved lab spec; rerunning it reproduces."
    )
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
    joint_limits: JointLimitDistance | None = Field(
        None, description="Distance to the joint position limits per tick and the closest "
        "approach; written for every run of an arm with position limits (presets, custom "
        "arms, monitored motions, servo labs); null only when no arm joint has position limits "
        "(continuous joints)."
    )
    straight_elbow: StraightElbowInfo | None = Field(
        None, description="Custom arms: the straight-elbow angle and how it was found; null "
        "for presets, whose config.straight_elbow_deg is stated by the preset (full_extension "
        "says how)."
    )
    full_extension: FullExtension | None = Field(
        None, description="Preset arms (and custom runs of a preset's URDF and elbow): how the "
        "straight elbow follows from the geometry and, where full extension is an exact rank "
        "loss only in some postures (the Panda: panda_joint5 = 0), that condition and the "
        "minimum the run reached; null for other custom arms and older records."
    )
    motion: MotionSource | None = Field(
        None, description="The recorded trajectory monitored (jacolab monitor); null for a "
        "scripted sweep or a servo lab."
    )
    crosscheck: CrossCheckSection | None = Field(
        None, description="Independent Jacobians (PyBullet, finite differences, Pinocchio, "
        "closed form) compared on a panel of postures, with tolerances and a verdict."
    )

    @field_validator("record_id", "lab")
    @classmethod
    def _safe_folder_name(cls, value: str) -> str:
        """``lab`` and ``record_id`` become folder names: no path may escape ``--out``."""
        reason = unsafe_name_reason(value)
        if reason is not None:
            raise ValueError(f"{value[:120]!r} is not a safe folder name ({reason}); "
                             f"allowed: {SAFE_NAME_RULE}")
        return value

    def to_dataframe(self, kind: str | None = None) -> pd.DataFrame:
        """One row per tick for Jacobian ``kind``: :func:`jacolab.record.frames.to_dataframe`."""
        from jacolab.record.frames import to_dataframe

        return to_dataframe(self, kind)

    def __repr_args__(self) -> Iterator[tuple[str | None, Any]]:
        """A short repr (lab, id, robot, ticks, kinds, min sigma_min): not every tick."""
        from jacolab.record.display import repr_args

        yield from repr_args(self)

    def _repr_html_(self) -> str:
        """A small HTML summary table for notebooks (:func:`jacolab.record.display.repr_html`)."""
        from jacolab.record.display import repr_html

        return repr_html(self)


def new_record_id(now: datetime | None = None) -> str:
    """A unique, sortable id: UTC time to the second plus 6 random hex digits."""
    stamp = (now or datetime.now(UTC)).strftime("%Y%m%dT%H%M%SZ")
    return f"{stamp}-{secrets.token_hex(3)}"



class SweepRecord(EvidenceRecord):
    """A scripted sweep (``jacolab run`` of a sweep lab): no closed loop, no recorded motion."""

    kind: Literal["sweep"] = "sweep"
    servo: None = None
    motion: None = None


class MotionRecord(EvidenceRecord):
    """A recorded joint trajectory monitored on an arm (``jacolab monitor``)."""

    kind: Literal["motion"] = "motion"
    motion: MotionSource = Field(description="The recorded trajectory monitored.")
    servo: None = None


class ServoRecord(EvidenceRecord):
    """A closed loop in physics (``jacolab run`` of a servo lab)."""

    kind: Literal["servo"] = "servo"
    servo: ServoSection = Field(
        description="Closed-loop trace, events and outcome.")
    motion: None = None


RECORD_KINDS: dict[str, type[EvidenceRecord]] = {
    "sweep": SweepRecord, "motion": MotionRecord, "servo": ServoRecord}
"""The record model of each kind: the discriminated union the loader resolves ``kind`` by."""

def record_union() -> Any:
    """Every registered kind (:data:`RECORD_KINDS`, as registered when called) as one pydantic
    discriminated union on ``kind``: the JSON schema's ``oneOf``."""
    return Annotated[Union[tuple(RECORD_KINDS.values())], Field(discriminator="kind")]  # noqa: UP007


def register_record_kind(model: type[EvidenceRecord]) -> type[EvidenceRecord]:
    """Register the record model of a new lab mode (its ``kind`` field's one literal value);
    usable as a class decorator. Registering a kind twice is a ValueError."""
    default = model.model_fields["kind"].default
    if not isinstance(default, str) or not default:
        raise ValueError(f"{model.__name__}.kind needs a default: the kind's name")
    if default in RECORD_KINDS and RECORD_KINDS[default] is not model:
        raise ValueError(f"record kind {default!r} is registered already "
                         f"({RECORD_KINDS[default].__name__})")
    RECORD_KINDS[default] = model
    return model


def record_model(kind: object) -> type[EvidenceRecord]:
    """The model of record kind ``kind``; ValueError naming the known kinds otherwise."""
    model = RECORD_KINDS.get(kind) if isinstance(kind, str) else None
    if model is None:
        raise ValueError(f"unknown record kind {kind!r}; known kinds: "
                         f"{', '.join(sorted(RECORD_KINDS))}")
    return model
