"""``python -m jacolab`` without paying the interpreter start and the imports each time.

:func:`run` has the signature and result of ``subprocess.run([python, "-m", "jacolab", *args],
capture_output=True)``: a real child process with its own cwd, environment, file descriptors 0, 1
and 2 (files, so C-level prints are caught like Python's), exit code (negative: killed by that
signal) and no shared state with the test process. The child is forked from a server process
that has imported jacolab, its commands and the simulators once, then runs the same module as
``python -m jacolab`` does (``runpy``, ``__main__``, ``sys.argv``), so the whole command path,
``jacolab.__main__.main`` and the CLI's signal handlers included, is the one under test.

What a warm child cannot show is what happens at import time (the PyBullet banner on fd 1, a
missing extra's import error, a signal while importing): the tests of those keep a cold
``subprocess.run([sys.executable, "-m", "jacolab", ...])``, as do the tests of the console
script and of signals and pipes.

One server per test process (so per xdist worker), on an abstract Unix socket of its own; it is
stopped when the test process exits.
"""

from __future__ import annotations

import atexit
import contextlib
import json
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent

_lock = threading.Lock()
_server: dict[str, Any] = {}


def _start() -> str:
    """Start the server if needed; return its socket path."""
    with _lock:
        proc = _server.get("proc")
        if proc is not None and proc.poll() is None:
            return str(_server["sock"])
        _stop()
        folder = Path(tempfile.mkdtemp(prefix="warm-server-"))
        # an abstract Unix socket (Linux): no file that a cleaner of /tmp could remove
        sock = f"\0jacolab-warm-{os.getpid()}-{secrets.token_hex(8)}"
        log = open(folder / "server.log", "wb")  # noqa: SIM115 (kept open for the server)
        env = {**os.environ, "PYTHONPATH": str(ROOT)}
        proc = subprocess.Popen([sys.executable, "-c", "from tests.warm import serve; serve()",
                                 sock[1:]], cwd=ROOT, env=env, stdin=subprocess.DEVNULL,
                                stdout=subprocess.PIPE, stderr=log)
        assert proc.stdout is not None
        ready = proc.stdout.readline()
        if ready != b"ready\n":
            proc.kill()
            raise RuntimeError("the warm jacolab server did not start: "
                               + (folder / "server.log").read_text(errors="replace"))
        _server.update(proc=proc, sock=sock, folder=folder, log=log)
        atexit.register(_stop)
        return str(sock)


def _stop() -> None:
    proc = _server.pop("proc", None)
    if proc is not None:
        proc.terminate()  # waited for: its children's CPU time counts in this process's
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    if "log" in _server:
        _server.pop("log").close()
    folder = _server.pop("folder", None)
    if folder is not None:
        shutil.rmtree(folder, ignore_errors=True)


def run(args: Sequence[str], *, cwd: str | Path | None = None,
        env: Mapping[str, str] | None = None, text: bool = False, timeout: float = 600.0,
        input: bytes | str | None = None, stdout: str | Path | None = None
        ) -> subprocess.CompletedProcess[Any]:
    """``subprocess.run([sys.executable, "-m", "jacolab", *args], capture_output=True, ...)``
    in a warm child (module docstring). ``timeout`` is a guard against a hang (the child is
    killed and :class:`subprocess.TimeoutExpired` raised), never a timed assertion.
    ``stdout``: a file or device opened as the child's fd 1 instead of the captured file
    (``"/dev/full"``: every write fails with ENOSPC); the result's stdout is then empty."""
    sock_path = _start()
    with tempfile.TemporaryDirectory(prefix="warm-child-") as tmp:
        files = {name: os.path.join(tmp, name) for name in ("in", "out", "err")}
        if stdout is not None:
            files["out"] = str(stdout)
        data = input.encode() if isinstance(input, str) else (input or b"")
        Path(files["in"]).write_bytes(data)
        request = {"args": [str(a) for a in args], "cwd": str(cwd or os.getcwd()),
                   "env": dict(os.environ if env is None else env), **files}
        with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as conn:
            conn.connect(sock_path)
            conn.sendall(json.dumps(request).encode() + b"\n")
            conn.settimeout(timeout)
            reader = conn.makefile("rb")
            pid = int(reader.readline())
            try:
                line = reader.readline()
            except TimeoutError:
                with contextlib.suppress(ProcessLookupError):
                    os.kill(pid, signal.SIGKILL)
                raise subprocess.TimeoutExpired(["jacolab", *args], timeout) from None
            reader.close()
        code = int(line)
        out = b"" if stdout is not None else Path(files["out"]).read_bytes()
        err = Path(files["err"]).read_bytes()
    if text:
        return subprocess.CompletedProcess(list(args), code, out.decode(), err.decode())
    return subprocess.CompletedProcess(list(args), code, out, err)


