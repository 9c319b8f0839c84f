"""Golden references: the compact view of a record, and how a rerun's view is compared with one.

``records/golden/<lab>.json`` is a :class:`~jacolab.record.golden.GoldenReference` built from the
record of a run of ``<lab>`` with the lab's TOML defaults: the resolved spec, provenance,
robot, metric definitions, the whole-run results (summary, outcomes, events, ellipses, measured
failure labels, closed-loop outcome and events, cross-check verdicts), statistics of every
per-tick column over the whole run, and every per-tick column at a fixed set of ticks
(:func:`select_ticks`). It is about 1/30 of the record, so a refresh rewrites kilobytes, not
megabytes.

:func:`compare_golden` takes a golden reference and a record someone already ran, builds the
same view of that record, sampled at the *stored* ticks, and compares the two column by column
with the machinery of :mod:`jacolab.compare.pair` and :mod:`jacolab.compare.flatten`, with the
tolerance stated in the file. The stored tick list is compared with the one the rule picks on
the rerun, and the stated tolerance with the code's (:data:`GOLDEN_TOLERANCE`), so editing either
is a difference too. Rerunning (``jacolab golden``, its ``--update``, ``jacolab reproduce
GOLDEN.json``) is :mod:`jacolab.rerun.golden`; this module never runs a lab.

Owns the golden view (:func:`golden_from_record`, its JSON layout, where it is written) and its
comparison. May import ``compare``, ``record`` and below; never the runner (a contract in
``pyproject.toml``).
"""

from __future__ import annotations

import hashlib
import json
import re
from collections.abc import Sequence
from dataclasses import dataclass
from itertools import chain
from pathlib import Path
from typing import Any

import numpy as np

from jacolab._data import golden_dir
from jacolab.compare.classes import context_from_flat, ill_conditioned_tick
from jacolab.compare.flatten import flatten
from jacolab.compare.pair import (
    ABSENT,
    TIMING_FAILURE_CODES,
    ColumnResult,
    Tolerance,
    Verdict,
    compare_values,
    is_informational,
    judge_column,
)
from jacolab.errors import SpecError
from jacolab.files import atomic_write
from jacolab.record.columns import (
    CLOSED_LOOP_RTOL,
    FLOAT32_EPS,
    KAPPA_ILL_CONDITIONED,
    NOISE_FLOOR_REL,
    class_table,
    first_ill_conditioned_tick,
)
from jacolab.record.golden import (
    GOLDEN_FORMAT,
    GOLDEN_FORMAT_VERSION,
    GoldenCrossCheck,
    GoldenPairVerdict,
    GoldenReference,
    GoldenServo,
    GoldenTolerance,
)
from jacolab.record.models import EvidenceRecord, ServoRecord

N_EVEN = 64
"""Evenly spaced ticks stored per golden, on top of the crossing and extreme ticks."""

GOLDEN_TOLERANCE = GoldenTolerance(
    rtol=1e-9, atol=1e-12, rule="each column by its tolerance class (classes): well-conditioned "
    "numbers |x - ref| <= atol + rtol*|ref| (normwise for vectors), other classes widen that by "
    "what their conditioning justifies; integers, strings, booleans, nulls and list lengths "
    "must be equal; formatted text never decides",
    note="A rerun on the machine that wrote a golden is bit-exact; on another CPU or BLAS "
    "kernel, well-separated singular values agree to ~1e-15 relative, so rtol 1e-9 (~1e7 ulp) "
    "leaves room for rounding and none for a change in what is measured (a 1% change is 1e7 "
    "times outside). Values whose rounding is not relative (a singular value at a rank loss, a "
    "flat minimum's location, a closed loop past its singularity) are judged by their class. "
    "Wall-clock fields (provenance, created_at, latency) never decide.",
    classes=class_table(),
    constants={"noise_floor_rel": NOISE_FLOOR_REL, "closed_loop_rtol": CLOSED_LOOP_RTOL,
               "kappa_ill_conditioned": KAPPA_ILL_CONDITIONED, "float32_eps": FLOAT32_EPS})

EXACT = Tolerance(rtol=0.0, atol=0.0)

