"""The plant seam: what a closed loop drives, whichever simulator (or arm) is behind it.

A :class:`Plant` is stepped at a fixed period ``time_step_s`` (s). Per control tick the loop of
:mod:`jacolab.servo.loop`

1. reads the **state** in: :meth:`Plant.measure` gives the arm joint positions ``q`` (rad) and
   velocities ``qd`` (rad/s) at the plant's time ``t = time_s`` (s), and :meth:`Plant.tool_pose`
   the tool frame's world pose there (m, rotation matrix);
2. sends the **command** out: :meth:`Plant.command_velocity` sets each arm joint's target
   velocity (rad/s, already clamped to its limit by the loop);
3. calls :meth:`Plant.step`, which advances the plant by ``time_step_s``.

Joint order is the arm's chain order (``joint_names`` of its kinematic model). PyBullet's
:class:`~jacolab.robot.physics.PhysicsArm` is one plant, :class:`~jacolab.robot.mujoco_plant.
MujocoPlant` the second. The protocol lives in ``robot`` (the bottom layer that knows arms) so that
``servo`` (above it) can depend on it alone.
"""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


class Plant(Protocol):
    """An arm under joint velocity control, advanced one fixed time step at a time."""

    time_step_s: float
    """The step :meth:`step` advances by (s): the control period."""

    @property
    def dof(self) -> int:
        """Number of arm joints (length of ``q``, ``qd`` and the command)."""
        ...

    @property
    def time_s(self) -> float:
        """The plant's time (s): ``time_step_s`` times the steps since :meth:`reset`."""
        ...

    def reset(self, q_rad: FloatArray) -> None:
        """Place the arm at ``q_rad`` (rad) at rest, zero command, time 0."""
        ...

    def measure(self) -> tuple[FloatArray, FloatArray]:
        """The state in: arm joint positions (rad) and velocities (rad/s) now."""
        ...

    def tool_pose(self) -> tuple[FloatArray, FloatArray]:
        """The tool frame's world position (m) and 3 x 3 rotation at the current state."""
        ...

    def command_velocity(self, qd_rad_s: FloatArray) -> None:
        """The command out: each arm joint's target velocity (rad/s) until the next command."""
        ...

    def step(self) -> None:
        """Advance the plant by :attr:`time_step_s`."""
        ...


PLANTS: dict[str, str] = {
    "pybullet": "jacolab.robot.physics:PhysicsArm",
    "mujoco": "jacolab.robot.mujoco_plant:MujocoPlant",  # the live extra
}
"""Every plant by name: ``module:class`` of a class taking ``(urdf_path, tool_link, *,
time_step_s, gravity_mps2)`` (imported on first use, so a simulator loads only when asked for).
MuJoCo's plant (:mod:`jacolab.robot.mujoco_plant`) is the second."""


def open_plant(
    name: str, urdf_path: Path, tool_link: str, *, time_step_s: float, gravity_mps2: float
) -> Any:
    """Open plant ``name`` on the URDF (a context manager); SpecError naming the plants."""
    from jacolab.errors import SpecError

    target = PLANTS.get(name)
    if target is None:
        raise SpecError(f"Unknown plant {name!r}; the plants are: {', '.join(sorted(PLANTS))}.")
    module, _, cls = target.partition(":")
    factory = getattr(importlib.import_module(module), cls)
    return factory(urdf_path, tool_link, time_step_s=time_step_s, gravity_mps2=gravity_mps2)
