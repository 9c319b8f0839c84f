"""The planar two-link worked example: w, sigma, kappa and joint speed by three methods.

At the elbow angles of :data:`jacolab.robot.planar.WORKED_EXAMPLE_ELBOW_DEG`, the closed form,
central finite differences of PyBullet FK and PyBullet's Jacobian are evaluated side by side.
"""

from __future__ import annotations

import math

import numpy as np

from jacolab.crosscheck.finite_diff import FD_STEP_RAD, fd_jacobian
from jacolab.kinematics.closed_forms import ClosedForm
from jacolab.kinematics.metrics import jacobian_metrics
from jacolab.record.crosscheck import WorkedExample, WorkedExampleRow
from jacolab.robot.kinematic import KinematicArm
from jacolab.robot.planar import PLANAR_L1_M, PLANAR_L2_M, WORKED_EXAMPLE_ELBOW_DEG


def worked_example(
    arm: KinematicArm,
    closed_form: ClosedForm,
    q1_rad: float,
    task_speed_mps: float,
    rank_rtol: float,
    fd_tol_linear: float,
    h: float = FD_STEP_RAD,
) -> WorkedExample:
    """The planar elbow table: w, sigma_min/max, kappa, joint speed, by three methods.

    Position rows only (v_x, v_y, v_z; v_z is identically zero, so the singular values are those
    of the 2 x 2 block and ``w = |det J_xy| = l1 l2 |sin q2|``). The analytic and PyBullet ranks use
    ``rank_rtol``; the finite-difference rank counts ``sigma_i > fd_tol_linear``, the resolution of
    float32 FK, so it cannot claim a singular value it cannot measure.
    """
    assert closed_form.jacobian is not None
    limits = arm.limits.velocity_rad_s
    rows: list[WorkedExampleRow] = []
    for deg in WORKED_EXAMPLE_ELBOW_DEG:
        q = np.array([q1_rad, math.radians(deg)])
        arm.set_q(q)
        jacs = {"analytic": closed_form.jacobian(q.tolist()),
                "finite_difference": fd_jacobian(arm, q, h),
                "pybullet": arm.jacobian()}
        for method, jac in jacs.items():
            lin = jac[:3]
            if method == "finite_difference":
                smax = float(np.linalg.svd(lin, compute_uv=False)[0])
                rtol = max(rank_rtol, fd_tol_linear / smax)
                rule = f"sigma_i > {fd_tol_linear:.2g} (finite-difference resolution)"
            else:
                rtol = rank_rtol
                rule = f"sigma_i > {rank_rtol:g} * sigma_max (double precision)"
            m = jacobian_metrics(lin, task_speed=task_speed_mps, velocity_limits_rad_s=limits,
                                 rank_rtol=rtol)
            rows.append(WorkedExampleRow(
                elbow_deg=deg, method=method, w=m.w, sigma_min=m.sigma_min,
                sigma_max=m.sigma_max, kappa=m.kappa, rank=m.rank,
                joint_speed_rad_s=m.demand_rad_s, rank_rule=rule,
            ))
    return WorkedExample(
        l1_m=PLANAR_L1_M, l2_m=PLANAR_L2_M, q1_deg=math.degrees(q1_rad),
        task_speed_mps=task_speed_mps, rows=rows,
        note="Position rows of the tip Jacobian (v_z = 0 identically). w = prod(sigma) = "
        "|det J_xy| = l1*l2*|sin q2|, and sigma_min*sigma_max = w for this 2-joint arm; joint "
        f"speed = {task_speed_mps:g} / sigma_min for {task_speed_mps:g} m/s along the weakest "
        "direction u_min (null: unbounded). At 0 deg the finite differences report the float32 "
        "noise floor, not zero; their rank rule says so.",
    )
