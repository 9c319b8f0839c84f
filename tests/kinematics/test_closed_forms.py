"""Closed forms: the planar Jacobian against its own forward kinematics, the UR5 determinant
against PyBullet, and the singularity kind named at exactly singular UR5 postures."""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pytest

from jacolab.kinematics.closed_forms import (
    UR5_A2_M,
    UR5_A3_M,
    UR5_D5_M,
    planar_det,
    planar_jacobian,
    ur5_det,
    ur5_factors,
    ur5_singularity_kind,
)
from jacolab.kinematics.metrics import jacobian_metrics
from jacolab.robot.kinematic import KinematicArm
from jacolab.robot.sources import PRESETS, resolve_urdf

L1, L2 = 0.5, 0.4


def _planar_tip(q: np.ndarray) -> np.ndarray:
    return np.array([L1 * math.cos(q[0]) + L2 * math.cos(q[0] + q[1]),
                     L1 * math.sin(q[0]) + L2 * math.sin(q[0] + q[1])])


def test_planar_jacobian_is_the_derivative_of_its_forward_kinematics() -> None:
    rng = np.random.default_rng(1)
    h = 1e-6  # double-precision FK: the step can be small
    for q in rng.uniform(-math.pi, math.pi, size=(20, 2)):
        jac = planar_jacobian(q, L1, L2)
        for i in range(2):
            e = np.zeros(2)
            e[i] = h
            fd = (_planar_tip(q + e) - _planar_tip(q - e)) / (2 * h)
            assert np.allclose(jac[:2, i], fd, atol=1e-8)
        assert np.array_equal(jac[5], [1.0, 1.0])
        assert not jac[2:5].any()


def test_planar_det_and_manipulability_identities() -> None:
    rng = np.random.default_rng(2)
    for q in rng.uniform(-math.pi, math.pi, size=(20, 2)):
        jac = planar_jacobian(q, L1, L2)
        assert math.isclose(np.linalg.det(jac[:2]), planar_det(q, L1, L2), abs_tol=1e-15)
        sigma = np.linalg.svd(jac[:3], compute_uv=False)
        w = L1 * L2 * abs(math.sin(q[1]))
        assert math.isclose(float(np.prod(sigma)), w, rel_tol=1e-12, abs_tol=1e-15)
        assert math.isclose(sigma[0] * sigma[-1], w, rel_tol=1e-12, abs_tol=1e-15)


@pytest.fixture(scope="module")
def ur5() -> Iterator[KinematicArm]:
    preset = PRESETS["ur5"]
    arm = KinematicArm(resolve_urdf(preset.urdf), preset.tool_link)
    yield arm
    arm.close()


def test_ur5_det_factorization_matches_pybullet(ur5: KinematicArm) -> None:
    rng = np.random.default_rng(3)
    for q in rng.uniform(-math.pi, math.pi, size=(20, 6)):
        ur5.set_q(q)
        assert math.isclose(np.linalg.det(ur5.jacobian()), ur5_det(q), abs_tol=1e-12)


def _shoulder_singular() -> np.ndarray:
    """q2, q3 with a2 c2 + a3 c23 = 0, then q4 with s234 = 0: the shoulder factor vanishes."""
    q2 = -0.5
    q23 = math.acos(-UR5_A2_M * math.cos(q2) / UR5_A3_M)
    q3 = q23 - q2
    return np.array([0.3, q2, q3, -q23, 1.0, 0.2])


SINGULAR = {
    "elbow": np.array([0.3, -1.0, 0.0, -1.2, 1.1, 0.2]),
    "wrist": np.array([0.3, -1.0, 1.4, -1.2, 0.0, 0.2]),
    "shoulder": _shoulder_singular(),
}


@pytest.mark.parametrize("kind", sorted(SINGULAR))
def test_ur5_exactly_singular_postures_are_rank_5_and_named(ur5: KinematicArm, kind: str) -> None:
    q = SINGULAR[kind]
    factors = ur5_factors(q)
    assert abs(factors[kind]) < 1e-12
    assert all(abs(v) > 0.05 for k, v in factors.items() if k != kind)
    ur5.set_q(q)
    m = jacobian_metrics(ur5.jacobian(), task_speed=0.1,
                         velocity_limits_rad_s=ur5.limits.velocity_rad_s)
    assert m.rank == 5
    assert ur5_singularity_kind(q) == kind
    assert abs(ur5_det(q)) < 1e-12


def test_ur5_shoulder_factor_is_normalised() -> None:
    scale = abs(UR5_A2_M) + abs(UR5_A3_M) + abs(UR5_D5_M)
    rng = np.random.default_rng(4)
    for q in rng.uniform(-math.pi, math.pi, size=(50, 6)):
        f = ur5_factors(q)
        assert all(-1.0 <= v <= 1.0 for v in f.values())
        assert math.isclose(f["shoulder"] * scale * UR5_A2_M * UR5_A3_M * f["elbow"] * f["wrist"],
                            ur5_det(q), abs_tol=1e-15)
