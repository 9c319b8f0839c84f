"""LabSpec: a lab's TOML file, validated, merged with command-line overrides, then resolved.

Two types: :class:`LabSpec` is a spec as written (TOML, flags, Python; optional fields allowed)
and :class:`ResolvedSpec` has every value known (what a record's ``config`` holds). The flags of
``jacolab run`` are declared once, in :data:`OVERRIDES`. Limits on numbers (angles, rate, task
speed, length scale, tick count) are stated as constants below with their reasons.

A spec names its robot either by preset (``robot = "ur5"``) or explicitly (``urdf``, ``tool_link``,
``elbow_joint``, ``posture_rad``). :func:`resolve_spec` fills every default from the loaded arm,
so the record's ``config`` is complete: rerunning it reproduces the run without the TOML file.
Angles people type are in degrees (``elbow_*_deg``); postures are in radians (``posture_rad``).
"""

from __future__ import annotations

import math
import re
import tomllib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Annotated, Any, Self

from pydantic import Field, PrivateAttr, ValidationError, field_validator, model_validator

from jacolab.base import FrozenModel, item_words
from jacolab.errors import SpecError, UnknownNameError
from jacolab.files import SAFE_NAME_RULE, unsafe_name_reason
from jacolab.robot.sources import PRESETS, get_preset, is_file_source
from jacolab.spec.catalog import find_lab
from jacolab.spec.choices import (
    BYTES_PER_TICK,
    DEFAULT_MAX_TICKS,
    LENGTH_SCALE_RANGE_M,
    MAX_ABS_ANGLE_DEG,
    MAX_ABS_ANGLE_RAD,
    MAX_RATE_HZ,
    MAX_TASK_SPEED_MPS,
    ROW_KEYS,
    EngineName,
    JacobianKind,
    LimitName,
    Mode,
    Profile,
    RowName,
)
from jacolab.spec.flags import FLAG_NAMES, OVERRIDES, Override, parse_elbow_to, parse_posture
from jacolab.spec.servo import ServoSpec

__all__ = [
    "DEFAULT_MAX_TICKS", "DEFAULT_THRESHOLDS", "FLAG_NAMES", "OVERRIDES", "JacobianKind",
    "LabSpec", "LimitName", "Override", "Profile", "ResolvedSpec", "SpecBase", "build_spec",
    "custom_spec", "load_lab", "load_lab_file", "parse_elbow_to", "parse_posture",
    "resolve_spec", "robot_source",
]

DEFAULT_THRESHOLDS: tuple[float, ...] = (0.05, 0.02, 0.01)

PositiveFinite = Annotated[float, Field(gt=0, allow_inf_nan=False)]


class SpecCheckError(ValueError):
    """A check that involves several fields: ``keys`` names them, so a message can say where each
    value came from (a flag, the lab file, or the default)."""

    def __init__(self, message: str, keys: Sequence[str]) -> None:
        super().__init__(message)
        self.keys = tuple(keys)


