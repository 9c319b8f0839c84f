"""``jacolab labs``, ``run``, ``check`` and ``schema``: the commands that run or describe labs."""

from __future__ import annotations

import shlex
import sys
from pathlib import Path
from typing import Annotated, Any

import typer

from jacolab.cli.app import app, stderr_console, stdout_console, user_errors
from jacolab.errors import JacolabError


def _elbow_to(value: str | None) -> float | str | None:
    if value is None or value in ("upper_limit", "lower_limit"):
        return value
    try:
        return float(value)
    except ValueError:
        from jacolab.errors import SpecError

        raise SpecError(
            f"--elbow-to {value!r} is neither an angle in degrees nor one of upper_limit, "
            "lower_limit."
        ) from None


@app.command("labs")
@user_errors
def labs_command() -> None:
    """List the labs, one line each."""
    from rich.markup import escape
    from rich.table import Table

    from jacolab.spec.catalog import lab_names
    from jacolab.spec.lab import load_lab

    table = Table(title="jacolab labs (run one with `jacolab run NAME`)")
    table.add_column("lab")
    table.add_column("what it does")
    for name in lab_names():
        try:
            description = load_lab(name).description
        except JacolabError as exc:
            description = f"[red]invalid:[/red] {escape(str(exc))}"
        table.add_row(name, description)
    stdout_console().print(table)


@app.command("run")
@user_errors
def run_command(
    lab: Annotated[str | None, typer.Argument(help="Lab name (see `jacolab labs`).")] = None,
    jacobian: Annotated[
        str | None, typer.Option(help="Jacobian kind to monitor: full, position or both.")
    ] = None,
    threshold: Annotated[
        list[float] | None,
        typer.Option("--threshold", "-t", help="sigma_min threshold; repeat for several."),
    ] = None,
    elbow_from: Annotated[float | None, typer.Option(help="Elbow angle at t = 0 [deg].")] = None,
    elbow_to: Annotated[
        str | None, typer.Option(help="Elbow angle at the end [deg], or upper_limit/lower_limit.")
    ] = None,
    rate: Annotated[float | None, typer.Option(help="Control rate [Hz].")] = None,
    duration: Annotated[float | None, typer.Option(help="Sweep duration [s].")] = None,
    seed: Annotated[int | None, typer.Option(help="Seed of every random draw.")] = None,
    profile: Annotated[
        str | None, typer.Option(help="Sweep profile: cosine, linear or ease-out.")
    ] = None,
    task_speed: Annotated[
        float | None, typer.Option(help="Task command for the joint-speed demand [m/s].")
    ] = None,
    length_scale: Annotated[
        float | None,
        typer.Option(help="Characteristic length [m]: multiply the full Jacobian's angular rows "
                     "by it so all rows are m/s (default: unscaled)."),
    ] = None,
    engine: Annotated[
        str | None,
        typer.Option(help="Kinematics library of the per-tick loop: pybullet (default) or "
                     "pinocchio (same Jacobian, computeFrameJacobian)."),
    ] = None,
    urdf: Annotated[str | None, typer.Option(help="Your own URDF file (custom arm).")] = None,
    tool_link: Annotated[str | None, typer.Option(help="Tool link of --urdf.")] = None,
    elbow_joint: Annotated[str | None, typer.Option(help="Elbow joint of --urdf.")] = None,
    posture: Annotated[
        str | None, typer.Option(help="Comma-separated arm joint values [rad], chain order.")
    ] = None,
    controller: Annotated[
        str | None, typer.Option(help="Servo labs: pinv, dls, dls-adaptive or scale.")
    ] = None,
    damping: Annotated[float | None, typer.Option(help="Servo labs: dls lambda.")] = None,
    margin: Annotated[
        float | None, typer.Option(help="Servo labs: dls-adaptive sigma_min margin.")
    ] = None,
    damping_max: Annotated[
        float | None, typer.Option(help="Servo labs: dls-adaptive lambda at sigma_min = 0.")
    ] = None,
    perturb: Annotated[
        list[str] | None,
        typer.Option(help="Servo labs: encoder-noise=STD (rad), latency=K (ticks) or "
                     "velocity-limit-scale=F; repeat for several."),
    ] = None,
    out: Annotated[Path, typer.Option(help="Folder that records go under.")] = Path("records"),
    plots: Annotated[bool, typer.Option(help="Write the PNG plots beside the record.")] = True,
    save: Annotated[bool, typer.Option(help="Save the record (--no-save: print only).")] = True,
    quiet: Annotated[
        bool, typer.Option("--quiet", "-q", help="Print only the record path.")
    ] = False,
) -> None:
    """Run a lab: sweep the elbow, monitor the Jacobian every tick, save an EvidenceRecord."""
    from jacolab.spec.lab import parse_posture

    if lab is None and urdf is None:
        from jacolab.errors import SpecError
        from jacolab.spec.catalog import lab_names

        raise SpecError(
            f"Name a lab (one of: {', '.join(lab_names())}) or a custom arm with "
            "--urdf PATH --tool-link NAME --elbow-joint NAME."
        )
    overrides: dict[str, Any] = {
        "jacobian": jacobian, "thresholds": threshold, "elbow_from_deg": elbow_from,
        "elbow_to_deg": _elbow_to(elbow_to), "rate_hz": rate, "duration_s": duration,
        "seed": seed, "profile": profile, "task_speed_mps": task_speed, "urdf": urdf,
        "tool_link": tool_link, "elbow_joint": elbow_joint,
        "characteristic_length_m": length_scale, "engine": engine,
    }
    posture_list = parse_posture(posture) if posture is not None else None
    if controller is not None or damping is not None or margin is not None \
            or damping_max is not None or perturb:
        from jacolab.spec.servo import check_controller, parse_perturb

        overrides["servo"] = {
            "controller": None if controller is None else check_controller(controller),
            "damping": damping, "margin": margin, "damping_max": damping_max,
            "perturb": parse_perturb(perturb) if perturb else None,
        }
    if out.exists() and not out.is_dir():
        from jacolab.errors import OutputError

        raise OutputError(f"--out {out} is a file, not a folder; give a folder for the records.")
    _run_with_progress(lab, overrides, posture_list, out if save else None, plots, quiet)


