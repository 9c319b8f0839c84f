"""Worker processes forked beside a run, and signals held where a step must not be cut.

:class:`jacolab.report.plot_worker.PlotWorker` (the figures) and
:class:`jacolab.run.crosscheck_worker.CrossCheckWorker` (part of a sweep, the cross-check, the
provenance) are each one forked child talking to the run through two pipes. What they share is
here, standard library only:

* :func:`available`: where forking a worker can help (Linux, 2 or more CPUs, the main thread);
* :func:`fork_worker`: fork the child with SIGINT and SIGTERM held across the fork. The child
  runs the interpreter's at-fork handlers (``random`` reseeds, ``logging`` re-creates its
  locks) with the run's signal handlers, which raise: a signal there (the run stopping the
  worker at once, on bad input) printed "Exception ignored ... Traceback" on the run's stderr.
  The child first sets its own dispositions (:func:`child_start`), then lets a signal sent
  meanwhile in;
* :func:`child_start`: in the child, die with the run (``PR_SET_PDEATHSIG``), leave Ctrl-C to
  it, default SIGTERM, no cyclic collector, and stdout/stderr objects of its own (a lock another
  thread of the run held at the fork, a progress bar's, cannot block it);
* :func:`reap`: stop (SIGTERM) or wait for a child and reap it, SIGKILL after a timeout, with
  the signals held so an interrupt cannot leave it unreaped;
* :func:`signals_held`: SIGINT and SIGTERM delivered only after a block (also the record
  writer's renames, :mod:`jacolab.record.io`).
"""

from __future__ import annotations

import contextlib
import gc
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator
from typing import IO

_PR_SET_PDEATHSIG = 1
STOP_TIMEOUT_S = 5.0
"""How long :func:`reap` waits for a stopped child before SIGKILL."""
WAIT_TIMEOUT_S = 60.0
"""How long :func:`reap` waits for a child to finish its answer before SIGKILL."""


def available() -> bool:
    """True where a forked worker can help: Linux (``fork``, ``prctl``), at least 2 CPUs this
    process may run on, called from the main thread (signals are delivered there)."""
    if not sys.platform.startswith("linux") or not hasattr(os, "fork"):
        return False
    if threading.current_thread() is not threading.main_thread():
        return False
    try:
        return len(os.sched_getaffinity(0)) >= 2
    except OSError:
        return False


@contextlib.contextmanager
def signals_held() -> Iterator[None]:
    """SIGINT and SIGTERM blocked in this thread inside the block, delivered after it (off the
    main thread, where signals are not delivered anyway, nothing is blocked)."""
    old = (signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
           if threading.current_thread() is threading.main_thread() else None)
    try:
        yield
    finally:
        if old is not None:
            signal.pthread_sigmask(signal.SIG_SETMASK, old)


def die_with_parent(parent: int) -> None:
    """Have the kernel SIGKILL this process when ``parent`` (the process that forked it) dies;
    exit now if it died already."""
    import ctypes

    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    if os.getppid() != parent:  # it died before prctl took effect
        os._exit(1)


def child_start(parent: int) -> None:
    """In a forked worker: die with ``parent``, no cyclic collector (a short-lived process: no
    collector passes over the run's heap), Ctrl-C ignored (the run handles it and stops the
    worker), SIGTERM ends it, stdout/stderr objects of its own on the same descriptors."""
    die_with_parent(parent)
    gc.disable()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    for name, fd in (("stdout", 1), ("stderr", 2)):
        with contextlib.suppress(OSError):
            setattr(sys, name, os.fdopen(os.dup(fd), "w", buffering=1, encoding="utf-8",
                                         errors="replace", closefd=True))


def fork_worker(serve: Callable[[IO[bytes], IO[bytes]], None]
                ) -> tuple[int, IO[bytes], IO[bytes]]:
    """Fork a child that runs ``serve(requests, answers)`` (the two pipes' ends it reads and
    writes) after :func:`child_start`, then exits with ``os._exit`` (no exit handlers, no
    buffers of the run flushed twice; whatever ``serve`` raised is dropped: the run does the
    work itself when no answer comes). Returns ``(pid, requests, answers)``: the ends this
    process writes requests to and reads answers from."""
    requests_r, requests_w = os.pipe()
    answers_r, answers_w = os.pipe()
    parent = os.getpid()
    with signals_held():  # across the fork, see the module docstring
        pid = os.fork()
        if pid == 0:
            try:
                os.close(requests_w)
                os.close(answers_r)
                child_start(parent)
            except BaseException:
                os._exit(0)
    if pid == 0:  # the signals are let in once the child's own dispositions are set
        try:
            with os.fdopen(requests_r, "rb") as req, os.fdopen(answers_w, "wb") as ans:
                serve(req, ans)
        except BaseException:
            pass
        finally:
            os._exit(0)
    os.close(requests_r)
    os.close(answers_w)
    return pid, os.fdopen(requests_w, "wb"), os.fdopen(answers_r, "rb")


def reap(pid: int, *, stop: bool) -> None:
    """Reap child ``pid``: with ``stop``, SIGTERM it first and SIGKILL it after
    :data:`STOP_TIMEOUT_S`; without, wait for it to end on its own (:data:`WAIT_TIMEOUT_S`,
    then SIGKILL). SIGINT and SIGTERM are held meanwhile, so an interrupt cannot leave it
    unreaped."""
    with signals_held():
        if stop:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGTERM)
        deadline = time.monotonic() + (STOP_TIMEOUT_S if stop else WAIT_TIMEOUT_S)
        while True:
            done, _ = os.waitpid(pid, os.WNOHANG)
            if done:
                return
            if time.monotonic() > deadline:
                with contextlib.suppress(ProcessLookupError):
                    os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
                return
            time.sleep(0.001)