class SpecBase(FrozenModel):
    """The fields every spec has, in record order, with the checks that hold for both forms.

    :class:`LabSpec` is a spec as written (robot parts may be left to the preset, the elbow end
    may be a limit name); :class:`ResolvedSpec` is the same fields with every value known.
    """

    name: str = Field(description="Lab name, e.g. lab-ur5; records go to records/<name>/.")
    description: str = Field("", description="One line shown by `jacolab labs`.")
    robot: str | None = Field(None, description="Robot preset (ur5, kuka, panda), or None.")
    urdf: str | None = Field(
        None, description="URDF source; see jacolab.robot.sources.resolve_urdf."
    )
    tool_link: str | None = Field(None, description="Link whose frame origin the Jacobian is at.")
    elbow_joint: str | None = Field(None, description="Joint the sweep drives.")
    posture_rad: dict[str, float] | list[float] | None = Field(
        None, description="Value (rad) of every other arm joint, held during the sweep: a table "
        "by joint name, or a list with one value per arm joint in chain order (the elbow's entry "
        f"is replaced by the sweep). |value| <= {MAX_ABS_ANGLE_RAD:g} rad."
    )
    straight_elbow_deg: float = Field(0.0, description="Elbow angle of full extension (deg).")
    elbow_from_deg: float = Field(90.0, description="Elbow angle at t = 0 (deg).")
    elbow_to_deg: float | LimitName = Field(
        0.0, description="Elbow angle at t = duration (deg), or the joint's upper/lower limit."
    )
    profile: Profile = Field(
        "cosine",
        description="Sweep profile s(x), x = t/duration: cosine (1-cos(pi x))/2, slow at both "
        "ends; linear x; ease-out sin(pi x/2), slow near the end.",
    )
    duration_s: PositiveFinite = 3.0
    rate_hz: PositiveFinite = Field(1000.0, le=MAX_RATE_HZ, description="Control rate (Hz).")
    thresholds: list[PositiveFinite] = Field(
        default_factory=lambda: list(DEFAULT_THRESHOLDS),
        description="sigma_min thresholds (task units per rad/s) whose crossings are events.",
    )
    jacobian: JacobianKind = Field("both", description="full 6xN, position 3xN, or both.")
    task_speed_mps: PositiveFinite = Field(
        0.1, le=MAX_TASK_SPEED_MPS,
        description="Task command magnitude for the joint-speed demand (m/s; see metrics)."
    )
    velocity_limits_deg_s: list[PositiveFinite] | None = Field(
        None, description="Joint velocity limits (deg/s, as data sheets give them), one per arm "
        "joint in chain order, used instead of the URDF's <limit velocity> for the demand, "
        "saturation and servo clamps; requires velocity_limits_source. None: the URDF's."
    )
    velocity_limits_source: str | None = Field(
        None, description="Citation of velocity_limits_deg_s (document, section, where to find "
        "it); required when they are given, stated in the record's robot section."
    )
    seed: int = Field(
        0, ge=0, description="Seed of every random draw the lab makes (numpy needs >= 0)."
    )
    rank_rtol: PositiveFinite = Field(
        1e-10, lt=1.0, description="Rank counts sigma_i > rank_rtol * sigma_max."
    )
    latency_budget_s: PositiveFinite | None = Field(
        None, description="Per-tick diagnostic budget (s); defaults to one control period."
    )
    characteristic_length_m: PositiveFinite | None = Field(
        None, ge=LENGTH_SCALE_RANGE_M[0], le=LENGTH_SCALE_RANGE_M[1],
        description="If set (m), the full Jacobian's angular rows are multiplied by it, so "
        "every row is in m/s per rad/s and its sigma, kappa and thresholds are unit-consistent; "
        "None (default) monitors the unscaled J. Sweep labs only."
    )
    rows: list[RowName] | None = Field(
        None, description="Task rows to monitor (any of vx vy vz wx wy wz, in that order), e.g. "
        "[vx, vy, wz] for a planar arm; the one monitored kind, 'full', then holds those rows "
        "only (m/s and rad/s per rad/s). None: the full 6 rows and/or the position 3 rows."
    )
    engine: EngineName = Field(
        "pybullet", description="Kinematics library the monitor loop calls every tick: PyBullet "
        "calculateJacobian, Pinocchio computeFrameJacobian or MuJoCo mj_jacSite (same point and "
        "axes). Sweep labs; a servo lab's engine is its physics' (pybullet, or mujoco with "
        "physics = mujoco)."
    )
    mode: Mode = Field(
        "sweep", description="sweep: scripted elbow replay; servo: closed-loop Cartesian "
        "velocity control in PyBullet physics (settings in [servo], see jacolab.spec.servo)."
    )
    servo: ServoSpec | None = Field(None, description="Closed-loop settings (mode = servo).")

    @field_validator("thresholds")
    @classmethod
    def _sorted_unique(cls, value: list[float]) -> list[float]:
        if not value:
            raise ValueError("give at least one threshold")
        return sorted(set(value), reverse=True)

    @field_validator("rows")
    @classmethod
    def _rows_in_order(cls, value: list[str] | None) -> list[str] | None:
        if value is None:
            return None
        if not value:
            raise ValueError("give at least one row (vx vy vz wx wy wz)")
        return [r for r in ROW_KEYS if r in value]

    @field_validator("posture_rad")
    @classmethod
    def _posture_in_range(
        cls, value: dict[str, float] | list[float] | None
    ) -> dict[str, float] | list[float] | None:
        items = value.items() if isinstance(value, dict) else enumerate(value or ())
        for key, q in items:
            if not abs(q) <= MAX_ABS_ANGLE_RAD:
                where = f"{key}" if isinstance(key, str) else f"entry {key}"
                raise ValueError(
                    f"{where} = {q:g} rad is beyond +-{MAX_ABS_ANGLE_RAD:g} rad (about 16 turns); "
                    "give the joint angle within one or two turns of zero"
                )
        return value

    @field_validator("straight_elbow_deg", "elbow_from_deg", "elbow_to_deg")
    @classmethod
    def _angle_in_range(cls, value: float | str) -> float | str:
        if isinstance(value, float | int) and not abs(value) <= MAX_ABS_ANGLE_DEG:
            raise ValueError(
                f"{value:g} deg is beyond +-{MAX_ABS_ANGLE_DEG:.6g} deg "
                f"({MAX_ABS_ANGLE_RAD:g} rad); give an angle within a few turns of zero"
            )
        return value

    @model_validator(mode="after")
    def _cited_limits(self) -> Self:
        given, cited = self.velocity_limits_deg_s is not None, bool(
            (self.velocity_limits_source or "").strip())
        if given and not cited:
            raise SpecCheckError(
                "velocity_limits_deg_s replaces the URDF's velocity limits, so it needs "
                "velocity_limits_source: a citation of where the values come from (document, "
                "section, URL)", ("velocity_limits_deg_s", "velocity_limits_source"))
        if cited and not given:
            raise SpecCheckError(
                "velocity_limits_source cites limits, but velocity_limits_deg_s gives none; give "
                "one limit (deg/s) per arm joint, or drop the citation",
                ("velocity_limits_deg_s", "velocity_limits_source"))
        if self.velocity_limits_source is not None and not cited:
            raise SpecCheckError("velocity_limits_source is empty; give a citation",
                                 ("velocity_limits_source",))
        return self

    @model_validator(mode="after")
    def _ticks(self) -> Self:
        product = self.duration_s * self.rate_hz
        if not math.isfinite(product):
            raise SpecCheckError(
                f"duration_s * rate_hz = {self.duration_s:g} s * {self.rate_hz:g} Hz overflows "
                "to infinity; give a duration and rate whose product is a tick count",
                ("duration_s", "rate_hz"),
            )
        if round(product) < 1:
            raise SpecCheckError(
                f"duration_s * rate_hz = {self.duration_s:g} s * {self.rate_hz:g} Hz = "
                f"{product:g} gives no control tick after t = 0; make the sweep longer or the "
                "rate higher",
                ("duration_s", "rate_hz"),
            )
        return self

    @property
    def kinds(self) -> tuple[str, ...]:
        """The Jacobian kinds monitored, in record order (``rows`` given: only ``full``)."""
        if self.rows is not None:
            return ("full",)
        return ("full", "position") if self.jacobian == "both" else (self.jacobian,)

    @property
    def n_ticks(self) -> int:
        """Number of control ticks, both ends included: round(duration_s * rate_hz) + 1."""
        return round(self.duration_s * self.rate_hz) + 1

    @property
    def estimated_bytes(self) -> int:
        """Peak memory estimate of the run (bytes): n_ticks * BYTES_PER_TICK[mode]."""
        return self.n_ticks * BYTES_PER_TICK[self.mode]


