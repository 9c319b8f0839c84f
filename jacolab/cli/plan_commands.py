"""``jacolab plan``: OMPL paths, plain and manipulability-aware, as one plan record."""

from __future__ import annotations

import shlex
import sys
from pathlib import Path
from typing import Annotated

import typer

from jacolab.cli.app import app, print_json, stdout_console, user_errors
from jacolab.cli.lab_commands import JsonOption, QuietOption, SaveOption
from jacolab.errors import PlanError


def parse_vector(text: str, flag: str) -> list[float]:
    """Comma-separated numbers; a PlanError naming the item that is not one."""
    items = [t.strip() for t in text.split(",")]
    values = []
    for item in items:
        try:
            values.append(float(item))
        except ValueError:
            raise PlanError(f"{flag} {text!r}: {item!r} is not a number; give one joint value "
                            "per arm joint, comma-separated (radians unless --degrees).") from None
    return values


@app.command("plan")
@user_errors
def plan_command(
    robot: Annotated[
        str | None, typer.Argument(help="Robot preset (ur5, kuka, panda); or leave out and give "
                                   "--urdf, --tool-link and --elbow-joint.")
    ] = None,
    *,
    start: Annotated[str, typer.Option(help="Start joint values [rad], comma-separated, "
                                       "arm joint order.")],
    goal: Annotated[str, typer.Option(help="Goal joint values [rad], comma-separated.")],
    seed: Annotated[int, typer.Option(help="Seed of OMPL's generator for each planning run.")
                    ] = 0,
    planner: Annotated[str, typer.Option(help="OMPL geometric planner: BITstar, RRTstar, "
                                         "InformedRRTstar, SORRTstar, AORRTC, PRMstar, "
                                         "RRTConnect, PRM, RRT, FMT.")] = "BITstar",
    iterations: Annotated[int, typer.Option(
        "--iterations", help="Iteration budget per path [planner iterations: numIterations "
        "for BIT*/RRT*/InformedRRT*/SORRT*, termination polls for the others]: the same work on "
        "every machine, so the seed reproduces the path. 0: budget of --time alone.")] = 500,
    time: Annotated[float, typer.Option("--time", help="Wall-clock cap per path [s]; the "
                                        "whole budget with --iterations 0.")] = 30.0,
    weight: Annotated[float, typer.Option(help="Weight of the singularity penalty: the "
                                          "manipulability cost is the integral of "
                                          "1 + weight * w_ref / w along the path.")] = 2.0,
    degrees: Annotated[bool, typer.Option("--degrees", help="--start and --goal are in "
                                          "degrees.")] = False,
    urdf: Annotated[str | None, typer.Option(help="Your own URDF file instead of a preset.")
                    ] = None,
    tool_link: Annotated[str | None, typer.Option(help="Tool link of --urdf.")] = None,
    elbow_joint: Annotated[str | None, typer.Option(help="Elbow joint of --urdf (the record's "
                                                    "elbow axis).")] = None,
    out: Annotated[Path, typer.Option(help="Folder that records go under.")] = Path("records"),
    save: SaveOption = True,
    as_json: JsonOption = False,
    quiet: QuietOption = False,
) -> None:
    """Plan a plain (shortest) and a manipulability-aware joint-space path with OMPL.

    Both paths are profiled densely (sigma_min, w, kappa of the full and position Jacobians) and
    run through the monitor as timed motions; one plan record holds both. Needs
    pip install 'jacolab[plan]'.
    """
    from jacolab.api import run_plan
    from jacolab.record.io import record_dir
    from jacolab.record.models import RECORD_FILE

    record = run_plan(
        robot, start=parse_vector(start, "--start"), goal=parse_vector(goal, "--goal"),
        urdf=urdf, tool_link=tool_link, elbow_joint=elbow_joint, degrees=degrees,
        planner=planner, budget_s=time, weight=weight, seed=seed,
        iterations=None if iterations == 0 else iterations,
        out=out if save else None, command=shlex.join(["jacolab", *sys.argv[1:]]))
    path = record_dir(out, record) / RECORD_FILE if save else None
    plan = record.plan  # type: ignore[attr-defined]
    rows = []
    for p in plan.paths:
        full = next(k for k in p.profile.kinds if k.kind == "full")
        rows.append({"name": p.name, "reached": p.reached, "length_rad": p.length_rad,
                     "planning_time_s": p.planning_time_s, "iterations_run": p.iterations_run,
                     "ended_by": p.ended_by, "mean_w": full.mean_w,
                     "min_w": full.min_w, "waypoints": len(p.waypoints_q_rad)})
    if as_json:
        from jacolab.report.json_summary import results

        print_json(results("plan", record=str(path) if path else None, lab=record.lab,
                           planner=plan.planner, seed=plan.seed, weight=plan.weight,
                           budget_kind=plan.budget_kind, iterations=plan.iterations,
                           time_cap_s=plan.budget_s,
                           straight_length_rad=plan.straight_length_rad, paths=rows,
                           failures=[f.code for f in record.failures]))
    if quiet:
        if path is not None:
            print(path)
        return
    console = stdout_console()
    budget = (f"{plan.budget_s:g} s per path" if plan.iterations is None else
              f"{plan.iterations} iterations per path ({plan.budget_s:g} s cap)")
    console.print(f"{record.lab}: {plan.planner}, {budget}, seed "
                  f"{plan.seed}, weight {plan.weight:g}; straight line "
                  f"{plan.straight_length_rad:.4g} rad", markup=False)
    for r in rows:
        console.print(f"  {r['name']:>14}: {'reached' if r['reached'] else 'NOT reached'}, "
                      f"length {r['length_rad']:.4g} rad, mean w {r['mean_w']:.4g}, min w "
                      f"{r['min_w']:.4g}, {r['waypoints']} waypoints, planned in "
                      f"{r['planning_time_s']:.3g} s"
                      + (f" ({r['iterations_run']} iterations, ended by {r['ended_by']})"
                         if plan.iterations is not None else ""), markup=False)
    for f in record.failures:
        console.print(f"  failure {f.category}/{f.code}: {f.message}", markup=False)
    if path is not None:
        console.print(f"record: {path}", markup=False)