GOLDEN_INFORMATIONAL = frozenset({"full_trace_sha256", "closed_loop_ill_tick"})
"""Shown, never deciding: the digest says whether the rerun was bit-exact (tolerance decides);
the first ill-conditioned tick of the two runs, whichever comes first, ends the closed-loop
comparison."""

TICK_RULE = (f"{N_EVEN} evenly spaced ticks round(i*(n-1)/{N_EVEN - 1}), i = 0..{N_EVEN - 1} "
             "(every tick when n <= that); every sigma_min crossing tick and every controller "
             "event tick, each with its neighbours tick-1 and tick+1; the tick of every summary "
             "extreme and the two ticks around each refined minimum, closed-loop outcome tick "
             "(fault, halt, fallback, stop, min sigma_min), "
             "force dual, ellipse, measured failure label and cross-check trajectory or crossing "
             "posture; clipped to [0, n-1], increasing")


# ---- building ------------------------------------------------------------------------------

def select_ticks(record: EvidenceRecord, n_even: int = N_EVEN) -> list[int]:
    """The ticks a golden stores, by :data:`TICK_RULE` (a pure function of the record)."""
    n = len(record.traces.t_s)
    picked: set[int] = ({round(i * (n - 1) / (n_even - 1)) for i in range(n_even)}
                        if n > n_even else set(range(n)))
    near: list[int] = [e.tick for e in record.events]
    at: list[int | None] = []
    for s in record.summary:
        at += [s.min_sigma_min_tick, s.min_w_tick, s.max_kappa_tick, s.min_rank_tick,
               s.first_saturated_tick]
        if s.refined is not None:  # the curvature at the minimum sets its location's tolerance
            at += [s.refined.from_tick, s.refined.to_tick]
        for r in s.minima:  # every refined dip's neighbours, for the same reason
            at += [r.from_tick, r.to_tick] + ([] if r.tick is None else [r.tick])
    at += [e.tick for e in record.ellipses]
    at += [f.tick for f in record.failures if f.code not in TIMING_FAILURE_CODES]
    if isinstance(record, ServoRecord):
        sv = record.servo
        near += [e.tick for e in sv.events]
        o = sv.outcome
        at += [o.fault_tick, o.halt_tick, o.fallback_tick, o.stop_tick, o.min_sigma_min_tick]
        at += [d.tick for d in sv.force_duals] + [e.tick for e in sv.ellipses]
    if record.crosscheck is not None:
        at += [p.tick for p in record.crosscheck.panel]
    for tick in near:
        at += [tick - 1, tick, tick + 1]
    picked |= {t for t in at if t is not None}
    return sorted(t for t in picked if 0 <= t < n)


def _per_tick(data: dict[str, Any], ticks: Sequence[int], n: int) -> dict[str, Any]:
    """``data`` with every list of ``n`` entries (a per-tick column) cut to ``ticks``."""
    out: dict[str, Any] = {}
    for key, value in data.items():
        if isinstance(value, list) and len(value) == n:
            out[key] = [value[t] for t in ticks]
        elif isinstance(value, dict):
            out[key] = _per_tick(value, ticks, n)
        else:
            out[key] = value
    return out


def per_tick_columns(record: EvidenceRecord) -> dict[str, list[Any]]:
    """Every per-tick column of the record by its compare name (``traces.kinds.full.w``)."""
    n = len(record.traces.t_s)
    cols = {f"traces.{k}": v for k, v in flatten(record.traces.model_dump(mode="json")).items()
            if isinstance(v, list) and len(v) == n}
    if isinstance(record, ServoRecord):
        cols |= {f"servo.trace.{k}": v
                 for k, v in record.servo.trace.model_dump(mode="json").items()}
    if record.joint_limits is not None:
        cols |= {"joint_limits.distance": record.joint_limits.distance,
                 "joint_limits.joint": record.joint_limits.joint}
    return cols