class LabSpec(SpecBase):
    """One lab as written (TOML file, flags, Python): robot, elbow sweep, monitoring options.

    Unknown keys are errors. :func:`resolve_spec` turns it into a :class:`ResolvedSpec` on the
    loaded arm. :meth:`origin` says where a value came from, for messages.
    """

    _origins: dict[str, str] = PrivateAttr(default_factory=dict)

    @model_validator(mode="after")
    def _robot_named(self) -> LabSpec:
        custom = ("urdf", "tool_link", "elbow_joint")
        missing = [k for k in custom if getattr(self, k) is None]
        if self.robot is not None or not missing:
            return self
        if len(missing) == len(custom):
            raise SpecCheckError(
                f"no arm: a lab names a robot (robot = one of {', '.join(sorted(PRESETS))}) or a "
                "custom arm with urdf, tool_link and elbow_joint (--urdf PATH --tool-link NAME "
                "--elbow-joint NAME)", ())
        raise SpecCheckError(
            "a custom arm needs urdf, tool_link and elbow_joint together (--urdf PATH "
            "--tool-link NAME --elbow-joint NAME); missing: " + ", ".join(
                f"{k} ({FLAG_NAMES[k]})" for k in missing), ())

    def origin(self, key: str) -> str:
        """Where the value of ``key`` came from: a flag, the lab file, the spec, or the default."""
        found = self._origins.get(key)
        if found:
            return found
        return "the spec" if key in self.model_fields_set else "the default"


