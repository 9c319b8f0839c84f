"""``jacolab node``: the live node on the MuJoCo Panda over Zenoh (loopback), or its client
(``--drive line``). Thin wrapper of :mod:`jacolab.live.node`."""

from __future__ import annotations

import dataclasses
import math
import signal
from pathlib import Path
from typing import Annotated

import typer

from jacolab.cli.app import app, stderr_console, stdout_console, user_errors
from jacolab.errors import SpecError

DEFAULT_PORT = 7447  # repeated (not imported) so `jacolab --help` does not import zenoh


@app.command("node")
@user_errors
def node_command(
    sim: Annotated[str, typer.Option(help="The simulated arm (MuJoCo): panda.")] = "panda",
    duration: Annotated[float, typer.Option(help="Run time (s), wall clock.")] = 10.0,
    bag: Annotated[
        Path | None, typer.Option(help="ROS 2 bag (MCAP) folder to write; must not exist.")
    ] = None,
    controller: Annotated[
        str, typer.Option(help="pinv, dls, dls-adaptive or scale.")] = "dls-adaptive",
    rate: Annotated[float, typer.Option(help="Control rate (Hz).")] = 500.0,
    port: Annotated[int, typer.Option(help="Zenoh TCP port on 127.0.0.1.")] = DEFAULT_PORT,
    drive: Annotated[
        str | None, typer.Option(help="Be the client instead: 'line' publishes cmd_vel along "
                                 "the outward line for --duration s.")] = None,
    speed: Annotated[float, typer.Option(help="--drive line: tool speed (m/s).")] = 0.1,
    record: Annotated[
        Path, typer.Option(help="Records folder for the run's record (jacolab monitor's record "
                           "of the bag, with the node's tick timing as its latency).")
    ] = Path("records"),
    no_record: Annotated[
        bool, typer.Option("--no-record", help="Write no record (the bag only).")] = False,
) -> None:
    """Run the singularity-aware Cartesian controller on a MuJoCo Panda behind Zenoh.

    Subscribes to cmd_vel (geometry_msgs/msg/Twist, CDR), publishes joint_states,
    joint_commands and singularity_status, writes them all to --bag; loopback only, scouting
    off. Saves a record of the run under --record (marked interrupted after Ctrl-C) unless
    --no-record. Prints one JSON summary. Exit 0; 2 on bad input (an existing bag, a taken port, a
    missing live extra); Ctrl-C (SIGINT) or SIGTERM ends the run at the next control period, closes
    the bag, saves the record marked interrupted, prints the summary and exits 130 (143).
    """
    from jacolab.live.node import drive_line, run_node
    from jacolab.report.json_summary import dumps

    if drive is not None:
        if drive != "line":
            raise SpecError(f"--drive {drive!r}: the client drives: line.")
        if not (math.isfinite(speed) and 0 < speed <= 1.0):
            raise SpecError(f"--speed {speed!r} m/s must be in (0, 1].")
        sent = drive_line(port=port, duration_s=duration, speed_mps=speed)
        stdout_console().print(f"sent {sent} twists on cmd_vel to tcp/127.0.0.1:{port}")
        return
    if bag is None:
        raise SpecError("jacolab node needs --bag PATH (a new folder for the ROS 2 bag).")
    result = run_node(sim=sim, duration_s=duration, bag=bag, controller=controller,
                      rate_hz=rate, port=port, record=None if no_record else record)
    typer.echo(dumps(dataclasses.asdict(result)), nl=False)
    if result.stop_signal is not None:  # Ctrl-C or SIGTERM: the run ended early, cleanly
        what = "Interrupted" if result.stop_signal == "SIGINT" else "Terminated (SIGTERM)"
        saved = f"; record {result.record}" if result.record else "; no record (under 2 ticks)"
        stderr_console().print(
            f"{what} after {result.ticks} ticks: the bag {result.bag} is closed and complete"
            f"{saved}.", soft_wrap=True, markup=False, highlight=False)
        raise typer.Exit(128 + signal.Signals[result.stop_signal].value)
