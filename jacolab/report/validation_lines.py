"""What ``jacolab validate`` prints: one line per file, the stale staging folders, the totals.

A valid file gets one ``OK`` line saying what was checked (a record, golden reference, atlas or
sweep summary: each has its own describer in :data:`DESCRIBERS`); an invalid one an ``INVALID``
line per problem; a stale staging folder ``STALE`` (or ``REMOVED`` with ``--clean``). Reads
:class:`~jacolab.record.validate.ValidationResult` values, computes nothing; the only import of
rich here is the console it prints to.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

from rich.console import Console

from jacolab.record.validate import ValidationResult


def _golden_ok(r: ValidationResult) -> str | None:
    g = r.golden
    if g is None:
        return None
    return (f"{r.path} (golden reference of {g.lab}, {len(g.ticks)} of {g.n_ticks} ticks "
            f"stored, record schema v{g.record_schema_version}; `jacolab golden` checks it "
            "against a rerun)")


def _atlas_ok(r: ValidationResult) -> str | None:
    a = r.atlas
    if a is None:
        return None
    return (f"{r.path} (atlas of {a.robot}, {a.axis_a.joint} x {a.axis_b.joint}, {a.axis_a.n} "
            f"x {a.axis_b.n} points, arrays and {len(a.artifacts)} figure(s) intact)")


def _sweep_ok(r: ValidationResult) -> str | None:
    s = r.sweep
    if s is None:
        return None
    counts = ", ".join(f"{n} {k}" for k, n in s.counts.items())
    return (f"{r.path} (sweep of {s.lab}, {len(s.runs)} runs: {counts}; every listed record "
            "present)")


def _record_ok(r: ValidationResult) -> str | None:
    if r.loaded is None:
        return None
    rec = r.loaded.record
    migrated = f", migrated from v{r.loaded.source_version}" if r.loaded.migrations else ""
    return (f"{r.path} ({rec.lab}, {rec.record_id}, schema v{rec.schema_version}{migrated}, "
            f"{len(rec.artifacts)} artifacts intact)")


DESCRIBERS: tuple[Callable[[ValidationResult], str | None], ...] = (
    _golden_ok, _atlas_ok, _sweep_ok, _record_ok)
"""What a valid file was checked as, in this order; the first that applies describes it."""


def ok_line(result: ValidationResult) -> str:
    """``OK       <path> (<what it is and what was checked>)`` for a valid file."""
    described = next(d for d in (f(result) for f in DESCRIBERS) if d is not None)
    return f"OK       {described}"


def invalid_lines(result: ValidationResult) -> list[str]:
    """``INVALID  <path>: <problem>`` per problem (the path once, when the problem names it)."""
    return [f"INVALID  {p if str(result.path) in p else f'{result.path}: {p}'}"
            for p in result.problems]


def staging_line(folder: Path, removed: bool, kept_why: str | None = None) -> str:
    """The line for a stale staging folder: removed (``--clean``), kept and why, or how to
    remove it."""
    if removed and kept_why is not None:
        return f"KEPT     {folder}: {kept_why}."
    if removed:
        return (f"REMOVED  {folder} (stale staging folder of a killed run, with jacolab's marker "
                "inside)")
    return (f"STALE    {folder}: staging folder of a killed run (its process is gone); remove it "
            "with `jacolab validate --clean`.")


def totals_line(results: Sequence[ValidationResult], stale: Sequence[Path], clean: bool,
                failed: int = 0) -> str:
    """``<n> valid, <m> invalid`` and the stale staging folders left, removed or not removable."""
    bad = sum(not r.ok for r in results)
    left = 0 if clean else len(stale)
    tail = f", {left} stale staging folders" if left else ""
    tail += f", {len(stale) - failed} stale staging folders removed" if clean and stale else ""
    tail += f", {failed} could not be removed" if failed else ""
    return f"{len(results) - bad} valid, {bad} invalid{tail}."


def print_validation(console: Console, results: Sequence[ValidationResult],
                     stale: Sequence[Path], clean: bool,
                     kept: Mapping[Path, str] | None = None) -> None:
    """Print every file's lines, the stale staging folders and the totals to ``console``."""
    for r in results:
        if r.ok:
            console.print(ok_line(r), soft_wrap=True, markup=False)
            continue
        for line in invalid_lines(r):
            console.print(line, style="red", soft_wrap=True, markup=False)
    kept = kept or {}
    for folder in stale:
        why = kept.get(folder)
        console.print(staging_line(folder, clean, why),
                      style=None if clean and why is None else "red", soft_wrap=True,
                      markup=False)
    console.print(totals_line(results, stale, clean, len(kept)))
