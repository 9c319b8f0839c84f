"""The command-line overrides of ``jacolab run``, declared once.

Each :class:`Override` names the spec field it sets, its flag, its help, the type the option
parses (a ``Literal`` shows its choices in ``--help``), how the parsed value becomes the spec
value, and whether it applies to a monitored motion. The Typer options of ``jacolab run``
(:mod:`jacolab.cli.lab_commands`) and of ``jacolab monitor`` (the :data:`MOTION_OVERRIDES`,
:mod:`jacolab.cli.monitor_commands`), the overrides dict (:func:`overrides_from_options`) and
the flag named in messages (:data:`FLAG_NAMES`) all derive from :data:`OVERRIDES`, so adding an
override is one entry, with the same help, units and default in both commands. No pydantic
here: ``--help`` is fast.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from jacolab.errors import SpecError
from jacolab.spec.choices import (
    LENGTH_SCALE_RANGE_M,
    MAX_RATE_HZ,
    MAX_TASK_SPEED_MPS,
    ControllerName,
    EngineName,
    JacobianKind,
    Profile,
    StopMode,
)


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


def _parse_perturb(items: Iterable[str]) -> dict[str, Any]:
    from jacolab.spec.servo import parse_perturb  # pydantic: only when --perturb is given

    return parse_perturb(items)


def parse_elbow_to(text: str) -> float | str:
    """Parse ``--elbow-to``: an angle in degrees, or ``upper_limit`` / ``lower_limit``."""
    if text in ("upper_limit", "lower_limit"):
        return text
    try:
        return float(text)
    except ValueError:
        raise SpecError(
            f"--elbow-to {text!r} is neither an angle in degrees nor one of upper_limit, "
            "lower_limit."
        ) from None


def parse_straight_elbow(text: str) -> float | str:
    """``--straight-elbow auto`` -> ``"auto"`` (found on the model's geometry, also over a lab
    file's angle); ``DEG`` -> float; else SpecError."""
    if text.strip().lower() == "auto":
        return "auto"
    try:
        deg = float(text)
    except ValueError:
        deg = math.nan
    if not math.isfinite(deg):
        raise SpecError(f"--straight-elbow {text!r} is neither auto nor a finite angle in "
                        "degrees (e.g. --straight-elbow -156.6).")
    return deg


def parse_rows(text: str) -> list[str]:
    """``--rows vx,vy,wz`` -> ``["vx", "vy", "wz"]`` (the spec checks the names)."""
    return [r.strip().lower() for r in text.split(",") if r.strip()]


@dataclass(frozen=True)
class Override:
    """One command-line override, declared once: the CLI option and the overrides dict derive
    from it (:data:`OVERRIDES`).

    ``field`` is a LabSpec field, or ``servo.<field>`` for a ServoSpec field; ``cli_type`` is the
    type the option parses (a ``Literal`` shows its choices in ``--help``); ``parse`` turns the
    parsed option into the spec value (None: as is). ``motion``: the field applies to a
    monitored motion too, so ``jacolab monitor`` has the option (a field the motion file itself
    decides, such as the sweep's timing, or a servo setting, does not); ``check``: ``jacolab
    check`` has it too (the arm and the seed of its random postures); ``motion_default`` is
    the default ``monitor --help`` shows for it (a motion has no lab file: the LabSpec default,
    written out here so ``--help`` needs no pydantic; ``tests/cli/test_monitor.py`` checks it
    against the LabSpec field).
    """

    field: str
    flag: str
    help: str
    cli_type: Any = float
    parse: Callable[[Any], Any] | None = None
    short: str | None = None
    motion: bool = False
    motion_default: str = "not set"
    check: bool = False

    @property
    def param(self) -> str:
        """The Python parameter name of the option: ``--elbow-from`` -> ``elbow_from``."""
        return self.flag.lstrip("-").replace("-", "_")


OVERRIDES: tuple[Override, ...] = (
    Override("jacobian", "--jacobian", "Jacobian kind to monitor.", JacobianKind, motion=True,
             motion_default="both"),
    Override("thresholds", "--threshold", "sigma_min threshold; repeat for several.",
             list[float], short="-t", motion=True, motion_default="0.05, 0.02, 0.01"),
    Override("elbow_from_deg", "--elbow-from", "Elbow angle at t = 0 [deg]."),
    Override("elbow_to_deg", "--elbow-to",
             "Elbow angle at the end [deg], or upper_limit or lower_limit.", str, parse_elbow_to),
    Override("rate_hz", "--rate", f"Control rate [Hz], at most {MAX_RATE_HZ:g}."),
    Override("duration_s", "--duration", "Sweep duration [s]."),
    Override("seed", "--seed", "Seed of every random draw (>= 0).", int, motion=True,
             motion_default="0", check=True),
    Override("profile", "--profile", "Sweep profile.", Profile),
    Override("task_speed_mps", "--task-speed",
             f"Task command for the joint-speed demand [m/s], at most {MAX_TASK_SPEED_MPS:g}.",
             motion=True, motion_default="0.1"),
    Override("characteristic_length_m", "--length-scale",
             "Characteristic length [m]: multiply the full Jacobian's angular rows by it so all "
             f"rows are m/s ({LENGTH_SCALE_RANGE_M[0]:g} to {LENGTH_SCALE_RANGE_M[1]:g}; default: "
             "unscaled).", motion=True, motion_default="unscaled"),
    Override("urdf", "--urdf", "Your own URDF file (custom arm).", str, motion=True, check=True),
    Override("tool_link", "--tool-link", "Tool link of --urdf.", str, motion=True, check=True),
    Override("elbow_joint", "--elbow-joint", "Elbow joint of --urdf (its angle is traced).", str,
             motion=True, check=True),
    Override("posture_rad", "--posture", "Comma-separated arm joint values [rad], chain order.",
             str, parse_posture),
    Override("straight_elbow_deg", "--straight-elbow",
             "Elbow angle of full extension [deg], or auto (the default for --urdf: found on the "
             "model; presets keep theirs).", str, parse_straight_elbow, motion=True,
             motion_default="the preset's; auto for --urdf"),
    Override("engine", "--engine", "Sweep labs: the kinematics library called every tick.",
             EngineName),
    Override("rows", "--rows", "Task rows to monitor, a comma-separated subset of "
             "vx,vy,vz,wx,wy,wz (e.g. vx,vy,wz for a planar arm).", str, parse_rows,
             motion=True, motion_default="every row of the kind"),
    Override("servo.controller", "--controller", "Servo labs: the closed-loop controller.",
             ControllerName),
    Override("servo.damping", "--damping", "Servo labs: dls lambda."),
    Override("servo.margin", "--margin", "Servo labs: dls-adaptive sigma_min margin."),
    Override("servo.damping_max", "--damping-max",
             "Servo labs: dls-adaptive lambda at sigma_min = 0."),
    Override("servo.stop", "--stop",
             "Servo labs: after a safety stop, coordinated (all joints slowed by one common "
             "factor, the tool decelerates along its path) or per-joint (each drive brakes "
             "alone).",
             StopMode),
    Override("servo.perturb", "--perturb",
             "Servo labs: encoder-noise=STD [rad], latency=K [ticks] or velocity-limit-scale=F; "
             "repeat for several.", list[str], _parse_perturb),
)
"""Every command-line override of ``jacolab run`` (``motion=True``: of ``jacolab monitor``
too). Adding one is one entry here."""

MOTION_OVERRIDES: tuple[Override, ...] = tuple(o for o in OVERRIDES if o.motion)
"""The overrides that apply to a monitored motion: the lab-spec options of ``jacolab monitor``."""

CHECK_OVERRIDES: tuple[Override, ...] = tuple(o for o in OVERRIDES if o.check)
"""The overrides ``jacolab check`` takes: the custom arm and the seed."""

ARM_OVERRIDES: tuple[Override, ...] = tuple(o for o in OVERRIDES
                                            if o.field in ("urdf", "tool_link"))
"""A custom arm's URDF and tool link: the arm options of ``jacolab atlas``."""

FLAG_NAMES: dict[str, str] = {o.field: o.flag for o in OVERRIDES}
"""Spec field (``servo.<field>`` for servo settings) -> its flag."""


def overrides_from_options(values: Mapping[str, Any],
                           table: Iterable[Override] = OVERRIDES) -> dict[str, Any]:
    """The spec overrides of the options given: ``{param: value}`` (None or [] = not given) ->
    ``{field: spec value}``, servo fields nested under ``"servo"``. Unset options are absent,
    so messages blame a flag only when it was given. ``table``: the overrides the command has
    (:data:`MOTION_OVERRIDES` for ``jacolab monitor``)."""
    out: dict[str, Any] = {}
    for o in table:
        value = values.get(o.param)
        if value is None or value == []:
            continue
        value = o.parse(value) if o.parse is not None else value
        section, _, key = o.field.rpartition(".")
        (out.setdefault(section, {}) if section else out)[key] = value
    return out
