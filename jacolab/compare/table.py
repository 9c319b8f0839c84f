"""The side-by-side table of ``jacolab compare``: one column per record, one row per figure.

Rows are read from the records (setup, versions, outcomes, extra sections such as ``crosscheck``)
and marked: ``≠`` the row differs between records beyond tolerance, ``~`` it differs but is
informational (times, ids, latency, provenance: never decides), ``≈`` it differs only by
sampling (records at different rates, aligned on the elbow angle or on time: the rate, tick
counts, values at ticks the rate chose, crossing angles within one elbow step; never decides),
``n/c`` not comparable (the metric is defined differently; the reason is listed under the
table). With a baseline, numeric cells show their absolute and relative deltas against it.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from functools import partial
from typing import Any

from jacolab.compare.flatten import leaf_key, section
from jacolab.compare.pair import (
    ABSENT,
    CompareReport,
    Tolerance,
    compare_values,
    is_informational,
)
from jacolab.compare.pair import TIMING_FAILURE_CODES as TIMING
from jacolab.formatting import Notation, number
from jacolab.record.columns import is_number_column
from jacolab.record.io import LoadedRecord
from jacolab.record.models import CrossingEvent

CORE_SECTIONS = frozenset({
    "schema_version", "record_id", "lab", "created_at", "seed", "provenance", "robot", "config",
    "metrics", "latency", "traces", "summary", "outcomes", "events", "ellipses", "failures",
    "failures_note", "artifacts",
})
VERDICT_KEYS = frozenset({"verdict", "agree", "pass", "passed", "ok", "status", "outcome",
                          "equivalent"})
OUTCOME_KEYS = ("outcome", "outcomes", "summary", "result")
"""An extra section with no verdict field shows its outcome sub-object, else its first fields."""
MAX_SECTION_ROWS = 30


@dataclass
class CompareRow:
    """One table row: raw values (for diffing) and cells (for showing), one per record."""

    label: str
    values: list[Any]
    cells: list[str]
    informational: bool = False
    columns: tuple[str, ...] = ()
    mark: str = ""
    note: str = ""


@dataclass
class CompareTable:
    """The rows of a report, the record headers, and notes printed under the table."""

    headers: list[str]
    rows: list[CompareRow]
    notes: list[str] = field(default_factory=list)


def _g(value: Any, digits: int = 6, notation: Notation = "g", none: str = "null") -> str:
    """A cell: floats through :func:`~jacolab.formatting.number`, lists comma-joined, ints and
    strings as they are, null as ``none``, a value the record does not have as ``-``."""
    if value is ABSENT:
        return "-"
    if value is None:
        return none
    if isinstance(value, float):
        return number(value, digits, notation)
    if isinstance(value, list):
        return ", ".join(_g(v, digits, notation, none) for v in value)
    return str(value)


def _row(label: str, records: list[LoadedRecord], get: Callable[[LoadedRecord], Any],
         show: Callable[[Any], str] = _g, *, info: bool = False,
         columns: tuple[str, ...] = ()) -> CompareRow:
    values = []
    for r in records:
        try:
            values.append(get(r))
        except (KeyError, IndexError, AttributeError, StopIteration):
            values.append(ABSENT)
    return CompareRow(label, values, [show(v) for v in values], info, columns)


def _kinds(records: list[LoadedRecord]) -> list[str]:
    return list(dict.fromkeys(k for r in records for k in r.record.traces.kinds))


def _pairs(records: list[LoadedRecord]) -> list[tuple[str, float]]:
    return list(dict.fromkeys((o.kind, o.threshold) for r in records for o in r.record.outcomes))


def _crossing_angle(e: CrossingEvent) -> float:
    """The sub-tick (interpolated) crossing angle; the tick's angle in a v1 record."""
    return e.elbow_deg if e.elbow_deg_interpolated is None else e.elbow_deg_interpolated


