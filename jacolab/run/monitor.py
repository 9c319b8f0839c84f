"""The one monitor loop: every motion source is measured tick by tick the same way.

A **motion source** says, tick by tick, which arm state to measure (:class:`MotionSource`): a
scripted or recorded replay (:class:`Replay`) just hands out its joint positions; the closed-loop
servo (:class:`jacolab.servo.loop.ClosedLoop`) measures its physics, and after the Jacobian is
taken it commands the arm and steps the simulation.

One tick of :func:`monitor`:

1. ``q = source.state(k)`` (rad, arm joint order): the state to measure (not timed: reading
   sensors is not the diagnostic's work);
2. timed with ``time.perf_counter_ns``: set the kinematic model to ``q``, take the 6 x n Jacobian
   ``[J_v; J_omega]`` at the tool link origin in world axes (``[J_v; L J_omega]`` with a
   characteristic length ``L``), the singular values of every monitored kind (the decision a
   monitor makes on the tick: sigma_min against the thresholds), and ``source.act(k, J)`` (the
   closed loop's controller and safety monitor);
3. ``source.advance(k)`` (not timed: the physics step).

After the loop, the stored Jacobians go through one stacked SVD per kind
(:func:`jacolab.kinematics.metrics.stacked_metrics`) for the singular vectors, demand and
saturation; it is the same LAPACK call per matrix, so every value is identical to computing it on
the tick. Peak memory: ``6 n + n + 1`` float64 plus the kinds' results, about 1.5 KB per tick for
a 6-joint arm with both kinds.
"""

from __future__ import annotations

import contextlib
import gc
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from jacolab.kinematics.metrics import MetricColumns, stacked_metrics
from jacolab.kinematics.rows import ROWS
from jacolab.robot.engines import KinematicModel

FloatArray = NDArray[np.float64]

Progress = Callable[[int, int], None]
"""``progress(done, total)``: called every 100 ticks and at the end."""

LOOP_NOTE = (
    "singular vectors, demand and saturation are computed after the loop from the stored "
    "Jacobians (one stacked SVD per kind, values identical to the per-tick SVD); Python's cyclic "
    "garbage collector is paused during the loop, as in a real-time loop"
)


class MotionSource(Protocol):
    """Where the states come from: one per tick, ``n_ticks`` of them."""

    @property
    def n_ticks(self) -> int:
        """Number of ticks the source provides."""
        ...

    def state(self, k: int) -> FloatArray:
        """The arm state (rad, arm joint order) to measure at tick ``k``."""
        ...

    def act(self, k: int, jacobian: FloatArray) -> None:
        """React to tick ``k``'s Jacobian (timed with the tick); a replay does nothing."""

    def advance(self, k: int) -> None:
        """Move on after tick ``k`` (not timed), e.g. step the physics."""


@dataclass
class Replay:
    """A motion source that replays joint positions ``q_rad`` (ticks x joints, rad)."""

    q_rad: FloatArray

    @property
    def n_ticks(self) -> int:
        """Number of ticks: rows of ``q_rad``."""
        return int(self.q_rad.shape[0])

    def state(self, k: int) -> FloatArray:
        """Row ``k`` of ``q_rad``."""
        return self.q_rad[k]

    def act(self, k: int, jacobian: FloatArray) -> None:
        """Nothing: a replay does not react."""

    def advance(self, k: int) -> None:
        """Nothing: the next row is the next state."""


@dataclass
class Measurements:
    """Everything the monitor measured, per tick (row ``k`` is tick ``k``)."""

    q_rad: FloatArray
    """(ticks, n) the states measured (rad)."""
    jacobians: FloatArray
    """(ticks, 6, n) the monitored Jacobians (angular rows times L when a length scale is set)."""
    kinds: dict[str, MetricColumns]
    latency_ns: NDArray[np.int64]
    decision_sigma: dict[str, FloatArray]
    """Per kind (ticks, k): the singular values computed on the tick."""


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


