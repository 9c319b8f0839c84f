"""The convention mistakes a Jacobian can silently carry, as transforms of a right Jacobian.

Each :class:`Mistake` turns the right Jacobian (tool frame origin, world-aligned axes,
``[v; omega]``) into what a specific wrong convention would give, so a cross-check can name the
mistake whose numbers it sees instead of only reporting a difference.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def skew(v: FloatArray) -> FloatArray:
    """The cross-product matrix: ``skew(a) @ b = a x b``."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


@dataclass(frozen=True)
class Mistake:
    """A known convention mistake: ``apply(J, p, R, c)`` turns a right Jacobian into the wrong one.

    ``p``, ``R`` are the tool frame's world position and rotation, ``c`` its centre of mass.
    """

    code: str
    says: str
    apply: Callable[[FloatArray, FloatArray, FloatArray, FloatArray], FloatArray]


def _local(j: FloatArray, p: FloatArray, r: FloatArray, c: FloatArray) -> FloatArray:
    return np.vstack((r.T @ j[:3], r.T @ j[3:]))


def _world(j: FloatArray, p: FloatArray, r: FloatArray, c: FloatArray) -> FloatArray:
    return np.vstack((j[:3] + skew(p) @ j[3:], j[3:]))


def _com(j: FloatArray, p: FloatArray, r: FloatArray, c: FloatArray) -> FloatArray:
    return np.vstack((j[:3] - skew(c - p) @ j[3:], j[3:]))


def _swapped(j: FloatArray, p: FloatArray, r: FloatArray, c: FloatArray) -> FloatArray:
    return np.vstack((j[3:], j[:3]))


MISTAKES: tuple[Mistake, ...] = (
    Mistake("LOCAL", "is expressed in the tool frame's own axes (Pinocchio LOCAL) instead of "
            "world-aligned axes (LOCAL_WORLD_ALIGNED)", _local),
    Mistake("WORLD", "gives the velocity of the point at the world origin (Pinocchio WORLD) "
            "instead of the tool frame origin (LOCAL_WORLD_ALIGNED)", _world),
    Mistake("COM", "is taken at the tool link's centre of mass instead of its URDF frame origin",
            _com),
    Mistake("ROWS_SWAPPED", "has its rows in [angular; linear] order instead of [linear; angular]",
            _swapped),
)