def _crossings(r: LoadedRecord, kind: str, c: float) -> Any:
    outcome = next(o for o in r.record.outcomes if o.kind == kind and o.threshold == c)
    events = [e for e in r.record.events if e.kind == kind and e.threshold == c]
    return [_crossing_angle(e) for e in events] if events else outcome.outcome.replace("_", " ")


def _crossing_cell(r: LoadedRecord, kind: str, c: float) -> str:
    events = [e for e in r.record.events if e.kind == kind and e.threshold == c]
    if not any(o.kind == kind and o.threshold == c for o in r.record.outcomes):
        return "-"
    if not events:
        return _g(_crossings(r, kind, c))
    return " ".join(f"{'↓' if e.direction == 'down' else '↑'}{_crossing_angle(e):.4f}"
                    for e in events)


def _summary(r: LoadedRecord, kind: str, attr: str) -> Any:
    return getattr(next(s for s in r.record.summary if s.kind == kind), attr)


def _refined(r: LoadedRecord, kind: str, attr: str) -> Any:
    refined = _summary(r, kind, "refined")
    return ABSENT if refined is None else getattr(refined, attr)


def _provenance(r: LoadedRecord, name: str) -> Any:
    return getattr(r.record.provenance, name)


def _blas(r: LoadedRecord) -> str | None:
    """Library, version and selected kernel, e.g. ``openblas 0.3.31.188.0 (Haswell)``."""
    p = r.record.provenance
    if p.blas is None:
        return None
    return " ".join(x for x in (p.blas, p.blas_version) if x) + (
        f" ({p.blas_kernel})" if p.blas_kernel else "")


def _failures(r: LoadedRecord, timing: bool) -> list[str]:
    return sorted(f"{f.code}" + (f" ({f.kind})" if f.kind else "") for f in r.record.failures
                  if (f.code in TIMING) == timing)


def _setup_rows(records: list[LoadedRecord]) -> list[CompareRow]:
    def version(r: LoadedRecord) -> str:
        return str(r.source_version) + (" (migrated)" if r.migrations else "")

    def sweep(r: LoadedRecord) -> list[Any]:
        """First and last elbow angle and how the elbow got there: a scripted sweep's profile;
        a servo run's loop (the end is where the task drives it; where it got is the
        ``final_elbow_deg`` outcome row); a recorded motion, whose elbow may turn back, with its
        range."""
        c, elbow = r.record.config, r.record.traces.elbow_deg
        if r.record.kind == "motion":
            how = f"recorded; min {min(elbow):g}, max {max(elbow):g}" if elbow else "recorded"
        elif r.record.kind == "servo":
            how = "servo target"
        else:
            how = c.profile
        return [c.elbow_from_deg, c.elbow_to_deg, how]

    return [
        _row("file", records, lambda r: str(r.path), info=True),
        _row("record id", records, lambda r: r.record_id, info=True, columns=("record_id",)),
        _row("created (UTC)", records, lambda r: r.record.created_at.strftime("%Y-%m-%d %H:%M:%S"),
             info=True),
        _row("schema version", records, version, columns=("schema_version",)),
        _row("lab", records, lambda r: r.record.lab, columns=("lab",)),
        _row("robot", records, lambda r: r.record.robot.name, columns=("robot.name",)),
        _row("tool link / elbow joint", records,
             lambda r: f"{r.record.robot.tool_link} / {r.record.robot.elbow_joint}",
             columns=("robot.tool_link", "robot.elbow_joint")),
        _row("URDF sha256", records, lambda r: r.record.robot.urdf_sha256[:12],
             columns=("robot.urdf_sha256",)),
        _row("Jacobian kinds", records, lambda r: list(r.record.traces.kinds),
             columns=("config.jacobian",)),
        _row("thresholds", records, lambda r: r.record.config.thresholds,
             columns=("config.thresholds",)),
        _row("elbow sweep [deg]", records, sweep,
             lambda v: "-" if v is ABSENT else f"{v[0]:g} -> {v[1]:g} ({v[2]})",
             columns=("config.elbow_from_deg", "config.elbow_to_deg", "config.profile")),
        _row("seed", records, lambda r: r.record.seed, columns=("seed",)),
        _row("rate [Hz]", records, lambda r: r.record.config.rate_hz, columns=("config.rate_hz",)),
        _row("duration [s]", records, lambda r: r.record.config.duration_s,
             columns=("config.duration_s",)),
        _row("ticks", records, lambda r: len(r.record.traces.t_s), columns=("traces.t_s",)),
        _row("task speed [m/s]", records, lambda r: r.record.config.task_speed_mps,
             columns=("config.task_speed_mps",)),
        *[_row(f"version: {name}", records, partial(_provenance, name=name), info=True)
          for name in ("jacolab", "python", "numpy", "pybullet", "pinocchio", "platform")],
        _row("computed on: CPU", records, partial(_provenance, name="cpu_model"), info=True),
        _row("computed on: BLAS", records, _blas, info=True),
        _row("git commit", records, lambda r: (r.record.provenance.git_commit or "-")[:10]
             + (" (dirty)" if r.record.provenance.git_dirty else ""), info=True),
    ]


