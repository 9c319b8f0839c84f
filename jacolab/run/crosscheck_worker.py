"""Part of a sweep, the cross-check and the provenance in a forked process (Linux, 2+ CPUs).

A ``jacolab run`` spends about 0.1 s of its critical path on work that needs only the arm and
the lab's seed, not the run's measurements: importing Pinocchio and building its model of the
URDF, evaluating every cross-check method (PyBullet, finite differences, Pinocchio, the closed
form) at the panel's seeded random postures (:func:`jacolab.crosscheck.cross_check.
prepare_check`), and the provenance's package versions, CPU and BLAS fields
(:func:`jacolab.run.provenance.static_provenance`); and about 0.2 s measuring the sweep's ticks,
which are independent of each other. :class:`CrossCheckWorker` forks a process once the arm
model is open, before the measurement starts. In a PyBullet sweep it first measures the last
3/8 of the ticks on its copy of the arm (:meth:`~CrossCheckWorker.sweep`, :func:`jacolab.run.
monitor.run_sweep`) while the run measures the others, and sends them back (about 0.35 MB
of arrays, pickled, written from a thread: a pipe holds 64 kB and the run reads them only once
its own share is measured); meanwhile, or at once in other modes, it prepares the cross-check
and the provenance while the run finishes its measurement. At assembly the run sends it its
part of the panel (the sweep samples and the crossing ticks, known only now,
:func:`jacolab.crosscheck.cross_check.lab_panel`); the worker adds the seeded random postures,
evaluates the postures it has not seen, compares the methods and sends the crosscheck section
and the provenance fields back (pickled, a few kB). The record is the same as when all of it
runs in the run's own process (``crosscheck_process=False`` of
:func:`jacolab.run.modes.execute`; tested field by field), apart from ``crosscheck.wall_time_s``
(the worker's own time: preparation plus the rest of the panel), the per-tick latency
(wall-clock; each tick timed in the process that measured it) and the ids and times that differ
between any two runs. Total CPU time is within a few percent of one process's (the fork and its
copy-on-write pages against the work no longer done twice; measured on lab-ur5).

Why forking here is safe: the worker is forked from the main thread before the git queries
start; it uses only its copy of the process memory (PyBullet's DIRECT client is in-process state
with no thread of its own; it re-poses its copy of the arm, never the run's), numpy and
Pinocchio; it writes only to its pipe, with fresh ``sys.stdout``/``sys.stderr`` objects (a lock
another thread held at the fork, a progress bar's, cannot block it), and ends with
``os._exit`` (no exit handlers, no buffers of the parent flushed twice). It ignores SIGINT (the
run handles Ctrl-C, which the terminal sends to both) and the kernel kills it if the run dies
(``PR_SET_PDEATHSIG``); the run stops and reaps it on any way out (:meth:`~CrossCheckWorker.
close`), so no process outlives the run (the plumbing both workers share:
:mod:`jacolab.processes`). If the worker fails or dies (killed, out of memory),
the run does the same work in-process (the rest of the sweep's ticks too): same record, same
messages and exit codes.

Used only where :func:`available` (Linux, at least 2 CPUs this process may run on, the main
thread), by ``jacolab run`` (:func:`jacolab.api.run_lab` with ``crosscheck_process=True``,
which is off by default for long-lived callers); sweep workers and
:func:`jacolab.run.lab.run_lab` keep the cross-check in-process.
"""

from __future__ import annotations

import contextlib
import pickle
import threading
from collections.abc import Iterator, Sequence
from typing import IO, Any

import numpy as np

from jacolab.crosscheck.cross_check import (
    N_RANDOM,
    PanelParts,
    PreparedCheck,
    build_panel,
    cross_check,
    prepare_check,
)
from jacolab.processes import available, fork_worker, reap
from jacolab.record.crosscheck import CrossCheckSection
from jacolab.robot.kinematic import KinematicArm
from jacolab.run.monitor import FloatArray, Replay, Ticks, measure_ticks
from jacolab.run.provenance import static_provenance

Answer = tuple[CrossCheckSection | None, dict[str, Any] | None]


def _serve(arm: KinematicArm, seed: int, sweep_first: bool, requests: IO[bytes],
           answers: IO[bytes]) -> None:
    """In the worker: answer the run's requests in order, ``("sweep", q_rad, kinds, L)`` with
    ``("swept", Ticks)`` and ``("check", (trajectory, crossings, worked), seed)`` (or
    ``("check", None)``: the provenance only) with ``(section, provenance)``, and prepare the
    cross-check and the provenance beside them: at once, or after the sweep when one is
    expected first. A part that raised is None in its answer (the run then does it in-process,
    raising there)."""
    prepared: PreparedCheck | None = None
    provenance: dict[str, Any] | None = None
    ready = False

    def prepare() -> None:
        nonlocal prepared, provenance, ready
        ready = True
        try:
            provenance = static_provenance()
        except Exception:
            provenance = None
        try:
            prepared = prepare_check(arm, seed)
        except Exception:
            prepared = None

    if not sweep_first:
        prepare()
    while True:
        try:
            request: tuple[Any, ...] = pickle.load(requests)
        except (EOFError, pickle.UnpicklingError):
            return  # the run ended (done, an error or an interrupt)
        if request[0] == "sweep":
            _, q_rad, kinds, length = request
            try:
                answer: Any = ("swept", measure_ticks(arm, Replay(q_rad), kinds,
                                                      characteristic_length_m=length))
            except Exception:
                answer = ("swept", None)
            # A pipe holds 64 kB and the ticks are about 0.35 MB: the run reads them only once
            # its own share is measured, so they are written from a thread while this one
            # prepares the cross-check, instead of blocked on the pipe until then.
            failed: list[BaseException] = []
            sending = threading.Thread(target=_send_or_note, args=(answers, answer, failed),
                                       name="jacolab swept ticks")
            sending.start()
            if not ready:
                prepare()
            sending.join()
            if failed:
                return  # the run is gone (its end of the pipe closed)
            continue
        if not ready:
            prepare()
        section = None
        if request[1] is not None and prepared is not None:
            _, (trajectory, crossings, worked), panel_seed = request
            try:
                panel = build_panel(arm, panel_seed, N_RANDOM, trajectory, crossings)
                section = cross_check(arm, panel, seed=panel_seed, worked=worked,
                                      prepared=prepared)
            except Exception:
                section = None
        _send(answers, (section, provenance))
        return


