"""Draw a run's figures in forked processes, overlapping the run (Linux, 2 or more CPUs).

A run with plots spends most of its time in matplotlib: importing it (about 0.4 s) and drawing
the figures (about 0.2 s each). :class:`PlotWorker` forks a worker when the run starts (before
the URDF is loaded): the worker imports matplotlib and loads the fonts (:func:`warm_up`) while
the run computes. When the record is ready, :meth:`PlotWorker.write` sends it (pickled,
about 1 MB for a 3001-tick sweep) to the worker, which forks once more and draws the figures in
two processes at once (:func:`jacolab.report.plots.plot_jobs`, split by their drawing cost) into
the record's staging folder. The files and their artifact entries are exactly those of
:func:`jacolab.report.plots.write_plots` in the calling process (same code, same order, same
bytes); only the wall time differs.

Saving stays atomic (:func:`jacolab.record.io.save_record`): :meth:`~PlotWorker.write` returns
only when every figure is written or the workers are gone. An interrupt (SIGINT, SIGTERM) while
it waits stops both workers and reaps them before the staging folder is removed; the workers
ignore SIGINT (the run handles it) and are killed by the kernel if the run dies
(``PR_SET_PDEATHSIG``). An exception in a worker (a full disk: ``OSError``) is raised in the
run, as if drawn there. A worker that dies without an answer makes :meth:`~PlotWorker.write`
draw in the calling process instead.

Only :func:`jacolab.processes.available` platforms fork: Linux, at least 2 usable CPUs, the
main thread.
"""

from __future__ import annotations

import contextlib
import os
import pickle
import signal
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import IO, Any

from jacolab.processes import child_start, fork_worker, reap
from jacolab.record.models import Artifact, EvidenceRecord


def _send(fh: IO[bytes], message: Any) -> None:
    try:
        data = pickle.dumps(message, protocol=pickle.HIGHEST_PROTOCOL)
    except Exception as exc:  # an exception that cannot be pickled: its text
        data = pickle.dumps(("error", RuntimeError(f"{type(exc).__name__}: {exc}")))
    fh.write(data)
    fh.flush()


def _run_jobs(jobs: Sequence[tuple[int, Callable[..., list[Artifact]]]], record: EvidenceRecord,
              folder: Path) -> tuple[str, Any]:
    try:
        return "ok", [(i, job(record, folder)) for i, job in jobs]
    except BaseException as exc:
        return "error", exc


def split_jobs(costs: Sequence[float]) -> tuple[list[int], list[int]]:
    """Indices of jobs for two processes with drawing costs as even as greedy gets (costliest
    first, each to the lighter side); each list in job order."""
    sides: tuple[list[int], list[int]] = ([], [])
    load = [0.0, 0.0]
    for i in sorted(range(len(costs)), key=lambda i: -costs[i]):
        side = 0 if load[0] <= load[1] else 1
        sides[side].append(i)
        load[side] += costs[i]
    return sorted(sides[0]), sorted(sides[1])


def _draw_split(record: EvidenceRecord, folder: Path) -> tuple[str, Any]:
    """In the worker: draw ``record``'s figures in this process and one forked child."""
    from jacolab.report.plots import plot_jobs

    jobs = plot_jobs(record)
    mine, theirs = split_jobs([cost for _, cost in jobs])
    if not theirs:
        status, parts = _run_jobs([(i, jobs[i][0]) for i in mine], record, folder)
        return status, [a for _, arts in parts for a in arts] if status == "ok" else parts
    read_fd, write_fd = os.pipe()
    me = os.getpid()
    children: list[int] = []

    def stop(signum: int, frame: Any) -> None:  # the run stopped us: the second process first
        for pid in children:
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
        os._exit(1)

    signal.signal(signal.SIGTERM, stop)
    held = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGTERM})  # until child is known
    child = os.fork()
    if child == 0:  # the second drawing process
        try:
            os.close(read_fd)
            child_start(me)
            signal.pthread_sigmask(signal.SIG_SETMASK, held)
            with os.fdopen(write_fd, "wb") as out:
                _send(out, _run_jobs([(i, jobs[i][0]) for i in theirs], record, folder))
        finally:
            os._exit(0)
    children.append(child)
    signal.pthread_sigmask(signal.SIG_SETMASK, held)
    os.close(write_fd)
    status, own = _run_jobs([(i, jobs[i][0]) for i in mine], record, folder)
    with os.fdopen(read_fd, "rb") as fh:
        try:
            other_status, other = pickle.load(fh)
        except (EOFError, pickle.UnpicklingError):
            other_status, other = "error", RuntimeError("the second plot process died")
    os.waitpid(child, 0)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if status != "ok":
        return status, own
    if other_status != "ok":
        return other_status, other
    return "ok", [a for _, arts in sorted(own + other, key=lambda p: p[0]) for a in arts]


