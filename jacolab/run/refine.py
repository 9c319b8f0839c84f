"""The refined minimum of every kind: a search on the arm model between the ticks of a record.

For each monitored kind, the tick ``i`` of the sampled minimum of ``sigma_min`` and its
neighbours ``i-1``, ``i+1`` bound a golden-section search along the path through their joint
vectors (:func:`jacolab.kinematics.refine.refine_along_path`). Each evaluation sets the model to
``q(s)`` and takes the same Jacobian the monitor took: the kind's rows of ``[J_v; J_omega]``
(``--rows`` for ``full``; ``[J_v; L J_omega]`` with a length scale ``L``), then its singular
values. It applies to every motion source: a scripted sweep (the path is the sweep's own, one
joint moving), a recorded motion (the straight line between recorded samples) and a servo record
(the straight line between measured states, which the physics need not have followed exactly
between two ticks; the search says what the model's Jacobian does there).

**Every dip, not only the deepest** (``summary[kind].minima``, :func:`dip_ticks`): a motion
may pass several singularities (a UR5 through its wrist singularity, then seconds later its
elbow one), so each distinct local minimum of the sampled sigma_min that falls below a
threshold, or heads towards a rank loss (it is no larger than the drop into it from a
neighbouring tick: a V that one more step at that rate would take to zero), is refined the same
way and kept when its refined value is below a threshold or loses rank. Two local minima are
one dip unless sigma_min rises between them to more than :data:`DIP_RISE` times the larger of
the two (plus the rounding floor). ``summary[kind].refined`` stays the search at the global
sampled minimum (the same numbers as the matching entry of ``minima``).

Each refined minimum whose rank drops below the rank sampled at its tick gets a
``control/rank_deficient_between_ticks`` label ("exact rank loss between ticks") with its refined
time and value; a later dip whose tick itself lost rank gets a ``control/rank_deficient`` label
of its own (the first is :func:`jacolab.run.events.kind_failures`'s).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from jacolab.kinematics.metrics import MetricColumns
from jacolab.kinematics.noise_floor import SIGMA_NOISE_FLOOR_RTOL as NOISE_FLOOR_REL
from jacolab.kinematics.refine import numerical_rank, refine_along_path
from jacolab.kinematics.rows import ROWS
from jacolab.record.models import FailureLabel, KindSummary, RefinedMinimum, finite_or_none
from jacolab.robot.engines import KinematicModel
from jacolab.run.events import kind_phrase
from jacolab.spec.choices import ROW_KEYS
from jacolab.spec.lab import ResolvedSpec

FloatArray = NDArray[np.float64]

BETWEEN_TICKS_CODE = "rank_deficient_between_ticks"

DIP_RISE = 2.0
"""Two local minima of sigma_min are distinct dips when it rises between them to more than this
factor times the larger of the two (plus the rounding floor): a singularity passed, left and
approached again, not jitter on one approach."""

MAX_DIPS = 16
"""At most this many dips per kind are refined (the deepest); about 60 model evaluations each."""


def dip_ticks(sigma_min: FloatArray, thresholds: Sequence[float], floor: float) -> list[int]:
    """The sampled tick of every distinct dip of ``sigma_min`` worth refining, in tick order.

    A candidate is a local minimum (strictly below the tick before, not above the tick after;
    an end counts) that lies below the largest threshold, or heads towards a rank loss: its
    value is at most the larger rise to a neighbouring tick. Neighbouring candidates are merged
    (the lower one kept) unless sigma_min rises between them above ``DIP_RISE x`` the larger
    plus ``floor`` (the rounding floor, ``NOISE_FLOOR_REL x sigma_max``). The :data:`MAX_DIPS`
    deepest are kept.
    """
    x = np.asarray(sigma_min, dtype=np.float64)
    n = x.size
    if n == 0:
        return []
    top = max(thresholds, default=0.0)
    left = np.full(n, np.inf)   # drop into tick i from the tick before (inf at the start)
    right = np.full(n, np.inf)  # rise from tick i to the tick after (inf at the end)
    left[1:] = x[:-1] - x[1:]
    right[:-1] = x[1:] - x[:-1]
    rise = np.maximum(np.where(np.isfinite(left), left, -np.inf),
                      np.where(np.isfinite(right), right, -np.inf))
    if n == 1:
        rise[:] = 0.0
    candidates = np.flatnonzero((left > 0.0) & (right >= 0.0) & ((x < top) | (x <= rise)))
    values = x.tolist()
    dips: list[int] = []
    peak = 0.0  # the largest sigma_min since the last dip's tick (each tick scanned once)
    last = 0
    for i in candidates.tolist():
        if dips:
            j = dips[-1]
            peak = max(peak, *values[last:i + 1])
            last = i
            if peak <= DIP_RISE * max(values[i], values[j]) + floor:
                if values[i] < values[j]:
                    dips[-1], peak = i, values[i]
                continue
        dips.append(i)
        peak, last = values[i], i
    if len(dips) > MAX_DIPS:
        dips = sorted(sorted(dips, key=lambda k: (values[k], k))[:MAX_DIPS])
    return dips


def kind_singular_values(
    model: KinematicModel, kind: str, spec: ResolvedSpec
) -> Callable[[FloatArray], FloatArray]:
    """``q -> singular values`` of the kind's Jacobian on ``model``, as the monitor takes it."""
    rows: slice | list[int] = ROWS[kind]
    if kind == "full" and spec.rows is not None:
        rows = [ROW_KEYS.index(r) for r in spec.rows]
    scale = spec.characteristic_length_m

    def singular_values(q: FloatArray) -> FloatArray:
        model.set_q(q)
        jac = np.array(model.jacobian(), dtype=np.float64)
        if scale is not None:
            jac[3:] *= scale
        # with singular vectors, as the record's metrics are computed (LAPACK gesdd rounds the
        # values differently without them), so the search at the tick repeats the sampled value
        # + 0.0: an exactly zero value as +0, never -0.0, as in the record's metrics
        return np.asarray(np.linalg.svd(jac[rows], full_matrices=False)[1], dtype=np.float64) + 0.0

    return singular_values


