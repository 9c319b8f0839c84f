"""Render a :class:`~jacolab.compare.pair.CompareReport` as a rich table, Markdown, or JSON.

The three formats say the same things: invalid inputs (file and field), warnings (a URDF that
differs), the side-by-side table with its marks, and for each compared pair the verdict, the
tolerance, the first differing column and tick, and the max abs / rel error of every per-tick
column.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from rich.cells import cell_len
from rich.console import Console
from rich.table import Table as RichTable
from rich.text import Text

from jacolab.compare.align import is_crossing_angle
from jacolab.compare.environment import provenance_differences
from jacolab.compare.flatten import parent
from jacolab.compare.pair import ColumnResult, CompareReport, PairComparison
from jacolab.compare.table import CompareRow, CompareTable
from jacolab.formatting import markdown_table, number
from jacolab.record.io import LoadedRecord
from jacolab.report.fit import is_wide, print_at_width

MAX_LISTED = 12
WIDE = 1_000_000
"""The width the compare table is laid out for under ``--wide``: every column at full width."""
LEGEND = ("marks: ≠ differs beyond tolerance; ~ differs, informational (never decides); "
          "n/c not comparable")
SAMPLING_LEGEND = ("; ≈ differs only by sampling (different rates, traces aligned on the "
                   "elbow angle or on time; never decides)")


def legend(table: CompareTable) -> str:
    """The marks legend, with ``≈`` explained when a row carries it."""
    return LEGEND + (SAMPLING_LEGEND if any(r.mark == "≈" for r in table.rows) else "")


def _tick_where(pair: PairComparison, index: int) -> str:
    which, tick = pair.tick_at(index)
    tr = (pair.reference if which == "reference" else pair.other).record.traces
    if 0 <= tick < len(tr.t_s):
        return f" (t = {tr.t_s[tick]:.4g} s, elbow {tr.elbow_deg[tick]:.5g} deg in the {which})"
    return ""


def _first_tick_line(pair: PairComparison, column: ColumnResult) -> str:
    index = column.index[0] if column.index is not None else 0
    if pair.alignment is None:
        return f"First differing tick: tick {index} in {column.path}{_tick_where(pair, index)}."
    which, tick = pair.tick_at(index)
    point = "elbow angle" if pair.alignment.axis == "elbow_deg" else "time"
    return (f"First differing {point}: tick {tick} of the {which} record in {column.path}"
            f"{_tick_where(pair, index)}.")


def _alignment_lines(pair: PairComparison) -> list[str]:
    al = pair.alignment
    if al is None:
        return []
    lines = [al.describe()]
    angles = [c for c in pair.columns if c.max_abs is not None and is_crossing_angle(c.path)]
    if angles:
        worst = max(angles, key=lambda c: c.max_abs or 0.0)
        ok = all(not c.differs for c in angles)
        lines.append(f"Crossing angles ({len(angles)}) compared within one elbow step of the "
                     f"coarser record at each crossing: largest difference "
                     f"{number(worst.max_abs)} deg ({worst.path}); "
                     + ("all within." if ok else "some are not (listed above)."))
    sampled = [c for c in pair.columns if c.sampled and c.differs]
    if sampled:
        shown = ", ".join(c.path for c in sampled[:6])
        more = f" and {len(sampled) - 6} more" if len(sampled) > 6 else ""
        lines.append(f"Values taken at ticks each rate chose (tick indices and times, event "
                     f"values, sampled extremes, ellipses, cross-check postures, label messages) "
                     f"are shown, never deciding: {len(sampled)} differ ({shown}{more}).")
    return lines


def _grouped(columns: list[ColumnResult]) -> list[tuple[str, str]]:
    """(path, detail) per differing column; the fields of an element present in one record only
    collapse into one entry for the element (``outcomes[full,0.05]: absent in the other``)."""
    out: list[tuple[str, str]] = []
    last = ""
    for c in columns:
        element = parent(c.path)
        if c.status == "missing" and element.endswith("]"):
            if element != last:
                where = "reference" if "reference" in c.detail else "other"
                out.append((element, f"absent in the {where} record"))
                last = element
            continue
        last = ""
        out.append((c.path, c.detail))
    return out


def _points(axis: str) -> str:
    return "elbow angles" if axis == "elbow_deg" else "times"


def computed_on_line(pair: PairComparison) -> str:
    """Where the two runs were computed: the provenance differences (CPU, its vector
    extensions, BLAS kernel, package versions), information that never changes the verdict."""
    differences = provenance_differences(pair.reference.record.provenance,
                                         pair.other.record.provenance)
    if differences:
        return ("Computed on (information, never deciding): " + "; ".join(differences) + ".")
    p = pair.reference.record.provenance
    where = ", ".join(x for x in (p.cpu_model, p.blas, p.blas_version, p.blas_kernel) if x)
    return "Computed on: the same CPU, BLAS kernel and package versions" + (
        f" ({where})." if where else ".")


def verdict_lines(pair: PairComparison) -> list[str]:
    """The verdict of one pair as plain sentences (no per-tick table)."""
    ref, other = pair.reference.record_id, pair.other.record_id
    word = "EQUIVALENT" if pair.equivalent else "DIFFERENT"
    al = pair.alignment
    traces = (f"per-tick traces compared at the same {_points(al.axis)} (linearly interpolated, "
              "see below)" if al is not None else "per-tick traces included")
    scope = f", {NUMBERS_ONLY}" if pair.numbers_only else ""
    lines = [f"Verdict: {other} vs reference {ref}: {word} within {pair.tol}{scope}; {traces}."]
    lines += _alignment_lines(pair)
    max_abs, max_rel = pair.max_errors()
    if pair.equivalent:
        lines.append(f"Max error over every deciding numeric column: abs {number(max_abs)}, "
                     f"rel {number(max_rel)}.")
    else:
        first = pair.first_difference
        assert first is not None
        lines.append(f"First differing column: {first.path}: {first.detail}.")
        tick = pair.first_tick_difference
        if tick is not None and tick.index is not None:
            lines.append(_first_tick_line(pair, tick))
        differing = pair.differing
        groups = len(_grouped(differing))
        lines.append(f"{len(differing)} deciding column(s) differ"
                     + (f" (first {MAX_LISTED} of {groups} entries shown)"
                        if groups > MAX_LISTED else "") + ":")
        lines += [f"  {path}: {detail}" for path, detail in _grouped(differing)[:MAX_LISTED]]
    deviations = pair.largest_deviations(5)
    if deviations:
        lines.append("Largest deviations (error / tolerance): " + "; ".join(
            f"{c.path} abs {number(c.max_abs)} rel {number(c.max_rel)} ({number(c.excess)}x)"
            for c in deviations) + ".")
    if pair.not_comparable:
        by_reason: dict[str, list[str]] = {}
        for path, why in pair.not_comparable.items():
            by_reason.setdefault(why, []).append(path)
        for why, paths in by_reason.items():
            shown = ", ".join(paths[:6]) + (f" and {len(paths) - 6} more" if len(paths) > 6 else "")
            lines.append(f"Not comparable ({why}): {shown}.")
    if pair.urdf_differs:
        lines.append(f"URDF sha256 differs: {pair.reference.record.robot.urdf_sha256[:12]} vs "
                     f"{pair.other.record.robot.urdf_sha256[:12]} (the robot model file changed).")
    lines += _numbers_lines(pair)
    lines.append(computed_on_line(pair))
    info = [c.path for c in pair.columns if c.informational and c.differs]
    if info:
        shown = ", ".join(info[:8]) + (f" and {len(info) - 8} more" if len(info) > 8 else "")
        lines.append(f"Shown, never deciding (timestamps, ids, latency, provenance, plot hashes): "
                     f"{shown} differ.")
    return lines


NUMBERS_ONLY = ("numbers only (traces, events, outcomes, summary, failure labels; config, input "
                "hashes and provenance ignored)")


def _listed(columns: Sequence[ColumnResult], n: int = 8) -> str:
    paths = [c.path for c in columns]
    return ", ".join(paths[:n]) + (f" and {len(paths) - n} more" if len(paths) > n else "")


def _numbers_lines(pair: PairComparison) -> list[str]:
    """What the numbers say beside the verdict: under ``--numbers-only`` the columns set aside;
    otherwise, for a DIFFERENT verdict whose numbers are equivalent, that they are and what else
    differs."""
    if pair.numbers_only:
        ignored = pair.ignored
        return [f"Ignored by --numbers-only: {len(ignored)} column(s) outside the numbers differ "
                f"({_listed(ignored)})." if ignored else
                "Ignored by --numbers-only: nothing outside the numbers differs."]
    if pair.equivalent or not pair.numbers_equivalent:
        return []
    others = pair.differing_besides_numbers
    return [f"The numbers are equivalent (traces, events, outcomes, summary, failure labels "
            f"within the tolerance); what differs is outside them (config, inputs, provenance): "
            f"{_listed(others)}. `jacolab compare --numbers-only` compares the numbers alone."]


def _header_lines(report: CompareReport) -> list[str]:
    lines = [f"{len(report.records)} valid record(s), {len(report.invalid)} invalid (skipped)."]
    lines += [f"INVALID: {bad.message}" if str(bad.path) in bad.message
              else f"INVALID {bad.path}: {bad.message}" for bad in report.invalid]
    lines += [f"WARNING: {w}" for w in report.warnings]
    return lines


def _footer_lines(report: CompareReport) -> list[str]:
    if len(report.records) < 2:
        return [f"Nothing to compare: {len(report.records)} valid record(s); give at least two."]
    if not report.pairs:
        return [f"Report only: {len(report.records)} records and no --baseline, so no verdict "
                "(give --baseline RECORD_ID, or exactly two records, for one)."]
    return []


def print_pair(pair: PairComparison, console: Console, against: str) -> None:
    """The verdict lines of one comparison and its max error per per-tick column."""
    lines = verdict_lines(pair)
    console.print(lines[0], style="bold green" if pair.equivalent else "bold red", markup=False)
    for line in lines[1:]:
        console.print(line, markup=False)
    errors = RichTable(title=f"max error per per-tick column ({against})")
    for col in ("column", "status", "max abs", "max rel"):
        errors.add_column(col, overflow="fold")
    for c in pair.per_tick_errors():
        errors.add_row(*(Text(x) for x in (c.path, c.status, number(c.max_abs), number(c.max_rel))))
    console.print(errors)


def _longest_word(text: str) -> int:
    return max((cell_len(word) for word in text.split()), default=0)


def _shorten(word: str, width: int) -> str:
    """``word`` cut in the middle with an ellipsis when wider than ``width``."""
    if cell_len(word) <= width or width < 5:
        return word
    keep = width - 1
    return word[:keep // 3] + "…" + word[len(word) - (keep - keep // 3):]


def _shorten_words(text: str, width: int) -> str:
    return " ".join(_shorten(word, width) for word in text.split(" "))


@dataclass
class Layout:
    """How the compare table fits a terminal of ``width`` columns (:func:`fit_compare_layout`)."""

    headers: list[str]
    """Column headers: the record ids, or letters A, B, ... explained by ``key``."""
    widths: list[int]
    """Content width of every column (mark, row, one per record); empty when fully stacked."""
    rows: list[CompareRow]
    """Rows shown in the table."""
    stacked: list[CompareRow]
    """Rows too wide for the table, printed below it one record per line."""
    key: list[str]
    """Lines naming each letter's record (letters only)."""


