"""Closed forms the cross-check compares against: the planar two-link arm and the UR5 determinant.

Pure numpy; angles in radians, lengths in metres, Jacobians with rows ``[v; omega]`` at the tool
frame origin in world-aligned axes (the convention of :mod:`jacolab.robot.kinematic`).

* **Planar two-link** (joints about z, link lengths ``l1``, ``l2``, tool at the tip)::

      x = l1 cos q1 + l2 cos(q1+q2),   y = l1 sin q1 + l2 sin(q1+q2)
      J_xy = [[-l1 s1 - l2 s12, -l2 s12],
              [ l1 c1 + l2 c12,  l2 c12]],   det J_xy = l1 l2 sin q2

  and the full 6 x 2 Jacobian adds ``v_z = 0`` and ``omega = (0, 0, 1)`` for both joints.
* **UR5** (example-robot-data ``ur5_robot.urdf``, joints in URDF order)::

      det J = a2 a3 sin(q3) sin(q5) (a2 cos q2 + a3 cos(q2+q3) + d5 sin(q2+q3+q4))

  with ``a2 = -0.425``, ``a3 = -0.39225``, ``d5 = 0.09465`` (m). The determinant of a square
  Jacobian does not depend on the point or the axes it is expressed in, so this holds at any link
  rigidly attached to ``wrist_3_link``. Each factor names one singularity: ``sin q3 = 0`` elbow,
  ``sin q5 = 0`` wrist, the last factor shoulder (wrist centre over the shoulder axis).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

UR5_A2_M = -0.425
UR5_A3_M = -0.39225
UR5_D5_M = 0.09465
UR5_JOINTS = (
    "shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
    "wrist_1_joint", "wrist_2_joint", "wrist_3_joint",
)


def planar_jacobian(q_rad: Sequence[float], l1_m: float, l2_m: float) -> FloatArray:
    """Full 6 x 2 Jacobian of the planar two-link arm at its tip (module docstring)."""
    q1, q2 = float(q_rad[0]), float(q_rad[1])
    s1, c1 = math.sin(q1), math.cos(q1)
    s12, c12 = math.sin(q1 + q2), math.cos(q1 + q2)
    jac = np.zeros((6, 2))
    jac[0] = (-l1_m * s1 - l2_m * s12, -l2_m * s12)
    jac[1] = (l1_m * c1 + l2_m * c12, l2_m * c12)
    jac[5] = (1.0, 1.0)
    return jac


def planar_det(q_rad: Sequence[float], l1_m: float, l2_m: float) -> float:
    """``det J_xy = l1 l2 sin q2`` (m^2 per rad^2)."""
    return l1_m * l2_m * math.sin(float(q_rad[1]))


def ur5_factors(q_rad: Sequence[float]) -> dict[str, float]:
    """The three factors of the UR5 determinant, each normalised to [-1, 1].

    ``elbow = sin q3``, ``wrist = sin q5``, ``shoulder = (a2 c2 + a3 c23 + d5 s234) /
    (|a2| + |a3| + |d5|)``; the normalisation bounds the shoulder factor by 1 like the others.
    """
    q2, q3, q4, q5 = (float(q_rad[i]) for i in (1, 2, 3, 4))
    shoulder = (UR5_A2_M * math.cos(q2) + UR5_A3_M * math.cos(q2 + q3)
                + UR5_D5_M * math.sin(q2 + q3 + q4))
    scale = abs(UR5_A2_M) + abs(UR5_A3_M) + abs(UR5_D5_M)
    return {"elbow": math.sin(q3), "wrist": math.sin(q5), "shoulder": shoulder / scale}


def ur5_factor_arrays(q_rad: FloatArray) -> dict[str, FloatArray]:
    """:func:`ur5_factors` over many postures at once: ``q_rad`` is ... x 6 (URDF order).

    Unnormalised shoulder factor ``a2 c2 + a3 c23 + d5 s234`` (m); elbow ``sin q3``, wrist
    ``sin q5``. Their zero sets are the UR5's singular sets (an atlas draws them).
    """
    q = np.asarray(q_rad, dtype=np.float64)
    q2, q3, q4, q5 = q[..., 1], q[..., 2], q[..., 3], q[..., 4]
    shoulder = UR5_A2_M * np.cos(q2) + UR5_A3_M * np.cos(q2 + q3) + UR5_D5_M * np.sin(q2 + q3 + q4)
    return {"elbow": np.sin(q3), "wrist": np.sin(q5), "shoulder": shoulder}


def ur5_det(q_rad: Sequence[float]) -> float:
    """The UR5 determinant factorization (module docstring), in m^3 (three rows are m per rad)."""
    q2, q3, q4, q5 = (float(q_rad[i]) for i in (1, 2, 3, 4))
    shoulder = (UR5_A2_M * math.cos(q2) + UR5_A3_M * math.cos(q2 + q3)
                + UR5_D5_M * math.sin(q2 + q3 + q4))
    return UR5_A2_M * UR5_A3_M * math.sin(q3) * math.sin(q5) * shoulder


def ur5_singularity_kind(q_rad: Sequence[float]) -> str:
    """``"elbow"``, ``"wrist"`` or ``"shoulder"``: the factor of smallest magnitude at ``q_rad``."""
    factors = ur5_factors(q_rad)
    return min(factors, key=lambda name: abs(factors[name]))


@dataclass(frozen=True)
class ClosedForm:
    """A closed form for one arm: what it gives and how the cross-check compares it.

    ``jacobian`` (if any) is the full 6 x n Jacobian; ``det`` is the determinant of the square
    matrix made of rows ``det_rows`` of the Jacobian; ``kind`` (if any) names the singularity.
    """

    name: str
    description: str
    joint_names: tuple[str, ...]
    det: Callable[[Sequence[float]], float]
    det_rows: tuple[int, ...]
    det_formula: str
    jacobian: Callable[[Sequence[float]], FloatArray] | None = None
    kind: Callable[[Sequence[float]], str] | None = None


UR5_CLOSED_FORM = ClosedForm(
    name="ur5-determinant",
    description="UR5 determinant factorization a2 a3 sin(q3) sin(q5) (a2 c2 + a3 c23 + d5 s234), "
    "a2 = -0.425, a3 = -0.39225, d5 = 0.09465 m; the smallest normalised factor names the "
    "singularity (elbow, wrist, shoulder)",
    joint_names=UR5_JOINTS,
    det=ur5_det,
    det_rows=(0, 1, 2, 3, 4, 5),
    det_formula="det J (6x6) = a2*a3*sin(q3)*sin(q5)*(a2*cos(q2)+a3*cos(q2+q3)+d5*sin(q2+q3+q4))",
    kind=ur5_singularity_kind,
)


def planar_closed_form(l1_m: float, l2_m: float, joint_names: tuple[str, str]) -> ClosedForm:
    """The planar two-link closed form for link lengths ``l1_m``, ``l2_m``."""
    return ClosedForm(
        name="planar-2link",
        description=f"planar two-link arm, l1 = {l1_m:g} m, l2 = {l2_m:g} m: J analytic, "
        "det J_xy = l1 l2 sin q2",
        joint_names=joint_names,
        det=lambda q: planar_det(q, l1_m, l2_m),
        det_rows=(0, 1),
        det_formula=f"det J_xy (rows v_x, v_y) = l1*l2*sin(q2), l1 = {l1_m:g} m, l2 = {l2_m:g} m",
        jacobian=lambda q: planar_jacobian(q, l1_m, l2_m),
    )