@contextlib.contextmanager
def heap_frozen() -> Iterator[None]:
    """Move every object alive now (the imported modules, classes, schemas: hundreds of
    thousands) out of the cyclic collector's reach for the block (``gc.freeze``), and back on
    the way out (``gc.unfreeze``); nothing changes when something is frozen already (its owner
    unfreezes). Reference counting frees as usual.

    A run allocates enough (the record's per-tick lists, its validation, the figures) to trigger
    a few full collections, each of which walked all of those objects: measured on lab-ur5,
    the collector cost 0.06 s of CPU with ``--no-plots`` and 0.1-0.15 s with the figures drawn in
    the process, about half of it in full passes. Frozen before a fork (the plot worker), the
    objects' pages are also never written by a collector pass in either process.
    """
    if gc.get_freeze_count():
        yield
        return
    gc.freeze()
    try:
        yield
    finally:
        gc.unfreeze()


@dataclass
class Ticks:
    """The per-tick part of :class:`Measurements` for ticks ``k0 .. k0 + len - 1`` (what
    :func:`measure_ticks` returns; rows in tick order)."""

    q_rad: FloatArray
    jacobians: FloatArray
    decision_sigma: dict[str, FloatArray]
    latency_ns: NDArray[np.int64]


def measure_ticks(
    model: KinematicModel,
    source: MotionSource,
    kinds: Sequence[str],
    *,
    characteristic_length_m: float | None = None,
    progress: Progress | None = None,
    ticks: range | None = None,
    total: int | None = None,
) -> Ticks:
    """The per-tick loop of :func:`monitor` (steps 1-3 of the module docstring) over ``ticks``
    (default: every tick of ``source``); ``progress(done, total)`` counts ticks from the first
    of ``ticks`` on, out of ``total`` (default ``source.n_ticks``)."""
    ticks = range(source.n_ticks) if ticks is None else ticks
    total = source.n_ticks if total is None else total
    n = len(ticks)
    first = np.asarray(source.state(ticks.start if n else 0), dtype=np.float64)
    dof = first.shape[0]
    q_all = np.empty((n, dof))
    jac_all = np.empty((n, 6, dof))
    rows = [(kind, ROWS[kind]) for kind in kinds]
    decision = {kind: np.empty((n, min(r.stop - r.start, dof))) for kind, r in rows}
    latency = np.empty(n, dtype=np.int64)
    clock = time.perf_counter_ns
    svd = np.linalg.svd
    scale = characteristic_length_m
    with gc_paused():
        for i, k in enumerate(ticks):
            q = first if i == 0 else source.state(k)
            start = clock()
            model.set_q(q)
            jac = model.jacobian()
            if scale is not None:
                jac[3:] *= scale
            for kind, r in rows:
                decision[kind][i] = svd(jac[r], compute_uv=False)
            source.act(k, jac)
            latency[i] = clock() - start
            q_all[i] = q
            jac_all[i] = jac
            source.advance(k)
            if progress is not None and (k % 100 == 0 or k == total - 1):
                progress(k + 1, total)
    return Ticks(q_all, jac_all, decision, latency)


def finish_measurements(ticks: Ticks, kinds: Sequence[str], *, task_speed: float,
                        velocity_limits_rad_s: FloatArray, rank_rtol: float) -> Measurements:
    """:class:`Measurements` from the loop's ticks: one stacked SVD per kind after the loop
    (singular vectors, demand, saturation; module docstring)."""
    with gc_paused():
        columns = {
            kind: stacked_metrics(ticks.jacobians[:, ROWS[kind]], task_speed=task_speed,
                                  velocity_limits_rad_s=velocity_limits_rad_s,
                                  rank_rtol=rank_rtol)
            for kind in kinds
        }
    return Measurements(q_rad=ticks.q_rad, jacobians=ticks.jacobians, kinds=columns,
                        latency_ns=ticks.latency_ns, decision_sigma=ticks.decision_sigma)


def join_ticks(head: Ticks, tail: Ticks) -> Ticks:
    """``head``'s ticks followed by ``tail``'s."""
    return Ticks(np.concatenate([head.q_rad, tail.q_rad]),
                 np.concatenate([head.jacobians, tail.jacobians]),
                 {k: np.concatenate([v, tail.decision_sigma[k]])
                  for k, v in head.decision_sigma.items()},
                 np.concatenate([head.latency_ns, tail.latency_ns]))