def _table_width(widths: Sequence[int]) -> int:
    """A rich table's width for these content widths: 1 space of padding on each side of every
    cell and a border between and around the columns."""
    return sum(widths) + 3 * len(widths) + 1


def _min_widths(rows: Sequence[CompareRow], headers: Sequence[str]) -> list[int]:
    marks = max((cell_len(r.mark) for r in rows), default=1) or 1
    label = max([_longest_word("row"), *(_longest_word(r.label) for r in rows)])
    cells = [max([_longest_word(h), *(_longest_word(r.cells[j]) for r in rows)])
             for j, h in enumerate(headers)]
    return [marks, label, *cells]


def _max_widths(rows: Sequence[CompareRow], headers: Sequence[str]) -> list[int]:
    marks = max((cell_len(r.mark) for r in rows), default=1) or 1
    label = max([3, *(cell_len(r.label) for r in rows)])
    cells = [max([cell_len(h), *(cell_len(r.cells[j]) for r in rows)])
             for j, h in enumerate(headers)]
    return [marks, label, *cells]


def _spread(low: list[int], high: list[int], room: int) -> list[int]:
    """Widths between ``low`` and ``high`` summing to at most ``room``: each column grows
    from its minimum in turn by one, the one with the most left to gain first."""
    widths = list(low)
    spare = room - sum(widths)
    while spare > 0:
        gains = [h - w for w, h in zip(widths, high, strict=True)]
        j = max(range(len(gains)), key=lambda i: gains[i])
        if gains[j] <= 0:
            break
        step = min(spare, gains[j], max(1, spare // len(widths)))
        widths[j] += step
        spare -= step
    return widths


MIN_TABLE_SHARE = 0.5
"""Below this share of rows left in the table, every row is stacked instead."""


def fit_compare_layout(table: CompareTable, records: Sequence[LoadedRecord], width: int) -> Layout:
    """Choose headers, column widths and the rows to stack so that no line exceeds ``width``
    and no word is broken: every column is at least as wide as its longest word.

    Tried in order: the table as it is; letters for the record headers (with a key above the
    table, the file row moved into the key); then rows whose words are too long for their
    column (a platform string, a long failure code) moved below the table, one record per
    line; and when that would stack more than half of the rows, every row stacked.
    """
    rows = list(table.rows)
    max_w = _max_widths(rows, table.headers)
    min_w = _min_widths(rows, table.headers)
    if _table_width(min_w) <= width:
        return Layout(list(table.headers), _spread(min_w, max_w, width - _table_width(min_w)
                                                   + sum(min_w)), rows, [], [])
    letters = [_letter(i) for i in range(len(records))]
    key = [f"{_letter(i)}{' (reference)' if h.endswith('(reference)') else ''}: "
           f"{r.record_id}, {r.path}" for i, (r, h) in enumerate(zip(records, table.headers,
                                                                      strict=True))]
    key = [_shorten_words(line, width) for line in key]
    rows = [r for r in rows if r.label != "file"]
    stacked: list[CompareRow] = []
    while rows:
        min_w = _min_widths(rows, letters)
        if _table_width(min_w) <= width:
            break
        column = max(range(1, len(min_w)), key=lambda j: min_w[j])
        wide = [r for r in rows if (_longest_word(r.label) if column == 1 else
                                    _longest_word(r.cells[column - 2])) >= min_w[column]]
        stacked += wide
        rows = [r for r in rows if r not in wide]
    if len(rows) < MIN_TABLE_SHARE * len(table.rows) or not rows:
        return Layout(letters, [], [], [r for r in table.rows if r.label != "file"], key)
    order = {id(r): i for i, r in enumerate(table.rows)}
    stacked.sort(key=lambda r: order[id(r)])
    max_w = _max_widths(rows, letters)
    return Layout(letters, _spread(min_w, max_w, width - _table_width(min_w) + sum(min_w)),
                  rows, stacked, key)


def _letter(i: int) -> str:
    return chr(ord("A") + i) if i < 26 else f"R{i + 1}"


def _row_style(row: CompareRow) -> str:
    return "bold yellow" if row.mark in ("≠", "n/c") else ("dim" if row.mark in ("~", "≈")
                                                             else "")


def _print_stacked(rows: Sequence[CompareRow], headers: Sequence[str], console: Console) -> None:
    indent = 4 + max(cell_len(h) for h in headers) + 2
    for row in rows:
        console.print(Text(f"{row.mark or ' ':<3} {row.label}", style=_row_style(row)))
        for h, cell in zip(headers, row.cells, strict=True):
            text = _shorten_words(cell, max(8, console.width - indent))
            console.print(Text(f"    {h:<{indent - 6}}  {text}"), overflow="fold")


def render_rich(report: CompareReport, table: CompareTable, console: Console) -> None:
    """Print the report to a terminal (or a pipe) with rich, within ``console.width``.

    Lines wrap at spaces; the side-by-side table is fitted by :func:`fit_compare_layout`. On a
    console marked wide (``--wide``: :func:`jacolab.report.fit.mark_wide`) the table shows every
    column and row at full width, however wide.
    """
    wide = is_wide(console)
    for line in _header_lines(report):
        console.print(line, style="bold red" if line.startswith("INVALID") else None,
                      markup=False)
    if report.records:
        layout = fit_compare_layout(table, report.records, WIDE if wide else console.width)
        for line in layout.key:
            console.print(line, markup=False)
        if layout.rows:
            t = RichTable(title="jacolab compare", caption=legend(table), show_lines=False)
            names = ["", "row", *layout.headers]
            for name, w in zip(names, layout.widths, strict=True):
                t.add_column(name, width=w, overflow="fold")
            for row in layout.rows:
                t.add_row(*(Text(c) for c in (row.mark, row.label, *row.cells)),
                          style=_row_style(row))
            if wide:
                print_at_width(console, t, _table_width(layout.widths))
            else:
                console.print(t)
        if layout.stacked:
            console.print(f"{'Rows' if layout.rows else 'All rows'} too wide for "
                          f"{console.width} columns, one record per line"
                          + (" (" + legend(table) + "):" if not layout.rows else ":"),
                          markup=False)
            _print_stacked(layout.stacked, layout.headers, console)
    for note in table.notes:
        console.print(note, markup=False)
    for pair in report.pairs:
        print_pair(pair, console, "against the reference")
    for line in _footer_lines(report):
        console.print(line, markup=False)


def render_markdown(report: CompareReport, table: CompareTable) -> str:
    """The report as GitHub Markdown."""
    out = [f"- {line}" for line in _header_lines(report)]
    if report.records:
        out += ["", markdown_table(["", "row", *table.headers],
                                   [[row.mark, row.label, *row.cells] for row in table.rows])]
        out += ["", f"_{legend(table)}_"]
    out += [f"- {n}" for n in table.notes]
    for pair in report.pairs:
        lines = verdict_lines(pair)
        out += ["", f"**{lines[0]}**", ""] + [f"- {line.strip()}" for line in lines[1:]]
        out += ["", markdown_table(
            ["per-tick column", "status", "max abs", "max rel"],
            [[c.path, c.status, number(c.max_abs), number(c.max_rel)]
             for c in pair.per_tick_errors()])]
    out += ["", *_footer_lines(report)] if _footer_lines(report) else []
    return "\n".join(out).strip() + "\n"


def _finite(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else x


def _column_json(c: Any) -> dict[str, Any] | None:
    if c is None:
        return None
    return {"column": c.path, "status": c.status, "detail": c.detail,
            "index": list(c.index) if c.index is not None else None,
            "max_abs": _finite(c.max_abs), "max_rel": _finite(c.max_rel),
            "max_rel_infinite": c.max_rel is not None and math.isinf(c.max_rel),
            "sampled": c.sampled or None}


def _alignment_json(pair: PairComparison) -> dict[str, Any] | None:
    al = pair.alignment
    if al is None:
        return None
    return {"on": al.axis, "method": "linear interpolation (kappa, demand_rad_s as "
            "reciprocals; integer and boolean columns by their neighbouring ticks)",
            "interpolated": al.interpolated, "points": al.n_points, "coincident": al.coincident,
            "overlap": list(al.overlap), "overlap_unit": al.axis_unit,
            "closed_loop": al.closed_loop, "reference_rate_hz": al.ref_rate_hz,
            "other_rate_hz": al.other_rate_hz, "description": al.describe()}


def report_json(report: CompareReport, table: CompareTable) -> dict[str, Any]:
    """The report as a JSON-ready dict (strict: an infinite relative error is null + a flag)."""
    ids = [r.record_id for r in report.records]
    return {
        "tolerance": {"rtol": report.tol.rtol, "atol": report.tol.atol,
                      "rule": "|x - ref| <= atol + rtol*|ref|"},
        "records": [{"path": str(r.path), "record_id": r.record_id, "lab": r.record.lab,
                     "schema_version": r.source_version} for r in report.records],
        "reference": report.reference.record_id if report.reference else None,
        "invalid": [{"path": str(b.path), "message": b.message} for b in report.invalid],
        "warnings": report.warnings,
        "rows": [{"label": row.label, "mark": row.mark, "note": row.note,
                  "informational": row.informational,
                  "cells": dict(zip(ids, row.cells, strict=True))} for row in table.rows],
        "verdicts": [{
            "reference": p.reference.record_id, "record": p.other.record_id,
            "equivalent": p.equivalent,
            "numbers_only": p.numbers_only,
            "numbers_equivalent": p.numbers_equivalent,
            "ignored": [_column_json(c) for c in p.ignored],
            "alignment": _alignment_json(p),
            "first_difference": _column_json(p.first_difference),
            "first_tick_difference": _column_json(p.first_tick_difference),
            "differing": [_column_json(c) for c in p.differing],
            "not_comparable": p.not_comparable,
            "urdf_differs": p.urdf_differs,
            "environment": provenance_differences(p.reference.record.provenance,
                                                  p.other.record.provenance),
            "max_abs": p.max_errors()[0], "max_rel": _finite(p.max_errors()[1]),
            "per_tick_errors": [_column_json(c) for c in p.per_tick_errors()],
            "lines": verdict_lines(p),
        } for p in report.pairs],
        "exit_code": report.exit_code,
    }


def render_json(report: CompareReport, table: CompareTable) -> str:
    """The report as strict JSON text."""
    return json.dumps(report_json(report, table), indent=2, allow_nan=False) + "\n"