def _run_with_progress(
    lab: str | None,
    overrides: dict[str, Any],
    posture: list[float] | None,
    out: Path | None,
    plots: bool,
    quiet: bool,
) -> None:
    from rich.progress import BarColumn, Progress, TaskID, TextColumn, TimeElapsedColumn

    from jacolab.api import run_lab
    from jacolab.record.io import record_dir
    from jacolab.record.models import RECORD_FILE
    from jacolab.report.run_summary import print_run_summary

    command = shlex.join(["jacolab", *sys.argv[1:]])
    bar = Progress(TextColumn("{task.description}"), BarColumn(),
                   TextColumn("{task.completed}/{task.total} ticks"), TimeElapsedColumn(),
                   console=stderr_console(), transient=True, disable=quiet)
    tasks: list[TaskID] = []

    def progress(done: int, total: int) -> None:
        if not tasks:  # shown from the first tick on, so input errors print on a clean line
            bar.start()
            tasks.append(bar.add_task(f"{lab or 'custom arm'}: ticking", total=total))
        bar.update(tasks[0], completed=done, total=total)

    try:
        record = run_lab(lab, out=out, plots=plots, posture=posture, progress=progress,
                         command=command, **overrides)
    finally:
        bar.stop()
    saved = None if out is None else record_dir(out, record) / RECORD_FILE
    if quiet:
        if saved is not None:
            print(saved)
        return
    print_run_summary(record, stdout_console(), saved)


@app.command("check")
@user_errors
def check_command(
    robot: Annotated[
        str | None, typer.Argument(help="Robot preset: ur5, kuka, panda or planar.")
    ] = None,
    urdf: Annotated[str | None, typer.Option(help="Your own URDF instead of a preset.")] = None,
    tool_link: Annotated[str | None, typer.Option(help="Tool link of --urdf.")] = None,
    elbow_joint: Annotated[
        str | None, typer.Option(help="Elbow joint of --urdf: adds its sweep to the panel.")
    ] = None,
    seed: Annotated[int | None, typer.Option(help="Seed of the random postures.")] = None,
    postures: Annotated[
        bool, typer.Option(help="Show the per-posture table (--no-postures: pairs only).")
    ] = True,
    mistake: Annotated[
        str | None,
        typer.Option(help="Make one convention mistake on purpose to see it caught: "
                     "pinocchio-local, pinocchio-world or pybullet-com."),
    ] = None,
) -> None:
    """Cross-check the Jacobian: PyBullet vs finite differences vs Pinocchio (vs closed form).

    Exit 0 when every pair agrees within its tolerance, 1 when any disagrees, 2 on bad input.
    """
    from jacolab.report.crosscheck_table import print_crosscheck
    from jacolab.run.check import check_arm

    result = check_arm(robot, urdf=urdf, tool_link=tool_link, elbow_joint=elbow_joint, seed=seed,
                       mistake=mistake)
    console = stdout_console()
    console.print(f"Checked {result.subject}. Every method at the {result.section.point}.",
                  highlight=False, soft_wrap=True, markup=False)
    print_crosscheck(result.section, console, postures=postures)
    raise typer.Exit(0 if result.agree else 1)


@app.command("schema")
@user_errors
def schema_command() -> None:
    """Print the EvidenceRecord JSON Schema."""
    import json

    from jacolab.record.models import EvidenceRecord

    print(json.dumps(EvidenceRecord.model_json_schema(), indent=2))
