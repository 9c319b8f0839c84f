"""One root exception for everything a user can get wrong.

Every subclass carries the context a user needs to fix the problem (the bad value and the valid
choices). The CLI prints ``str(error)`` as one paragraph and exits with ``error.exit_code``;
no traceback is shown for a :class:`JacolabError`.
"""

from __future__ import annotations

import importlib
from collections.abc import Iterable
from typing import Any


def _choices(values: Iterable[str], limit: int = 40) -> str:
    items = sorted(set(values))
    shown = ", ".join(items[:limit])
    more = f" (and {len(items) - limit} more)" if len(items) > limit else ""
    return shown + more if shown else "(none)"


class JacolabError(Exception):
    """Root of every error jacolab raises on purpose. ``exit_code`` is what the CLI returns."""

    exit_code: int = 2


class UnknownLabError(JacolabError):
    """A lab name that has no ``labs/<name>.toml``."""

    def __init__(self, name: str, valid: Iterable[str]) -> None:
        self.name = name
        self.valid = sorted(valid)
        super().__init__(
            f"Unknown lab {name!r}. Valid labs: {_choices(self.valid)}. "
            "Run `jacolab labs` to see what each one does."
        )


class SpecError(JacolabError):
    """A lab spec (TOML file or command-line override) that does not validate."""


class RobotModelError(JacolabError):
    """A URDF that is missing, does not parse, or lacks a named link or joint."""


class UnknownNameError(RobotModelError):
    """A link or joint name that is not in the URDF; lists the names that are."""

    def __init__(self, kind: str, name: str, valid: Iterable[str], urdf: str) -> None:
        self.kind = kind
        self.name = name
        self.valid = sorted(valid)
        super().__init__(
            f"The {kind} {name!r} is not in {urdf}. Valid {kind} names: {_choices(self.valid)}."
        )


def arm_joint_index(joint_names: list[str], name: str, tool_link: str) -> int:
    """The position of arm joint ``name`` in ``joint_names`` (the chain to ``tool_link``), or an
    :class:`UnknownNameError` listing the arm joints. Shared by the PyBullet and Pinocchio arms."""
    if name not in joint_names:
        raise UnknownNameError("joint", name, joint_names, f"the arm chain to {tool_link!r}")
    return joint_names.index(name)


class MotionError(JacolabError):
    """A recorded motion file that is missing, unreadable, or holds data that cannot be monitored
    (fewer than two samples, times that do not increase, NaN positions, missing arm joints)."""


class OutputError(JacolabError):
    """An output location that cannot be written, or a record that would be overwritten."""


class RecordError(JacolabError):
    """A record file that is missing, is not JSON, or does not validate against the schema."""


class SchemaVersionError(RecordError):
    """A record written with a schema version this jacolab cannot read."""


class ControllerError(SpecError):
    """A closed-loop controller name that does not exist; lists the valid ones."""

    def __init__(self, name: str, valid: Iterable[str]) -> None:
        self.name = name
        self.valid = list(valid)
        super().__init__(
            f"Unknown controller {name!r}. Valid controllers: {', '.join(self.valid)} "
            "(pinv: pseudoinverse; dls: fixed damping --damping; dls-adaptive: damping below "
            "--margin up to --damping-max; scale: MoveIt Servo condition-number slow-down)."
        )


class PerturbationError(SpecError):
    """A ``--perturb KEY=VALUE`` item with bad syntax, an unknown key or a bad value."""


class MissingExtraError(JacolabError, ImportError):
    """An optional part of jacolab whose packages are not installed: one line naming the package
    and the ``pip install 'jacolab[extra]'`` that brings it (exit 2). The one error of every
    extra (data, plan, live ...); raise it through :func:`require_extra`."""

    def __init__(self, package: str, extra: str, needed_for: str, hint: str = "") -> None:
        self.package = package
        self.extra = extra
        super().__init__(
            f"{needed_for} needs the Python package {package!r}, which is not installed: "
            f"pip install 'jacolab[{extra}]'" + (f" ({hint})" if hint else "")
        )


def require_extra(module: str, extra: str, needed_for: str, hint: str = "") -> Any:
    """Import ``module`` (``"pandas"``, ``"ompl"``, ``"mujoco"``, ``"zenoh"`` ...), or raise
    :class:`MissingExtraError` naming the ``extra`` that installs it."""
    try:
        return importlib.import_module(module)
    except ImportError:
        raise MissingExtraError(module.split(".")[0], extra, needed_for, hint) from None


class PlanError(SpecError):
    """A planning request that cannot be run: a start or goal outside the joint limits, of the
    wrong length or in the wrong unit, an unknown planner, a bad budget or weight."""

