"""The record commands of ``jacolab``: compare, reproduce, validate, golden (thin Typer wrappers).

Registered on :data:`jacolab.cli.app.app` when :mod:`jacolab.cli.app` is imported. Exit codes, the
same for every command here: 0 equivalent (or valid), 1 different, 2 invalid input.
"""

from __future__ import annotations

import math
import shlex
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.console import Console

from jacolab.cli.app import (
    JSON_HELP,
    app,
    print_json,
    stderr_console,
    stdout_console,
    user_errors,
)

if TYPE_CHECKING:
    from jacolab.compare.pair import Tolerance

RTOL_HELP = "Relative tolerance: |x - ref| <= atol + rtol*|ref| element-wise."
ATOL_HELP = "Absolute tolerance (see --rtol)."


WIDE_HELP = ("Show every column and row of the tables at full width, however wide (lines may "
             "be longer than the terminal); without it tables fit the terminal's width.")


def _console(wide: bool = False) -> Console:
    """stdout console at the terminal's width (COLUMNS; the terminal of stdin or stderr when
    stdout is piped; else 80 columns): tables fit it, unless ``wide`` (``--wide``)."""
    return stdout_console(wide=wide)


def _tolerance(rtol: float | None, atol: float | None) -> Tolerance:
    from jacolab.compare.pair import DEFAULT_ATOL, DEFAULT_RTOL, Tolerance
    from jacolab.errors import SpecError

    tol = Tolerance(DEFAULT_RTOL if rtol is None else rtol, DEFAULT_ATOL if atol is None else atol)
    for flag, value, top in (("--rtol", tol.rtol, 1.0), ("--atol", tol.atol, math.inf)):
        if not (math.isfinite(value) and 0 <= value <= top):
            limit = " and <= 1 (100 %)" if top < math.inf else ""
            raise SpecError(f"{flag} {value:g} is not allowed: tolerances must be finite numbers "
                            f">= 0{limit}; an infinite or huge tolerance would call any two "
                            "records equivalent.")
    return tol


@app.command("compare")
@user_errors
def compare_command(
    paths: Annotated[list[Path], typer.Argument(help="Record files or folders (recursive).")],
    baseline: Annotated[
        str | None, typer.Option(help="Record id to compare every other record against.")
    ] = None,
    rtol: Annotated[float | None, typer.Option(help=RTOL_HELP)] = None,
    atol: Annotated[float | None, typer.Option(help=ATOL_HELP)] = None,
    fmt: Annotated[
        str, typer.Option("--format", help="Output: table (rich), markdown or json.")
    ] = "table",
    only_changed: Annotated[
        bool, typer.Option("--only-changed", help="Show only rows that differ.")
    ] = False,
    plot: Annotated[
        Path | None, typer.Option(help="Write sigma_min and w vs elbow angle for all records.")
    ] = None,
    numbers_only: Annotated[
        bool, typer.Option("--numbers-only", help="Let only the numbers decide: traces, events, "
                           "outcomes, summary, failure labels. Config, input hashes (URDF, "
                           "motion file) and provenance are shown, never deciding: the same "
                           "motion given in radians and in degrees compares equivalent.")
    ] = False,
    wide: Annotated[bool, typer.Option("--wide", help=WIDE_HELP)] = False,
    as_json: Annotated[bool, typer.Option("--json", help=JSON_HELP + " Same as --format json.")
                       ] = False,
) -> None:
    """Compare records side by side; with two records or --baseline, give a verdict.

    Sweeps at different rates are aligned on the elbow angle (linear interpolation, stated in
    the verdict). A verdict whose numbers are equivalent while config, inputs or provenance
    differ says so (--numbers-only lets the numbers alone decide). Exit 0 equivalent within
    tolerance (or report only), 1 different, 2 invalid input.
    """
    from jacolab.compare.pair import build_report
    from jacolab.compare.table import build_table
    from jacolab.errors import SpecError
    from jacolab.record.discover import InvalidRecord, load_many, repeated_files
    from jacolab.report.compare_render import render_markdown, render_rich, report_json

    if fmt not in ("table", "markdown", "json"):
        raise SpecError(f"--format {fmt!r} is not one of table, markdown, json.")
    if as_json and fmt == "markdown":
        raise SpecError("--json and --format markdown ask for two outputs: give one of them.")
    tol = _tolerance(rtol, atol)
    if plot is not None:
        from jacolab.report.compare_plot import check_plot_target

        check_plot_target(plot)  # refuse a bad target before comparing, not after
    skipped: list[InvalidRecord] = []
    records, invalid = load_many(paths, skipped=skipped)
    for note in skipped:
        stderr_console().print(f"Skipped: {note.message}", soft_wrap=True, highlight=False,
                               markup=False)
    report = build_report(records, invalid, tol, baseline, numbers_only=numbers_only)
    report.warnings += [f"{p} was given more than once (the same record file); it is compared "
                        "once." for p in repeated_files(paths)]
    table = build_table(report, only_changed=only_changed)
    if plot is not None and records:
        from jacolab.report.compare_plot import plot_overlays

        for written in plot_overlays(records, plot):
            stderr_console().print(f"Plot: {written}", soft_wrap=True, highlight=False)
    if as_json or fmt == "json":
        print_json({"command": "compare", **report_json(report, table)}, report.exit_code)
    elif fmt == "markdown":
        sys.stdout.write(render_markdown(report, table))
    else:
        render_rich(report, table, _console(wide))
    raise typer.Exit(report.exit_code)