def refined_minimum(
    model: KinematicModel, model_name: str, kind: str, metrics: MetricColumns,
    q_rad: FloatArray, t_s: FloatArray, elbow_index: int, spec: ResolvedSpec,
    tick: int | None = None,
) -> RefinedMinimum:
    """The refined minimum of one kind's sigma_min around ``tick`` (default: the sampled global
    minimum; module docstring)."""
    n = q_rad.shape[0]
    i = int(np.argmin(metrics.sigma_min)) if tick is None else int(tick)
    prev = q_rad[i - 1] if i > 0 else None
    nxt = q_rad[i + 1] if i + 1 < n else None
    found = refine_along_path(kind_singular_values(model, kind, spec), prev, q_rad[i], nxt)
    if found.sigma[-1] > metrics.sigma_min[i]:  # a model other than the monitored one rounding
        found = replace(found, q_rad=q_rad[i].copy(), s=0.0, sigma=metrics.sigma[i].copy())

    def along(values: FloatArray, s: float) -> float:
        if s >= 0.0:
            return float(values[i] + s * (values[i + 1] - values[i])) if s > 0.0 else float(
                values[i])
        return float(values[i] + s * (values[i] - values[i - 1]))

    elbow_q = q_rad[:, elbow_index]
    bracket = sorted(math.degrees(along(elbow_q, s)) for s in found.bracket_s)
    return RefinedMinimum(
        sigma_min=float(found.sigma[-1]), rank=numerical_rank(found.sigma, spec.rank_rtol),
        elbow_deg=math.degrees(float(found.q_rad[elbow_index])), t_s=along(t_s, found.s),
        q_rad=found.q_rad.tolist(), s=found.s,
        from_tick=i - 1 if prev is not None else i, to_tick=i + 1 if nxt is not None else i,
        bracket_elbow_deg=bracket, evaluations=found.evaluations, model=model_name,
        tick=i, sampled_sigma_min=float(metrics.sigma_min[i]), sampled_rank=int(metrics.rank[i]),
    )


