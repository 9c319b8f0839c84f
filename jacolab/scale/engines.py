"""Where the work runs: local worker processes or a Dask distributed cluster.

:func:`run_tasks` maps a picklable top-level function over items and yields ``(index, result,
error)`` as each finishes (completion order). Results travel back to the client, which writes
every file itself, so workers need no shared disk.

* ``local``: :class:`concurrent.futures.ProcessPoolExecutor` with ``workers`` processes
  (default: the machine's core count), started by a ``forkserver`` that has already imported
  jacolab's runner, so a worker starts in milliseconds and never inherits the client's threads.
* ``dask``: a ``distributed.Client`` connected to ``scheduler`` (``tcp://HOST:8786``), or to a
  given client object; the optional extra ``pip install jacolab[dask]``. A Dask worker is warm
  after its first run; workers started with ``dask worker ... --preload jacolab.scale.warm``
  (or ``LocalCluster(..., preload=["jacolab.scale.warm"])``) run the same warm-up as the local
  forkserver once, at start (measured: a first run's thread CPU 0.50 -> 0.30 s).
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from typing import Any

from jacolab.errors import JacolabError, SpecError

PRELOAD = ["jacolab.scale.warm"]
"""Modules the local forkserver imports once, before it forks workers: importing
:mod:`jacolab.scale.warm` runs a tiny lab, so each worker starts with the runner imported and
its first-use costs paid (measured: a first lab-ur5 run in a fresh process costs about 0.35 s
more CPU than the next ones)."""

ONE_THREAD = {name: "1" for name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS",
                                     "MKL_NUM_THREADS")}
"""Environment of the local workers: one BLAS thread each, as Dask's nanny sets for its workers.
Measured on 8 lab-ur5 runs on 2 cores: 2 workers took longer than 1 with OpenBLAS's default
threads (each worker's BLAS threads compete for the same cores), and less with one thread."""


@contextlib.contextmanager
def _environment(values: dict[str, str]) -> Iterator[None]:
    """Set environment variables for the processes started inside the block, then restore."""
    saved = {k: os.environ.get(k) for k in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def start_forkserver() -> None:
    """Start the local pool's forkserver now, with its preload (:data:`PRELOAD`) and one BLAS
    thread (:data:`ONE_THREAD`), and return at once (about 2 ms of CPU: the forkserver and
    multiprocessing's resource tracker are spawned, nothing is waited for).

    ``jacolab sweep`` calls it first thing, so the forkserver imports the runner and runs its
    warm-up lab (about 0.65 s of CPU) on the second core while this process imports the command
    line and resolves the grid (about 0.5 s), instead of after them. :func:`_local` then finds it
    running (``ensure_running`` starts one only if none is alive). A forkserver started for a
    sweep that then fails on bad input exits when this process does (it watches a pipe whose
    write end this process holds)."""
    from multiprocessing import forkserver

    multiprocessing.get_context("forkserver").set_forkserver_preload(PRELOAD)
    with _environment(ONE_THREAD):
        forkserver.ensure_running()


def stop_forkserver() -> None:
    """Stop the forkserver this process started (SIGTERM, then reap it), if one runs.

    ``jacolab sweep`` calls it on its way out. Left alone, a forkserver started for a sweep
    that failed on bad input would go on with its warm-up after this process exited, holding
    this process's stdout and stderr open: a caller reading them through pipes
    (``subprocess.run(..., capture_output=True)``) waited for that warm-up, measured 0.5 s
    after the exit. After a sweep its workers are already gone, and it would exit on its own."""
    import signal
    from multiprocessing import forkserver

    server = getattr(forkserver, "_forkserver", None)
    pid = getattr(server, "_forkserver_pid", None)
    if not pid:
        return
    with contextlib.suppress(OSError):  # gone already, or not this process's child
        os.kill(pid, signal.SIGTERM)
        os.waitpid(pid, 0)


def default_workers() -> int:
    """The number of usable cores (``os.sched_getaffinity`` where available)."""
    try:
        return max(len(os.sched_getaffinity(0)), 1)
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def describe_error(exc: BaseException) -> str:
    """One line for a failed task: a JacolabError's message, else the exception type and text."""
    if isinstance(exc, JacolabError):
        return str(exc)
    return f"{type(exc).__name__}: {exc}"


def _local(fn: Callable[[Any], Any], items: Sequence[Any], workers: int,
           submitted: Callable[[], None] | None = None
           ) -> Iterator[tuple[int, Any, str | None]]:
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(PRELOAD)  # used only if no forkserver runs yet
    with ProcessPoolExecutor(max_workers=min(workers, max(len(items), 1)),
                             mp_context=context) as pool:
        with _environment(ONE_THREAD):  # the forkserver and its workers start on first submit
            pending: dict[Future[Any], int] = {pool.submit(fn, item): i for i, item in
                                               enumerate(items)}
        if submitted is not None:
            submitted()
        try:
            while pending:
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for future in done:
                    index = pending.pop(future)
                    exc = future.exception()
                    yield (index, None, describe_error(exc)) if exc else (
                        index, future.result(), None)
        except BaseException:  # an interrupt, or the caller closing the generator early
            for future in pending:
                future.cancel()
            _stop_workers(pool)  # the runs in progress are abandoned, not waited for
            raise


def _stop_workers(pool: ProcessPoolExecutor) -> None:
    """Terminate the pool's worker processes (SIGTERM), so leaving the ``with`` block does not
    wait for runs whose results nobody will read."""
    processes = getattr(pool, "_processes", None) or {}
    for process in list(processes.values()):
        with contextlib.suppress(Exception):
            process.terminate()


def dask_client(scheduler: str) -> Any:
    """A ``distributed.Client`` connected to ``scheduler``; errors say how to fix it."""
    try:
        from distributed import Client
    except ImportError:
        raise SpecError(
            f"--scheduler {scheduler} needs Dask distributed, which is not installed; install "
            "the extra with `pip install 'jacolab[dask]'`, or drop --scheduler to use local "
            "worker processes."
        ) from None
    try:
        return Client(scheduler, timeout="10s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise SpecError(
            f"Cannot reach the Dask scheduler {scheduler!r} ({exc}). Give its address as "
            "tcp://HOST:PORT (`dask scheduler` prints it; the default port is 8786)."
        ) from None


def _dask(fn: Callable[[Any], Any], items: Sequence[Any], client: Any,
          submitted: Callable[[], None] | None = None
          ) -> Iterator[tuple[int, Any, str | None]]:
    """Map ``fn`` over ``items`` on the cluster. Each result is fetched as soon as its task
    finishes (``as_completed(..., with_results=True)``: the client's IO thread gathers it while
    the caller is still writing the previous one), not on request after the caller asks."""
    from distributed import as_completed

    futures = client.map(fn, list(items), pure=False)
    index = {f.key: i for i, f in enumerate(futures)}
    if submitted is not None:
        submitted()
    try:
        for future, result in as_completed(futures, with_results=True, raise_errors=False):
            i = index[future.key]
            if future.status == "error":
                yield i, None, describe_error(future.exception())
            else:
                yield i, result, None
            future.release()
    except BaseException:
        client.cancel(futures)
        raise


def run_tasks(
    fn: Callable[[Any], Any],
    items: Sequence[Any],
    *,
    workers: int | None = None,
    scheduler: str | Any | None = None,
    submitted: Callable[[], None] | None = None,
) -> Iterator[tuple[int, Any, str | None]]:
    """Yield ``(index, result, error)`` for ``fn(items[index])`` as each task finishes.

    ``scheduler`` (an address or a ``distributed.Client``) selects Dask; otherwise ``workers``
    local processes (default :func:`default_workers`). ``error`` is None on success.
    ``submitted()``, when given, is called once every task has been handed to the workers
    (before the first result), from the thread iterating the result.
    """
    if not items:
        return iter(())
    if scheduler is None:
        n = default_workers() if workers is None else workers
        if n < 1:
            raise SpecError(f"--workers {n}: give at least 1 worker process.")
        return _local(fn, items, n, submitted)
    if not isinstance(scheduler, str):
        return _dask(fn, items, scheduler, submitted)
    return _dask_own_client(fn, items, scheduler, submitted)


def _dask_own_client(fn: Callable[[Any], Any], items: Sequence[Any], scheduler: str,
                     submitted: Callable[[], None] | None = None
                     ) -> Iterator[tuple[int, Any, str | None]]:
    client = dask_client(scheduler)
    try:
        yield from _dask(fn, items, client, submitted)
    finally:
        client.close()


def engine_workers(scheduler: str | Any | None, workers: int | None) -> int:
    """Worker processes (local) or threads across the cluster (Dask) a sweep runs on."""
    if scheduler is None:
        return default_workers() if workers is None else workers
    if isinstance(scheduler, str):
        return 0  # counted by the client once connected; 0 = not known here
    return int(sum(scheduler.nthreads().values()))


def engine_name(scheduler: str | Any | None) -> str:
    """``local`` or ``dask <address>`` for the summary."""
    if scheduler is None:
        return "local"
    return f"dask {scheduler if isinstance(scheduler, str) else scheduler.scheduler.address}"
