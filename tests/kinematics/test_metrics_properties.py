"""Properties of the SVD metrics on random Jacobians (hypothesis), checked against numpy.

Every expected value is computed independently here (``det``, ``matrix_rank``, a rotated copy,
a duplicated column), never taken from the code under test.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from jacolab.kinematics.metrics import DEFAULT_RANK_RTOL, jacobian_metrics

SETTINGS = settings(max_examples=60, deadline=None)
entries = st.floats(-2.0, 2.0, allow_nan=False, allow_infinity=False)


@st.composite
def wide_jacobians(draw: st.DrawFn) -> np.ndarray:
    """m x n with m <= n (task rows no more than joints), m in {2, 3, 6}."""
    m = draw(st.sampled_from([2, 3, 6]))
    n = draw(st.integers(m, 7))
    return draw(arrays(np.float64, (m, n), elements=entries))


@st.composite
def low_rank(draw: st.DrawFn) -> np.ndarray:
    """m x n of rank r <= min(m, n) (a product of m x r and r x n factors)."""
    m, n = draw(st.integers(2, 6)), draw(st.integers(2, 7))
    r = draw(st.integers(1, min(m, n)))
    a = draw(arrays(np.float64, (m, r), elements=entries))
    b = draw(arrays(np.float64, (r, n), elements=entries))
    return a @ b


@st.composite
def rotations(draw: st.DrawFn) -> np.ndarray:
    """A rotation matrix from a random non-degenerate quaternion."""
    q = np.array(draw(st.lists(st.floats(-1, 1), min_size=4, max_size=4)))
    assume(np.linalg.norm(q) > 0.1)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def _metrics(jac: np.ndarray):
    return jacobian_metrics(jac, task_speed=0.1, velocity_limits_rad_s=np.full(jac.shape[1], 3.0))


@SETTINGS
@given(wide_jacobians())
def test_w_is_product_of_sigma_and_sqrt_det_jjt(jac: np.ndarray) -> None:
    got = _metrics(jac)
    assume(got.sigma_max > 1e-3 and got.kappa is not None and got.kappa < 1e4)
    det = float(np.linalg.det(jac @ jac.T))
    assert math.isclose(got.w, float(np.prod(got.sigma)), rel_tol=1e-12)
    assert math.isclose(got.w, math.sqrt(det), rel_tol=1e-8)


@SETTINGS
@given(low_rank())
def test_kappa_at_least_one_and_rank_matches_numpy(jac: np.ndarray) -> None:
    got = _metrics(jac)
    assume(got.sigma_max > 0)
    if got.kappa is not None:
        assert got.kappa >= 1.0
        assert math.isclose(got.kappa, got.sigma_max / got.sigma_min, rel_tol=1e-12)
    expected = int(np.linalg.matrix_rank(jac, tol=DEFAULT_RANK_RTOL * got.sigma_max))
    assert got.rank == expected
    assert (got.kappa is None) == (got.rank < min(jac.shape))


@SETTINGS
@given(arrays(np.float64, (6, 6), elements=entries), rotations())
def test_sigma_invariant_under_blockdiag_rotation(jac: np.ndarray, rot: np.ndarray) -> None:
    block = np.zeros((6, 6))
    block[:3, :3] = rot
    block[3:, 3:] = rot
    a, b = _metrics(jac), _metrics(block @ jac)
    scale = max(a.sigma_max, 1e-300)
    np.testing.assert_allclose(b.sigma, a.sigma, rtol=0, atol=1e-12 * scale)


@SETTINGS
@given(st.integers(2, 6).flatmap(lambda n: st.tuples(
    arrays(np.float64, (6, n), elements=entries), st.integers(0, n - 1), st.integers(1, n - 1))))
def test_duplicated_column_gives_sigma_min_zero(case: tuple[np.ndarray, int, int]) -> None:
    jac, src, shift = case
    dst = (src + shift) % jac.shape[1]
    jac = jac.copy()
    jac[:, dst] = jac[:, src]
    got = _metrics(jac)
    assume(got.sigma_max > 1e-3)
    assert got.sigma_min <= 1e-14 * got.sigma_max
    assert got.kappa is None and got.demand_rad_s is None and got.saturated


@SETTINGS
@given(wide_jacobians())
def test_singular_pair_and_demand(jac: np.ndarray) -> None:
    got = _metrics(jac)
    assume(got.kappa is not None and got.sigma_min > 1e-6)
    np.testing.assert_allclose(jac @ got.v_min, got.sigma_min * got.u_min, atol=1e-10)
    assert math.isclose(got.demand_rad_s or 0.0, 0.1 / got.sigma_min, rel_tol=1e-12)
    assert got.u_min[np.argmax(np.abs(got.u_min))] > 0