def _skip_artist_docstrings() -> None:
    """Before matplotlib's artist classes are defined: have them skip building their ``set()``
    signature and docstring, and ``kwdoc`` (the property tables in matplotlib's docstrings)
    return an empty table.

    matplotlib builds both for every :class:`~matplotlib.artist.Artist` subclass as it is
    defined (inspecting each class's setters and their docstrings), and its modules register
    ``kwdoc`` tables for their docstrings at import: 40% of importing it. Nothing drawn reads
    them; only this worker and its drawing process, which only draw and then exit, are
    affected. Measured (3 fresh processes each): :func:`warm_up` 0.40 -> 0.25 s CPU, the PNG
    files byte-identical. Where matplotlib is already imported (forked from a process that had
    imported it) or its internals differ, nothing changes."""
    if "matplotlib.lines" in sys.modules:  # the artist classes exist already
        return
    import matplotlib.artist as artist

    if not (hasattr(artist, "kwdoc") and hasattr(artist.Artist,
                                                 "_update_set_signature_and_docstring")):
        return
    artist.kwdoc = _empty_kwdoc
    artist.Artist._update_set_signature_and_docstring = classmethod(_no_set_docstring)


def _empty_kwdoc(artist: Any) -> str:
    return ""


def _no_set_docstring(cls: Any) -> None:
    return None


def warm_up() -> None:
    """Import everything drawing needs (matplotlib, the figure modules, the Agg canvas, Pillow's
    PNG writer) and load the fonts the figures use, so neither drawing process pays for it
    when the record arrives (without the docstrings matplotlib builds at import:
    :func:`_skip_artist_docstrings`). No figure is drawn: measured on lab-ur5, drawing a small
    one here cost about 0.1 s of CPU and made the four figures no faster (text layout and glyph
    caches are per size and resolution)."""
    _skip_artist_docstrings()
    import PIL.PngImagePlugin  # noqa: F401  (savefig imports it on first use)
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: F401
    from matplotlib.font_manager import FontProperties, findfont, get_font

    import jacolab.report.plots  # noqa: F401  (every figure module and matplotlib's axes)

    for weight in ("normal", "bold"):
        get_font(findfont(FontProperties(weight=weight)))


def _serve(requests: IO[bytes], answers: IO[bytes]) -> None:
    warm_up()
    try:
        record, folder = pickle.load(requests)
    except (EOFError, pickle.UnpicklingError):
        return  # the run ended without plots (an error, or nothing to save)
    _send(answers, _draw_split(record, folder))


class PlotWorker:
    """A forked worker that draws one record's figures (see the module docstring).

    Use as a context manager around the run; :meth:`write` is an
    :data:`~jacolab.record.io.ArtifactWriter` (call it once). Leaving the context stops a
    worker that was not used.
    """

    def __init__(self) -> None:
        self.pid: int | None
        self._requests: IO[bytes] | None
        self._answers: IO[bytes] | None
        self.pid, self._requests, self._answers = fork_worker(_serve)

    def __enter__(self) -> PlotWorker:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def write(self, record: EvidenceRecord, folder: Path) -> list[Artifact]:
        """Have the worker draw every figure of ``record`` into ``folder``; their artifacts.

        Raises what drawing raised. Falls back to drawing here if the worker is gone.
        """
        from_worker = self._exchange(record, folder)
        if from_worker is None:
            from jacolab.report.plots import write_plots

            return write_plots(record, folder)
        status, value = from_worker
        if status != "ok":
            raise value
        return list(value)

    def _exchange(self, record: EvidenceRecord, folder: Path) -> tuple[str, Any] | None:
        if self._requests is None or self._answers is None:
            return None
        try:
            try:
                _send(self._requests, (record, folder))
                self._requests.close()
                self._requests = None
                answer: tuple[str, Any] = pickle.load(self._answers)
            except (BrokenPipeError, EOFError, pickle.UnpicklingError):
                answer = None  # type: ignore[assignment]
            self._reap(wait=True)
            return answer
        except BaseException:
            self.close()  # an interrupt: stop the workers before the staging folder goes
            raise

    def close(self) -> None:
        """Stop the worker (if still running) and reap it; idempotent."""
        self._reap(wait=False)

    def _reap(self, *, wait: bool) -> None:
        for fh in (self._requests, self._answers):
            if fh is not None:
                with contextlib.suppress(OSError):
                    fh.close()
        self._requests = self._answers = None
        if self.pid is None:
            return
        pid, self.pid = self.pid, None
        reap(pid, stop=not wait)