class ResolvedSpec(SpecBase):
    """A lab spec with every value known, as stored in a record's ``config``.

    Same fields, in the same order, as :class:`LabSpec`; the robot parts, the posture of every
    non-elbow arm joint, the elbow end angle and the latency budget are explicit, so rerunning it
    (``jacolab reproduce``) needs no TOML file and no preset.
    """

    urdf: str = Field(description="URDF source; see jacolab.robot.sources.resolve_urdf.")
    tool_link: str = Field(description="Link whose frame origin the Jacobian is at.")
    elbow_joint: str = Field(description="Joint the sweep drives.")
    posture_rad: dict[str, float] = Field(
        description="Value (rad) of every arm joint but the elbow, held during the sweep."
    )
    elbow_to_deg: float = Field(description="Elbow angle at t = duration (deg).")
    latency_budget_s: PositiveFinite = Field(description="Per-tick diagnostic budget (s).")


def _origins(data: Mapping[str, Any], given: Mapping[str, Any], source: str,
             given_source: str | None = None) -> dict[str, str]:
    origins = {key: source for key, value in data.items() if value is not None}
    origins.update({key: given_source.replace("{key}", key) if given_source is not None
                    else f"{FLAG_NAMES.get(key, key)} on the command line" for key in given})
    return origins


def _where(key: str, origins: Mapping[str, str]) -> str:
    if key in origins:
        return f"{key} from {origins[key]}"
    default = LabSpec.model_fields[key].default
    return f"{key} not given" if default is None else f"{key} from the default"


def _describe(error: ValidationError, origins: Mapping[str, str], source: str) -> str:
    parts = []
    for item in error.errors():
        loc = ".".join(str(x) for x in item["loc"]) or "(top level)"
        key = str(item["loc"][0]) if item["loc"] else ""
        where = origins.get(key, source)
        if item["type"] == "extra_forbidden":
            valid = ", ".join(LabSpec.model_fields)
            parts.append(f"unknown key {loc!r} in {where} (valid keys: {valid})")
            continue
        cause = (item.get("ctx") or {}).get("error")
        if not item["loc"] and isinstance(cause, SpecCheckError):
            where_from = "; ".join(_where(k, origins) for k in cause.keys)
            parts.append(f"{cause} ({where_from})" if where_from else str(cause))
            continue
        parts.append(item_words(item, where))
    return "Invalid lab spec: " + "; ".join(parts) + "."


def _count(n: int) -> str:
    return f"{n:,}" if n < 10**15 else f"{n:.3g}"


def check_ticks(spec: LabSpec, max_ticks: int = DEFAULT_MAX_TICKS) -> None:
    """Refuse a spec whose tick count exceeds ``max_ticks``, before anything is allocated.

    The message gives the request, the cap, the memory estimate (:data:`BYTES_PER_TICK`) and
    where duration and rate came from.
    """
    if isinstance(max_ticks, bool) or not isinstance(max_ticks, int) or max_ticks < 2:
        raise SpecError(
            f"--max-ticks {max_ticks!r} must be a whole number of at least 2 (the sweep's two "
            f"ends); the default is {DEFAULT_MAX_TICKS:,}."
        )
    n = spec.n_ticks
    if n <= max_ticks:
        return
    per = BYTES_PER_TICK[spec.mode]
    raise SpecError(
        f"{spec.name} asks for {_count(n)} control ticks (duration_s = {spec.duration_s:g} s "
        f"from {spec.origin('duration_s')} times rate_hz = {spec.rate_hz:g} Hz from "
        f"{spec.origin('rate_hz')}, plus one), above the cap of {max_ticks:,} ticks. At about "
        f"{per / 1e3:g} kB per tick ({spec.mode} lab) it would need about "
        f"{spec.estimated_bytes / 1e9:.3g} GB, against {max_ticks * per / 1e9:.3g} GB at the "
        "cap. Shorten the run or lower the rate, or raise the cap with --max-ticks "
        f"(max_ticks= in Python) to at least {_count(n)} if the machine has that memory."
    )


