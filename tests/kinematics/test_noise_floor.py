"""The noise floor separates SVD rounding at a rank loss from any measured sigma_min."""

from __future__ import annotations

import math

import numpy as np

from jacolab.kinematics.metrics import DEFAULT_RANK_RTOL
from jacolab.kinematics.noise_floor import (
    SIGMA_NOISE_FLOOR_RTOL,
    at_noise_floor,
    inverse_semi_axis,
)


def test_an_exactly_rank_deficient_matrix_has_its_sigma_min_at_the_floor() -> None:
    rng = np.random.default_rng(12)
    for _ in range(50):
        a = rng.normal(size=(6, 5)) @ rng.normal(size=(5, 7))  # rank 5 of 6, exactly
        sigma = np.linalg.svd(a, compute_uv=False)
        assert at_noise_floor(float(sigma[-1]), float(sigma[0]))
        assert not at_noise_floor(float(sigma[-2]), float(sigma[0]))


def test_zero_and_rounding_are_the_same_rank_loss() -> None:
    assert inverse_semi_axis(0.0, 2.0) == inverse_semi_axis(1e-17, 2.0) == math.inf
    assert inverse_semi_axis(1e-8, 2.0) == 1e8  # a measured value near a singularity
    assert at_noise_floor(0.0, 0.0)  # a zero matrix
    assert SIGMA_NOISE_FLOOR_RTOL < DEFAULT_RANK_RTOL
