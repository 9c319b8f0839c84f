"""Per-tick diagnostics of a kinematic replay, with the latency of each tick measured.

One tick = set the arm state, take the 6 x n Jacobian, and compute the SVD metrics of every
monitored kind (``full``: all 6 rows; ``position``: the 3 linear rows). The time of exactly that
work is one latency sample (``time.perf_counter_ns``); storing the results is not timed.
"""

from __future__ import annotations

import contextlib
import gc
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from jacolab.kinematics.metrics import JacobianMetrics, jacobian_metrics
from jacolab.kinematics.rows import ROWS
from jacolab.robot.kinematic import KinematicArm

FloatArray = NDArray[np.float64]

Progress = Callable[[int, int], None]

LOOP_NOTE = "Python's cyclic garbage collector is paused during the loop, as in a real-time loop"


@contextlib.contextmanager
def gc_paused() -> Iterator[None]:
    """Pause the cyclic garbage collector for a control loop (reference counting still frees).

    A collection pass in the middle of the loop stalls one tick for milliseconds (measured on
    lab-ur5 over 10 000 ticks: max 1.9 ms with the collector running, 0.4 ms paused, the same
    p50), which is the collector's latency, not the diagnostic's.
    """
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()


@dataclass
class SweepResult:
    """Everything measured along a sweep: per-kind metrics per tick and latency samples (ns)."""

    kinds: dict[str, list[JacobianMetrics]]
    latency_ns: NDArray[np.int64]
    linear_jacobians: dict[int, FloatArray]


def run_sweep(
    arm: KinematicArm,
    q_rad: FloatArray,
    kinds: Sequence[str],
    *,
    task_speed: float,
    rank_rtol: float,
    keep_linear_at: Callable[[int, dict[str, JacobianMetrics]], bool] | None = None,
    progress: Progress | None = None,
    characteristic_length_m: float | None = None,
) -> SweepResult:
    """Replay ``q_rad`` (ticks x joints) on ``arm`` and measure every tick.

    With ``characteristic_length_m = L`` the full kind monitors ``[J_v; L J_omega]`` (every row
    in m/s per rad/s); the position kind is the same either way.

    ``keep_linear_at(tick, metrics)`` may ask for the linear 3 x n block of a tick to be kept
    (for velocity-ellipse plots); ``progress(done, total)`` is called every 100 ticks and at the
    end.
    """
    n = q_rad.shape[0]
    limits = arm.limits.velocity_rad_s
    out: dict[str, list[JacobianMetrics]] = {k: [] for k in kinds}
    latency = np.empty(n, dtype=np.int64)
    kept: dict[int, FloatArray] = {}
    clock = time.perf_counter_ns
    with gc_paused():
        for k in range(n):
            start = clock()
            arm.set_q(q_rad[k])
            jac = arm.jacobian()
            if characteristic_length_m is not None:
                jac[3:] *= characteristic_length_m
            tick = {
                kind: jacobian_metrics(
                    jac[ROWS[kind]], task_speed=task_speed, velocity_limits_rad_s=limits,
                    rank_rtol=rank_rtol,
                )
                for kind in kinds
            }
            latency[k] = clock() - start
            for kind, m in tick.items():
                out[kind].append(m)
            if keep_linear_at is not None and keep_linear_at(k, tick):
                kept[k] = jac[:3].copy()
            if progress is not None and (k % 100 == 0 or k == n - 1):
                progress(k + 1, n)
    return SweepResult(kinds=out, latency_ns=latency, linear_jacobians=kept)