def _send_or_note(answers: IO[bytes], message: Any, failed: list[BaseException]) -> None:
    """:func:`_send`, with what it raised (the run gone: a broken pipe) appended to ``failed``
    instead of printed by the thread it runs in."""
    try:
        _send(answers, message)
    except BaseException as exc:
        failed.append(exc)


def _send(answers: IO[bytes], message: Any) -> None:
    try:
        data = pickle.dumps(message, protocol=pickle.HIGHEST_PROTOCOL)
    except Exception:
        data = pickle.dumps((message[0], None) if message[0] == "swept" else (None, None))
    answers.write(data)
    answers.flush()


class CrossCheckWorker:
    """A forked process that prepares the cross-check of ``arm`` (seed ``seed``) and the
    provenance while the run measures (see the module docstring).

    Use as a context manager around the run; call :meth:`submit` once with the panel (or
    None: provenance only), then :meth:`answer`. Leaving the context stops and reaps it.
    """

    def __init__(self, arm: KinematicArm, seed: int, *, sweep_first: bool = False) -> None:
        self.seed = seed
        self._sweeping = False
        self.pid: int | None
        self._requests: IO[bytes] | None
        self._answers: IO[bytes] | None
        self.pid, self._requests, self._answers = fork_worker(
            lambda req, ans: _serve(arm, seed, sweep_first, req, ans))
        self._answer: Answer | None = None

    def __enter__(self) -> CrossCheckWorker:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def sweep(self, q_rad: FloatArray, kinds: Sequence[str],
              characteristic_length_m: float | None) -> bool:
        """Have the worker measure every row of ``q_rad`` (a replay on its copy of the arm,
        :func:`jacolab.run.monitor.measure_ticks`); False if it is gone. Once per worker."""
        if self._requests is None or self._sweeping:
            return False
        try:
            self._requests.write(pickle.dumps(("sweep", np.ascontiguousarray(q_rad),
                                               list(kinds), characteristic_length_m),
                                              protocol=pickle.HIGHEST_PROTOCOL))
            self._requests.flush()
        except BrokenPipeError:
            return False
        self._sweeping = True
        return True

    def swept(self) -> Ticks | None:
        """The ticks the worker measured after :meth:`sweep`; None if it could not (died,
        raised): the caller measures them itself."""
        if not self._sweeping:
            return None
        self._sweeping = False
        answer = self._receive()
        if answer is None or answer[0] != "swept" or not isinstance(answer[1], Ticks):
            self._give_up()
            return None
        ticks: Ticks = answer[1]
        return ticks

    def submit(self, parts: PanelParts | None, seed: int | None = None) -> None:
        """Send the run's part of the panel to cross-check (``(trajectory, crossings,
        worked)`` of :func:`~jacolab.crosscheck.cross_check.lab_panel`; None: the provenance
        only) and the panel's ``seed`` (default: the worker's); returns at once. The worker
        builds the panel (:func:`~jacolab.crosscheck.cross_check.build_panel`) and checks it."""
        if self._requests is None:
            return
        try:
            self._requests.write(pickle.dumps(("check", None) if parts is None else (
                "check", parts, self.seed if seed is None else seed),
                protocol=pickle.HIGHEST_PROTOCOL))
            self._requests.flush()
        except BrokenPipeError:  # the worker is gone: answer() says so
            pass
        finally:
            with contextlib.suppress(OSError):
                self._requests.close()
            self._requests = None

    def answer(self) -> Answer:
        """``(section, provenance)`` from the worker, after :meth:`submit`; each None where the
        worker could not give it (died, raised): the caller computes that part itself."""
        if self._answer is not None:
            return self._answer
        got = self._receive()
        answer: Answer = (None, None)
        if isinstance(got, tuple) and len(got) == 2 and got[0] != "swept":
            answer = got
        self._answer = answer
        self._give_up(wait=True)
        return answer

    def _receive(self) -> Any:
        """The worker's next answer; None if it is gone (an interrupt stops it and re-raises)."""
        if self._answers is None:
            return None
        try:
            try:
                return pickle.load(self._answers)
            except (EOFError, pickle.UnpicklingError, OSError):
                return None
        except BaseException:
            self.close()  # an interrupt: stop the worker first
            raise

    def _give_up(self, *, wait: bool = False) -> None:
        self._reap(wait=wait)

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


@contextlib.contextmanager
def crosscheck_worker(wanted: bool, arm: KinematicArm, seed: int, *, sweep_first: bool = False
                      ) -> Iterator[CrossCheckWorker | None]:
    """A :class:`CrossCheckWorker` forked now where wanted and :func:`available`, else None;
    stopped and reaped on the way out. ``sweep_first``: the run will ask it to measure part of
    a sweep first (:func:`jacolab.run.monitor.run_sweep`), so it prepares the cross-check after
    that."""
    if not (wanted and available()):
        yield None
        return
    with CrossCheckWorker(arm, seed, sweep_first=sweep_first) as worker:
        yield worker