def _outcome_rows(records: list[LoadedRecord]) -> list[CompareRow]:
    rows = []
    for kind, c in _pairs(records):
        row = _row(f"{kind}: sigma_min < {c:g} at elbow [deg]", records,
                   partial(_crossings, kind=kind, c=c),
                   columns=(f"outcomes[{kind},{c!r}]", f"events[{kind},{c!r}"))
        row.cells = [_crossing_cell(r, kind, c) for r in records]
        rows.append(row)
    for kind in _kinds(records):
        summary: tuple[tuple[str, str, int, Notation], ...] = (
            ("min sigma_min", "min_sigma_min", 7, "e"), ("min w", "min_w", 7, "e"),
            ("max kappa", "max_kappa", 6, "g"), ("min rank", "min_rank", 6, "g"))  # rank: an int
        for label, attr, digits, notation in summary:
            rows.append(_row(f"{kind}: {label}", records, partial(_summary, kind=kind, attr=attr),
                             partial(_g, digits=digits, notation=notation, none="unbounded"),
                             columns=(f"summary[{kind}].{attr}",)))
        refined: tuple[tuple[str, str, int, Notation], ...] = (
            ("refined min sigma_min", "sigma_min", 7, "e"),
            ("refined min at elbow [deg]", "elbow_deg", 4, "f"), ("refined rank", "rank", 6, "g"))
        for label, attr, digits, notation in refined:
            rows.append(_row(f"{kind}: {label}", records, partial(_refined, kind=kind, attr=attr),
                             partial(_g, digits=digits, notation=notation, none="-"),
                             columns=(f"summary[{kind}].refined.{attr}",)))
    rows += [
        _row("latency p50 [us]", records, lambda r: r.record.latency.p50_s * 1e6,
             lambda v: _g(v, 1, "f"), info=True),
        _row("latency p95 [us]", records, lambda r: r.record.latency.p95_s * 1e6,
             lambda v: _g(v, 1, "f"), info=True),
        _row("failure labels", records, lambda r: _failures(r, False),
             lambda v: _g(v) if v else "none", columns=("failures",)),
        _row("timing failure labels", records, lambda r: _failures(r, True),
             lambda v: _g(v) if v else "none", info=True),
    ]
    return rows