AUTO = "auto"
"""``straight_elbow_deg = "auto"`` (lab file, ``--straight-elbow auto``, Python): found on the
model's geometry, as when the key is left out."""


def _straight_auto(data: Mapping[str, Any], given: Mapping[str, Any], source: str
                   ) -> tuple[dict[str, Any], dict[str, Any]]:
    """``data`` and ``given`` without a ``straight_elbow_deg`` of ``"auto"`` (an override's
    ``"auto"`` also drops the lab file's angle); another text is a SpecError naming both forms."""
    data, given = dict(data), dict(given)
    for where, mapping in (("the command line", given), (source, data)):
        value = mapping.get("straight_elbow_deg")
        if isinstance(value, str):
            if value.strip().lower() != AUTO:
                raise SpecError(
                    f"straight_elbow_deg = {value!r} (from {where}) is neither \"auto\" nor an "
                    "angle in degrees; give a number (e.g. straight_elbow_deg = -156.6) or "
                    "\"auto\" (the full extension, found on the model's geometry).")
            del mapping["straight_elbow_deg"]
            if mapping is given:
                data.pop("straight_elbow_deg", None)
    return data, given


def build_spec(
    data: Mapping[str, Any],
    overrides: Mapping[str, Any],
    source: str,
    *,
    max_ticks: int = DEFAULT_MAX_TICKS,
    overrides_source: str | None = None,
) -> LabSpec:
    """Validate ``data`` with ``overrides`` (non-None values win) into a :class:`LabSpec`.

    ``source`` names where ``data`` came from (``lab file PATH``); a message blames a flag only
    for a key the overrides give (``overrides_source``, e.g. ``"--grid {key}=..."``, names where
    the overrides came from instead of the flags). The tick count is checked against
    ``max_ticks``.
    """
    given = {k: v for k, v in overrides.items() if v is not None}
    data, given = _straight_auto(data, given, source)
    origins = _origins(data, given, source, overrides_source)
    try:
        spec = LabSpec.model_validate({**data, **given})
    except ValidationError as exc:
        raise SpecError(_describe(exc, origins, source)) from None
    spec._origins = origins
    check_lab_name(spec.name, origins.get("name", source))
    check_ticks(spec, max_ticks)
    return spec


def check_lab_name(name: str, origin: str) -> None:
    """Refuse a lab name that is not one safe folder name (``../x``, ``/tmp/x``, ``.hidden``):
    records go to ``<out>/<name>/`` and sweep summaries to ``<out>/sweeps/<name>-<hash>/``, so
    the name is checked where it is taken (a lab file's ``name`` key or file name, ``--name``)
    before anything runs or is written. ``origin`` says where it came from."""
    reason = unsafe_name_reason(name)
    if reason is not None:
        raise SpecError(
            f"The lab name {name[:120]!r} (from {origin}) is not a safe folder name ({reason}); "
            f"allowed: {SAFE_NAME_RULE}. Records go to <out>/<name>/ and sweep summaries to "
            "<out>/sweeps/<name>-<hash>/, so give a name of that form (the lab's `name` key, its "
            "file name, or --name).")


def load_lab(
    name: str, overrides: Mapping[str, Any] | None = None, *, max_ticks: int = DEFAULT_MAX_TICKS
) -> LabSpec:
    """Load lab ``name`` (a known lab, or a path to a .toml file) and apply ``overrides``.

    Errors name the file and the key (see :mod:`jacolab.spec.catalog` for where labs are found).
    """
    return load_lab_file(find_lab(name), overrides, max_ticks=max_ticks)


