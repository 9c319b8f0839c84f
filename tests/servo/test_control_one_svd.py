"""The controllers invert from the tick's one SVD: bit-identical to ``np.linalg.pinv``."""

from __future__ import annotations

import numpy as np

from jacolab.servo.control import (
    ControlParams,
    _pinv_from_svd,
    _svd_full,
    control,
    pinv_velocity,
)


def test_pinv_from_the_svd_is_bit_identical_to_numpy_pinv() -> None:
    rng = np.random.default_rng(7)
    for i in range(3000):
        jac = rng.normal(size=(6, 7)) * 0.4
        if i % 3 == 0:
            jac[:, 3] = jac[:, 2] * (1.0 + 1e-9 * rng.normal())  # nearly singular
        if i % 5 == 0:
            jac[5] = jac[4]  # rank deficient
        x = rng.normal(size=6)
        for rcond in (1e-10, 1e-3):
            assert np.array_equal(_pinv_from_svd(_svd_full(jac), x, rcond),
                                  pinv_velocity(jac, x, rcond))


def test_control_reports_every_singular_value() -> None:
    jac = np.random.default_rng(8).normal(size=(6, 7))
    for name in ("pinv", "dls", "dls-adaptive", "scale"):
        out = control(name, jac, np.ones(6), ControlParams(), next_jacobian=lambda dq: jac)
        assert out.sigma is not None
        assert np.array_equal(out.sigma, np.linalg.svd(jac, full_matrices=False)[1])
        assert out.sigma_min == out.sigma[-1]