def column_stats(values: list[Any]) -> dict[str, Any]:
    """Whole-run statistics of one per-tick column (:class:`~jacolab.record.golden.ColumnStats`).

    Numbers: per component min, max and mean over the ticks that are not null, and the count of
    null ticks; booleans: per component the count of true ticks; strings: ticks per value.
    """
    outer = set(map(type, values))
    if outer == {list}:  # a vector per tick
        fast = _numeric_stats(values, list(chain.from_iterable(values)))
    elif list not in outer:  # a scalar per tick: one component
        fast = _numeric_stats(values, values)
    else:
        fast = None
    if fast is not None:
        return fast
    rows = [v if isinstance(v, list) else [v] for v in values]
    return _column_stats_slow(rows, [x for row in rows for x in row])


def _column_stats_slow(rows: list[list[Any]], flat: list[Any]) -> dict[str, Any]:
    """:func:`column_stats` element by element (any types)."""
    if flat and all(isinstance(x, str) for x in flat):
        counts: dict[str, int] = {}
        for x in flat:
            counts[x] = counts.get(x, 0) + 1
        return {"counts": dict(sorted(counts.items()))}
    if flat and all(isinstance(x, bool) for x in flat):
        return {"true_count": [int(c) for c in np.array(rows, dtype=bool).sum(axis=0)]}
    nulls = sum(1 for row in rows if any(x is None for x in row))
    good = np.array([row for row in rows if all(x is not None for x in row)], dtype=np.float64)
    if good.size == 0:
        return {"nulls": nulls}
    return {"nulls": nulls, "min": good.min(axis=0).tolist(), "max": good.max(axis=0).tolist(),
            "mean": good.mean(axis=0).tolist()}


_PLAIN_NUMERIC = frozenset({int, float, type(None)})


def _numeric_stats(rows: list[Any], flat: list[Any]) -> dict[str, Any] | None:
    """:func:`column_stats` of plain ints, floats and nulls in rows of equal width, as arrays
    (the same values: the rows without a null, reduced over axis 0); None for anything else
    (strings, booleans, ragged rows, a NaN value, no number at all), which the element-by-element
    path judges. ``rows``: one list per tick, or one scalar per tick (``flat`` is then ``rows``).
    """
    kinds = set(map(type, flat))
    if not flat or not kinds <= _PLAIN_NUMERIC or kinds == {type(None)}:
        return None
    try:
        values = np.array(rows, dtype=np.float64)
    except ValueError:  # ragged
        return None
    if rows is flat:
        values = values.reshape(-1, 1)
    if values.ndim != 2:
        return None
    null = np.isnan(values)
    if int(null.sum()) != flat.count(None):  # a NaN that is not a null
        return None
    null_rows = null.any(axis=1)
    good = values[~null_rows]
    nulls = int(null_rows.sum())
    if good.size == 0:
        return {"nulls": nulls}
    return {"nulls": nulls, "min": good.min(axis=0).tolist(), "max": good.max(axis=0).tolist(),
            "mean": good.mean(axis=0).tolist()}


def trace_digest(record: EvidenceRecord) -> str:
    """SHA-256 of the whole per-tick trace (traces and servo trace) as compact sorted JSON."""
    data = {"traces": record.traces.model_dump(mode="json"),
            "servo_trace": None if not isinstance(record, ServoRecord) else
            record.servo.trace.model_dump(mode="json")}
    text = json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