def refine_summaries(
    summary: Sequence[KindSummary], metrics: Mapping[str, MetricColumns], model: KinematicModel,
    model_name: str, q_rad: FloatArray, t_s: FloatArray, elbow_index: int, spec: ResolvedSpec,
) -> None:
    """Set ``refined`` (the global sampled minimum's search) and ``minima`` (every dip's,
    :func:`dip_ticks`, kept when below a threshold or losing rank) on every kind's summary
    (in place)."""
    top = max(spec.thresholds, default=0.0)
    for s in summary:
        m = metrics[s.kind]
        found: dict[int, RefinedMinimum] = {}

        def refine(tick: int, kind: str = s.kind, columns: MetricColumns = m,
                   found: dict[int, RefinedMinimum] = found) -> RefinedMinimum:
            if tick not in found:
                found[tick] = refined_minimum(model, model_name, kind, columns, q_rad, t_s,
                                              elbow_index, spec, tick)
            return found[tick]

        lowest = int(np.argmin(m.sigma_min))
        s.refined = refine(lowest)
        sigma_max = float(np.max(m.sigma[:, 0])) if m.sigma.size else 0.0
        minima = []
        ticks = dip_ticks(m.sigma_min, spec.thresholds, NOISE_FLOOR_REL * sigma_max)
        for tick in sorted({*ticks, lowest}):
            r = refine(tick)
            full = m.sigma.shape[1]
            if r.sigma_min < top or r.rank < full:
                minima.append(r)
        s.minima = minima


def between_ticks_failures(summary: Sequence[KindSummary], full_ranks: Mapping[str, int],
                           task_rows: Sequence[str] | None = None) -> list[FailureLabel]:
    """One rank-loss label per refined dip (``summary[kind].minima``; ``full_ranks[kind]`` the
    kind's full rank; ``task_rows`` the full kind's ``--rows``, named in the messages):
    ``rank_deficient_between_ticks`` where the refined rank drops below the rank sampled at the
    dip's tick; ``rank_deficient`` for a dip whose tick itself lost rank, after the first such
    dip (that one has :func:`jacolab.run.events.kind_failures`'s label)."""
    labels = []
    for s in summary:
        rows = kind_phrase(s.kind, task_rows)
        full = full_ranks[s.kind]
        on_tick = 0
        for r in s.minima:
            sampled = full if r.sampled_rank is None else r.sampled_rank
            if r.rank < sampled:
                labels.append(_between_ticks_label(s.kind, r, sampled, rows))
            elif sampled < full:
                on_tick += 1
                if on_tick > 1:
                    labels.append(FailureLabel(
                        category="control", code="rank_deficient", tick=r.tick, kind=s.kind,
                        message=f"The {rows} Jacobian loses rank again: rank {sampled} of "
                        f"{full} at tick {r.tick} (sampled sigma_min {r.sampled_sigma_min:.3g}); "
                        f"the search between ticks {r.from_tick} and {r.to_tick} finds sigma_min "
                        f"{r.sigma_min:.3g} at t = {r.t_s:.6g} s, elbow {r.elbow_deg:.4f} deg.",
                        value=finite_or_none(r.sigma_min), quantity="sigma_min",
                    ))
    return labels


def _between_ticks_label(kind: str, r: RefinedMinimum, sampled: int, rows: str
                         ) -> FailureLabel:
    return FailureLabel(
        category="control", code=BETWEEN_TICKS_CODE, tick=r.tick, kind=kind,
        message=f"Exact rank loss between ticks: the {rows} Jacobian has rank {sampled} at "
        f"tick {r.tick} (sampled sigma_min {r.sampled_sigma_min:.3g}), but a search on the "
        f"model between ticks {r.from_tick} and {r.to_tick} finds rank {r.rank} (sigma_min "
        f"{r.sigma_min:.3g}) at t = {r.t_s:.6g} s, elbow {r.elbow_deg:.4f} deg: the arm passes "
        "through a singular posture between two ticks.",
        value=finite_or_none(r.sigma_min), quantity="sigma_min",
    )
