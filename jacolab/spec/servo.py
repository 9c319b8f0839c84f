"""ServoSpec: the closed-loop part of a lab spec (``[servo]`` in the TOML), and ``--perturb``.

A servo lab (``mode = "servo"``) keeps the LabSpec fields it shares with a sweep: ``robot``,
``posture_rad`` and ``elbow_from_deg`` give the start posture, ``task_speed_mps`` the commanded
tool speed, ``duration_s`` and ``rate_hz`` the run (one physics step per control tick),
``thresholds`` the sigma_min crossings, ``seed`` the encoder noise. This module holds the rest.
It imports nothing from the rest of jacolab except the errors and :mod:`jacolab.spec.choices`, so
:mod:`jacolab.spec.lab` can nest it.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Annotated, Any, Literal

from pydantic import Field, ValidationError, model_validator

from jacolab.base import FrozenModel, error_words, item_words
from jacolab.errors import ControllerError, PerturbationError, SpecError
from jacolab.spec.choices import (
    CONTROLLER_NAMES,
    STOP_MODES,
    ControllerName,
    PhysicsName,
    StopMode,
)

__all__ = [
    "CONTROLLER_NAMES", "PERTURB_KEYS", "ControllerName", "Perturbations", "ServoSpec",
    "check_controller", "check_stop", "merge_servo", "parse_perturb", "window_ticks",
]

MAX_DAMPING = 1e3
"""Largest damping, damping_max and margin (task units/s per rad/s): lambda**2 must stay finite
next to J J^T, and no arm has sigma values near this."""
MAX_KAPPA = 1e12
"""Largest kappa thresholds of the scale controller (near 1/rank_rtol: beyond, kappa is inf)."""

PositiveFinite = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegFinite = Annotated[float, Field(ge=0, allow_inf_nan=False)]


class Perturbations(FrozenModel):
    """What the lab does to the measurement and the drives (all off by default)."""


    encoder_noise_rad: NonNegFinite = Field(
        0.0, le=1.0, description="Std (rad) of zero-mean Gaussian noise added to every measured "
        "joint position each tick, drawn from numpy default_rng(seed); velocities are not "
        "perturbed.")
    latency_ticks: int = Field(
        0, ge=0, le=1000, description="The controller sees the measured state this many ticks late "
        "(before tick K it sees tick 0).")
    velocity_limit_scale: PositiveFinite = Field(
        1.0, le=1e3, description="Multiplies every URDF velocity limit used by the clamp, the "
        "safety monitor and the saturation flags.")


PERTURB_KEYS: dict[str, str] = {
    "encoder-noise": "encoder_noise_rad",
    "latency": "latency_ticks",
    "velocity-limit-scale": "velocity_limit_scale",
}
"""``--perturb KEY=VALUE`` keys and the :class:`Perturbations` field each sets."""


class ServoSpec(FrozenModel):
    """Closed-loop task, controller, safety monitor and perturbations. Unknown keys are errors."""


    physics: PhysicsName = Field(
        "pybullet", description="The plant: pybullet (PyBullet DIRECT) or mujoco (MuJoCo, "
        "implicitfast, gravity compensated; the live extra). With mujoco the lab's engine must be "
        "mujoco too: the controller sees MuJoCo's own mj_jacSite Jacobian.")
    controller: ControllerName = Field(
        "dls-adaptive", description="pinv, dls, dls-adaptive or scale (see jacolab.servo.control).")
    damping: NonNegFinite = Field(
        0.05, le=MAX_DAMPING, description="dls: fixed lambda (task units/s per rad/s).")
    margin: PositiveFinite = Field(
        0.05, le=MAX_DAMPING, description="dls-adaptive: sigma_min below which damping engages.")
    damping_max: PositiveFinite = Field(
        0.1, le=MAX_DAMPING, description="dls-adaptive: lambda at sigma_min = 0.")
    lower_kappa: PositiveFinite = Field(
        17.0, le=MAX_KAPPA, description="scale: kappa where slowing starts.")
    hard_stop_kappa: PositiveFinite = Field(
        30.0, le=MAX_KAPPA, description="scale: kappa where it halts.")
    leaving_multiplier: float = Field(
        2.0, ge=1.0, le=1e6, allow_inf_nan=False,
        description="scale: halt threshold when leaving = lower + multiplier (hard - lower).")
    direction: list[float] | Literal["outward"] = Field(
        "outward", description="Tool velocity direction (world x, y, z; normalised), or outward: "
        "from the origin of the link the second arm joint drives (the shoulder pivot) to the "
        "tool at t = 0. Resolved to numbers in the record.")
    control_jacobian: Literal["full", "position"] = Field(
        "full", description="full: 6-row twist [v; omega = 0] (orientation held); position: "
        "3-row linear velocity only.")
    safety_window_s: PositiveFinite = Field(
        0.05, le=1e3, description="Safety stop when a commanded joint speed stays above its limit "
        "for more than this long (s).")
    stop: StopMode = Field(
        "coordinated", description="After a safety stop: coordinated (every joint's velocity "
        "target is one common factor, ramping to 0, times the joint velocity measured at the stop, "
        "so the tool decelerates along its path) or per-joint (target 0 for every drive, each "
        "brakes alone). See jacolab.servo.stop.")
    stop_ramp_s: PositiveFinite = Field(
        0.005, le=1e3, description="coordinated stop: its shortest duration (s); the common "
        "factor falls at most dt/stop_ramp_s per tick and waits for the slowest leading drive. "
        "5 ms: as fast as the UR5's drives stop a slow arm alone (3 ms measured), while heavy "
        "joints set the pace of a fast one.")
    stop_speed_ratio: PositiveFinite = Field(
        0.01, le=1.0, description="The arm counts as stopped when every |q_dot| < ratio * limit.")
    gravity_mps2: NonNegFinite = Field(9.81, le=1e3, description="Gravity along -z (m/s^2).")
    rcond: PositiveFinite = Field(
        1e-10, lt=1.0, description="pinv cut-off, relative to sigma_max.")
    perturb: Perturbations = Field(default_factory=lambda: Perturbations.model_validate({}))

    @model_validator(mode="after")
    def _check(self) -> ServoSpec:
        if self.hard_stop_kappa <= self.lower_kappa:
            raise ValueError(
                f"hard_stop_kappa ({self.hard_stop_kappa:g}) must exceed lower_kappa "
                f"({self.lower_kappa:g})")
        if isinstance(self.direction, list):
            if len(self.direction) != 3:
                raise ValueError(f"direction needs 3 components (x, y, z), got {self.direction}")
            if not all(abs(x) <= 1e6 for x in self.direction):
                raise ValueError(f"direction components must be within +-1e6 (it is normalised), "
                                 f"got {self.direction}")
            if math.hypot(*self.direction) < 1e-9:
                raise ValueError("direction must not be the zero vector")
        return self


def window_ticks(window_s: float, rate_hz: float) -> int:
    """The safety window in ticks, ``round(window_s * rate_hz)``, at least 1.

    The monitor trips at the first tick where the over-limit streak (consecutive ticks with some
    commanded ``|q_dot_i| > limit_i``, this tick included) is longer than this many ticks.
    """
    return max(1, round(window_s * rate_hz))


def check_controller(name: str) -> str:
    """Return ``name`` if it is a controller, else raise :class:`ControllerError`."""
    if name not in CONTROLLER_NAMES:
        raise ControllerError(name, CONTROLLER_NAMES)
    return name


def check_stop(mode: str, where: str) -> str:
    """Return ``mode`` if it is a stop mode, else raise :class:`SpecError` naming ``where``."""
    if mode not in STOP_MODES:
        raise SpecError(
            f"Unknown stop mode {mode!r} ({where}). Valid stop modes: {', '.join(STOP_MODES)} "
            "(coordinated: every joint slowed by one common factor, so the tool decelerates along "
            "its path; per-joint: every drive brakes alone to zero).")
    return mode


def parse_perturb(items: Iterable[str]) -> dict[str, Any]:
    """Parse ``--perturb KEY=VALUE`` items into :class:`Perturbations` fields.

    Keys: ``encoder-noise=STD`` (rad, >= 0), ``latency=K`` (ticks, integer >= 0),
    ``velocity-limit-scale=F`` (> 0). A repeated key keeps the last value.
    """
    out: dict[str, Any] = {}
    valid = ", ".join(f"{k}=..." for k in PERTURB_KEYS)
    for item in items:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key or not text.strip():
            raise PerturbationError(
                f"--perturb {item!r} is not KEY=VALUE. Valid keys: {valid} (e.g. --perturb "
                "encoder-noise=0.001 --perturb latency=3 --perturb velocity-limit-scale=0.5).")
        if key not in PERTURB_KEYS:
            raise PerturbationError(
                f"--perturb key {key!r} is unknown. Valid keys: {valid}.")
        field = PERTURB_KEYS[key]
        try:
            value: float | int = int(text) if field == "latency_ticks" else float(text)
        except ValueError:
            kind = "a whole number of ticks" if field == "latency_ticks" else "a number"
            raise PerturbationError(
                f"--perturb {key}={text!r}: the value must be {kind}.") from None
        out[field] = value
    try:
        Perturbations.model_validate(out)
    except ValidationError as exc:
        detail = exc.errors()[0]
        bad_field = str(detail["loc"][0])
        key = next(k for k, f in PERTURB_KEYS.items() if f == bad_field)
        raise PerturbationError(
            f"--perturb {key}={detail.get('input')!r}: {error_words(detail)}. Ranges: "
            "encoder-noise 0..1 (rad), latency an integer 0..1000 (ticks), velocity-limit-scale "
            "in (0, 1000]."
        ) from None
    return out


def merge_servo(
    base: ServoSpec | None,
    overrides: Mapping[str, Any],
    source: str,
    flag_names: Mapping[str, str] | None = None,
) -> ServoSpec:
    """Return ``base`` (or the defaults) with ``overrides`` applied; ``perturb`` merges by key.

    ``overrides`` holds ServoSpec fields (non-None values win) and optionally ``perturb``, a
    mapping of :class:`Perturbations` fields. A message blames ``source`` for a value of
    ``base`` and the flag (``flag_names["servo.<field>"]``) for an override.
    """
    data = base.model_dump() if base is not None else {}
    given = {k: v for k, v in overrides.items() if v is not None}
    for key, value in given.items():
        if key == "perturb":
            data["perturb"] = {**data.get("perturb", {}), **value}
        else:
            data[key] = value
    if "controller" in data:
        check_controller(str(data["controller"]))
    if "stop" in data:
        flag = (flag_names or {}).get("servo.stop")
        where = (f"{flag} on the command line" if flag else "the servo overrides") \
            if "stop" in given else source
        check_stop(str(data["stop"]), where)
    try:
        return ServoSpec.model_validate(data)
    except ValidationError as exc:
        parts = []
        for item in exc.errors():
            key = str(item["loc"][0]) if item["loc"] else ""
            where = source
            if key in given:
                flag = (flag_names or {}).get(f"servo.{key}")
                where = f"{flag} on the command line" if flag else "the servo overrides"
            parts.append(f"servo.{item_words(item, where)}")
        raise SpecError("Invalid servo settings: " + "; ".join(parts) + ".") from None
