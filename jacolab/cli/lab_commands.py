"""``jacolab labs``, ``run``, ``check`` and ``schema``: the commands that run or describe labs."""

from __future__ import annotations

import inspect
import shlex
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Annotated, Any, TypeVar

import typer

from jacolab.cli.app import (
    JSON_HELP,
    app,
    print_json,
    skip_teardown,
    stderr_console,
    stdout_console,
    tick_progress,
    user_errors,
)
from jacolab.errors import JacolabError
from jacolab.spec.choices import BYTES_PER_TICK, DEFAULT_MAX_TICKS
from jacolab.spec.flags import CHECK_OVERRIDES, OVERRIDES, Override, overrides_from_options

F = TypeVar("F", bound=Callable[..., Any])
_annotated: Any = Annotated  # subscripted with run-time types below


def override_options(table: Sequence[Override] = OVERRIDES, *,
                     default: str | Callable[[Override], str] = "lab file",
                     after: str | None = None) -> Callable[[F], F]:
    """A decorator giving ``func`` one ``None``-default option per entry of ``table`` (default
    :data:`~jacolab.spec.flags.OVERRIDES`), after its parameter ``after`` (default: its first);
    Typer reads the signature, and the values arrive in ``**flags``. ``default`` is what
    ``--help`` shows as their default, what decides when the option is left out: one text for
    every option, or a function of the entry (``monitor``: its ``motion_default``).
    """
    def shown(o: Override) -> str:
        return default(o) if callable(default) else default

    def decorate(func: F) -> F:
        sig = inspect.signature(func, eval_str=True)
        params = [p for p in sig.parameters.values() if p.kind is not p.VAR_KEYWORD]
        names = [p.name for p in params]
        cut = names.index(after) + 1 if after is not None else 1
        keyword = inspect.Parameter.KEYWORD_ONLY
        options = [
            inspect.Parameter(
                o.param, keyword, default=None,
                annotation=_annotated[o.cli_type | None,
                                      typer.Option(o.flag, *([o.short] if o.short else []),
                                                   help=o.help, show_default=shown(o))],
            )
            for o in table
        ]
        func.__signature__ = sig.replace(  # type: ignore[attr-defined]
            parameters=[*params[:1], *(p.replace(kind=keyword) for p in params[1:cut]),
                        *options, *(p.replace(kind=keyword) for p in params[cut:])]
        )
        return func

    return decorate


_with_override_options = override_options()


# The output options of the commands that write a record (`run`, `monitor`), declared once
PlotsOption = Annotated[bool, typer.Option(help="Write the PNG plots beside the record.")]
AnimateOption = Annotated[bool, typer.Option(
    help="Also write animation.gif beside the plots (listed among the record's artifacts; see "
    "`jacolab animate`).")]
SaveOption = Annotated[bool, typer.Option(help="Save the record (--no-save: print only).")]
QuietOption = Annotated[bool, typer.Option("--quiet", "-q", help="Print only the record path.")]
JsonOption = Annotated[bool, typer.Option("--json", help=JSON_HELP)]
WideOption = Annotated[bool, typer.Option(
    "--wide", help="Show every column of the tables at full width, however wide (lines may be "
    "longer than the terminal); without it tables fit the terminal's width.")]


LABS_DIR_HELP = ("Folder of extra lab .toml files, added to the shipped labs; repeat for several "
                 "(the JACOLAB_LABS environment variable adds folders too, separated by "
                 "os.pathsep). A lab name defined twice is an error naming both files.")


def _lab_argument(lab: str | None, labs_dir: list[Path] | None) -> str | None:
    """A lab name found in the shipped labs, ``--labs-dir`` or $JACOLAB_LABS, as its file path."""
    if lab is None:
        return None
    from jacolab.spec.catalog import find_lab

    return str(find_lab(lab, labs_dir or ()))


@app.command("labs")
@user_errors
def labs_command(
    labs_dir: Annotated[list[Path] | None, typer.Option(help=LABS_DIR_HELP)] = None,
    as_json: Annotated[bool, typer.Option("--json", help=JSON_HELP)] = False,
) -> None:
    """List the labs, one line each."""
    from rich.markup import escape
    from rich.table import Table

    from jacolab.report.fit import print_fitted
    from jacolab.spec.catalog import lab_files
    from jacolab.spec.lab import load_lab_file

    labs: list[tuple[str, Path, str | None, str | None]] = []
    for name, path in sorted(lab_files(labs_dir or ()).items()):
        try:
            labs.append((name, path, load_lab_file(path).description, None))
        except JacolabError as exc:
            labs.append((name, path, None, str(exc)))
    if as_json:
        from jacolab.report.json_summary import labs_summary

        print_json(labs_summary(labs))
        return
    table = Table(title="jacolab labs (run one with `jacolab run NAME`)")
    table.add_column("lab")
    table.add_column("what it does")
    for name, _, description, error in labs:
        table.add_row(name, description if error is None
                      else f"[red]invalid:[/red] {escape(error)}")
    print_fitted(stdout_console(), table)


