"""LabSpec: a lab's TOML file, validated, merged with command-line overrides, then resolved.

A spec names its robot either by preset (``robot = "ur5"``) or explicitly (``urdf``, ``tool_link``,
``elbow_joint``, ``posture_rad``). :func:`resolve_spec` fills every default from the loaded arm,
so the record's ``config`` is complete: rerunning it reproduces the run without the TOML file.
Angles people type are in degrees (``elbow_*_deg``); postures are in radians (``posture_rad``).
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Field, ValidationError, field_validator, model_validator

from jacolab.base import FrozenModel
from jacolab.errors import SpecError
from jacolab.robot.sources import get_preset
from jacolab.spec.catalog import find_lab
from jacolab.spec.servo import ServoSpec

JacobianKind = Literal["full", "position", "both"]
Profile = Literal["cosine", "linear", "ease-out"]
LimitName = Literal["upper_limit", "lower_limit"]

DEFAULT_THRESHOLDS: tuple[float, ...] = (0.05, 0.02, 0.01)

PositiveFinite = Annotated[float, Field(gt=0, allow_inf_nan=False)]


class LabSpec(FrozenModel):
    """One lab: robot, elbow sweep, monitoring options. Unknown keys are errors."""


    name: str = Field(description="Lab name, e.g. lab-ur5; records go to records/<name>/.")
    description: str = Field("", description="One line shown by `jacolab labs`.")
    robot: str | None = Field(None, description="Robot preset (ur5, kuka, panda), or None.")
    urdf: str | None = Field(None, description="URDF source; see jacolab.robot.sources.resolve_urdf.")
    tool_link: str | None = Field(None, description="Link whose frame origin the Jacobian is at.")
    elbow_joint: str | None = Field(None, description="Joint the sweep drives.")
    posture_rad: dict[str, float] | None = Field(
        None, description="Value (rad) of every other arm joint, held during the sweep."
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
    rate_hz: PositiveFinite = 1000.0
    thresholds: list[PositiveFinite] = Field(
        default_factory=lambda: list(DEFAULT_THRESHOLDS),
        description="sigma_min thresholds (task units per rad/s) whose crossings are events.",
    )
    jacobian: JacobianKind = Field("both", description="full 6xN, position 3xN, or both.")
    task_speed_mps: PositiveFinite = Field(
        0.1, description="Task command magnitude for the joint-speed demand (m/s; see metrics)."
    )
    seed: int = Field(0, description="Seed of every random draw the lab makes.")
    rank_rtol: PositiveFinite = Field(
        1e-10, description="Rank counts sigma_i > rank_rtol * sigma_max."
    )
    latency_budget_s: PositiveFinite | None = Field(
        None, description="Per-tick diagnostic budget (s); defaults to one control period."
    )
    characteristic_length_m: PositiveFinite | None = Field(
        None, description="If set (m), the full Jacobian's angular rows are multiplied by it, so "
        "every row is in m/s per rad/s and its sigma, kappa and thresholds are unit-consistent; "
        "None (default) monitors the unscaled J. Sweep labs only."
    )
    engine: Literal["pybullet", "pinocchio"] = Field(
        "pybullet", description="Kinematics library the monitor loop calls every tick: PyBullet "
        "calculateJacobian or Pinocchio computeFrameJacobian (same point and axes). Sweep labs."
    )
    mode: Literal["sweep", "servo"] = Field(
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

    @model_validator(mode="after")
    def _robot_named(self) -> LabSpec:
        if self.robot is None and (self.urdf is None or self.tool_link is None
                                   or self.elbow_joint is None):
            raise ValueError("name a robot preset, or give urdf, tool_link and elbow_joint")
        if round(self.duration_s * self.rate_hz) < 1:
            raise ValueError(
                f"duration_s * rate_hz = {self.duration_s * self.rate_hz:g} gives no control tick "
                "after t = 0; make the sweep longer or the rate higher"
            )
        return self

    @property
    def kinds(self) -> tuple[str, ...]:
        """The Jacobian kinds monitored, in record order."""
        return ("full", "position") if self.jacobian == "both" else (self.jacobian,)

    @property
    def n_ticks(self) -> int:
        """Number of control ticks, both ends included: round(duration_s * rate_hz) + 1."""
        return round(self.duration_s * self.rate_hz) + 1


FLAG_NAMES: dict[str, str] = {
    "thresholds": "--threshold",
    "jacobian": "--jacobian",
    "elbow_from_deg": "--elbow-from",
    "elbow_to_deg": "--elbow-to",
    "rate_hz": "--rate",
    "duration_s": "--duration",
    "seed": "--seed",
    "profile": "--profile",
    "task_speed_mps": "--task-speed",
    "urdf": "--urdf",
    "tool_link": "--tool-link",
    "elbow_joint": "--elbow-joint",
    "posture_rad": "--posture",
    "characteristic_length_m": "--length-scale",
    "engine": "--engine",
}


def _describe(error: ValidationError, source: str, overrides: Mapping[str, Any]) -> str:
    parts = []
    for item in error.errors():
        loc = ".".join(str(x) for x in item["loc"]) or "(top level)"
        key = str(item["loc"][0]) if item["loc"] else ""
        where = f"{FLAG_NAMES.get(key, key)} on the command line" if key in overrides else source
        if item["type"] == "extra_forbidden":
            valid = ", ".join(LabSpec.model_fields)
            parts.append(f"unknown key {loc!r} in {where} (valid keys: {valid})")
        else:
            got = item.get("input")
            shown = "" if isinstance(got, dict) else f" (got {got!r})"
            parts.append(f"{loc!r} in {where}: {item['msg']}{shown}")
    return "Invalid lab spec: " + "; ".join(parts) + "."


def build_spec(data: Mapping[str, Any], overrides: Mapping[str, Any], source: str) -> LabSpec:
    """Validate ``data`` with ``overrides`` (non-None values win) into a :class:`LabSpec`."""
    merged = {**data, **{k: v for k, v in overrides.items() if v is not None}}
    try:
        return LabSpec.model_validate(merged)
    except ValidationError as exc:
        raise SpecError(_describe(exc, source, overrides)) from None


def load_lab(name: str, overrides: Mapping[str, Any] | None = None) -> LabSpec:
    """Load lab ``name`` (a known lab, or a path to a .toml file) and apply ``overrides``.

    Errors name the file and the key (see :mod:`jacolab.spec.catalog` for where labs are found).
    """
    return load_lab_file(find_lab(name), overrides)


def load_lab_file(path: Path, overrides: Mapping[str, Any] | None = None) -> LabSpec:
    """Load a lab TOML file at ``path`` and apply ``overrides``."""
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"The lab file {path} is not valid TOML: {exc}.") from None
    except OSError as exc:
        raise SpecError(f"The lab file {path} cannot be read: {exc.strerror}.") from None
    data.setdefault("name", path.stem)
    return build_spec(data, overrides or {}, f"lab file {path}")


def custom_spec(overrides: Mapping[str, Any]) -> LabSpec:
    """A spec for ``jacolab run --urdf PATH --tool-link NAME --elbow-joint NAME``."""
    urdf = overrides.get("urdf")
    name = f"custom-{Path(str(urdf)).stem}" if urdf else "custom"
    return build_spec({"name": name}, overrides, "the command line")


def parse_posture(text: str) -> list[float]:
    """Parse ``--posture 0,-1.2,1.5`` (rad, arm joint order) into floats, or raise SpecError."""
    try:
        values = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise SpecError(
            f"--posture {text!r} is not a comma-separated list of numbers (radians, one per arm "
            "joint in chain order, e.g. 0,-1.2,1.5,-1,1.2,0.4)."
        ) from None
    if not values or not all(math.isfinite(v) for v in values):
        raise SpecError(f"--posture {text!r} must hold finite numbers, one per arm joint.")
    return values


def resolve_spec(
    spec: LabSpec,
    joint_names: Sequence[str],
    lower_rad: Sequence[float],
    upper_rad: Sequence[float],
    posture_list: Sequence[float] | None = None,
) -> LabSpec:
    """Fill every default of ``spec`` from the loaded arm and check it against the joint limits.

    ``posture_list`` (from ``--posture``) gives one value per arm joint in ``joint_names`` order;
    the elbow's entry is replaced by the sweep. Returns a spec whose ``urdf``, ``tool_link``,
    ``elbow_joint``, ``posture_rad`` (every non-elbow arm joint), ``elbow_to_deg`` (a number) and
    ``latency_budget_s`` are all explicit.
    """
    preset = get_preset(spec.robot) if spec.robot else None
    elbow = spec.elbow_joint or (preset.elbow_joint if preset else None)
    names = list(joint_names)
    if elbow not in names:
        from jacolab.errors import UnknownNameError

        raise UnknownNameError("joint", str(elbow), names, "the arm chain of the URDF")
    e = names.index(elbow)
    lo, hi = math.degrees(lower_rad[e]), math.degrees(upper_rad[e])
    limited = lower_rad[e] < upper_rad[e]

    if posture_list is not None:
        if len(posture_list) != len(names):
            raise SpecError(
                f"--posture has {len(posture_list)} values but the arm has {len(names)} joints "
                f"({', '.join(names)}); give one value (rad) per joint, in that order."
            )
        posture = {n: float(v) for n, v in zip(names, posture_list, strict=True) if n != elbow}
    else:
        posture = dict(preset.posture_rad) if preset and spec.posture_rad is None else {}
        posture.update(spec.posture_rad or {})
    unknown = sorted(set(posture) - set(names))
    if unknown:
        from jacolab.errors import UnknownNameError

        raise UnknownNameError("joint", unknown[0], names, "the arm chain (posture_rad)")
    posture.pop(elbow, None)
    for i, n in enumerate(names):
        if n == elbow:
            continue
        value = posture.setdefault(n, 0.0)
        if lower_rad[i] < upper_rad[i] and not lower_rad[i] <= value <= upper_rad[i]:
            raise SpecError(
                f"The posture of {n} is {value:g} rad, outside its URDF limits "
                f"[{lower_rad[i]:g}, {upper_rad[i]:g}] rad; choose a value inside them."
            )

    to = spec.elbow_to_deg
    if isinstance(to, str):
        if not limited:
            raise SpecError(f"elbow_to_deg = {to!r}, but {elbow} has no position limits.")
        to = hi if to == "upper_limit" else lo
    for key, value in (("elbow_from_deg", spec.elbow_from_deg), ("elbow_to_deg", to)):
        if limited and not lo - 1e-9 <= value <= hi + 1e-9:
            flag = FLAG_NAMES[key]
            raise SpecError(
                f"{key} ({flag}) = {value:g} deg is outside the limits of {elbow}: "
                f"[{lo:.4g}, {hi:.4g}] deg from the URDF. Choose an angle inside them, or "
                "elbow_to_deg = 'upper_limit' / 'lower_limit' to sweep to a limit."
            )
    if spec.elbow_from_deg == to:
        raise SpecError(
            f"elbow_from_deg and elbow_to_deg are both {to:g} deg: the sweep would not move."
        )
    return spec.model_copy(
        update={
            "urdf": spec.urdf or (preset.urdf if preset else None),
            "tool_link": spec.tool_link or (preset.tool_link if preset else None),
            "elbow_joint": elbow,
            "posture_rad": {n: posture[n] for n in names if n != elbow},
            "elbow_to_deg": float(to),
            "straight_elbow_deg": (
                math.degrees(preset.straight_elbow_rad)
                if preset and "straight_elbow_deg" not in spec.model_fields_set
                else spec.straight_elbow_deg
            ),
            "latency_budget_s": spec.latency_budget_s or 1.0 / spec.rate_hz,
        }
    )


def robot_source(spec: LabSpec) -> tuple[str, str]:
    """Return ``(urdf source, tool link)`` of ``spec``, from its preset where not given."""
    preset = get_preset(spec.robot) if spec.robot else None
    urdf = spec.urdf or (preset.urdf if preset else None)
    tool = spec.tool_link or (preset.tool_link if preset else None)
    if urdf is None or tool is None:  # excluded by LabSpec validation
        raise SpecError("The lab names neither a robot preset nor urdf and tool_link.")
    return urdf, tool