def golden_data(
    record: EvidenceRecord, sample_ticks: Sequence[int] | None = None, *,
    digest: str | None = None,
) -> dict[str, Any]:
    """The golden view of a record as JSON data: what :func:`golden_from_record` stores.

    ``ticks`` is always the rule's choice on this record; the samples are taken at
    ``sample_ticks`` (default: those ticks). A check samples a rerun at the stored ticks, so the
    samples line up even if the stored tick list was edited (that edit shows in ``ticks``).
    ``digest``: the record's :func:`trace_digest` when the caller has it already.
    """
    n = len(record.traces.t_s)
    ticks = select_ticks(record)
    at = list(ticks if sample_ticks is None else sample_ticks)
    dump = record.model_dump(mode="json")
    servo = None
    if isinstance(record, ServoRecord):
        servo = {k: v for k, v in dump["servo"].items() if k in GoldenServo.model_fields}
    cross = None
    if record.crosscheck is not None:
        c = dump["crosscheck"]
        cross = {k: v for k, v in c.items() if k in GoldenCrossCheck.model_fields}
        cross["pairs"] = [{k: v for k, v in p.items() if k in GoldenPairVerdict.model_fields}
                          for p in c["pairs"]]
    samples: dict[str, Any] = {"traces": _per_tick(dump["traces"], at, n)}
    if isinstance(record, ServoRecord):
        samples["servo"] = _per_tick(dump["servo"]["trace"], at, n)
    if record.joint_limits is not None:
        samples["joint_limits"] = _per_tick(dump["joint_limits"], at, n)
    return {
        "format": GOLDEN_FORMAT,
        "format_version": GOLDEN_FORMAT_VERSION,
        "lab": record.lab,
        "kind": record.kind,
        "record_schema_version": record.schema_version,
        "created_at": dump["created_at"],
        "seed": record.seed,
        "provenance": dump["provenance"],
        "tolerance": GOLDEN_TOLERANCE.model_dump(mode="json"),
        "config": dump["config"],
        "robot": dump["robot"],
        "metrics": dump["metrics"],
        "summary": dump["summary"],
        "outcomes": dump["outcomes"],
        "events": dump["events"],
        "ellipses": dump["ellipses"],
        "failures": [f for f in dump["failures"] if f["code"] not in TIMING_FAILURE_CODES],
        "failures_note": record.failures_note,
        "full_extension": dump.get("full_extension"),
        "servo": servo,
        "crosscheck": cross,
        "closed_loop_ill_tick": (None if not isinstance(record, ServoRecord) else
                                 first_ill_conditioned_tick(record.servo.trace.control_kappa)),
        "n_ticks": n,
        "tick_rule": TICK_RULE,
        "ticks": ticks,
        "full_trace_sha256": trace_digest(record) if digest is None else digest,
        "whole_run": {name: column_stats(values)
                      for name, values in per_tick_columns(record).items()},
        "samples": samples,
    }


def golden_from_record(record: EvidenceRecord) -> GoldenReference:
    """The golden reference of a record (validated)."""
    return GoldenReference.model_validate(golden_data(record))


def _layout(value: Any, level: int) -> str:
    """Strict JSON, one line per scalar, per list of scalars (a tick's row) and per key."""
    pad, inner = " " * level, " " * (level + 1)
    if isinstance(value, dict):
        if not value:
            return "{}"
        items = [f"{inner}{json.dumps(k)}: {_layout(v, level + 1)}" for k, v in value.items()]
        return "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(value, list):
        if all(not isinstance(v, dict | list) for v in value):
            return json.dumps(value, allow_nan=False, separators=(",", ":"))
        return "[\n" + ",\n".join(inner + _layout(v, level + 1) for v in value) + "\n" + pad + "]"
    return json.dumps(value, allow_nan=False)


def golden_json(golden: GoldenReference) -> str:
    """The golden reference as strict JSON text, ``format`` first, one row per line.

    Lists of scalars (one tick's sigma, one column's stats) stay on one line, so a refresh that
    changes a few figures shows as a few changed lines in git.
    """
    return _layout(golden.model_dump(mode="json"), 0) + "\n"


_SAFE_LAB = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]*")


def golden_path(lab: str, folder: Path | None = None) -> Path:
    """Where the golden reference of ``lab`` lives (a plain lab name: no path may escape)."""
    if not _SAFE_LAB.fullmatch(lab):
        raise SpecError(f"Lab name {lab!r} is not a plain name (letters, digits, '-', '_' and "
                        "'.', not leading): a golden reference is <golden folder>/<lab>.json.")
    return (folder or golden_dir()) / f"{lab}.json"


def write_golden(golden: GoldenReference, path: Path) -> Path:
    """Write a golden reference atomically (a temporary sibling renamed onto ``path``)."""
    with atomic_write(path) as tmp:
        tmp.write_text(golden_json(golden), encoding="utf-8")
    return path


# ---- checking ------------------------------------------------------------------------------

