"""Compare records column by column: tolerance verdicts, comparability, and what differs.

Each record is flattened (:mod:`jacolab.compare.flatten`) into named columns; every column of a
record is compared with the same column of a reference record (the ``--baseline``, or the first
of two):

* numbers (scalars or whole per-tick columns) are *close* when ``|x - ref| <= atol + rtol |ref|``
  element-wise; the max absolute and relative errors are kept; ``null`` (an unbounded kappa)
  equals only ``null``;
* strings, booleans and shapes must be equal; a column present in one record only differs;
* columns in :func:`is_informational` (timestamps, record ids, latency and everything derived
  from wall-clock time, provenance, plot artifacts, descriptions) are shown, never decide;
* comparability is checked first: where the two records define a metric differently (unit or
  definition), or state different frames, row orders or units notes, the columns of that metric
  are *not comparable* and named so; the definition itself then differs, so the verdict is
  "different". Columns a schema migration rewrote are not comparable across source versions.
* two scripted sweeps at different rates are **aligned on the elbow angle** first
  (:mod:`jacolab.compare.align`): per-tick columns are compared at the same elbow angles
  (linear interpolation of the finer record), crossing angles within one elbow step of the
  coarser record, and values taken at ticks the rate chose are shown, never deciding.

The verdict is *equivalent* when no deciding column differs. With ``numbers_only``
(``jacolab compare --numbers-only``) only the record's numbers decide
(:func:`jacolab.record.columns.is_number_column`: traces, events, outcomes, summary, failure
labels ...): config, input hashes (URDF, motion file), provenance and the rest are shown as
ignored. Without it, a verdict whose numbers are equivalent says so and names what else differs.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any, Literal

import numpy as np

from jacolab.compare.align import (
    Alignment,
    align_columns,
    crossing_column_tick,
    is_crossing_angle,
    sampled_reason,
    trace_alignment,
)
from jacolab.compare.classes import NOT_COMPARED, ClassContext, allowance, context_from_flat
from jacolab.compare.classes import ill_conditioned_tick as _ill_tick
from jacolab.compare.flatten import (
    PATH_CACHE_SIZE,
    descend_plain,
    flatten,
    leaf_key,
    section,
    split_path,
)
from jacolab.errors import RecordError
from jacolab.record.columns import is_number_column, rule_for
from jacolab.record.discover import InvalidRecord
from jacolab.record.io import LoadedRecord

DEFAULT_RTOL = 1e-9
DEFAULT_ATOL = 1e-12

INFORMATIONAL_SECTIONS = frozenset(
    {"record_id", "created_at", "provenance", "latency", "artifacts", "failures_note"}
)
INFORMATIONAL_COLUMNS = frozenset({"config.description", "config.latency_budget_s",
                                   "motion.path"})
"""Prose, the budget that only the (timing) latency failure label depends on, and where a
motion file was read from (relative to the folder the command ran in; its ``motion.sha256``
decides)."""
INFORMATIONAL_LEAVES = frozenset({"evaluations", "planning_time_s", "cost_evaluations",
                                  "states_checked"})
"""Fields that count work or wall-clock time, not results: a planned path's planning time and
the states and edges its planner evaluated (its waypoints, length and profile decide), and the
refined minimum's model evaluations (its sigma_min,
angle and q decide, at the default tolerance: two searches that end in the same bracket agree to
far better than rtol 1e-9 / atol 1e-12, even where the last steps compare values at the SVD's
rounding floor)."""
TIMING_FAILURE_CODES = frozenset({"latency_over_budget"})
"""Failure labels raised from wall-clock measurements; shown, excluded from equivalence."""

FRAME_COLUMNS = ("metrics.frame", "metrics.units_note", "metrics.rank_rule")
NOT_JACOBIAN = frozenset({"schema_version", "lab", "seed", "robot", "config", "metrics"})
NOT_JACOBIAN_COLUMNS = frozenset({"traces.t_s", "traces.q_rad", "traces.elbow_deg"})

Status = Literal["same", "close", "different", "missing", "not_comparable"]
ABSENT: Any = type("Absent", (), {"__repr__": lambda self: "(absent)"})()


@dataclass(frozen=True)
class Tolerance:
    """Element-wise closeness ``|x - ref| <= atol + rtol * |ref|`` (numpy.isclose convention)."""

    rtol: float = DEFAULT_RTOL
    atol: float = DEFAULT_ATOL

    def __str__(self) -> str:
        return f"rtol={self.rtol:g}, atol={self.atol:g} (|x - ref| <= atol + rtol*|ref|)"


@lru_cache(maxsize=PATH_CACHE_SIZE)
def is_informational(path: str) -> bool:
    """Columns shown but never deciding: ids, times, provenance, latency, artifacts, prose.

    Besides the listed sections, any field named ``latency`` or ``wall_*`` in any section
    (e.g. ``crosscheck.wall_time_s``) is wall-clock time and never decides, nor does a count of
    work (:data:`INFORMATIONAL_LEAVES`).
    """
    if section(path) in INFORMATIONAL_SECTIONS or path in INFORMATIONAL_COLUMNS:
        return True
    if leaf_key(path) in INFORMATIONAL_LEAVES:
        return True
    parts = [part.split("[", 1)[0] for part in split_path(path)]
    return any(part == "latency" or part.startswith("wall_") for part in parts)


@dataclass
class ColumnResult:
    """One column of one record against the reference."""

    path: str
    status: Status
    informational: bool = False
    max_abs: float | None = None
    max_rel: float | None = None
    index: tuple[int, ...] | None = None
    detail: str = ""
    per_tick: bool = False
    excess: float = 0.0
    """Largest error / (atol + rtol |ref|): above 1 means outside tolerance."""
    sampled: str = ""
    """Records aligned on the elbow angle: why this value depends on the ticks the rate chose
    (shown, never deciding); empty otherwise."""
    tclass: str = ""
    """The tolerance class that judged the column (:mod:`jacolab.record.columns`); empty when
    the uniform tolerance did (records aligned on the elbow angle or on time)."""
    number: bool = True
    """True for one of the record's numbers (:func:`~jacolab.record.columns.is_number_column`);
    False for config, inputs, provenance and the other settings."""
    ignored: bool = False
    """True when ``--numbers-only`` set this column aside (it is not one of the numbers)."""
    incomparable_decides: bool = False
    """True for a number that is not comparable under ``--numbers-only``: it decides (the
    metric definitions that make it so are not numbers, so they cannot)."""

    @property
    def differs(self) -> bool:
        """True when the column is outside tolerance or present in one record only."""
        return self.status in ("different", "missing")

    @property
    def decides(self) -> bool:
        """True when this column makes the verdict "different"."""
        if self.ignored or self.informational or self.sampled:
            return False
        return self.differs or self.incomparable_decides


def equivalence_view(loaded: LoadedRecord) -> dict[str, Any]:
    """The record's JSON with wall-clock-derived failure labels dropped (shown elsewhere)."""
    data = loaded.record.model_dump(mode="json")
    data["failures"] = [f for f in data.get("failures", [])
                        if f.get("code") not in TIMING_FAILURE_CODES]
    return data


