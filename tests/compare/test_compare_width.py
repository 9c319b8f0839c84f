"""jacolab compare in a terminal: no line wider than the console, no word broken (80 and 120)."""

from __future__ import annotations

import io
import re
from pathlib import Path

import pytest
from rich.console import Console

from jacolab.compare.pair import Tolerance, build_report
from jacolab.compare.table import build_table
from jacolab.record.io import LoadedRecord, load_one
from jacolab.report.compare_render import fit_compare_layout, render_rich, verdict_lines

BOX = re.compile(r"[│┃┏┓┗┛┡┩└┘┳┻╇╈┼━─┠┨┯┷]")


@pytest.fixture(scope="module")
def records(tmp_path_factory: pytest.TempPathFactory) -> list[LoadedRecord]:
    """Three short runs: a reference, a changed threshold, another rate (deep folders)."""
    from jacolab.api import run_lab

    out = tmp_path_factory.mktemp("a-rather-long-folder-name-for-records") / "records"
    loaded = []
    for overrides in ({}, {"thresholds": [0.03]}, {"rate_hz": 50.0}):
        rec = run_lab("lab-ur5", out=out, plots=False, duration_s=0.2,
                      **{"rate_hz": 100.0, **overrides})
        loaded.append(load_one(out / rec.lab / rec.record_id / "record.json"))
    return loaded


def _render(recs: list[LoadedRecord], width: int, **kwargs: object) -> tuple[str, list[str]]:
    report = build_report(recs, [], Tolerance(), **kwargs)  # type: ignore[arg-type]
    table = build_table(report)
    buffer = io.StringIO()
    render_rich(report, table, Console(file=buffer, width=width, color_system=None))
    words = [w for row in table.rows if row.label != "file"
             for text in (row.label, *row.cells) for w in text.split()]
    words += [w for pair in report.pairs for line in verdict_lines(pair) for w in line.split()]
    return buffer.getvalue(), words


@pytest.mark.parametrize("width", [80, 120])
@pytest.mark.parametrize("which", [(0, 1), (0, 2), (0, 1, 2)])
def test_every_line_fits_and_no_word_is_broken(records: list[LoadedRecord], width: int,
                                               which: tuple[int, ...]) -> None:
    recs = [records[i] for i in which]
    baseline = recs[0].record_id if len(recs) > 2 else None
    text, words = _render(recs, width, baseline=baseline)
    lines = text.splitlines()
    print(text)
    assert max(len(line) for line in lines) <= width
    flat = " ".join(BOX.sub(" ", line) for line in lines).split()
    present = set(flat)
    broken = sorted({w for w in words if len(w) <= width - 8 and w not in present
                     and not any(w in token for token in flat)})
    assert not broken, f"words broken across lines at {width} columns: {broken[:10]}"


def test_the_table_stays_side_by_side_where_it_fits(records: list[LoadedRecord]) -> None:
    report = build_report(records[:2], [], Tolerance())
    table = build_table(report)
    wide = fit_compare_layout(table, report.records, 400)
    assert wide.headers == table.headers and not wide.stacked and not wide.key
    narrow = fit_compare_layout(table, report.records, 80)
    assert narrow.headers == ["A", "B"] and narrow.key[0].startswith("A (reference): ")
    assert narrow.rows and len(narrow.rows) >= len(table.rows) // 2
    assert sum(narrow.widths) + 3 * len(narrow.widths) + 1 <= 80
    labels = {r.label for r in narrow.rows} | {r.label for r in narrow.stacked}
    assert labels == {r.label for r in table.rows} - {"file"}  # nothing dropped silently
    assert str(Path(records[0].path).name) in narrow.key[0]