# ------------------------------------------------------------------ the server (its own process)
PRELOAD = ("jacolab.cli", "jacolab.compare", "jacolab.crosscheck", "jacolab.kinematics",
           "jacolab.plan", "jacolab.record", "jacolab.report", "jacolab.rerun", "jacolab.robot",
           "jacolab.run", "jacolab.scale", "jacolab.servo", "jacolab.spec")
"""Packages whose every module the server imports before it forks: the commands import most of
them lazily, so without this each child imported them again (measured: 72 warm children of
tests/cli imported typer's, rich's and pydantic's lazy parts, 60 of them jacolab.report, 13
matplotlib). Not preloaded: ``jacolab.live`` and ``jacolab.envs`` (their third-party imports,
Zenoh and Gymnasium's registry, are what their own tests check), and the extras that the
modules import only when called (MuJoCo, OMPL, Dask, pandas)."""


def _preload() -> None:
    """Import what ``jacolab`` commands import (:data:`PRELOAD`, PyBullet with its banner
    silenced, Pinocchio), and what a run's plot worker imports and loads before it draws
    (matplotlib, the figure modules, the fonts: :func:`jacolab.report.plot_worker.warm_up`).

    Importing changes nothing a command does (the same modules, each run once at import, as in
    a cold process); the figures drawn are byte-identical (``warm_up``'s docstring). Refuses
    to serve if an import started a thread: a fork copies only the calling thread."""
    import importlib
    import pkgutil

    import jacolab.api  # noqa: F401
    from jacolab.robot._quiet import import_pybullet

    import_pybullet()
    with contextlib.suppress(ImportError):
        import pinocchio  # noqa: F401
    for name in PRELOAD:
        package = importlib.import_module(name)
        for info in pkgutil.walk_packages(package.__path__, name + "."):
            importlib.import_module(info.name)
    from jacolab.report.plot_worker import warm_up

    warm_up()
    if threading.active_count() != 1:
        raise RuntimeError(f"an import started a thread: {threading.enumerate()}")


def serve() -> None:
    """Import what ``jacolab`` commands import, then fork a child per request (module doc)."""
    sock_path = "\0" + sys.argv[1]
    _preload()
    server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    server.bind(sock_path)
    server.listen(64)
    # reap the minders (waited for, not ignored, so their CPU time counts in this process's
    # children's, and in the test process's once this server is waited for)
    signal.signal(signal.SIGCHLD, _reap)
    sys.stdout.write("ready\n")
    sys.stdout.flush()
    while True:
        conn, _ = server.accept()
        if os.fork() == 0:
            server.close()
            signal.signal(signal.SIGCHLD, signal.SIG_DFL)
            _mind(conn)
        conn.close()


def _reap(signum: int, frame: object) -> None:
    with contextlib.suppress(ChildProcessError):
        while os.waitpid(-1, os.WNOHANG)[0]:
            pass


def _mind(conn: socket.socket) -> None:
    """In a forked minder: read one request, fork the command's child, report pid and code."""
    code = 0
    try:
        reader = conn.makefile("rb")
        request = json.loads(reader.readline())
        pid = os.fork()
        if pid == 0:
            conn.close()
            _child(request)
        conn.sendall(f"{pid}\n".encode())
        _, status = os.waitpid(pid, 0)
        conn.sendall(f"{os.waitstatus_to_exitcode(status)}\n".encode())
    except BaseException:  # a vanished test process: nothing to report to
        code = 1
    finally:
        os._exit(code)


def _child(request: dict[str, Any]) -> None:
    """In the forked child: become ``python -m jacolab ARGS`` in the request's cwd and env."""
    code: int = 1
    try:
        for fd, name, flags in ((0, "in", os.O_RDONLY),
                                (1, "out", os.O_WRONLY | os.O_TRUNC),
                                (2, "err", os.O_WRONLY | os.O_TRUNC)):
            target = os.open(request[name], flags | os.O_CREAT)
            os.dup2(target, fd)
            os.close(target)
        os.chdir(request["cwd"])
        os.environ.clear()
        os.environ.update(request["env"])
        import tempfile as child_tempfile

        child_tempfile.tempdir = None  # chosen again from this environment's TMPDIR
        signal.signal(signal.SIGINT, signal.default_int_handler)
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        import runpy

        sys.argv = ["-m", *request["args"]]  # runpy puts the module's path in argv[0]
        try:
            runpy.run_module("jacolab", run_name="__main__", alter_sys=True)
            code = 0
        except SystemExit as exc:
            if exc.code is None:
                code = 0
            elif isinstance(exc.code, int):
                code = exc.code
            else:  # what the interpreter does with SystemExit("message")
                sys.stderr.write(f"{exc.code}\n")
                code = 1
        except BaseException:
            import traceback

            traceback.print_exc()
            code = 1
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except BaseException:
                code = code or 120  # as the interpreter does when the final flush fails
    finally:
        os._exit(code)