def load_lab_file(
    path: Path, overrides: Mapping[str, Any] | None = None, *, max_ticks: int = DEFAULT_MAX_TICKS
) -> LabSpec:
    """Load a lab TOML file at ``path`` and apply ``overrides``.

    Refused before use, naming the file: a path that is not a regular file (a FIFO would block
    the read forever), text that is not UTF-8 or not TOML, and TOML nested too deeply for the
    parser (``x = [[[[...]]]]``), which is the parser's RecursionError, not a crash."""
    if path.exists() and not path.is_file():
        raise SpecError(f"The lab file {path} is not a regular file (a folder, FIFO or device); "
                        "give the path of a .toml file.")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"The lab file {path} is not valid TOML: {exc}.") from None
    except RecursionError:
        raise SpecError(f"The lab file {path} nests arrays or tables too deeply to be read (the "
                        "TOML parser ran out of recursion depth); a lab file holds flat keys "
                        "and short lists such as `posture_deg = [0, -90, 0]`.") from None
    except UnicodeDecodeError as exc:
        raise SpecError(f"The lab file {path} is not UTF-8 text ({exc.reason} at byte "
                        f"{exc.start}); TOML files are UTF-8.") from None
    except OSError as exc:
        raise SpecError(f"The lab file {path} cannot be read: {exc.strerror}.") from None
    data.setdefault("name", path.stem)
    urdf = data.get("urdf")
    if isinstance(urdf, str):
        data["urdf"] = urdf_beside(urdf, path)
    return build_spec(data, overrides or {}, f"lab file {path}", max_ticks=max_ticks)


def urdf_beside(urdf: str, lab_file: Path) -> str:
    """A lab file's ``urdf``: a relative path is relative to the lab file's folder (as written
    beside it), made absolute; a package source or an absolute path stays as it is. A relative
    path found only from the working folder (how lab files were read before) is kept as given.
    """
    if "\0" in urdf:  # no file system path holds one (os.stat raises ValueError)
        raise SpecError(f"The lab file {lab_file} gives urdf = {urdf!r}, which holds a NUL "
                        "character (\\0): no file path can. Give the path of a .urdf file, or "
                        "one of the sources example-robot-data:<path>, pybullet_data:<path>.")
    given = Path(urdf).expanduser()
    if not is_file_source(urdf) or given.is_absolute():
        return urdf
    beside = lab_file.parent / given
    if beside.exists() or not given.exists():
        return str(beside.resolve())
    return urdf


def custom_spec(overrides: Mapping[str, Any], *, max_ticks: int = DEFAULT_MAX_TICKS) -> LabSpec:
    """A spec for ``jacolab run --urdf PATH --tool-link NAME --elbow-joint NAME``."""
    urdf = overrides.get("urdf")
    name = custom_lab_name(str(urdf)) if urdf else "custom"
    return build_spec({"name": name}, overrides, "the command line", max_ticks=max_ticks)


def custom_lab_name(urdf: str) -> str:
    """``custom-<file stem>``: the lab name (and record folder) of an arm given by ``--urdf``,
    its stem made a safe folder name (letters, digits, ``._-``; at most 80 characters)."""
    return "custom-" + re.sub(r"[^A-Za-z0-9._-]", "_", Path(urdf).stem)[:80]


def as_lab_spec(spec: LabSpec | ResolvedSpec) -> LabSpec:
    """``spec`` as a :class:`LabSpec` (a resolved spec is a valid written one)."""
    if isinstance(spec, LabSpec):
        return spec
    return LabSpec.model_validate(spec.model_dump())


