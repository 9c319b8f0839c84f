"""The node's controller tick without per-tick allocation: bit-identical to
:func:`jacolab.servo.control.control` on the same Jacobian and twist.

:func:`~jacolab.servo.control.control` is written for clarity and allocates a dozen small
arrays a tick, goes through ``np.linalg``'s wrappers (argument checks, an ``np.errstate`` context
each call) and builds a :class:`~jacolab.servo.control.ControlOutput`. On a 6 x 7 Jacobian that
overhead is most of the tick. :class:`ControllerTick` does the same operations in the same order
into buffers allocated once:

* the Jacobian: :meth:`jacolab.robot.mujoco_model.MujocoArm.jacobian_into` (``mj_kinematics``,
  ``mj_comPos``, ``mj_jacSite`` into kept buffers);
* one thin SVD through numpy's own LAPACK gufunc (``gesdd``, the routine ``np.linalg.svd``
  calls) with ``out=`` buffers, without the wrapper: bit-identical to ``np.linalg.svd``;
* the law: the pseudoinverse from that SVD (the operations of ``np.linalg.pinv``, as
  :func:`~jacolab.servo.control._pinv_from_svd`) or the damped solve ``J^T (J J^T + lambda^2
  I)^-1 x_dot`` through numpy's ``solve1`` gufunc (as ``np.linalg.solve``), each with ``out=``;
* a non-finite guard, the clip to the velocity limits (``maximum`` then ``minimum``, what
  ``np.clip`` computes) and the command written into MuJoCo's ``ctrl``.

The wrappers' error handling is replaced by the loop's own: a tick runs inside one
``np.errstate(all="ignore")`` (:meth:`ControllerTick.errstate`), and a non-finite command (an
SVD that did not converge gives NaNs) is zeroed, as the node always did. ``scale`` (MoveIt
Servo's scaling) needs a second Jacobian and SVD for its direction probe; that probe goes
through :func:`~jacolab.servo.control.moving_towards_singularity` (allocating), the rest as above.
``tests/live/test_tick.py`` checks every controller against ``control`` bit for bit.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from jacolab.servo.control import (
    ControlParams,
    Status,
    adaptive_damping,
    moving_towards_singularity,
    singularity_scale,
)

FloatArray = NDArray[np.float64]


def _public_svd(a: FloatArray, *, out: tuple[FloatArray, FloatArray, FloatArray],
                signature: str) -> None:
    """``np.linalg.svd(a, full_matrices=False)`` into ``out`` (the same LAPACK call)."""
    u, s, vt = np.linalg.svd(a, full_matrices=False)
    out[0][...], out[1][...], out[2][...] = u, s, vt


def _public_solve(a: FloatArray, b: FloatArray, *, out: FloatArray, signature: str) -> None:
    """``np.linalg.solve(a, b)`` into ``out`` (the same LAPACK call)."""
    out[...] = np.linalg.solve(a, b)


def _gufuncs() -> tuple[Any, Any]:
    """numpy's thin-SVD and one-right-hand-side solve gufuncs (what ``np.linalg.svd`` and
    ``np.linalg.solve`` call), from its private ``_umath_linalg``; the public wrappers (same
    results, a few microseconds more a tick) where a numpy release no longer has them."""
    try:
        from numpy.linalg import _umath_linalg

        return _umath_linalg.svd_s, _umath_linalg.solve1
    except (ImportError, AttributeError):
        return _public_svd, _public_solve


class ControllerTick:
    """One controller tick on preallocated buffers (module docstring).

    ``plant`` is the :class:`~jacolab.robot.mujoco_plant.MujocoPlant`, ``model`` the
    :class:`~jacolab.robot.mujoco_model.MujocoArm` whose ``mj_jacSite`` is the Jacobian,
    ``limits`` the joint velocity limits (rad/s) the command is clipped to. After :meth:`run`:
    :attr:`q`, :attr:`qd` (measured), :attr:`sigma` (every singular value, descending),
    :attr:`s_min`, :attr:`kappa` (None past ``rcond``), :attr:`status`, :attr:`damping`,
    :attr:`scale`, :attr:`qd_cmd` (the law's output) and :attr:`sent` (clipped, commanded).
    """

    def __init__(self, plant: Any, model: Any, controller: str, params: ControlParams,
                 limits: FloatArray) -> None:
        from jacolab.spec.servo import check_controller

        check_controller(controller)
        self._svd, self._solve = _gufuncs()
        self.controller = controller
        self.params = params
        self._plant, self._model = plant, model
        n = model.dof
        self.limits = np.array(limits, dtype=np.float64)
        self._neg_limits = -self.limits
        self.q = np.zeros(n)
        self.qd = np.zeros(n)
        self.twist = np.zeros(6)
        # column-major, as MujocoArm.jacobian() returns it: J J^T takes the same BLAS path
        # (the layout changes the rounding of the damped solve's Gram matrix)
        self.jac = np.zeros((6, n), order="F")
        self._jac_t = self.jac.T
        self._u = np.zeros((6, 6))
        self._s = np.zeros(6)
        self._vt = np.zeros((6, n))
        self._u_t, self._vt_t = self._u.T, self._vt.T
        self.sigma = np.zeros(6)
        self._inv = np.zeros(6)
        self._inv_col = self._inv[:, np.newaxis]
        self._m66 = np.zeros((6, 6))
        self._pinv = np.zeros((n, 6))
        self._gram = np.zeros((6, 6))
        self._gram_diag = np.lib.stride_tricks.as_strided(
            self._gram, shape=(6,), strides=(7 * self._gram.itemsize,))
        self._y = np.zeros(6)
        self._scaled = np.zeros(6)
        self.qd_cmd = np.zeros(n)
        self.sent = np.zeros(n)
        self.s_min = math.nan
        self.kappa: float | None = None
        self.status: Status = "pinv"
        self.damping = 0.0
        self.scale = 1.0

    @staticmethod
    def errstate() -> Any:
        """The floating-point error state a run of ticks needs: the gufuncs' NaN on a failed
        factorisation is the loop's to handle (a zeroed command), not a warning."""
        return np.errstate(all="ignore")

    def run(self) -> None:
        """One tick on :attr:`twist`: measure, Jacobian, SVD and law, guard, clip, command.

        :attr:`qd` (measured joint speeds, which no law uses) is read by :meth:`measure_rates`
        after the tick, for publishing; :attr:`sigma` is filled there too."""
        q, jac = self.q, self.jac
        self._plant.measure_q_into(q)
        self._model.jacobian_into(q, jac)
        self._svd(jac, out=(self._u, self._s, self._vt), signature="d->ddd")
        s = self._s.tolist()
        p = self.params
        s0 = s[0]
        s_min = s[-1] + 0.0  # an exactly zero singular value as +0, as control() gives
        self.s_min = s_min
        self.kappa = s0 / s_min if s_min > p.rcond * s0 else None
        name = self.controller
        if name == "pinv":
            self._pinv_solve(self.twist, s)
            self.status, self.damping, self.scale = "pinv", 0.0, 1.0
        elif name == "dls":
            self._damped_solve(p.damping)
            self.status, self.damping, self.scale = "dls", p.damping, 1.0
        elif name == "dls-adaptive":
            lam = adaptive_damping(s_min, p.margin, p.damping_max)
            if lam == 0.0:
                self._pinv_solve(self.twist, s)
                self.status = "pinv"
            else:
                self._damped_solve(lam)
                self.status = "damped"
            self.damping, self.scale = lam, 1.0
        else:  # scale
            self._scale_solve(s)
        cmd, sent = self.qd_cmd, self.sent
        if not math.isfinite(float(np.dot(cmd, cmd))) and not np.isfinite(cmd).all():
            np.nan_to_num(cmd, copy=False, nan=0.0, posinf=0.0, neginf=0.0)
        np.maximum(cmd, self._neg_limits, out=sent)  # np.clip's result, without its wrapper
        np.minimum(sent, self.limits, out=sent)
        self._plant.command_within_limits(sent)

    def measure_rates(self) -> None:
        """After :meth:`run`: :attr:`qd` (the measured joint speeds, for joint_states; the plant
        has not stepped since) and :attr:`sigma` (every singular value of the tick's SVD,
        descending, an exact zero as +0)."""
        self._plant.measure_qd_into(self.qd)
        np.add(self._s, 0.0, out=self.sigma)

    def _pinv_solve(self, x: FloatArray, s: list[float]) -> None:
        """``J^+ x`` from the SVD: ``np.linalg.pinv``'s cutoff and products. ``s``: the
        singular values (descending, so the first is the maximum) as floats; ``1.0 / v`` in
        Python is IEEE division, the value ``np.divide`` gives."""
        cut = self.params.rcond * s[0]
        self._inv[:] = [1.0 / v if v > cut else 0.0 for v in s]
        np.multiply(self._inv_col, self._u_t, out=self._m66)
        np.matmul(self._vt_t, self._m66, out=self._pinv)
        np.matmul(self._pinv, x, out=self.qd_cmd)

    def _damped_solve(self, lam: float) -> None:
        """``J^T (J J^T + lam^2 I)^-1 x_dot``, as :func:`~jacolab.servo.control.dls_velocity`
        (``lam^2`` added to the diagonal in place: the sum ``+ lam^2 I`` gives, where an
        off-diagonal ``-0.0`` would stay ``-0.0``, equal to ``+0.0``)."""
        if lam < 0.0 or not math.isfinite(lam):
            raise ValueError(f"damping must be finite and >= 0, got {lam!r}")
        np.matmul(self.jac, self._jac_t, out=self._gram)
        np.add(self._gram_diag, lam * lam, out=self._gram_diag)
        self._solve(self._gram, self.twist, out=self._y, signature="dd->d")
        np.matmul(self._jac_t, self._y, out=self.qd_cmd)

    def _scale_solve(self, s: list[float]) -> None:
        p, x = self.params, self.twist
        model, q = self._model, self.q

        def next_jacobian(dq: FloatArray) -> FloatArray:
            model.set_q(q + dq)
            return np.asarray(model.jacobian())

        towards = (True if self.kappa is None else moving_towards_singularity(
            self.jac, x, next_jacobian, p.rcond, svd=(self._u, self._s, self._vt)))
        factor, status = singularity_scale(self.kappa, towards, p.lower_kappa,
                                           p.hard_stop_kappa, p.leaving_multiplier)
        np.multiply(factor, x, out=self._scaled)
        if factor > 0.0:
            self._pinv_solve(self._scaled, s)
        else:
            self.qd_cmd.fill(0.0)
        self.status, self.damping, self.scale = status, 0.0, factor