@app.command("run")
@user_errors
@_with_override_options
def run_command(
    lab: Annotated[
        str | None, typer.Argument(help="Lab name (see `jacolab labs`) or a lab .toml file.")
    ] = None,
    labs_dir: Annotated[list[Path] | None, typer.Option(help=LABS_DIR_HELP)] = None,
    max_ticks: Annotated[
        int,
        typer.Option(help="Refuse a run of more control ticks than this, before it allocates "
                     f"(about {BYTES_PER_TICK['sweep'] // 1000} kB per sweep tick, "
                     f"{BYTES_PER_TICK['servo'] // 1000} kB per servo tick)."),
    ] = DEFAULT_MAX_TICKS,
    out: Annotated[str, typer.Option(help="Folder that records go under.")] = "records",
    plots: PlotsOption = True,
    animate: AnimateOption = False,
    save: SaveOption = True,
    quiet: QuietOption = False,
    as_json: JsonOption = False,
    wide: WideOption = False,
    **flags: Any,
) -> None:
    """Run a lab: sweep the elbow, monitor the Jacobian every tick, save an EvidenceRecord."""
    from jacolab.errors import OutputError, SpecError

    skip_teardown()
    if lab is None and flags.get("urdf") is None:
        from jacolab.spec.catalog import lab_names

        raise SpecError(
            f"Name a lab (one of: {', '.join(lab_names(labs_dir or ()))}) or a custom arm with "
            "--urdf PATH --tool-link NAME --elbow-joint NAME."
        )
    overrides = overrides_from_options(flags)
    if not out.strip():
        raise OutputError(
            f"--out {out!r} is empty; give the folder records go under (default: records)."
        )
    folder = Path(out)
    if folder.exists() and not folder.is_dir():
        raise OutputError(f"--out {out} is a file, not a folder; give a folder for the records.")
    lab = _lab_argument(lab, labs_dir)
    _run_with_progress(lab, overrides, folder if save else None, plots, quiet, max_ticks,
                       animate, as_json, wide)


def _run_with_progress(
    lab: str | None,
    overrides: dict[str, Any],
    out: Path | None,
    plots: bool,
    quiet: bool,
    max_ticks: int,
    animate: bool = False,
    as_json: bool = False,
    wide: bool = False,
) -> None:
    from jacolab.api import run_lab
    from jacolab.record.io import record_dir
    from jacolab.record.models import RECORD_FILE

    command = shlex.join(["jacolab", *sys.argv[1:]])
    label = Path(lab).stem if lab else "custom arm"
    with tick_progress(label, quiet=quiet or as_json) as progress:
        record = run_lab(lab, out=out, plots=plots, progress=progress, command=command,
                         max_ticks=max_ticks, animate=animate, crosscheck_process=True,
                         animation_progress=progress.stage("drawing", "frames") if animate
                         else None, **overrides)
    saved = None if out is None else record_dir(out, record) / RECORD_FILE
    if out is not None:
        from jacolab.record.io import stale_partials

        stale = stale_partials(out / record.lab)
        if stale:
            stderr_console().print(
                f"Note: {len(stale)} stale staging folder(s) of killed runs in {out / record.lab}"
                f" ({', '.join(p.name for p in stale[:3])}{' ...' if len(stale) > 3 else ''});"
                f" `jacolab validate --clean {out}` removes them.", soft_wrap=True, markup=False)
    if as_json:
        from jacolab.report.json_summary import run_summary

        print_json(run_summary(record, saved))
        return
    if quiet:
        if saved is not None:
            print(saved)
        return
    from jacolab.report.run_summary import print_run_summary  # rich tables: only to print them

    print_run_summary(record, stdout_console(wide=wide), saved)


def _check_default(o: Override) -> str:
    """What ``check --help`` shows as an arm option's default."""
    return "the lab file's; 0 for random postures only" if o.field == "seed" else "not set"


@app.command("check")
@user_errors
@override_options(CHECK_OVERRIDES, default=_check_default)
def check_command(
    robot: Annotated[
        str | None, typer.Argument(help="Robot preset: ur5, kuka, panda or planar.")
    ] = None,
    postures: Annotated[
        bool, typer.Option(help="Show the per-posture table (--no-postures: pairs only).")
    ] = True,
    mistake: Annotated[
        str | None,
        typer.Option(help="Make one convention mistake on purpose to see it caught: "
                     "pinocchio-local, pinocchio-world or pybullet-com."),
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help=JSON_HELP)] = False,
    **flags: Any,
) -> None:
    """Cross-check the Jacobian: PyBullet vs finite differences vs Pinocchio (vs closed form).

    Exit 0 when every pair agrees within its tolerance, 1 when any disagrees, 2 on bad input.
    """
    from jacolab.report.crosscheck_table import print_crosscheck
    from jacolab.run.check import check_arm

    result = check_arm(robot, mistake=mistake, **overrides_from_options(flags, CHECK_OVERRIDES))
    if as_json:
        from jacolab.report.json_summary import check_summary

        print_json(check_summary(result), 0 if result.agree else 1)
    console = stdout_console()
    console.print(f"Checked {result.subject}. Every method at the {result.section.point}.",
                  highlight=False, soft_wrap=True, markup=False)
    print_crosscheck(result.section, console, postures=postures)
    if result.note is not None:
        console.print(f"Note: {result.note}", highlight=False, soft_wrap=True, markup=False)
    raise typer.Exit(0 if result.agree else 1)


@app.command("schema")
@user_errors
def schema_command() -> None:
    """Print the EvidenceRecord JSON Schema (one model per record kind, chosen by `kind`)."""
    import json

    from pydantic import TypeAdapter

    import jacolab.record.plan  # noqa: F401  (registers the plan kind)
    from jacolab.record.models import record_union

    schema = {"title": "EvidenceRecord",
              "description": "One run of a lab: one model per record kind, chosen by 'kind'.",
              **TypeAdapter(record_union()).json_schema()}
    print(json.dumps(schema, indent=2))