def resolve_spec(
    spec: LabSpec | ResolvedSpec,
    joint_names: Sequence[str],
    lower_rad: Sequence[float],
    upper_rad: Sequence[float],
    posture_list: Sequence[float] | None = None,
) -> ResolvedSpec:
    """Fill every default of ``spec`` from the loaded arm and check it against the joint limits.

    ``posture_list`` (the ``posture=`` argument) gives one value per arm joint in ``joint_names``
    order, as a list ``posture_rad`` does; the elbow's entry is replaced by the sweep. Returns a
    :class:`ResolvedSpec`: ``urdf``, ``tool_link``, ``elbow_joint``, ``posture_rad`` (every
    non-elbow arm joint), ``elbow_to_deg`` (a number) and ``latency_budget_s`` are all explicit.
    Resolving a resolved spec changes nothing.
    """
    spec = as_lab_spec(spec)
    preset = get_preset(spec.robot) if spec.robot else None
    elbow = spec.elbow_joint or (preset.elbow_joint if preset else None)
    names = list(joint_names)
    if elbow not in names:
        raise UnknownNameError("joint", str(elbow), names, "the arm chain of the URDF")
    e = names.index(elbow)
    lo, hi = math.degrees(lower_rad[e]), math.degrees(upper_rad[e])
    limited = lower_rad[e] < upper_rad[e]

    written = spec.posture_rad if posture_list is None else [float(v) for v in posture_list]
    p_origin = spec.origin("posture_rad") if posture_list is None else "the posture argument"
    origins: dict[str, str] = {}
    if isinstance(written, list):
        if len(written) != len(names):
            raise SpecError(
                f"The posture (posture_rad from {p_origin}) has {len(written)} values but the "
                f"arm has {len(names)} joints ({', '.join(names)}); give one value (rad) per "
                "joint, in that order."
            )
        posture = {n: v for n, v in zip(names, written, strict=True) if n != elbow}
        origins = dict.fromkeys(posture, p_origin)
    else:
        posture = dict(preset.posture_rad) if preset and written is None else {}
        origins = dict.fromkeys(posture, f"the {spec.robot} preset")
        posture.update(written or {})
        origins.update(dict.fromkeys(written or {}, p_origin))
    unknown = sorted(set(posture) - set(names))
    if unknown:
        raise UnknownNameError("joint", unknown[0], names,
                               f"the arm chain (posture_rad from {p_origin})")
    posture.pop(elbow, None)
    for i, n in enumerate(names):
        if n == elbow:
            continue
        value = posture.setdefault(n, 0.0)
        if lower_rad[i] < upper_rad[i] and not lower_rad[i] <= value <= upper_rad[i]:
            raise SpecError(
                f"The posture of {n} is {value:g} rad (from {origins.get(n, 'the default')}), "
                f"outside its URDF limits [{lower_rad[i]:g}, {upper_rad[i]:g}] rad; choose a "
                "value inside them."
            )

    to = spec.elbow_to_deg
    if isinstance(to, str):
        if not limited:
            raise SpecError(f"elbow_to_deg = {to!r} (from {spec.origin('elbow_to_deg')}), but "
                            f"{elbow} has no position limits; give an angle in degrees.")
        to = hi if to == "upper_limit" else lo
    for key, value in (("elbow_from_deg", spec.elbow_from_deg), ("elbow_to_deg", to)):
        if limited and not lo - 1e-9 <= value <= hi + 1e-9:
            raise SpecError(
                f"{key} = {value:g} deg (from {spec.origin(key)}) is outside the limits of "
                f"{elbow}: [{lo:.4g}, {hi:.4g}] deg from the URDF. Choose an angle inside them, "
                "or elbow_to_deg = 'upper_limit' / 'lower_limit' to sweep to a limit."
            )
    if spec.elbow_from_deg == to:
        raise SpecError(
            f"elbow_from_deg and elbow_to_deg are both {to:g} deg (from "
            f"{spec.origin('elbow_from_deg')} and {spec.origin('elbow_to_deg')}): the sweep "
            "would not move."
        )
    limits = spec.velocity_limits_deg_s
    if limits is not None and len(limits) != len(names):
        raise SpecError(
            f"velocity_limits_deg_s (from {spec.origin('velocity_limits_deg_s')}) has "
            f"{len(limits)} values but the arm has {len(names)} joints ({', '.join(names)}); "
            "give one limit (deg/s, > 0) per joint, in that order."
        )
    urdf, tool = robot_source(spec)
    data = spec.model_dump()
    data.update(
        urdf=urdf,
        tool_link=tool,
        elbow_joint=elbow,
        posture_rad={n: posture[n] for n in names if n != elbow},
        elbow_to_deg=float(to),
        straight_elbow_deg=(
            math.degrees(preset.straight_elbow_rad)
            if preset and "straight_elbow_deg" not in spec.model_fields_set
            else spec.straight_elbow_deg
        ),
        latency_budget_s=spec.latency_budget_s or 1.0 / spec.rate_hz,
    )
    try:
        return ResolvedSpec.model_validate(data)
    except ValidationError as exc:
        raise SpecError(_describe(exc, {}, f"the resolved spec of {spec.name}")) from None


def robot_source(spec: LabSpec | ResolvedSpec) -> tuple[str, str]:
    """Return ``(urdf source, tool link)`` of ``spec``, from its preset where not given."""
    preset = get_preset(spec.robot) if spec.robot else None
    urdf = spec.urdf or (preset.urdf if preset else None)
    tool = spec.tool_link or (preset.tool_link if preset else None)
    if urdf is None or tool is None:  # excluded by LabSpec validation
        raise SpecError("The lab names neither a robot preset nor urdf and tool_link.")
    return urdf, tool
