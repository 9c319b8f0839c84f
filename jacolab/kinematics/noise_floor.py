"""The noise floor of a computed singular value, and the force-ellipse semi-axis ``1/sigma``.

A singular value is computed with a backward error of about ``c * eps * sigma_max`` (``eps =
2.2e-16``, ``c`` a small multiple of the matrix size): LAPACK's SVD returns the exact singular
values of ``J + E`` with ``|E|_2 <= c eps |J|_2``. At an exact rank loss the computed ``sigma_min``
is therefore rounding, not a measurement: 0.0 with one BLAS kernel, 1e-17 with another (both seen
on the UR5's straight elbow). Anything at or below ``SIGMA_NOISE_FLOOR_RTOL * sigma_max`` is that
rounding, and code that would divide by it (the force ellipse's ``1/sigma``, a demand
``speed/sigma``) must treat it as **rank lost** (unbounded), the same on every machine.

The floor sits two decades below the rank rule's default
(:data:`jacolab.kinematics.metrics.DEFAULT_RANK_RTOL`, 1e-10, a lab setting): it is not a
threshold to tune but the level below which the digits carry no information.
"""

from __future__ import annotations

import math

SIGMA_NOISE_FLOOR_RTOL = 1e-12
"""Relative noise floor of a singular value: ``sigma <= 1e-12 * sigma_max`` is rounding.

``c * eps`` is about 1e-15 for the 6 x 7 Jacobians here; 1e-12 leaves three decades for ``c`` and
for the rounding of the Jacobian itself (PyBullet and Pinocchio agree to ~1e-16 per entry), and
stays four decades below the smallest sigma_min a 1 kHz sweep measures before an exact
singularity (above 1e-8).
"""


def at_noise_floor(sigma: float, sigma_max: float) -> bool:
    """True when ``sigma`` is at or below the noise floor of a matrix whose largest singular
    value is ``sigma_max`` (module docstring); a zero matrix (``sigma_max = 0``) is all floor."""
    return not sigma > SIGMA_NOISE_FLOOR_RTOL * sigma_max


def inverse_semi_axis(sigma: float, sigma_max: float) -> float:
    """``1 / sigma``, the force-ellipse semi-axis (N or N m per N m of joint torque) dual to the
    velocity semi-axis ``sigma``; ``inf`` (unbounded: rank lost) when ``sigma`` is at the noise
    floor, so 0.0 and 1e-17 give the same answer."""
    return math.inf if at_noise_floor(sigma, sigma_max) else 1.0 / sigma
