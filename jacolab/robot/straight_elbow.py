"""The elbow of a custom arm: which joints may be one, and the angle at which it is straight.

**Joint types.** Only a revolute or continuous joint can be the elbow (its sweep is an angle);
:func:`check_elbow_joint` refuses a prismatic one, naming its type, and a mimic joint (one that
follows another joint in the URDF), naming the joint it follows.

**Straight elbow.** Define, along the arm's chain (``KinematicArm.joint_names``), for the elbow
joint ``e``: the *shoulder* point lies on the axis of joint ``e - 1``, where it comes nearest the
axis of joint ``e - 2`` (the shoulder centre: on the Panda, joint 3's axis runs along the upper
arm and meets joint 2's at the shoulder); the *wrist* point on the axis of joint ``e + 1``,
nearest the axis of joint ``e + 2`` (the wrist centre). Without such a neighbour, or with
parallel axes, the point is the joint's frame origin (the tool link's origin when the elbow is
the last arm joint). A point on a joint's axis does not move when that joint turns, so the
shoulder-to-wrist distance ``d(q_e)`` is a function of the elbow angle alone. The elbow is
*straight* (the arm fully extended: shoulder, elbow and wrist centre in line) where ``d`` is
largest. :func:`find_straight_elbow` finds that angle on the loaded model, within the elbow's
URDF limits (one turn for a continuous joint): on the Panda it gives
``-(atan(a/d3) + atan(a/d5)) = -26.757 deg``. Presets keep their own stated angle.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from jacolab.errors import RobotModelError
from jacolab.robot.kinematic import KinematicArm

FloatArray = NDArray[np.float64]

ELBOW_TYPES = ("revolute", "continuous")
GRID_POINTS = 721
DIGITS_DEG = 9
"""The found angle is rounded to 1e-9 deg (the fit is exact to ~1e-12 deg in double precision),
so an elbow straight at 0 is found at exactly 0."""


def check_elbow_joint(arm: KinematicArm, elbow: str) -> None:
    """Refuse an elbow joint that is not revolute or continuous, or that is a mimic joint (it
    follows another joint in the URDF), with a RobotModelError (exit 2)."""
    kind = arm.joint_types[arm.joint_index(elbow)]
    if kind not in ELBOW_TYPES:
        revolute = [n for n, t in zip(arm.joint_names, arm.joint_types, strict=True)
                    if t in ELBOW_TYPES]
        raise RobotModelError(
            f"The elbow joint {elbow!r} is {kind}, but an elbow must be revolute or continuous "
            f"(its sweep is an angle in degrees). Revolute joints of this arm: "
            f"{', '.join(revolute) or '(none)'}."
        )
    followed = arm.mimics.get(elbow)
    if followed is not None:
        free = [n for n, t in zip(arm.joint_names, arm.joint_types, strict=True)
                if t in ELBOW_TYPES and n not in arm.mimics]
        raise RobotModelError(
            f"The elbow joint {elbow!r} is a mimic joint (its URDF <mimic joint={followed!r}> "
            f"makes it follow {followed!r}), so it cannot be swept on its own: the robot cannot "
            "make that motion, and PyBullet, which ignores <mimic>, would describe it anyway. "
            f"Choose a joint that is not a mimic: {', '.join(free) or '(none)'}."
        )


@dataclass(frozen=True)
class StraightElbow:
    """The elbow angle of largest shoulder-to-wrist distance, and how it was found."""

    angle_rad: float
    distance_m: float
    shoulder_frame: str
    wrist_frame: str
    method: str


def _axis_centre(p_a: FloatArray, u_a: FloatArray, p_b: FloatArray, u_b: FloatArray
                 ) -> float:
    """Signed distance along line ``a`` (point ``p_a``, unit direction ``u_a``) of its point
    closest to line ``b``; 0 (the point ``p_a`` itself) when the lines are parallel."""
    w = p_a - p_b
    b = float(u_a @ u_b)
    denom = 1.0 - b * b
    if denom < 1e-12:
        return 0.0
    return float((b * (u_b @ w) - (u_a @ w)) / denom)


def _axis(jac: FloatArray, j: int, kind: str) -> FloatArray | None:
    """World direction of arm joint ``j``'s axis (the angular column of a revolute joint's
    Jacobian column), or None for a prismatic joint (no angular column)."""
    if kind == "prismatic":
        return None
    u = np.asarray(jac[3:, j], dtype=np.float64)
    n = float(np.linalg.norm(u))
    return u / n if n > 0 else None


def _centres(arm: KinematicArm, model: object, e: int, q: FloatArray
             ) -> tuple[float, float, str, str]:
    """Where on their axes the shoulder and wrist points lie: ``(s_shoulder, s_wrist,
    shoulder description, wrist description)``, ``s`` the signed distance (m) from the joint
    frame origin along its axis, measured at posture ``q`` (the points are fixed on the links,
    so the result does not depend on ``q``)."""
    names, types, dof = arm.joint_names, arm.joint_types, arm.dof
    jac = model.jacobian(q.tolist())  # type: ignore[attr-defined]

    def centre(j: int, other: int) -> tuple[float, str]:
        if not 0 <= other < dof:
            return 0.0, f"the frame origin of {names[j]}"
        u_j, u_o = _axis(jac, j, types[j]), _axis(jac, other, types[other])
        if u_j is None or u_o is None:
            return 0.0, f"the frame origin of {names[j]}"
        p_j, p_o = model.joint_positions(q.tolist(), [names[j], names[other]])  # type: ignore[attr-defined]
        s = _axis_centre(p_j, u_j, p_o, u_o)
        if abs(s) < 1e-12:
            return 0.0, f"the frame origin of {names[j]} (on the {names[other]} axis)"
        return s, (f"the point of the {names[j]} axis nearest the {names[other]} axis "
                   f"({s:+.4g} m from its frame origin)")

    s_sh, what_sh = centre(e - 1, e - 2)
    if e + 1 < dof:
        s_w, what_w = centre(e + 1, e + 2)
    else:
        s_w, what_w = 0.0, f"the origin of the tool link {arm.tool_link}"
    return s_sh, s_w, what_sh, what_w


def shoulder_wrist_distance(
    arm: KinematicArm, elbow: str, angles_rad: Sequence[float] | FloatArray,
    posture_rad: FloatArray | None = None,
) -> FloatArray:
    """``d(q_e)`` (m) at each elbow angle, other joints at ``posture_rad`` (default zeros).

    The shoulder point lies on the axis of the joint before the elbow, where it comes nearest
    the axis of the joint before that (the shoulder centre; the joint's frame origin when there
    is none, or the axes are parallel); the wrist point on the axis of the joint after the elbow,
    nearest the axis of the joint after that (the wrist centre; the tool link's origin when the
    elbow is the last joint). Points on a joint's axis do not move with that joint, so ``d``
    depends on the elbow angle alone. Frame positions and axes come from Pinocchio's forward
    kinematics of the same URDF file (double precision; PyBullet's link positions are single
    precision)."""
    return _distance(arm, elbow, angles_rad, posture_rad)[0]


def _distance(
    arm: KinematicArm, elbow: str, angles_rad: Sequence[float] | FloatArray,
    posture_rad: FloatArray | None = None,
) -> tuple[FloatArray, str, str]:
    """:func:`shoulder_wrist_distance` and the descriptions of its shoulder and wrist points."""
    from jacolab.robot.engines import open_frame_jacobian

    e = arm.joint_index(elbow)
    if e == 0:
        raise RobotModelError(
            f"The elbow {elbow!r} is the first joint of the chain; a straight elbow needs a joint "
            "before it (the shoulder). Give --straight-elbow DEG."
        )
    model = open_frame_jacobian(arm.urdf_path, arm.tool_link, arm.joint_names)
    q = np.zeros(arm.dof) if posture_rad is None else np.array(posture_rad, dtype=np.float64)
    s_sh, s_w, what_sh, what_w = _centres(arm, model, e, q)
    last = e + 1 >= arm.dof
    frames = [arm.joint_names[e - 1], arm.tool_link if last else arm.joint_names[e + 1]]
    out = np.empty(len(angles_rad))
    for i, a in enumerate(angles_rad):
        q[e] = a
        shoulder, wrist = model.joint_positions(q.tolist(), frames)
        if s_sh or s_w:
            jac = model.jacobian(q.tolist())
            u_sh = _axis(jac, e - 1, arm.joint_types[e - 1])
            if s_sh and u_sh is not None:
                shoulder = shoulder + s_sh * u_sh
            if s_w and not last:
                u_w = _axis(jac, e + 1, arm.joint_types[e + 1])
                if u_w is not None:
                    wrist = wrist + s_w * u_w
        out[i] = float(np.linalg.norm(wrist - shoulder))
    return out, what_sh, what_w


def find_straight_elbow(
    arm: KinematicArm, elbow: str, posture_rad: FloatArray | None = None
) -> StraightElbow:
    """The elbow angle (rad) maximising the shoulder-to-wrist distance (module docstring).

    The wrist frame origin turns on a circle about the elbow axis while the shoulder stays put,
    so ``d^2(q) = A + B cos q + C sin q`` exactly. ``d`` is sampled at :data:`GRID_POINTS` angles
    over the limits (Pinocchio forward kinematics, double precision), ``A, B, C`` fitted by least
    squares, and the maximiser ``atan2(C, B)`` taken when it lies inside the limits
    (else the better limit). The fit's largest residual is reported, and the grid's own argmax
    must agree with the fit to within two grid steps, or RobotModelError is raised.
    """
    check_elbow_joint(arm, elbow)
    e = arm.joint_index(elbow)
    lo, hi = float(arm.limits.lower_rad[e]), float(arm.limits.upper_rad[e])
    limited = lo < hi
    if not limited:
        lo, hi = -math.pi, math.pi
    grid = np.linspace(lo, hi, GRID_POINTS)
    d, what_sh, what_w = _distance(arm, elbow, grid, posture_rad)
    basis = np.column_stack([np.ones_like(grid), np.cos(grid), np.sin(grid)])
    coef, *_ = np.linalg.lstsq(basis, d**2, rcond=None)
    residual = float(np.max(np.abs(basis @ coef - d**2)))
    names = arm.joint_names
    wrist = names[e + 1] if e + 1 < arm.dof else f"tool link {arm.tool_link}"
    if math.hypot(coef[1], coef[2]) <= 1e3 * max(residual, 1e-12):
        on_axis = (f" The {wrist} frame origin lies on the {elbow} axis, so {elbow} only turns "
                   "it: choose a tool link beyond the elbow (or add a fixed tool frame offset "
                   "from it in the URDF)." if e + 1 >= arm.dof else "")
        raise RobotModelError(
            f"The shoulder-to-wrist distance of {names[e - 1]} to {wrist} does not change with "
            f"{elbow} (range {d.max() - d.min():.3g} m): it has no straight angle.{on_axis} "
            "Or give --straight-elbow DEG.")
    peak = math.atan2(coef[2], coef[1])
    peak = math.radians(round(math.degrees(peak), DIGITS_DEG)) + 0.0
    # the representative of the peak angle nearest the middle of the range
    mid = (lo + hi) / 2.0
    peak += 2.0 * math.pi * round((mid - peak) / (2.0 * math.pi))
    inside = lo <= peak <= hi
    if not inside:
        ends = shoulder_wrist_distance(arm, elbow, [lo, hi], posture_rad)
        peak = lo if ends[0] >= ends[1] else hi
    step = (hi - lo) / (GRID_POINTS - 1)
    k = int(np.argmax(d))
    if abs(grid[k] - peak) > 2.0 * step and abs(abs(grid[k] - peak) - 2 * math.pi) > 2 * step:
        raise RobotModelError(
            f"The straight angle of {elbow} fitted at {math.degrees(peak):.4g} deg disagrees with "
            f"the sampled maximum at {math.degrees(grid[k]):.4g} deg; give --straight-elbow DEG.")
    where = "inside the limits" if inside else "outside the limits, so the nearer limit is used"
    span = f"[{math.degrees(lo):.4g}, {math.degrees(hi):.4g}] deg" + (
        "" if limited else " (continuous joint: one turn)")
    return StraightElbow(
        angle_rad=float(peak),
        distance_m=float(math.sqrt(max(coef[0] + math.hypot(coef[1], coef[2]), 0.0)))
        if inside else float(d.max()),
        shoulder_frame=names[e - 1], wrist_frame=wrist,
        method=f"the model's geometry (Pinocchio forward kinematics of the loaded URDF): the "
        f"{elbow} angle of full extension, maximising the distance from the shoulder ({what_sh})"
        f" to the wrist ({what_w}), "
        f"d^2 = A + B cos q + C sin q fitted to {GRID_POINTS} samples over {span} "
        f"(max residual {residual:.2g} m^2); maximum {where}",
    )
