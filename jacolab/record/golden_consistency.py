"""Internal consistency of a golden reference: its whole-run figures agree with what it stores.

A golden reference (:mod:`jacolab.record.golden`) stores the whole-run ``summary``, ``events``
and ``outcomes``, the statistics of every per-tick column over all ticks (``whole_run``) and
every per-tick column at the stored ``ticks`` (``samples``). The code writes all of them from the
same floats, so they must agree **exactly**:

* ``summary[K].min_sigma_min`` is the sample of ``traces.kinds.K.sigma_min`` at its
  ``min_sigma_min_tick`` (that tick is always stored) and ``whole_run["traces.kinds.K.sigma_min"]
  .min``; likewise ``min_w`` (``w``), ``min_rank`` (``rank``, at ``min_rank_tick``) and
  ``max_kappa`` (``kappa`` at ``max_kappa_tick``; null exactly when some tick's kappa is
  unbounded, else the whole-run max), and ``max_demand_rad_s`` (null exactly when some demand is
  unbounded, else the whole-run max);
* a stored ``first_saturated_tick`` holds ``saturated`` true;
* each event repeats the samples (sigma_min, w, kappa, elbow_deg, t_s) at its tick, and each
  outcome's ``first_down_elbow_deg`` the elbow angle at ``first_down_tick``, where those ticks
  are stored.

A hand edit that keeps a number a number passes the schema; it fails here, with the field named.
Whether the golden still reproduces is ``jacolab golden``'s job, not this module's.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from jacolab.record.golden import ColumnStats, GoldenReference
from jacolab.record.models import KindSummary, KindTrace, Traces

_MISSING = object()


class _Samples:
    """The stored samples of one golden, looked up by run tick."""

    def __init__(self, golden: GoldenReference) -> None:
        self.row = {tick: i for i, tick in enumerate(golden.ticks)}
        self.traces: Traces = golden.samples.traces

    def at(self, values: list[Any], tick: int | None) -> Any:
        """The value of a sample column at run ``tick``; ``_MISSING`` when it is not stored."""
        i = self.row.get(tick) if tick is not None else None
        return _MISSING if i is None or i >= len(values) else values[i]


def _stat(stats: Mapping[str, ColumnStats], column: str, which: str) -> Any:
    found = stats.get(column)
    values = None if found is None else getattr(found, which)
    return values[0] if values else _MISSING


def _extreme_problems(s: KindSummary, tr: KindTrace, samples: _Samples,
                      stats: Mapping[str, ColumnStats]) -> list[str]:
    where, col = f"summary[{s.kind}]", f"traces.kinds.{s.kind}"
    problems = []
    for field, column, tick, which in (("min_sigma_min", "sigma_min", s.min_sigma_min_tick, "min"),
                                       ("min_w", "w", s.min_w_tick, "min"),
                                       ("min_rank", "rank", s.min_rank_tick, "min"),
                                       ("max_kappa", "kappa", s.max_kappa_tick, "max")):
        stated = getattr(s, field)
        sample = samples.at(getattr(tr, column), tick)
        if sample is _MISSING:
            problems.append(f"field '{where}.{field}_tick' = {tick} is not a stored tick")
        elif sample != stated:
            problems.append(f"field '{where}.{field}' = {stated!r} is not samples.{col}.{column} "
                            f"at its tick {tick} ({sample!r})")
        if stated is None:  # an unbounded kappa: some tick holds null
            nulls = stats[f"{col}.{column}"].nulls if f"{col}.{column}" in stats else 0
            if not nulls:
                problems.append(f"field '{where}.{field}' is null (unbounded) but "
                                f"whole_run['{col}.{column}'] counts no null tick")
            continue
        whole = _stat(stats, f"{col}.{column}", which)
        if whole != stated:
            problems.append(f"field '{where}.{field}' = {stated!r} is not "
                            f"whole_run['{col}.{column}'].{which} ({whole!r})")
    demand = stats.get(f"{col}.demand_rad_s")
    if demand is not None and (
        (s.max_demand_rad_s is None) != (demand.nulls > 0)
        or (s.max_demand_rad_s is not None and _stat(stats, f"{col}.demand_rad_s", "max")
            != s.max_demand_rad_s)):
        problems.append(f"field '{where}.max_demand_rad_s' = {s.max_demand_rad_s!r} is not "
                        f"the whole_run['{col}.demand_rad_s'] maximum (null when a tick's "
                        "demand is unbounded)")
    if samples.at(tr.saturated, s.first_saturated_tick) is False:
        problems.append(f"field '{where}.first_saturated_tick' = {s.first_saturated_tick}: "
                        f"samples.{col}.saturated is false there")
    return problems


def _event_problems(golden: GoldenReference, samples: _Samples) -> list[str]:
    problems = []
    traces = samples.traces
    for i, ev in enumerate(golden.events):
        tr = traces.kinds.get(ev.kind)
        if tr is None:
            problems.append(f"field 'events[{i}]' names kind {ev.kind!r}, which has no samples")
            continue
        for name, stated, column in (("sigma_min", ev.sigma_min, tr.sigma_min), ("w", ev.w, tr.w),
                                     ("kappa", ev.kappa, tr.kappa),
                                     ("elbow_deg", ev.elbow_deg, traces.elbow_deg),
                                     ("t_s", ev.t_s, traces.t_s)):
            sample = samples.at(column, ev.tick)
            if sample is not _MISSING and sample != stated:
                problems.append(f"field 'events[{i}].{name}' = {stated!r} differs from the "
                                f"samples at its tick {ev.tick} ({sample!r})")
    for o in golden.outcomes:
        sample = samples.at(traces.elbow_deg, o.first_down_tick)
        if sample is not _MISSING and sample != o.first_down_elbow_deg:
            problems.append(f"field 'outcomes[{o.kind},{o.threshold!r}].first_down_elbow_deg' = "
                            f"{o.first_down_elbow_deg!r} differs from samples.traces.elbow_deg "
                            f"at tick {o.first_down_tick} ({sample!r})")
    return problems


def golden_consistency_problems(golden: GoldenReference) -> list[str]:
    """Every contradiction between a golden's whole-run figures and its samples and statistics,
    each naming the field; empty for a golden the code wrote."""
    samples = _Samples(golden)
    problems = []
    for s in golden.summary:
        tr = samples.traces.kinds.get(s.kind)
        if tr is None:
            problems.append(f"field 'summary[{s.kind}]' names a kind with no samples")
            continue
        problems += _extreme_problems(s, tr, samples, golden.whole_run)
    return problems + _event_problems(golden, samples)