@app.command("reproduce")
@user_errors
def reproduce_command(
    record: Annotated[Path, typer.Argument(help="A record.json (or its folder), or a golden.")],
    rtol: Annotated[float | None, typer.Option(help=RTOL_HELP)] = None,
    atol: Annotated[float | None, typer.Option(help=ATOL_HELP)] = None,
    save: Annotated[
        bool, typer.Option(help="Save the new record beside the others (--no-save: don't).")
    ] = True,
    out: Annotated[
        Path | None, typer.Option(help="Folder for the new record (default: beside the old).")
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help=JSON_HELP)] = False,
) -> None:
    """Rerun a record's (or golden reference's) stored config with its seed and compare.

    Exit 0 / 1 / 2.
    """
    from jacolab.record.golden import is_golden_reference
    from jacolab.report.compare_render import print_pair
    from jacolab.report.plots import write_plots
    from jacolab.rerun.reproduce import reproduce

    console = _console()
    command = shlex.join(["jacolab", *sys.argv[1:]])
    if is_golden_reference(record):
        _reproduce_golden(record, _tolerance(rtol, atol) if rtol is not None or atol is not None
                          else None, save, out, command, console, as_json)
    result = reproduce(record, tol=_tolerance(rtol, atol), save=save, out=out, command=command,
                       write_artifacts=write_plots)
    if as_json:
        from jacolab.report.json_summary import reproduce_summary

        print_json(reproduce_summary(result), result.exit_code)
    stored = result.stored.record
    console.print(f"Reproduced {result.stored.path} (lab {stored.lab}, record {stored.record_id}, "
                  f"seed {stored.seed}) as {result.new.record_id}.", soft_wrap=True, markup=False)
    if result.environment:
        console.print("Environment differs from the stored record: "
                      + "; ".join(result.environment) + ".", style="yellow", soft_wrap=True,
                      markup=False)
    else:
        console.print("Environment: same Python, numpy, pybullet, pydantic, jacolab, platform and "
                      "URDF as the stored record.", soft_wrap=True)
    print_pair(result.comparison, console, "rerun vs stored")
    console.print(f"New record: {result.saved}" if result.saved else "New record not saved "
                  "(--no-save).", soft_wrap=True, markup=False)
    raise typer.Exit(result.exit_code)


def _reproduce_golden(
    path: Path, tol: Tolerance | None, save: bool, out: Path | None, command: str,
    console: Console, as_json: bool = False,
) -> None:
    """``jacolab reproduce GOLDEN.json``: the golden check; the rerun is saved unless --no-save."""
    from jacolab.report.plots import write_plots
    from jacolab.rerun.golden import check_golden
    from jacolab.rerun.reproduce import default_out

    target = (out or default_out(path)) if save else None
    check = check_golden(path, tol, out=target, write_artifacts=write_plots if save else None,
                         command=command)
    if as_json:
        from jacolab.report.json_summary import reproduce_golden_summary

        print_json(reproduce_golden_summary(path, check), check.exit_code)
    if check.comparison is not None:
        g, new = check.comparison.golden, check.comparison.new
        console.print(f"Reproduced golden reference {path} (lab {g.lab}, seed {g.seed}) as "
                      f"{new.record_id}.", soft_wrap=True, markup=False)
        console.print("Environment differs from the golden: " + "; ".join(check.environment) + "."
                      if check.environment else "Environment: same Python, numpy, pybullet, "
                      "pydantic, jacolab, platform and URDF as the golden.", soft_wrap=True,
                      markup=False)
    style = {0: "bold green", 1: "bold red", 2: "bold red"}[check.exit_code]
    console.print(check.message(), style=style, soft_wrap=True, markup=False)
    if check.comparison is not None:
        for c in check.comparison.differing[:8]:
            console.print(f"  differs: {c.path}: {c.detail}", soft_wrap=True, markup=False)
        console.print(f"New record: {check.saved}" if check.saved else "New record not saved "
                      "(--no-save).", soft_wrap=True, markup=False)
    raise typer.Exit(check.exit_code)


