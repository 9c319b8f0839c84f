"""Cartesian velocity controllers: joint velocities from a task Jacobian and a commanded twist.

Every controller is a small pure function of the Jacobian ``J`` (m x n, task units per rad/s), the
commanded twist ``x_dot`` (m task units/s) and its parameters; none keeps state between ticks.
With the thin SVD ``J = U diag(sigma) V^T``:

* ``pinv``: ``q_dot = J^+ x_dot`` (Moore-Penrose; singular values below ``rcond * sigma_max``
  are treated as zero). Exact where ``J`` has full row rank; unbounded as ``sigma_min -> 0``.
* ``dls``: ``q_dot = J^T (J J^T + lambda^2 I)^-1 x_dot = sum_i sigma_i / (sigma_i^2 + lambda^2)
  v_i u_i^T x_dot``. Joint speed per unit task speed is at most ``1 / (2 lambda)``; the price is
  a task residual ``||x_dot - J q_dot||`` along the weak directions. ``lambda = 0`` with full row
  rank is ``pinv``.
* ``dls-adaptive``: ``pinv`` while ``sigma_min >= margin``; below it ``lambda^2 = lambda_max^2
  (1 - (sigma_min / margin)^2)`` (the variable damping of Orocos KDL's
  ``ChainIkSolverVel_wdls``), continuous at the margin (``lambda = 0``) and reaching
  ``lambda_max`` at ``sigma_min = 0``.
* ``scale``: MoveIt Servo's singularity scaling. The twist is multiplied by
  ``s = 1 - (kappa - lower) / (upper - lower)`` for ``lower < kappa < upper`` and by 0 (halt) for
  ``kappa >= upper``, then solved with ``pinv``; ``upper = hard_stop`` when the command moves
  toward the singularity and ``upper = lower + leaving_multiplier * (hard_stop - lower)`` when it
  moves away. Toward or away: take a small step ``J^+ (u_min / 100)`` in joint space, evaluate
  ``kappa`` there; the sign of ``u_min`` that raises ``kappa`` points toward the singularity, and
  the command approaches when its dot product with that direction is positive (MoveIt 2
  ``moveit_servo/src/utils/common.cpp``, ``velocityScalingFactorForSingularity``). Note: MoveIt 2's
  current code halts at ``hard_stop`` in both directions and uses ``upper`` only for the slope;
  this lab follows the looser leaving limit its parameter name describes and says so in the record.

Units: for a 6 x n Jacobian the rows mix m/s and rad/s, so ``sigma``, ``kappa``, ``margin`` and
``lambda`` all depend on the length unit (metres here).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from jacolab.spec.servo import ServoSpec

FloatArray = NDArray[np.float64]

ControllerName = Literal["pinv", "dls", "dls-adaptive", "scale"]
CONTROLLERS: tuple[str, ...] = ("pinv", "dls", "dls-adaptive", "scale")

Status = Literal[
    "pinv", "dls", "damped", "no_warning", "decelerate_approaching", "decelerate_leaving",
    "halt_for_singularity",
]
"""Per-tick controller status: ``pinv``/``dls`` (fixed laws), ``pinv``/``damped`` (adaptive: the
fallback is off/on), ``no_warning``/``decelerate_*``/``halt_for_singularity`` (scale)."""

DEFAULT_RCOND = 1e-10
PROBE_FRACTION = 0.01
"""MoveIt Servo's direction probe: a task step of ``u_min / 100`` (its ``scale = 100``)."""


@dataclass(frozen=True)
class ControlParams:
    """Parameters of every controller (each law reads only its own)."""

    damping: float = 0.05
    margin: float = 0.05
    damping_max: float = 0.1
    lower_kappa: float = 17.0
    hard_stop_kappa: float = 30.0
    leaving_multiplier: float = 2.0
    rcond: float = DEFAULT_RCOND

    @classmethod
    def from_servo(cls, servo: ServoSpec) -> ControlParams:
        """The parameters a servo lab's ``[servo]`` table states."""
        return cls(damping=servo.damping, margin=servo.margin, damping_max=servo.damping_max,
                   lower_kappa=servo.lower_kappa, hard_stop_kappa=servo.hard_stop_kappa,
                   leaving_multiplier=servo.leaving_multiplier, rcond=servo.rcond)