def _is_number(x: Any) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool)


_NUMBER_TYPES: frozenset[type] = frozenset({int, float})
_PLAIN_NUMERIC: frozenset[type] = frozenset({int, float, type(None)})


def _numeric(values: list[Any]) -> bool:
    """True when every leaf of a (nested) list is a number or null, and at least one is a number.

    One nesting level at a time: a level whose element types are all plain ``int``, ``float``
    or None is decided by its set of types; plain lists descend a level; a level holding any
    other type is judged element by element (:func:`_numeric_slow`).
    """
    seen, rest = descend_plain(values, _PLAIN_NUMERIC)
    any_number = not seen.isdisjoint(_NUMBER_TYPES)
    return any_number if rest is None else _numeric_slow(rest, any_number)


def _numeric_slow(values: list[Any], any_number: bool = False) -> bool:
    """:func:`_numeric` element by element (``any_number``: a number was already seen)."""
    stack = [values]
    while stack:
        for v in stack.pop():
            if isinstance(v, list):
                stack.append(v)
            elif _is_number(v):
                any_number = True
            elif v is not None:
                return False
    return any_number


def _short(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, float):
        return f"{value:.10g}"
    if isinstance(value, list):
        if len(value) <= 8 and all(v is None or isinstance(v, int | float | str) for v in value):
            return "[" + ", ".join(_short(v) for v in value) + "]"
        return f"[{len(value)} items]"
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _excess(err: float, limit: float) -> float:
    if err == 0:
        return 0.0
    return err / limit if limit > 0 else math.inf


