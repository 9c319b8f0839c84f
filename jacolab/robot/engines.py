"""Kinematic engines: the one place a kinematic model of a URDF arm is constructed.

:func:`open_model` ``(engine, urdf_path, tool_link)`` returns a :class:`KinematicModel`: the arm
joints on the chain from the base to ``tool_link`` (chain order), their URDF limits, and the
6 x dof Jacobian at the **origin of the tool link's URDF frame, world-aligned axes**, rows
``[v_x, v_y, v_z, w_x, w_y, w_z]`` (m/s and rad/s per rad/s of joint speed). Every engine gives
that same convention (PyBullet and Pinocchio agree to ~1e-16, see ``jacolab check``; MuJoCo
and Pinocchio to ~2e-15).

The engines live in :data:`ENGINES`, one entry per engine name (MuJoCo's ``mj_jacSite``, from the
``live`` extra, is the third): adding one is one module with a class that satisfies
:class:`KinematicModel` plus one entry here. Engine modules are imported only when their engine is
opened, so a PyBullet run never imports Pinocchio.

:func:`open_frame_jacobian` is the cross-check's Pinocchio frame Jacobian in a chosen reference
frame (``LOCAL`` and ``WORLD`` exist to show the cross-check catching a convention mistake).
"""

from __future__ import annotations

import importlib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Literal, Protocol, overload

import numpy as np
from numpy.typing import NDArray

from jacolab.errors import SpecError

if TYPE_CHECKING:
    from jacolab.robot.kinematic import JointLimits, KinematicArm
    from jacolab.robot.pinocchio_model import PinocchioArm, PinocchioJacobian, Reference

FloatArray = NDArray[np.float64]


class KinematicModel(Protocol):
    """What the runner, monitor, cross-check and reports use of a kinematic arm model.

    State is set kinematically (:meth:`set_q`), never simulated; a model is a context manager
    whose exit releases the engine (:meth:`close`).
    """

    urdf_path: Path
    """The URDF file the model was loaded from."""
    tool_link: str
    """The link whose frame origin the Jacobian is taken at."""
    joint_names: list[str]
    """Arm joints on the chain from the base to the tool link, chain order."""
    limits: JointLimits
    """Per-arm-joint position (rad), velocity (rad/s, ``inf`` where none) and effort (N m)
    limits."""

    @property
    def dof(self) -> int:
        """Number of arm joints (Jacobian columns)."""
        ...

    def joint_index(self, name: str) -> int:
        """Position of arm joint ``name`` in :attr:`joint_names` (an error naming the joints)."""
        ...

    def set_q(self, q_rad: FloatArray) -> None:
        """Set the arm joints to ``q_rad`` (rad, :attr:`joint_names` order)."""
        ...

    def jacobian(self) -> FloatArray:
        """The 6 x dof Jacobian at the state last set by :meth:`set_q` (module docstring)."""
        ...

    def tool_pose(self) -> tuple[FloatArray, FloatArray]:
        """The tool frame's world position (m) and 3 x 3 rotation at the set state."""
        ...

    def close(self) -> None:
        """Release the engine (idempotent)."""
        ...

    def __enter__(self) -> KinematicModel: ...

    def __exit__(self, *exc: object) -> None: ...


@dataclass(frozen=True)
class Engine:
    """One kinematic engine: the class (``module:ClassName``) constructed as
    ``ClassName(urdf_path, tool_link)``, and the call that computes its Jacobian (recorded)."""

    model_class: str
    jacobian_call: str

    def open(self, urdf_path: Path, tool_link: str) -> KinematicModel:
        """Import the engine's module and construct its model of ``urdf_path`` at ``tool_link``."""
        module_name, class_name = self.model_class.split(":")
        model_class = getattr(importlib.import_module(module_name), class_name)
        model: KinematicModel = model_class(Path(urdf_path), tool_link)
        return model


ENGINES: dict[str, Engine] = {
    "pybullet": Engine("jacolab.robot.kinematic:KinematicArm", "calculateJacobian"),
    "pinocchio": Engine("jacolab.robot.pinocchio_model:PinocchioArm",
                        "Pinocchio computeFrameJacobian (--engine pinocchio)"),
    "mujoco": Engine("jacolab.robot.mujoco_model:MujocoArm",
                     "MuJoCo mj_jacSite (engine mujoco)"),
}
"""The kinematic engines by name (``engine = ...`` in a lab, ``--engine`` on the command line)."""

MODEL_CLASSES = frozenset(
    entry.model_class.split(":")[1] for entry in ENGINES.values()
) | {"PinocchioJacobian"}
"""Class names only this package constructs (checked over the package by a test)."""


def engine(name: str) -> Engine:
    """The :data:`ENGINES` entry ``name``; a :class:`~jacolab.errors.SpecError` naming the valid
    engines for any other name."""
    try:
        return ENGINES[name]
    except KeyError:
        valid = ", ".join(repr(n) for n in ENGINES)
        raise SpecError(
            f"Unknown kinematic engine {name!r}. The engines are {valid}: give one of them as "
            "engine = ... in the lab or --engine on the command line."
        ) from None


@overload
def open_model(engine_name: Literal["pybullet"], urdf_path: Path, tool_link: str
               ) -> KinematicArm: ...
@overload
def open_model(engine_name: Literal["pinocchio"], urdf_path: Path, tool_link: str
               ) -> PinocchioArm: ...
@overload
def open_model(engine_name: str, urdf_path: Path, tool_link: str) -> KinematicModel: ...


def open_model(engine_name: str, urdf_path: Path, tool_link: str) -> KinematicModel:
    """The ``engine_name`` model of the arm in ``urdf_path`` up to ``tool_link`` (module
    docstring); a :class:`~jacolab.errors.SpecError` for an unknown engine name."""
    return engine(engine_name).open(urdf_path, tool_link)


def open_frame_jacobian(
    urdf_path: Path, tool_link: str, joint_names: Sequence[str],
    reference: Reference = "LOCAL_WORLD_ALIGNED",
) -> PinocchioJacobian:
    """Pinocchio's frame Jacobian of ``urdf_path`` at ``tool_link`` in ``reference``, columns
    matched to ``joint_names`` by name (:class:`~jacolab.robot.pinocchio_model.
    PinocchioJacobian`, the cross-check's independent method)."""
    from jacolab.robot.pinocchio_model import PinocchioJacobian

    return PinocchioJacobian(Path(urdf_path), tool_link, joint_names, reference)