@dataclass
class GoldenComparison(Verdict):
    """Every column of a rerun's golden view against the stored golden reference."""

    golden: GoldenReference
    new: EvidenceRecord
    tol: Tolerance
    columns: list[ColumnResult]
    new_digest: str | None = None
    """The rerun's :func:`trace_digest`, computed once by :func:`compare_golden` (None: computed
    when asked)."""

    def tick_of(self, column: ColumnResult) -> int | None:
        """The run tick of a sample column's first difference (row ``i`` is ``ticks[i]``)."""
        if not column.per_tick or column.index is None:
            return None
        i = column.index[0]
        return self.golden.ticks[i] if 0 <= i < len(self.golden.ticks) else None

    @property
    def first_tick_difference(self) -> tuple[ColumnResult, int] | None:
        """The sample column whose first difference comes at the earliest tick, and that tick."""
        hits = [(c, t) for c in self.differing if (t := self.tick_of(c)) is not None]
        return min(hits, key=lambda h: h[1]) if hits else None

    @property
    def bit_exact(self) -> bool:
        """True when the rerun's whole per-tick trace hashes as the stored digest."""
        digest = trace_digest(self.new) if self.new_digest is None else self.new_digest
        return digest == self.golden.full_trace_sha256

    def closest_call(self) -> ColumnResult | None:
        """The deciding numeric column nearest to its allowance (largest error / allowance)."""
        numeric = [c for c in self.columns if not c.informational and c.max_abs]
        return max(numeric, key=lambda c: c.excess, default=None)

    def max_errors(self) -> tuple[float, float]:
        """Max abs and max rel error over every deciding numeric column."""
        numeric = [c for c in self.columns if not c.informational and c.max_abs is not None]
        return (max((c.max_abs or 0.0 for c in numeric), default=0.0),
                max((c.max_rel or 0.0 for c in numeric), default=0.0))


def _rerun_view(new: EvidenceRecord, at: list[int], digest: str | None = None) -> dict[str, Any]:
    """The golden view of a rerun sampled at ``at``, normalised by the model as a stored file is.

    The model is validated with ``ticks = at`` (so the sample lengths agree), then ``ticks`` is
    set back to the rule's choice on the rerun, which is what the stored list is compared with.
    """
    data = golden_data(new, at, digest=digest)
    rule_ticks = data["ticks"]
    try:
        view = GoldenReference.model_validate({**data, "ticks": at}).model_dump(mode="json")
    except ValueError:  # no stored tick inside the rerun: compare the raw view
        view = data
    view["ticks"] = rule_ticks
    return view


def compare_golden(
    golden: GoldenReference, new: EvidenceRecord, tol: Tolerance | None = None
) -> GoldenComparison:
    """Compare a rerun with a golden reference (``tol`` default: the one the file states)."""
    tol = tol or Tolerance(golden.tolerance.rtol, golden.tolerance.atol)
    n_new = len(new.traces.t_s)
    ref = flatten(golden.model_dump(mode="json"))
    digest = trace_digest(new)
    other = flatten(_rerun_view(new, [t for t in golden.ticks if t < n_new], digest))
    ctx = context_from_flat(ref, golden=True,
                            other_ill_tick=ill_conditioned_tick(other, golden=True))
    n_stored = len(golden.ticks)
    columns = []
    for path in dict.fromkeys([*ref, *other]):
        x, y = ref.get(path, ABSENT), other.get(path, ABSENT)
        # The stated tolerance is compared exactly with the code's: a file cannot loosen itself.
        if path.startswith("tolerance."):
            result = compare_values(x, y, EXACT, path)
        else:
            result = judge_column(x, y, tol, path, ctx)
        result.informational = (result.informational or is_informational(path)
                                or path in GOLDEN_INFORMATIONAL)
        result.per_tick = (path.startswith("samples.") and isinstance(x, list)
                           and len(x) == n_stored)
        columns.append(result)
    comparison = GoldenComparison(golden, new, tol, columns, digest)
    for c in columns:
        tick = comparison.tick_of(c)
        if tick is not None and c.differs:
            c.detail = f"at stored tick {tick} (row {c.index[0] if c.index else 0}): {c.detail}"
    return comparison


__all__ = ["GOLDEN_TOLERANCE", "GoldenComparison", "compare_golden", "golden_from_record",
           "golden_json", "golden_path", "select_ticks", "write_golden"]