def _rel(err: float, ref: float) -> float:
    if err == 0:
        return 0.0
    return err / abs(ref) if ref != 0 else math.inf


def compare_values(
    ref: Any, other: Any, tol: Tolerance, path: str = "", allow: Any = None
) -> ColumnResult:
    """Compare one column's values (scalar or list) of the other record against the reference.

    ``allow``: the largest difference each entry may show (an array shaped like ``ref``, from
    :func:`jacolab.compare.classes.allowance`); None: ``tol.atol + tol.rtol |ref|`` elementwise.
    """
    if ref is ABSENT or other is ABSENT:
        where = "reference" if ref is ABSENT else "other"
        shown = other if ref is ABSENT else ref
        return ColumnResult(path, "missing", detail=f"absent in the {where} record "
                            f"(the other has {_short(shown)})")
    if isinstance(ref, list) and isinstance(other, list):
        return _compare_lists(ref, other, tol, path, allow)
    if isinstance(ref, list) or isinstance(other, list):
        return ColumnResult(path, "different", detail=f"{_short(ref)} vs {_short(other)}")
    if _is_number(ref) and _is_number(other):
        err = abs(float(other) - float(ref))
        rel = _rel(err, float(ref))
        limit = tol.atol + tol.rtol * abs(ref) if allow is None else float(np.max(allow))
        status: Status = "same" if err == 0 else "close" if err <= limit else "different"
        return ColumnResult(path, status, max_abs=err, max_rel=rel,
                            detail="" if status == "same" else f"{_short(ref)} vs {_short(other)}",
                            excess=_excess(err, limit))
    same = type(ref) is type(other) and ref == other
    if not same and isinstance(ref, str) and isinstance(other, str):
        return ColumnResult(path, "different", detail=_string_diff(ref, other))
    return ColumnResult(path, "same" if same else "different",
                        detail="" if same else f"{_short(ref)} vs {_short(other)}")


def judge_column(
    ref: Any, other: Any, tol: Tolerance, path: str, ctx: ClassContext | None
) -> ColumnResult:
    """Compare one column by its tolerance class (:mod:`jacolab.record.columns`).

    ``ctx`` is the reference's :class:`~jacolab.compare.classes.ClassContext`; None compares
    with the uniform ``tol`` (records aligned on the elbow angle or on time). A column its class
    does not compare (formatted text, closed-loop statistics of a run that became
    ill-conditioned) is shown, never deciding.
    """
    if ctx is None or ref is ABSENT or other is ABSENT:
        return compare_values(ref, other, tol, path)
    rule = rule_for(path)
    # floats and numeric lists by their class; an integer (a tick, a count) is exact
    numeric = (isinstance(ref, float) or (isinstance(ref, list) and _numeric(ref))) and \
        (_is_number(other) or (isinstance(other, list) and _numeric(other)))
    allow = None
    not_compared = rule.how == "text"
    # two numeric lists become arrays once, for the allowance and the comparison alike
    arrays = _as_arrays(ref, other) if numeric else None
    if numeric and not not_compared:
        try:
            allow = allowance(path, ref if arrays is None else arrays[0], ctx, tol.rtol,
                              tol.atol, rule)
        except ValueError:  # ragged lists: compared element by element, uniformly
            allow = None
        else:
            not_compared = allow is NOT_COMPARED
    if arrays is not None:  # what compare_values does with two numeric lists
        result = _compare_arrays(*arrays, tol, path, None if not_compared else allow)
    else:
        result = compare_values(ref, other, tol, path, None if not_compared else allow)
    result.tclass = rule.tclass.value if numeric or not_compared else "exact"
    if not_compared:
        result.informational = True
    return result


