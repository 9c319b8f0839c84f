"""``jacolab monitor``: the per-tick monitor on a recorded trajectory (CSV, NumPy, ROS 2 bag).

Its lab-spec options are not declared here: they are the flag table's entries that apply to a
motion (:data:`jacolab.spec.flags.MOTION_OVERRIDES`), added by the decorator that gives
``jacolab run`` its options, so both commands show the same help, units and choices. The
motion's own options (``--robot``, ``--name``, ``--topic``, ``--rate`` ...) are declared here.
"""

from __future__ import annotations

import shlex
import sys
from pathlib import Path
from typing import Annotated, Any

import typer

from jacolab.cli.app import app, print_json, stdout_console, tick_progress, user_errors
from jacolab.cli.lab_commands import (
    AnimateOption,
    JsonOption,
    PlotsOption,
    QuietOption,
    SaveOption,
    WideOption,
    override_options,
)
from jacolab.spec.choices import BYTES_PER_TICK, DEFAULT_MAX_TICKS
from jacolab.spec.flags import MOTION_OVERRIDES, overrides_from_options


@app.command("monitor")
@user_errors
@override_options(MOTION_OVERRIDES, default=lambda o: o.motion_default, after="robot")
def monitor_command(
    motion: Annotated[
        Path, typer.Argument(help="Joint trajectory: .csv, .npz, .npy, or a ROS 2 bag folder "
                             "(sqlite3 or MCAP).")
    ],
    robot: Annotated[
        str | None, typer.Option(help="Robot preset: ur5, kuka, panda or planar.")
    ] = None,
    name: Annotated[
        str | None, typer.Option(help="Lab name of the record (default: the file's stem).")
    ] = None,
    topic: Annotated[
        str | None, typer.Option(help="Bag topic of the joint states (ROS 2 JointState "
                                 "messages; default /joint_states). ROS 2 bags only.")
    ] = None,
    rate: Annotated[
        float | None, typer.Option(help="Sample rate [Hz] of a file without a time column.")
    ] = None,
    max_gap_factor: Annotated[
        float, typer.Option(help="Label steps longer than this many median steps as gaps.")
    ] = 3.0,
    max_ticks: Annotated[
        int, typer.Option(help="Refuse a motion of more samples than this (about "
                          f"{BYTES_PER_TICK['sweep'] // 1000} kB of memory each).")
    ] = DEFAULT_MAX_TICKS,
    degrees: Annotated[
        bool, typer.Option("--degrees", help="The file's revolute joint positions are in "
                           "degrees [deg]: convert them to radians (without it a motion "
                           "that looks like degrees is refused).")
    ] = False,
    out: Annotated[Path, typer.Option(help="Folder that records go under.")] = Path("records"),
    plots: PlotsOption = True,
    animate: AnimateOption = False,
    save: SaveOption = True,
    quiet: QuietOption = False,
    as_json: JsonOption = False,
    wide: WideOption = False,
    **flags: Any,
) -> None:
    """Monitor a recorded joint trajectory tick by tick and save an EvidenceRecord.

    Joints are matched to the arm by name (extra joints such as a gripper are ignored); the
    record is the one `jacolab run` writes, with a motion section naming the file and its sha256.
    """

    from jacolab.api import run_motion
    from jacolab.errors import OutputError, SpecError
    from jacolab.record.io import record_dir
    from jacolab.record.models import RECORD_FILE
    from jacolab.report.run_summary import print_run_summary

    overrides = overrides_from_options(flags, MOTION_OVERRIDES)
    if robot is None and overrides.get("urdf") is None:
        raise SpecError("Name the arm the motion is for: --robot NAME (ur5, kuka, panda, planar) "
                        "or --urdf PATH --tool-link NAME --elbow-joint NAME.")
    if out.exists() and not out.is_dir():
        raise OutputError(f"--out {out} is a file, not a folder; give a folder for the records.")
    target = out if save else None
    with tick_progress(motion.name, quiet=quiet or as_json) as progress:
        record = run_motion(
            motion, out=target, plots=plots, robot=robot, name=name, topic=topic, rate_hz=rate,
            max_gap_factor=max_gap_factor, max_ticks=max_ticks, degrees=degrees,
            progress=progress,
            animate=animate,
            animation_progress=progress.stage("drawing", "frames") if animate else None,
            command=shlex.join(["jacolab", *sys.argv[1:]]), **overrides)
    saved = None if target is None else record_dir(target, record) / RECORD_FILE
    if as_json:
        from jacolab.report.json_summary import run_summary

        print_json(run_summary(record, saved, "monitor"))
        return
    if quiet:
        if saved is not None:
            print(saved)
        return
    print_run_summary(record, stdout_console(wide=wide), saved)
