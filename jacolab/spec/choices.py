"""The named choices and stated limits of a lab spec, without pydantic (``--help`` reads them).

Each limit says why it is there: a number past it either means nothing physically or overflows
the arithmetic it feeds. :mod:`jacolab.spec.lab` and :mod:`jacolab.spec.servo` apply them.
"""

from __future__ import annotations

import math
from typing import Literal

JacobianKind = Literal["full", "position", "both"]
Profile = Literal["cosine", "linear", "ease-out"]
LimitName = Literal["upper_limit", "lower_limit"]
Mode = Literal["sweep", "servo"]
EngineName = Literal["pybullet", "pinocchio", "mujoco"]
PhysicsName = Literal["pybullet", "mujoco"]
PHYSICS_NAMES: tuple[str, ...] = ("pybullet", "mujoco")
"""The plants a servo lab can run in (``[servo] physics``; :data:`jacolab.robot.plant.PLANTS`)."""
RowName = Literal["vx", "vy", "vz", "wx", "wy", "wz"]
ROW_KEYS: tuple[str, ...] = ("vx", "vy", "vz", "wx", "wy", "wz")
"""Task rows of ``[J_v; J_omega]`` by name (``--rows``), in row order."""

MAX_ABS_ANGLE_RAD = 100.0
"""Largest |joint angle| a spec accepts (rad; about 16 turns). Continuous joints have no URDF
limit, and beyond this sin/cos of the angle lose digits for nothing (1e300 rad has no phase)."""
MAX_ABS_ANGLE_DEG = math.degrees(MAX_ABS_ANGLE_RAD)
MAX_RATE_HZ = 1e6
"""Highest control rate (Hz): one tick per microsecond, beyond any arm controller."""
MAX_TASK_SPEED_MPS = 100.0
"""Highest task speed (m/s). It is divided by sigma_min for the joint-speed demand; above this no
tool moves, and 1e308 overflows to infinity."""
LENGTH_SCALE_RANGE_M = (1e-3, 1e3)
"""Characteristic lengths accepted (m). It multiplies the angular rows, and w is a product of
up to six sigma values, so an unbounded scale overflows w (1e308 m gives inf)."""

DEFAULT_MAX_TICKS = 300_000
"""Largest number of control ticks a run may ask for unless ``max_ticks`` (``--max-ticks``)
raises it: 5 minutes at 1 kHz (the shipped labs use 1 601 to 3 001). Measured peak RSS of a saved
run on this project's machine: lab-ur5 (sweep, both kinds) 174 MB at 3 001 ticks, 558 MB at
100 001, 1 786 MB at 300 001 (5.4 kB per tick, growing with the count: the record's JSON text is
built in one piece); lab-ur5-servo 235 MB at 1 601, 340 MB at 16 001, 1 007 MB at 80 001 ticks
(9.8 kB per tick). So the cap costs about 1.8 GB for a sweep and 3.6 GB for a servo lab."""
BYTES_PER_TICK: dict[str, int] = {"sweep": 6_000, "servo": 12_000}
"""Memory estimate per tick (bytes) by mode: the measurements above, rounded up for growth."""

ControllerName = Literal["pinv", "dls", "dls-adaptive", "scale"]
CONTROLLER_NAMES: tuple[str, ...] = ("pinv", "dls", "dls-adaptive", "scale")

StopMode = Literal["coordinated", "per-joint"]
STOP_MODES: tuple[str, ...] = ("coordinated", "per-joint")
"""What the arm does after a safety stop (``--stop``): ``coordinated`` scales every joint's
velocity target by one common factor ramping to 0 (the tool decelerates along its path);
``per-joint`` sends 0 to every drive, which then brakes alone. See :mod:`jacolab.servo.stop`."""
