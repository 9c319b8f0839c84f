"""``jacolab sweep`` and ``jacolab atlas``: many runs, on local processes or a Dask cluster."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from jacolab.cli.app import (
    app,
    print_json,
    skip_teardown,
    stderr_console,
    stdout_console,
    user_errors,
)
from jacolab.cli.lab_commands import JsonOption, override_options
from jacolab.spec.flags import ARM_OVERRIDES, overrides_from_options


def _bar(what: str, quiet: bool) -> Any:
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    console = stderr_console()  # no bar (and no blank line) when stderr is not a terminal
    return Progress(TextColumn(what), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                    TextColumn("ETA"), TimeRemainingColumn(), console=console,
                    transient=True, disable=quiet or not console.is_terminal)


@app.command("sweep")
@user_errors
def sweep_command(
    lab: Annotated[str, typer.Argument(help="Lab name (see `jacolab labs`) or a lab .toml file "
                                       "(yours may name your own URDF).")],
    grid: Annotated[
        list[str],
        typer.Option("--grid", "-g", help="key=v1,v2 or key=a:b (integers a..b-1); repeat for "
                     "more keys, e.g. --grid elbow_to_deg=0,2,5 --grid seed=0:20."),
    ],
    workers: Annotated[
        int | None, typer.Option(help="Local worker processes (default: the core count).")
    ] = None,
    scheduler: Annotated[
        str | None, typer.Option(help="Dask scheduler tcp://HOST:PORT (needs jacolab[dask]).")
    ] = None,
    out: Annotated[Path, typer.Option(help="Folder that records go under.")] = Path("records"),
    plots: Annotated[
        bool, typer.Option(help="Also write every run's PNG plots (on the client).")
    ] = False,
    max_runs: Annotated[
        int, typer.Option(help="Refuse a grid of more runs than this (raise it explicitly for "
                          "a bigger sweep).")
    ] = 1000,
    quiet: Annotated[
        bool, typer.Option("--quiet", "-q", help="Print only the summary path.")
    ] = False,
    as_json: JsonOption = False,
) -> None:
    """Run a lab over a grid of settings; one record per run, a summary and a summary plot.

    Runs whose records already exist under --out (same resolved config) are skipped, so an
    interrupted sweep resumes where it stopped.
    """
    from jacolab.scale.grid import parse_grid
    from jacolab.scale.sweep import SweepState, run_grid

    # a successful sweep ends without the interpreter's teardown (as `run` does): its records,
    # summary and plot are written and closed, its workers stopped, before it returns
    skip_teardown()
    parsed = parse_grid(grid, max_runs)
    # Local workers: the forkserver warms on the other core while this process resolves the
    # grid, so matplotlib loads now. Dask: the cluster's workers are up already and this
    # process's own start-up (distributed's import, the connection) is what they wait for, so
    # matplotlib loads once the runs are submitted (an import thread holds the GIL half of
    # the time).
    plot_sweep, load_plots = _imported_meanwhile("jacolab.report.sweep_plot", "plot_sweep",
                                                 start=scheduler is None)
    if out.exists() and not out.is_dir():
        from jacolab.errors import OutputError

        raise OutputError(f"--out {out} is a file, not a folder; give a folder for the records.")
    writer = None
    if plots:
        from jacolab.report.plots import write_plots

        writer = write_plots
    bar = _bar(f"{lab}: sweep", quiet or as_json)
    task: list[Any] = []

    def progress(done: int, total: int, entry: Any) -> None:
        if not task:
            bar.start()
            task.append(bar.add_task("runs", total=total))
        bar.update(task[0], completed=done, total=total)
        if entry.status == "failed":
            bar.console.print(f"run {entry.index} {entry.params} failed: {entry.error}",
                              markup=False, highlight=False)

    state = SweepState()
    try:
        summary, path = run_grid(lab, parsed, out=out, workers=workers, scheduler=scheduler,
                                 progress=progress, write_artifacts=writer, write_plot=plot_sweep,
                                 state=state, submitted=load_plots)
    except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM through the CLI's handler
        if task:
            bar.stop()
            task.clear()
        raise typer.Exit(sweep_interrupted(exc, state)) from None
    finally:
        if task:  # never started: stopping would print a blank line
            bar.stop()
    if as_json:
        from jacolab.report.json_summary import sweep_summary

        print_json(sweep_summary(summary, path), 1 if summary.counts["failed"] else 0)
    if quiet:
        print(path)
        return
    counts = summary.counts
    console = stdout_console()
    console.print(f"Sweep of {lab}: {len(summary.runs)} runs ({counts['ran']} ran, "
                  f"{counts['skipped']} already recorded, {counts['failed']} failed) in "
                  f"{summary.wall_s:.1f} s on {summary.engine}.", markup=False)
    console.print(f"Summary: {path}\nPlot: {path.with_name('sweep.png')}", markup=False)
    if counts["failed"]:
        raise typer.Exit(1)


def _imported_meanwhile(module: str, name: str, *, start: bool = True) -> tuple[Any, Any]:
    """``(call, start_import)``: ``module.name`` imported in a background thread, so matplotlib
    loads while the workers start and run (the summary plot is drawn at the end). The thread
    starts now (``start``) or when ``start_import()`` is first called; calling ``call`` starts
    it if nobody did, waits for the import (re-done here, raising its error, if the thread
    failed) and calls ``module.name``."""
    import importlib
    import threading

    loader = threading.Thread(target=importlib.import_module, args=(module,), daemon=True,
                              name=f"import {module}")
    lock = threading.Lock()

    def start_import() -> None:
        with lock:
            if loader.ident is None:
                loader.start()

    if start:
        start_import()

    def call(*args: Any, **kwargs: Any) -> Any:
        start_import()
        loader.join()
        return getattr(importlib.import_module(module), name)(*args, **kwargs)

    return call, start_import


def sweep_interrupted(exc: KeyboardInterrupt, state: Any) -> int:
    """Say what an interrupted sweep left (runs finished, where, the command that resumes) on
    stderr; return the exit code (130 Ctrl-C, 143 SIGTERM)."""
    import shlex
    import signal
    import sys

    from jacolab.cli.app import Terminated

    term = isinstance(exc, Terminated)
    what = "Terminated (SIGTERM)" if term else "Interrupted"
    done = len(state.runs)
    if not state.total:
        stderr_console().print(f"{what} before the sweep started a run: nothing was written.",
                               soft_wrap=True, markup=False, highlight=False)
        sys.stderr.write(f"Run again: {shlex.join(['jacolab', *sys.argv[1:]])}\n")
        return 128 + (signal.SIGTERM if term else signal.SIGINT)
    lines = [f"{what}: {done} of {state.total} runs of the sweep finished ("
             f"{state.count('ran')} ran now, {state.count('skipped')} already recorded, "
             f"{state.count('failed')} failed)" + (
                 "; the runs in progress were not saved (no staging folder left)."
                 if done < state.total else "; stopped before the summary plot was drawn.")]
    if state.count("ran") or state.count("skipped"):
        lines.append(f"Records: {state.records}/")
    if state.summary is not None:
        lines.append(f"Summary so far: {state.summary}")
    left = state.total - state.count("ran") - state.count("skipped")
    lines.append(f"Runs already recorded under --out are skipped, so only the {left} not "
                 "recorded run again.")
    console = stderr_console()
    console.print("\n".join(lines), soft_wrap=True, markup=False, highlight=False)
    # the command on one line, never wrapped, so it can be copied as it is
    sys.stderr.write(f"Resume with: {shlex.join(['jacolab', *sys.argv[1:]])}\n")
    sys.stderr.flush()
    return 128 + (signal.SIGTERM if term else signal.SIGINT)


@app.command("atlas")
@user_errors
@override_options(ARM_OVERRIDES, default="not set", after="robot")
def atlas_command(
    robot: Annotated[
        str | None, typer.Argument(help="Robot preset (ur5, kuka, panda), lab name or lab .toml "
                                   "file; or leave out and give --urdf and --tool-link.")
    ] = None,
    *,
    joints: Annotated[
        str, typer.Option(help="The two swept arm joints, e.g. elbow_joint,wrist_2_joint.")
    ],
    grid: Annotated[int, typer.Option(help="Points per joint axis.")] = 256,
    posture: Annotated[
        str | None, typer.Option(help="Every arm joint's value [rad], chain order (others held).")
    ] = None,
    chunk: Annotated[int, typer.Option(help="Grid points per chunk (task).")] = 32768,
    workers: Annotated[
        int | None, typer.Option(help="Local worker processes for the chunks (default: this "
                                 "process).")
    ] = None,
    scheduler: Annotated[
        str | None, typer.Option(help="Dask scheduler tcp://HOST:PORT for the chunks.")
    ] = None,
    out: Annotated[Path, typer.Option(help="Folder that records go under.")] = Path("records"),
    quiet: Annotated[
        bool, typer.Option("--quiet", "-q", help="Print only the atlas record path.")
    ] = False,
    as_json: JsonOption = False,
    **flags: Any,
) -> None:
    """Map sigma_min and w of the full and position Jacobians over a 2-D joint slice.

    The arm is a preset, a lab (its posture, thresholds and sweep are drawn), or your own URDF:
    --urdf PATH --tool-link NAME, its other joints at 0 rad unless --posture says otherwise.
    """
    import shlex
    import sys

    from jacolab.report.atlas_plot import plot_atlas
    from jacolab.scale.atlas import run_atlas
    from jacolab.spec.lab import parse_posture

    names = [j.strip() for j in joints.split(",") if j.strip()]
    values = parse_posture(posture) if posture is not None else None
    arm = overrides_from_options(flags, ARM_OVERRIDES)
    bar = _bar(f"{robot or arm.get('urdf') or 'atlas'}: atlas chunks", quiet or as_json)
    task: list[Any] = []

    def progress(done: int, total: int) -> None:
        if not task:
            bar.start()
            task.append(bar.add_task("chunks", total=total))
        bar.update(task[0], completed=done, total=total)

    try:
        record, path = run_atlas(robot, names, grid, out=out, posture=values, chunk_points=chunk,
                                 workers=workers, scheduler=scheduler, progress=progress, **arm,
                                 command=shlex.join(["jacolab", *sys.argv[1:]]),
                                 write_plot=plot_atlas)
    finally:
        if task:  # never started: stopping would print a blank line
            bar.stop()
    if as_json:
        from jacolab.report.json_summary import atlas_summary

        print_json(atlas_summary(record, path))
    if quiet:
        print(path)
        return
    console = stdout_console()
    console.print(f"Atlas of {record.robot}: {record.axis_a.joint} x {record.axis_b.joint}, "
                  f"{record.axis_a.n} x {record.axis_b.n} points in {record.wall_s:.2f} s "
                  f"({record.engine}).", markup=False)
    for entry in record.arrays:
        console.print(f"  {entry.name:<20} min {entry.min:.3g}  max {entry.max:.3g}",
                      markup=False)
    named = ", ".join(z.kind for z in record.zero_sets if z.drawn)
    if named:
        console.print(f"Closed-form zero sets in the slice: {named}.", markup=False)
    console.print(f"Record: {path}\nPlot: {path.with_name('atlas.png')}", markup=False)
