"""The ``jacolab`` command's entry point (console script and ``python -m jacolab``).

Signals are handled from the first line of jacolab code on: Ctrl-C or SIGTERM while the command
is still importing (Typer, rich and the commands take about 0.2 s) prints the same one-line
message as later, and exits 130 or 143, instead of a ``KeyboardInterrupt`` traceback or a silent
death by signal. Only the standard library is imported here. Once :func:`jacolab.cli.main`
runs, its own handlers (:func:`jacolab.cli.app.install_signal_handlers`) take over.

Before numpy loads, the process gets one BLAS thread (:data:`ONE_BLAS_THREAD`) unless the
environment already says how many, and pydantic's plugin search is off
(:data:`NO_PYDANTIC_PLUGINS`) unless the environment already says which plugins to use.
"""

from __future__ import annotations

import os
import signal
import sys
from types import FrameType
from typing import NoReturn

_received: list[int] = []

ONE_BLAS_THREAD = {name: "1" for name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS",
                                          "MKL_NUM_THREADS")}
"""Set (where unset) before the first import: jacolab's linear algebra is on 6 x n matrices,
which OpenBLAS never splits between threads, yet at import it starts one thread per further
core and its buffers. Measured on ``jacolab run lab-ur5`` on 2 cores (5 interleaved processes
each, CPU time): 0.924 -> 0.868 s with ``--no-plots``, 2.33 -> 2.29 s with the figures; the
record is the same (the sweep workers of :mod:`jacolab.scale.engines` run with one thread
already). Child processes inherit it."""


NO_PYDANTIC_PLUGINS = {"PYDANTIC_DISABLE_PLUGINS": "__all__"}
"""Set (where unset) before the first import: pydantic looks for plugins (the ``pydantic``
entry-point group of every installed distribution) when it builds the first validator, and
jacolab's record and spec models are validators built at run time. The scan read 122
distributions' metadata here: 8.5-9 ms of CPU per ``jacolab`` process (measured in a fresh
process, 3 runs), for no plugin installed. A user who does rely on a pydantic plugin (say, an
observability tool hooking every validation) sets ``PYDANTIC_DISABLE_PLUGINS=`` (empty, or the
names of plugins to skip) in the environment: a value already set is never changed. Child
processes inherit it."""


def default_environment() -> None:
    """Set :data:`ONE_BLAS_THREAD` and :data:`NO_PYDANTIC_PLUGINS` where the environment does
    not already set them (a value already set, even empty, is kept)."""
    for name, value in {**ONE_BLAS_THREAD, **NO_PYDANTIC_PLUGINS}.items():
        os.environ.setdefault(name, value)


def _on_early_signal(signum: int, frame: FrameType | None) -> None:
    _received.append(signum)
    raise KeyboardInterrupt


def _local_sweep(args: list[str]) -> bool:
    """``jacolab sweep ...`` on local workers (no ``--scheduler``, no ``--help``): the one
    command whose worker pool is worth starting before the command line is imported."""
    if not args or args[0] != "sweep":
        return False
    return not any(a in ("--help", "-h") or a.startswith("--scheduler") for a in args[1:])


def main() -> None:
    """Import the command line with SIGINT and SIGTERM handled, then run it."""
    default_environment()
    signal.signal(signal.SIGINT, _on_early_signal)
    signal.signal(signal.SIGTERM, _on_early_signal)
    early = _local_sweep(sys.argv[1:])
    if early:
        import atexit

        from jacolab.scale.engines import start_forkserver, stop_forkserver

        start_forkserver()  # it warms its workers while the command line imports
        # stopped at exit, also when the sweep ends without the interpreter's teardown
        # (jacolab.cli.app.exit_without_teardown runs the atexit handlers)
        atexit.register(stop_forkserver)
    try:
        from jacolab.cli import main as cli_main
    except BaseException:  # the interrupt itself, or an ImportError it caused in an extension
        if not _received:
            raise
        _exit_interrupted()
    try:
        cli_main()  # installs its own handlers first, and always ends in SystemExit
    except KeyboardInterrupt:  # a signal in the instant before those handlers were installed
        _exit_interrupted()
    finally:
        _freeze_heap()


def _freeze_heap() -> None:
    """Move every object alive now into the cyclic collector's permanent generation
    (``gc.freeze``) once the command is done, so the interpreter's collections at exit skip the
    heap numpy, PyBullet, pydantic and matplotlib built. Measured at the exit of a process that
    imported ``jacolab sweep``'s modules and resolved a grid: 0.13 s of CPU without, 0.02 s
    with (medians of 5). Every exit handler still runs; only this process, never a test that
    calls the Typer app in-process, is affected."""
    import gc

    gc.freeze()


def _exit_interrupted() -> NoReturn:
    term = signal.SIGTERM in _received
    what = "Terminated (SIGTERM)" if term else "Interrupted"
    sys.stderr.write(f"{what} while starting: nothing was written (no record, no staging "
                     "folder left).\n")
    raise SystemExit(128 + (signal.SIGTERM if term else signal.SIGINT)) from None


if __name__ == "__main__":
    main()