def _as_arrays(ref: Any, other: Any) -> tuple[np.ndarray, np.ndarray] | None:
    """Two lists already known numeric (:func:`_numeric`) as float arrays, null as NaN; None
    when either is not a list or is ragged (compared element by element instead)."""
    if not (isinstance(ref, list) and isinstance(other, list)):
        return None
    try:
        return np.array(ref, dtype=np.float64), np.array(other, dtype=np.float64)
    except ValueError:
        return None


def _string_diff(a: str, b: str) -> str:
    """Where two strings first differ, with some context: ``at char 57: '...x...' vs '...y...'``."""
    if len(a) <= 60 and len(b) <= 60:
        return f"{a!r} vs {b!r}"
    i = next((k for k, (x, y) in enumerate(zip(a, b, strict=False)) if x != y), min(len(a), len(b)))
    lo = max(0, i - 15)

    def window(s: str) -> str:
        return ("..." if lo else "") + s[lo:i + 35] + ("..." if len(s) > i + 35 else "")

    return f"first at char {i}: {window(a)!r} vs {window(b)!r}"


def _compare_lists(
    ref: list[Any], other: list[Any], tol: Tolerance, path: str, allow: Any = None
) -> ColumnResult:
    if _numeric(ref) and _numeric(other):
        try:
            a = np.array(ref, dtype=np.float64)
            b = np.array(other, dtype=np.float64)
        except ValueError:  # ragged: compared element by element below
            pass
        else:
            return _compare_arrays(a, b, tol, path, allow)
    if ref == other and _types_match(ref, other):
        return ColumnResult(path, "same")
    if len(ref) != len(other):
        return ColumnResult(path, "different", detail=f"{len(ref)} vs {len(other)} entries")
    for i, (x, y) in enumerate(zip(ref, other, strict=True)):
        if x != y or not _types_match(x, y):
            return ColumnResult(path, "different", index=(i,),
                                detail=f"first at [{i}]: {_short(x)} vs {_short(y)}")
    return ColumnResult(path, "different", detail="element types differ")


def _types_match(x: Any, y: Any) -> bool:
    """True when two equal-looking values have the same type at every leaf (any two numbers
    match; a bool matches only a bool). Two flat lists whose element types agree position by
    position match at once; nested lists are walked."""
    if type(x) is list and type(y) is list and len(x) == len(y):
        types = list(map(type, x))
        if types == list(map(type, y)) and not any(issubclass(t, list) for t in set(types)):
            return True
    if isinstance(x, list) and isinstance(y, list):
        return len(x) == len(y) and all(_types_match(a, b) for a, b in zip(x, y, strict=True))
    return type(x) is type(y) or (_is_number(x) and _is_number(y))


