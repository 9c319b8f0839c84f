"""A worker the run stops the instant it is forked dies quietly.

The run forks its workers (the cross-check worker, the plot worker) with the CLI's signal
handlers installed, which raise. A child still running the interpreter's at-fork handlers
(``random`` reseeds itself, ``logging`` re-creates its locks) when the run stops it (bad input
found just after the fork) printed "Exception ignored in ..." and a traceback on the run's
stderr: found once in the suite under load. Here an at-fork handler that takes 0.2 s makes that
window wide on purpose, in a fresh interpreter (its stderr is what is checked).
"""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

from jacolab.run import crosscheck_worker as cw

SCENARIO = textwrap.dedent("""
    import os, signal, sys, time

    def raising_handler(signum, frame):
        raise KeyboardInterrupt  # as jacolab.cli.app's handlers do

    slow = [False]
    os.register_at_fork(after_in_child=lambda: slow[0] and time.sleep(0.2))

    from jacolab.report.plot_worker import PlotWorker
    from jacolab.robot.engines import open_model
    from jacolab.robot.sources import PRESETS, resolve_urdf
    from jacolab.run.crosscheck_worker import CrossCheckWorker

    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, raising_handler)
    with open_model("pybullet", resolve_urdf(PRESETS["ur5"].urdf), "tool0") as arm:
        for make in (lambda: CrossCheckWorker(arm, seed=0), PlotWorker):
            slow[0] = True
            with make() as worker:  # leaving the block stops it while its handler sleeps
                pid = worker.pid
            slow[0] = False
            try:
                os.waitpid(pid, os.WNOHANG)
                print("not reaped", pid)
            except ChildProcessError:
                pass
    time.sleep(0.3)  # a child that lived on would print after this process's last line
    print("done")
""")


def test_workers_stopped_while_they_fork_print_nothing() -> None:
    if not cw.available():
        pytest.skip("the workers fork only on Linux with 2 or more CPUs")
    done = subprocess.run([sys.executable, "-c", SCENARIO], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout == "done\n"
    assert "Exception ignored" not in done.stderr and "Traceback" not in done.stderr, done.stderr