def monitor(
    model: KinematicModel,
    source: MotionSource,
    kinds: Sequence[str],
    *,
    task_speed: float,
    velocity_limits_rad_s: FloatArray,
    rank_rtol: float,
    characteristic_length_m: float | None = None,
    progress: Progress | None = None,
) -> Measurements:
    """Measure every tick of ``source`` on ``model`` (module docstring); the one per-tick loop.

    ``task_speed`` (task units/s) sets the joint-speed demand, compared with
    ``velocity_limits_rad_s`` (one per joint) for saturation; ``rank_rtol`` is the relative rank
    tolerance.
    """
    ticks = measure_ticks(model, source, kinds, characteristic_length_m=characteristic_length_m,
                          progress=progress)
    return finish_measurements(ticks, kinds, task_speed=task_speed,
                               velocity_limits_rad_s=velocity_limits_rad_s, rank_rtol=rank_rtol)


HELPER_SHARE_EIGHTHS = 3
"""The helper's share of a sweep's ticks, in eighths: less than half, because after its ticks it
prepares the cross-check (about 0.12 s of CPU on lab-ur5) while this process finishes the
measurement and starts the record (about 0.07 s); measured on lab-ur5 with CPU clocks in both
processes, 3/8 makes the two paths about equal (this process waited about 40 ms for the
cross-check with a half share)."""


class TickHelper(Protocol):
    """A second process that can measure the last ticks of a replay while this one measures
    the first (:class:`jacolab.run.crosscheck_worker.CrossCheckWorker`)."""

    def sweep(self, q_rad: FloatArray, kinds: Sequence[str],
              characteristic_length_m: float | None) -> bool:
        """Start measuring every row of ``q_rad`` (a replay) there; False: it cannot."""
        ...

    def swept(self) -> Ticks | None:
        """The ticks it measured (after :meth:`sweep`); None: it could not, measure them here."""
        ...


def run_sweep(
    arm: KinematicModel,
    q_rad: FloatArray,
    kinds: Sequence[str],
    *,
    task_speed: float,
    rank_rtol: float,
    progress: Progress | None = None,
    characteristic_length_m: float | None = None,
    helper: TickHelper | None = None,
) -> Measurements:
    """Replay ``q_rad`` (ticks x joints) on ``arm`` and measure every tick (:func:`monitor`),
    with saturation against the arm's URDF velocity limits.

    With a ``helper`` (a forked copy of this process holding the same ``arm``) the last
    :data:`HELPER_SHARE_EIGHTHS` eighths of the ticks are measured there while this process
    measures the others, each tick exactly
    as :func:`monitor` measures it (the same calls on the same model state, so the same
    Jacobians and singular values bit for bit; each tick's latency is timed in the process that
    measured it); the stacked SVDs after the loop run here on all of them. Where the helper
    cannot, this process measures those ticks too."""
    q = np.asarray(q_rad, dtype=np.float64)
    n = q.shape[0]
    mine = n - (n * HELPER_SHARE_EIGHTHS) // 8
    source = Replay(q)
    if helper is None or n < 2 or not helper.sweep(q[mine:], kinds, characteristic_length_m):
        return monitor(arm, source, kinds, task_speed=task_speed,
                       velocity_limits_rad_s=arm.limits.velocity_rad_s, rank_rtol=rank_rtol,
                       characteristic_length_m=characteristic_length_m, progress=progress)
    head = measure_ticks(arm, source, kinds, characteristic_length_m=characteristic_length_m,
                         progress=progress, ticks=range(mine), total=n)
    tail = helper.swept()
    if tail is None:  # the helper is gone: this process measures the rest
        tail = measure_ticks(arm, source, kinds, characteristic_length_m=characteristic_length_m,
                             progress=progress, ticks=range(mine, n), total=n)
    elif progress is not None:
        progress(n, n)
    return finish_measurements(join_ticks(head, tail), kinds, task_speed=task_speed,
                               velocity_limits_rad_s=arm.limits.velocity_rad_s,
                               rank_rtol=rank_rtol)


MetricsByKind = Mapping[str, MetricColumns]