def _compare_arrays(
    a: np.ndarray, b: np.ndarray, tol: Tolerance, path: str, allow: Any = None
) -> ColumnResult:
    if a.shape != b.shape:
        shown = (f"{_short(a.tolist())} vs {_short(b.tolist())}" if max(a.size, b.size) <= 8
                 else f"shape {a.shape} vs {b.shape}")
        return ColumnResult(path, "different", detail=shown, excess=math.inf)
    if a.size == 0:
        return ColumnResult(path, "same", max_abs=0.0, max_rel=0.0)
    null_a, null_b = np.isnan(a), np.isnan(b)
    both = ~null_a & ~null_b
    err = np.where(both, np.abs(np.where(both, b, 0.0) - np.where(both, a, 0.0)), 0.0)
    mag = np.abs(np.where(both, a, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.where(err == 0, 0.0, np.where(mag > 0, err / np.where(mag > 0, mag, 1.0), np.inf))
    limit = (tol.atol + tol.rtol * mag if allow is None
             else np.broadcast_to(np.asarray(allow, dtype=np.float64), a.shape))
    skipped = np.isinf(limit)  # entries the tolerance class does not compare
    bad = ((null_a != null_b) & ~skipped) | (err > limit)
    max_abs = float(np.where(skipped, 0.0, err).max())
    max_rel = float(np.where(skipped, 0.0, rel).max())
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(err == 0, 0.0, np.where(limit > 0, err / np.where(limit > 0, limit, 1.0),
                                                 np.inf))
    ratio = np.where(skipped, 0.0, ratio)
    excess = math.inf if ((null_a != null_b) & ~skipped).any() else float(ratio.max())
    if not bad.any():
        status: Status = "same" if max_abs == 0 else "close"
        return ColumnResult(path, status, max_abs=max_abs, max_rel=max_rel, excess=excess)
    index = tuple(int(i) for i in np.unravel_index(int(np.argmax(bad.ravel())), a.shape))
    x, y = a[index], b[index]
    shown = f"{'null' if np.isnan(x) else f'{x:.10g}'} vs {'null' if np.isnan(y) else f'{y:.10g}'}"
    where = ",".join(str(i) for i in index)
    return ColumnResult(path, "different", max_abs=max_abs, max_rel=max_rel, index=index,
                        detail=f"first at [{where}]: {shown}; {int(bad.sum())} of {a.size} "
                        "entries outside tolerance", excess=excess)


def _definitions(flat: dict[str, Any]) -> dict[str, tuple[Any, Any]]:
    out: dict[str, tuple[Any, Any]] = {}
    prefix = "metrics.definitions["
    for path, value in flat.items():
        if path.startswith(prefix) and "]." in path:
            name, _, attr = path[len(prefix):].partition("].")
            unit, definition = out.get(name, (None, None))
            if attr == "unit":
                unit = value
            elif attr == "definition":
                definition = value
            out[name] = (unit, definition)
    return out


def _mentions(key: str, metric: str) -> bool:
    """True when field ``key`` is built on ``metric`` (min_sigma_min_tick mentions sigma_min)."""
    tokens, want = key.split("_"), metric.split("_")
    return any(tokens[i:i + len(want)] == want for i in range(len(tokens) - len(want) + 1))


def _jacobian_derived(path: str) -> bool:
    return section(path) not in NOT_JACOBIAN and path not in NOT_JACOBIAN_COLUMNS


def incomparable_columns(
    ref: LoadedRecord, other: LoadedRecord, ref_flat: dict[str, Any], other_flat: dict[str, Any]
) -> dict[str, str]:
    """``{column: reason}`` for columns whose numbers mean different things in the two records."""
    reasons: dict[str, str] = {}
    defs_a, defs_b = _definitions(ref_flat), _definitions(other_flat)
    changed = sorted(n for n in defs_a.keys() & defs_b.keys() if defs_a[n] != defs_b[n])
    frames = [c for c in ref_flat.keys() & other_flat.keys()
              if (c in FRAME_COLUMNS or c.startswith("metrics.row_order"))
              and ref_flat[c] != other_flat[c]]
    touched: list[tuple[str, str]] = []
    if ref.source_version != other.source_version:
        for step in [*ref.migrations, *other.migrations]:
            touched += [(p, f"schema v{ref.source_version} vs v{other.source_version}: "
                         f"{step.summary}") for p in step.changed]
    for path in dict.fromkeys([*ref_flat, *other_flat]):
        for prefix, why in touched:
            if _under(path, prefix):
                reasons[path] = why
        if path in reasons or is_informational(path) or section(path) == "metrics":
            continue
        key = leaf_key(path)
        for name in changed:
            if _mentions(key, name):
                reasons[path] = f"metric {name!r} is defined differently (unit or definition)"
                break
        if path not in reasons and frames and _jacobian_derived(path):
            reasons[path] = f"{', '.join(sorted(frames))} differ"
    return reasons


def _under(path: str, prefix: str) -> bool:
    """True when column ``path`` is ``prefix`` or lies under it. ``*`` in ``prefix`` matches any
    run of characters inside one element name: ``events[*].t_s_interpolated`` matches
    ``events[full,0.05,down].t_s_interpolated``, ``ellipses[near-singular*]`` any near-singular
    ellipse whatever its label goes on to say."""
    pattern = re.escape(prefix).replace(re.escape("*"), r"[^\]]*")
    return re.fullmatch(pattern + r"(?:[.\[].*)?", path) is not None


class Verdict:
    """The verdict over a list of compared ``columns``: shared by record pairs and goldens."""

    columns: list[ColumnResult]

    @property
    def equivalent(self) -> bool:
        """True when no deciding column differs beyond tolerance."""
        return not any(c.decides for c in self.columns)

    @property
    def differing(self) -> list[ColumnResult]:
        """Deciding columns that differ, in document order (config before traces)."""
        return [c for c in self.columns if c.decides]

    @property
    def first_difference(self) -> ColumnResult | None:
        """The first deciding column that differs, in document order."""
        return next(iter(self.differing), None)


@dataclass
class PairComparison(Verdict):
    """Every column of ``other`` against ``reference``, with comparability and the verdict."""

    reference: LoadedRecord
    other: LoadedRecord
    tol: Tolerance
    columns: list[ColumnResult]
    not_comparable: dict[str, str]
    n_ticks: int
    alignment: Alignment | None = None
    """Set when two sweeps at different rates were aligned on the elbow angle."""
    numbers_only: bool = False
    """True when only the record's numbers decide (``--numbers-only``)."""

    @property
    def numbers_equivalent(self) -> bool:
        """True when none of the numbers (traces, events, outcomes ...) differs, whatever the
        config, inputs or provenance do."""
        return not any(c.number and (c.decides or (c.status == "not_comparable"
                                                    and not c.informational and not c.ignored))
                       for c in self.columns)

    @property
    def ignored(self) -> list[ColumnResult]:
        """Columns that differ but were set aside by ``--numbers-only``, in document order."""
        return [c for c in self.columns if c.ignored and c.differs]

    @property
    def differing_besides_numbers(self) -> list[ColumnResult]:
        """Deciding columns that differ and are not numbers (config, input hashes ...)."""
        return [c for c in self.differing if not c.number]

    def tick_at(self, index: int) -> tuple[str, int]:
        """(record, tick) of entry ``index`` of a per-tick column: ``("reference", k)``, or with
        an alignment the target record's tick of compared point ``index``."""
        if self.alignment is None:
            return "reference", index
        ticks = self.alignment.target_ticks
        return self.alignment.target, int(ticks[index]) if 0 <= index < len(ticks) else index

    @property
    def first_tick_difference(self) -> ColumnResult | None:
        """The per-tick column whose first difference comes at the earliest tick."""
        ticks = [c for c in self.differing if c.per_tick and c.index is not None]
        return min(ticks, key=lambda c: c.index[0]) if ticks else None  # type: ignore[index]

    @property
    def urdf_differs(self) -> bool:
        """True when both records name the same robot but loaded URDF files of different SHA-256."""
        a, b = self.reference.record.robot, self.other.record.robot
        return a.name == b.name and a.urdf_sha256 != b.urdf_sha256

    def per_tick_errors(self) -> list[ColumnResult]:
        """Every deciding per-tick column, with max abs and rel errors where numeric."""
        return [c for c in self.columns if c.per_tick and not c.informational and not c.sampled
                and not c.ignored]

    def largest_deviations(self, n: int = 8) -> list[ColumnResult]:
        """Deciding numeric columns furthest outside (or least inside) tolerance, worst first.

        List lengths (``events[#]``) are not deviations: they are reported in words.
        """
        numeric = [c for c in self.columns
                   if not c.informational and not c.sampled and not c.ignored
                   and c.max_rel is not None
                   and c.max_abs and not c.path.endswith("[#]")
                   and c.status != "not_comparable"]
        return sorted(numeric, key=lambda c: (c.excess, c.max_abs or 0.0), reverse=True)[:n]

    def max_errors(self) -> tuple[float, float]:
        """Max abs and max rel error over every deciding numeric column: not the columns that
        are not comparable, nor list lengths (said in words), nor, for aligned records, the
        crossing angles, which are compared within one elbow step instead."""
        numeric = [c for c in self.columns
                   if not c.informational and not c.sampled and not c.ignored
                   and c.max_abs is not None
                   and c.status != "not_comparable" and not c.path.endswith("[#]")
                   and not (self.alignment is not None and is_crossing_angle(c.path))]
        return (max((c.max_abs or 0.0 for c in numeric), default=0.0),
                max((c.max_rel or 0.0 for c in numeric), default=0.0))


def flat_view(loaded: LoadedRecord) -> dict[str, Any]:
    """The record's columns as compared: :func:`flatten` of its :func:`equivalence_view`."""
    return flatten(equivalence_view(loaded))


def compare_pair(ref: LoadedRecord, other: LoadedRecord, tol: Tolerance, *,
                 numbers_only: bool = False,
                 flats: tuple[dict[str, Any], dict[str, Any]] | None = None) -> PairComparison:
    """Compare every column of ``other`` with ``ref`` (aligned on the elbow angle, or on time for
    servo runs and motions, when the rates differ: :func:`jacolab.compare.align.trace_alignment`).

    ``numbers_only``: columns that are not numbers (:func:`is_number_column`) never decide; a
    number that is not comparable (defined differently, migrated) does. ``flats``: the two
    records' :func:`flat_view` when the caller has them (copied here, never changed).
    """
    a, b = (flat_view(ref), flat_view(other)) if flats is None else (dict(flats[0]),
                                                                     dict(flats[1]))
    reasons = incomparable_columns(ref, other, a, b)
    n_ticks = len(ref.record.traces.t_s)
    alignment = trace_alignment(ref.record, other.record)
    aligned = set(align_columns(a, b, alignment)) if alignment is not None else set()
    target_flat = b if alignment is not None and alignment.target == "other" else a
    ctx = None if alignment is not None else context_from_flat(a, other_ill_tick=_ill_tick(b))
    columns = []
    for path in dict.fromkeys([*a, *b]):
        x, y = a.get(path, ABSENT), b.get(path, ABSENT)
        result = judge_column(x, y, tol, path, ctx)
        result.informational = result.informational or is_informational(path)
        result.per_tick = (path in aligned if alignment is not None else
                           isinstance(x, list) and len(x) == n_ticks and n_ticks > 1)
        if alignment is not None and not result.informational:
            _aligned_verdict(result, x, y, tol, alignment, target_flat)
        if path.endswith("[#]") and result.differs:
            result.detail = count_sentence(path, x, y, ref, other)
        if path in reasons and not result.informational:
            result.status = "not_comparable"
            result.detail = reasons[path]
        result.number = is_number_column(path)
        if numbers_only:
            result.ignored = not result.number and not result.informational
            result.incomparable_decides = result.status == "not_comparable" and result.number
        columns.append(result)
    return PairComparison(ref, other, tol, columns, reasons, n_ticks, alignment, numbers_only)


def _aligned_verdict(result: ColumnResult, x: Any, y: Any, tol: Tolerance, al: Alignment,
                     target_flat: dict[str, Any]) -> None:
    """Sampled columns never decide; crossing angles agree within one elbow step."""
    reason = sampled_reason(result.path, al.axis)
    if reason is not None:
        result.sampled = reason
        return
    if is_crossing_angle(result.path) and _is_number(x) and _is_number(y):
        step = al.crossing_step_deg(crossing_column_tick(target_flat, result.path))
        err = abs(float(y) - float(x))
        limit = step + tol.atol + tol.rtol * abs(float(x))
        result.status = "same" if err == 0 else ("close" if err <= limit else "different")
        result.excess = _excess(err, limit)
        result.max_abs, result.max_rel = err, _rel(err, float(x))
        result.detail = (f"{_short(x)} vs {_short(y)} deg: {err:.4g} deg apart, "
                         f"{'within' if err <= limit else 'more than'} one elbow step of the "
                         f"coarser record there ({step:.4g} deg)")


def _crossing_words(record: LoadedRecord) -> str:
    items = [f"{e.kind} {e.threshold:g} {e.direction} at {e.elbow_deg:.4f} deg"
             for e in record.record.events]
    shown = "; ".join(items[:6]) + (f"; and {len(items) - 6} more" if len(items) > 6 else "")
    return f" ({shown})" if items else ""


def count_sentence(path: str, x: Any, y: Any, ref: LoadedRecord, other: LoadedRecord) -> str:
    """A list length that differs, in words: ``the reference has 3 crossings (...), the other
    4 (...)``; other lists: ``entries``."""
    def n(v: Any) -> str:
        return "none" if v is ABSENT else str(v)

    if path == "events[#]":
        return (f"the reference record has {n(x)} crossing(s){_crossing_words(ref)}, the other "
                f"{n(y)}{_crossing_words(other)}")
    name = path[:-3]
    return f"the reference record has {n(x)} {name} entries, the other {n(y)}"


@dataclass
class CompareReport:
    """All records compared: the valid ones, the invalid ones, and the pairwise verdicts."""

    records: list[LoadedRecord]
    invalid: list[InvalidRecord]
    tol: Tolerance
    reference: LoadedRecord | None = None
    pairs: list[PairComparison] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    numbers_only: bool = False
    """True when only the records' numbers decide (``--numbers-only``)."""
    flats: dict[int, dict[str, Any]] = field(default_factory=dict, repr=False, compare=False)
    """Each record's :func:`flat_view`, by ``id`` of the record: flattened once per report."""

    def flat_of(self, record: LoadedRecord) -> dict[str, Any]:
        """The :func:`flat_view` of one of the report's records, flattened once (do not change
        it: copy it first)."""
        key = id(record)
        if key not in self.flats:
            self.flats[key] = flat_view(record)
        return self.flats[key]

    @property
    def has_verdict(self) -> bool:
        """True when a verdict is given (two records, or a baseline)."""
        return bool(self.pairs)

    @property
    def exit_code(self) -> int:
        """2 if any input is invalid (or nothing to compare); else 1 if a pair differs; else 0."""
        if self.invalid or len(self.records) < 2:
            return 2
        return 1 if any(not p.equivalent for p in self.pairs) else 0


def find_baseline(records: Sequence[LoadedRecord], baseline: str) -> LoadedRecord:
    """The record whose id is ``baseline`` (or starts with it, if unique)."""
    exact = [r for r in records if r.record_id == baseline]
    hits = exact or [r for r in records if r.record_id.startswith(baseline)]
    if len(hits) == 1:
        return hits[0]
    ids = ", ".join(r.record_id for r in records) or "(none)"
    why = "matches several records" if hits else "matches no record"
    raise RecordError(f"--baseline {baseline!r} {why}. Record ids found: {ids}.")


def build_report(
    records: list[LoadedRecord],
    invalid: list[InvalidRecord],
    tol: Tolerance,
    baseline: str | None = None,
    *,
    numbers_only: bool = False,
) -> CompareReport:
    """Compare against ``baseline`` (or the first of exactly two records); else only report.

    ``numbers_only`` (see :func:`compare_pair`) needs a verdict: with more than two records and
    no ``baseline`` it is a :class:`~jacolab.errors.SpecError` (exit 2), not silently unused.
    """
    report = CompareReport(records=records, invalid=invalid, tol=tol, numbers_only=numbers_only)
    if baseline is not None:
        report.reference = find_baseline(records, baseline)
    elif len(records) == 2:
        report.reference = records[0]
    elif numbers_only and len(records) > 2:
        from jacolab.errors import SpecError

        raise SpecError(f"--numbers-only changes a verdict, and {len(records)} records without "
                        "--baseline get none (a report only): give exactly two records, or "
                        "--baseline RECORD_ID to compare every other record against one.")
    if report.reference is not None:
        ref = report.reference
        report.pairs = [compare_pair(ref, r, tol, numbers_only=numbers_only,
                                     flats=(report.flat_of(ref), report.flat_of(r)))
                        for r in records if r is not ref]
    shas: dict[str, set[str]] = {r.record.robot.name: set() for r in records}
    for r in records:
        shas[r.record.robot.name].add(r.record.robot.urdf_sha256)
    for robot, found in shas.items():
        if len(found) > 1:
            report.warnings.append(
                f"The {robot} records loaded URDF files with different SHA-256 "
                f"({', '.join(sorted(s[:12] for s in found))}): the robot model itself differs."
            )
    return report