def _section_rows(records: list[LoadedRecord], report: CompareReport) -> list[CompareRow]:
    """Scalar leaves of sections jacolab's core does not know (crosscheck, servo, ...).

    Shown per section: its verdict-like fields (:data:`VERDICT_KEYS`) if any, else the fields of
    its outcome sub-object (:data:`OUTCOME_KEYS`), else its first scalar fields.
    """
    flats = [report.flat_of(r) for r in records]
    extra = list(dict.fromkeys(section(p) for f in flats for p in f
                               if section(p) not in CORE_SECTIONS))
    rows: list[CompareRow] = []
    for name in extra:
        paths = [p for p in dict.fromkeys(p for f in flats for p in f)
                 if (p == name or p.startswith((name + ".", name + "[")))
                 and not any(isinstance(f.get(p), list) for f in flats)]
        if all(f.get(p) is None for p in paths for f in flats):
            continue  # the section is absent (null) in every record
        verdicts = [p for p in paths if leaf_key(p) in VERDICT_KEYS]
        outcome = [p for p in paths if p.startswith(tuple(f"{name}.{k}." for k in OUTCOME_KEYS))]
        chosen = verdicts or outcome or paths
        for p in chosen[:MAX_SECTION_ROWS]:
            values = [f.get(p, ABSENT) for f in flats]
            rows.append(CompareRow(p, values, [_g(v) for v in values], is_informational(p), (p,)))
        if len(chosen) > MAX_SECTION_ROWS:
            rows.append(CompareRow(f"{name}: {len(chosen) - MAX_SECTION_ROWS} more fields",
                                   [None] * len(records), [""] * len(records), True))
    return rows


def _delta(value: Any, ref: Any) -> str:
    if not (isinstance(value, int | float) and isinstance(ref, int | float)) or isinstance(
            value, bool) or value == ref:
        return ""
    d = value - ref
    rel = f", {number(d / abs(ref), plus=True)} rel" if ref else ""
    return f" (Δ {number(d, plus=True)}{rel})"


def _mark(rows: Iterable[CompareRow], reference: int, report: CompareReport,
          tol: Tolerance) -> None:
    incomparable = {p: f"{why} (vs {pair.other.record_id})" for pair in report.pairs
                    for p, why in pair.not_comparable.items()}
    aligned = any(pair.alignment is not None for pair in report.pairs)
    deciding = [c.path for pair in report.pairs for c in pair.columns if c.decides]
    for row in rows:
        if not row.values:  # no valid record at all: nothing to mark
            continue
        ref = row.values[reference]
        differs = any(compare_values(ref, v, tol).differs for v in row.values)
        nc = next((why for col in row.columns for p, why in incomparable.items()
                   if p == col or p.startswith(col)), None)
        if nc and not row.informational:
            row.mark, row.note = "n/c", nc
        elif differs and row.informational:
            row.mark = "~"
        elif differs and aligned and row.columns and not any(
                p == col or p.startswith(col) for col in row.columns for p in deciding):
            row.mark = "≈"
        elif differs:
            row.mark = "≠"


def build_table(report: CompareReport, *, only_changed: bool = False) -> CompareTable:
    """Rows for every record of ``report``, marked; with a baseline, numeric deltas added."""
    records = report.records
    ref_index = records.index(report.reference) if report.reference in records else 0
    rows = _setup_rows(records) + _outcome_rows(records) + _section_rows(records, report)
    if report.numbers_only:  # rows of anything but the numbers are shown, never deciding
        for row in rows:
            if row.columns and not any(is_number_column(c) for c in row.columns):
                row.informational = True
    _mark(rows, ref_index, report, report.tol)
    if report.reference is not None:
        for row in rows:
            ref = row.values[ref_index]
            row.cells = [cell + ("" if i == ref_index else _delta(v, ref))
                         for i, (cell, v) in enumerate(zip(row.cells, row.values, strict=True))]
    headers = [r.record_id + (" (reference)" if r is report.reference else "") for r in records]
    if only_changed:
        rows = [r for r in rows if r.mark]
    notes = [f"n/c {row.label}: {row.note}" for row in rows if row.mark == "n/c"]
    return CompareTable(headers=headers, rows=rows, notes=notes)