@dataclass(frozen=True)
class ControlOutput:
    """One tick of a controller: joint velocities and what the law did to get them."""

    qd_rad_s: FloatArray
    twist: FloatArray
    """The twist actually inverted: the command times ``scale``."""
    damping: float
    """lambda in use (task units/s per rad/s); 0 for an undamped solve."""
    scale: float
    """Multiplier applied to the commanded twist (1 except for ``scale``)."""
    status: Status
    sigma_min: float
    kappa: float | None
    towards_singularity: bool | None = None
    """scale only: True when the command approaches the singularity, None when not evaluated."""
    sigma: FloatArray | None = None
    """Every singular value of ``J`` (descending), from the tick's one SVD (callers reuse it)."""


def pinv_velocity(
    jacobian: FloatArray, twist: FloatArray, rcond: float = DEFAULT_RCOND
) -> FloatArray:
    """Return ``J^+ x_dot`` (rad/s), the minimum-norm least-squares joint velocity."""
    return np.linalg.pinv(np.asarray(jacobian, dtype=np.float64), rcond=rcond) @ twist


def dls_velocity(jacobian: FloatArray, twist: FloatArray, damping: float) -> FloatArray:
    """Return ``J^T (J J^T + lambda^2 I)^-1 x_dot`` (rad/s) for damping ``lambda >= 0``.

    With ``lambda = 0`` this needs ``J J^T`` invertible (full row rank), where it equals
    :func:`pinv_velocity`.
    """
    jac = np.asarray(jacobian, dtype=np.float64)
    if damping < 0.0 or not math.isfinite(damping):
        raise ValueError(f"damping must be finite and >= 0, got {damping!r}")
    gram = jac @ jac.T + (damping * damping) * np.eye(jac.shape[0])
    return jac.T @ np.linalg.solve(gram, np.asarray(twist, dtype=np.float64))


def adaptive_damping(sigma_min: float, margin: float, damping_max: float) -> float:
    """Return lambda: 0 for ``sigma_min >= margin``, else ``lambda_max sqrt(1 - (s/margin)^2)``."""
    if sigma_min >= margin:
        return 0.0
    ratio = max(sigma_min, 0.0) / margin
    return damping_max * math.sqrt(1.0 - ratio * ratio)


def singularity_scale(
    kappa: float | None,
    towards: bool,
    lower: float,
    hard_stop: float,
    leaving_multiplier: float,
) -> tuple[float, Status]:
    """MoveIt Servo's twist multiplier for condition number ``kappa`` (None: unbounded).

    ``upper = hard_stop`` when ``towards``, else ``lower + leaving_multiplier (hard_stop -
    lower)``. Returns ``(1, no_warning)`` for ``kappa <= lower``; ``(1 - (kappa - lower) / (upper
    - lower), decelerate_*)`` for ``lower < kappa < upper``; ``(0, halt_for_singularity)`` above.
    """
    upper = hard_stop if towards else lower + leaving_multiplier * (hard_stop - lower)
    k = math.inf if kappa is None else kappa
    if k <= lower:
        return 1.0, "no_warning"
    if k < upper:
        status: Status = "decelerate_approaching" if towards else "decelerate_leaving"
        return 1.0 - (k - lower) / (upper - lower), status
    return 0.0, "halt_for_singularity"


_Svd = tuple[FloatArray, FloatArray, FloatArray]


def _svd_full(jac: FloatArray) -> _Svd:
    u, sigma, vt = np.linalg.svd(jac, full_matrices=False)
    return u, sigma, vt


def _svd_summary(svd: _Svd, rcond: float) -> tuple[FloatArray, FloatArray, float | None]:
    u, raw, _ = svd
    sigma = raw + 0.0  # an exactly zero singular value as +0, never LAPACK's -0.0
    s_min = float(sigma[-1])
    kappa = float(sigma[0]) / s_min if s_min > rcond * float(sigma[0]) else None
    return u, sigma, kappa


def _svd(jac: FloatArray, rcond: float) -> tuple[FloatArray, FloatArray, float | None]:
    return _svd_summary(_svd_full(jac), rcond)