@app.command("validate")
@user_errors
def validate_command(
    paths: Annotated[
        list[Path] | None,
        typer.Argument(help="Record files or folders (recursive).", show_default="records"),
    ] = None,
    clean: Annotated[
        bool, typer.Option("--clean", help="Remove stale staging folders (.<id>.<pid>.partial) "
                           "left by killed runs: only folders holding jacolab's own marker, "
                           "never a link.")
    ] = False,
    as_json: Annotated[bool, typer.Option("--json", help=JSON_HELP)] = False,
) -> None:
    """Check every record found against the schema and its artifact hashes. Exit 0 or 2.

    Records (record.json), golden references, atlases (atlas.json with its arrays) and sweep
    summaries (sweep.json with the records they list). With no argument, the records/ folder
    here. Stale staging folders left by a killed run are
    reported (exit 2) or, with --clean, removed.
    """
    from jacolab.record.validate import (
        clean_staging,
        stale_staging,
        validate_paths,
        validation_exit_code,
    )

    paths = paths or [_records_here()]
    results = validate_paths(paths)
    stale = stale_staging(paths)
    kept = clean_staging(stale) if clean else {}  # listed as removed only when gone
    if as_json:
        from jacolab.report.json_summary import validate_summary

        print_json(validate_summary(results, [f for f in stale if f not in kept], clean),
                   validation_exit_code(results, stale, clean, kept))
    else:
        from jacolab.report.validation_lines import print_validation

        console = _console()
        print_validation(console, results, stale, clean, kept)
        for note in (n for r in results for n in r.notes):  # what a valid file could not prove
            console.print(f"NOTE     {note}", soft_wrap=True, markup=False)
    raise typer.Exit(validation_exit_code(results, stale, clean, kept))


def _records_here() -> Path:
    """``records/`` in the current directory, the default of ``jacolab validate``; a SpecError
    (exit 2) saying what to give when there is none."""
    folder = Path("records")
    if not folder.exists():
        from jacolab.errors import SpecError

        raise SpecError("No records/ folder here (the default of `jacolab validate` with no "
                        "argument): give the record files or folders to check, e.g. "
                        "`jacolab validate path/to/records`.")
    return folder


@app.command("golden")
@user_errors
def golden_command(
    labs: Annotated[
        list[str] | None, typer.Argument(help="Labs (default: every lab in labs/).")
    ] = None,
    update: Annotated[
        bool, typer.Option("--update", help="Rewrite the golden references instead of checking.")
    ] = False,
    folder: Annotated[
        Path | None, typer.Option(
            "--dir", help="Golden folder. Checking default: the goldens shipped with jacolab. "
            "--update default: records/golden of the jacolab checkout in the current directory "
            "(refused anywhere else: never the installed package's).")
    ] = None,
    rtol: Annotated[float | None, typer.Option(help=RTOL_HELP)] = None,
    atol: Annotated[float | None, typer.Option(help=ATOL_HELP)] = None,
    as_json: Annotated[bool, typer.Option("--json", help=JSON_HELP)] = False,
) -> None:
    """Check every golden reference against a rerun (the CI check), or rewrite them with --update.

    The check uses the tolerance each golden states unless --rtol or --atol is given. --update
    writes only to --dir, or to records/golden/ of the jacolab checkout in the current directory.
    """
    from jacolab.rerun.golden import check_goldens, update_goldens
    from jacolab.rerun.golden_target import update_command, update_folder

    console = stderr_console() if as_json else _console()  # --json: the lines go to stderr
    if update:
        target = update_folder(folder)
        console.print(f"Writing golden references to {target}", soft_wrap=True, markup=False)
        written = update_goldens(labs, target)
        for path in written:
            console.print(f"Wrote {path} ({path.stat().st_size} bytes)", soft_wrap=True,
                          markup=False)
        if as_json:
            from jacolab.report.json_summary import golden_update_summary

            print_json(golden_update_summary(target, written))
        return
    tol = _tolerance(rtol, atol) if rtol is not None or atol is not None else None
    checks = check_goldens(labs, folder, tol)
    codes = {c.exit_code for c in checks}
    code = 2 if 2 in codes else (1 if 1 in codes else 0)
    if as_json:
        from jacolab.report.json_summary import golden_summary

        print_json(golden_summary(checks, update_command(labs, folder) if code else None), code)
    for check in checks:
        style = {0: "green", 1: "red", 2: "red"}[check.exit_code]
        console.print(check.message(), style=style, soft_wrap=True, markup=False)
    if code:
        console.print("If the change is intended, update these golden references with: "
                      + update_command(labs, folder), soft_wrap=True, markup=False)
    raise typer.Exit(code)
