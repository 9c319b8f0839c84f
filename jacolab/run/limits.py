"""Distance to the joint position limits, per tick, computed from ``q_rad`` after the loop.

For arm joint ``j`` with URDF limits ``lower_j < upper_j``, the distance at tick ``k`` is
``min(q_kj - lower_j, upper_j - q_kj)`` (rad; m for a prismatic joint): positive inside the
limits, negative outside. The per-tick figure is the smallest over the limited joints, with the
joint it belongs to. Joints with ``lower >= upper`` (continuous, or no stated limits) never count.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from jacolab.record.models import EvidenceRecord, JointLimitDistance, LimitApproach
from jacolab.robot.kinematic import KinematicArm

FloatArray = NDArray[np.float64]


def limit_distance(
    q_rad: FloatArray, lower: FloatArray, upper: FloatArray
) -> tuple[FloatArray, NDArray[np.intp]] | None:
    """``(distance per tick, index of the nearest joint per tick)``; None if no joint is limited.

    Vectorised over ticks x joints (module docstring for the formula).
    """
    limited = np.flatnonzero(lower < upper)
    if not limited.size:
        return None
    q = q_rad[:, limited]
    margin = np.minimum(q - lower[limited], upper[limited] - q)
    nearest = np.argmin(margin, axis=1)
    return margin[np.arange(q.shape[0]), nearest], limited[nearest]


def closest_approach(
    distance: FloatArray, joint: NDArray[np.intp], q_rad: FloatArray, lower: FloatArray,
    upper: FloatArray, t_s: FloatArray, joint_names: Sequence[str],
) -> LimitApproach:
    """The tick of smallest limit distance: joint, side, distance and time."""
    k = int(np.argmin(distance))
    j = int(joint[k])
    side: Literal["lower", "upper"] = (
        "lower" if q_rad[k, j] - lower[j] <= upper[j] - q_rad[k, j] else "upper")
    return LimitApproach(distance=float(distance[k]), joint=joint_names[j], side=side, tick=k,
                         t_s=float(t_s[k]))


def add_limit_distance(
    record: EvidenceRecord, q_rad: FloatArray, arm: KinematicArm
) -> EvidenceRecord:
    """``record`` with ``joint_limits`` (distance and joint per tick, the closest approach)."""
    lower, upper = arm.limits.lower_rad, arm.limits.upper_rad
    found = limit_distance(q_rad, lower, upper)
    if found is None:
        return record
    distance, joint = found
    return record.model_copy(update={"joint_limits": JointLimitDistance(
        distance=distance.tolist(), joint=joint.tolist(),
        closest=closest_approach(distance, joint, q_rad, lower, upper,
                                 np.asarray(record.traces.t_s), arm.joint_names))})