def _pinv_from_svd(svd: _Svd, twist: FloatArray, rcond: float) -> FloatArray:
    """``J^+ x_dot`` from ``J``'s thin SVD: the very operations of ``np.linalg.pinv`` (same
    cutoff, same products), so bit-identical to :func:`pinv_velocity` without a second SVD."""
    u, s, vt = svd
    large = s > rcond * np.max(s)
    inv = np.divide(1.0, s, where=large, out=np.zeros_like(s))
    return np.matmul(vt.T, inv[:, np.newaxis] * u.T) @ twist


def moving_towards_singularity(
    jacobian: FloatArray,
    twist: FloatArray,
    next_jacobian: Callable[[FloatArray], FloatArray],
    rcond: float = DEFAULT_RCOND,
    svd: _Svd | None = None,
) -> bool:
    """True when ``twist`` has a positive component along the direction that raises ``kappa``.

    ``next_jacobian(dq)`` returns the Jacobian after the joint step ``dq`` (rad) from the current
    state; the probe step is ``dq = J^+ (u_min / 100)`` (see the module docstring). ``svd``:
    ``J``'s thin SVD when the caller has it (not computed again).
    """
    jac = np.asarray(jacobian, dtype=np.float64)
    full = _svd_full(jac) if svd is None else svd
    u, _, kappa = _svd_summary(full, rcond)
    u_min = u[:, -1]
    dq = _pinv_from_svd(full, PROBE_FRACTION * u_min, rcond)
    _, _, kappa_next = _svd(np.asarray(next_jacobian(dq), dtype=np.float64), rcond)
    k_now = math.inf if kappa is None else kappa
    k_next = math.inf if kappa_next is None else kappa_next
    towards = u_min if k_next > k_now else -u_min
    return bool(float(towards @ twist) > 0.0)


def control(
    name: str,
    jacobian: FloatArray,
    twist: FloatArray,
    params: ControlParams,
    next_jacobian: Callable[[FloatArray], FloatArray] | None = None,
) -> ControlOutput:
    """Run controller ``name`` (one of :data:`CONTROLLERS`) for one tick.

    ``next_jacobian`` is needed by ``scale`` only (its direction probe).
    """
    jac = np.asarray(jacobian, dtype=np.float64)
    x_dot = np.asarray(twist, dtype=np.float64)
    full = _svd_full(jac)  # the tick's one SVD: sigma, kappa and every pinv come from it
    _, sigma, kappa = _svd_summary(full, params.rcond)
    s_min = float(sigma[-1])
    if name == "pinv":
        qd = _pinv_from_svd(full, x_dot, params.rcond)
        return ControlOutput(qd, x_dot, 0.0, 1.0, "pinv", s_min, kappa, sigma=sigma)
    if name == "dls":
        qd = dls_velocity(jac, x_dot, params.damping)
        return ControlOutput(qd, x_dot, params.damping, 1.0, "dls", s_min, kappa, sigma=sigma)
    if name == "dls-adaptive":
        lam = adaptive_damping(s_min, params.margin, params.damping_max)
        if lam == 0.0:
            qd = _pinv_from_svd(full, x_dot, params.rcond)
            return ControlOutput(qd, x_dot, 0.0, 1.0, "pinv", s_min, kappa, sigma=sigma)
        qd = dls_velocity(jac, x_dot, lam)
        return ControlOutput(qd, x_dot, lam, 1.0, "damped", s_min, kappa, sigma=sigma)
    if name == "scale":
        if next_jacobian is None:
            raise ValueError("the scale controller needs next_jacobian for its direction probe")
        towards = (True if kappa is None
                   else moving_towards_singularity(jac, x_dot, next_jacobian, params.rcond,
                                                   svd=full))
        factor, status = singularity_scale(kappa, towards, params.lower_kappa,
                                           params.hard_stop_kappa, params.leaving_multiplier)
        scaled = factor * x_dot
        qd = (_pinv_from_svd(full, scaled, params.rcond) if factor > 0.0
              else np.zeros(jac.shape[1]))
        return ControlOutput(qd, scaled, 0.0, factor, status, s_min, kappa, towards,
                             sigma=sigma)
    raise ValueError(f"unknown controller {name!r}; valid: {', '.join(CONTROLLERS)}")
