"""Provenance of a run: package versions, platform, the machine and BLAS kernel, and git state.

The machine part (CPU model and vector extensions, numpy's BLAS library, version and the kernel
OpenBLAS picked) is what decides the last bits of every SVD (see the reproducibility notes in
``docs/compare.md``); it is collected once per process (:func:`machine_provenance`), since it
cannot change while numpy is loaded. numpy and threadpoolctl are imported only inside it, so
``jacolab --help`` stays light.
"""

from __future__ import annotations

import functools
import importlib
import importlib.metadata
import os
import platform
import subprocess
import sys
from pathlib import Path
from typing import Any

from jacolab.record.models import Provenance

_CHECKOUT = Path(__file__).resolve().parents[2]  # the source tree, when run from one


def _version(dist: str) -> str:
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


_GIT_COMMIT = ("rev-parse", "HEAD")
_GIT_STATUS = ("status", "--porcelain", "--untracked-files=no")


class GitQuery:
    """The checkout's commit and dirty state, asked of git in the background.

    :meth:`start` launches ``git rev-parse HEAD`` and ``git status`` at once and returns at
    once (no thread: the two git processes run beside the caller, e.g. while a lab sweeps);
    :meth:`result` waits for them (5 s each at most) and gives what
    :func:`collect_provenance` records: (commit, dirty), None where git could not say.
    :meth:`close` stops and reaps them (idempotent; :meth:`result` closes too). ``git status``
    runs with ``GIT_OPTIONAL_LOCKS=0``: it never takes the index lock, so a ``git commit`` in
    the checkout at the same time is not refused. Measured on
    ``jacolab run lab-ur5 --no-plots`` on 2 loaded cores: the two git calls took 10-25 ms of
    the run's wall time when run in turn at assembly.
    """

    def __init__(self) -> None:
        self._procs: list[subprocess.Popen[str] | None] = []

    @classmethod
    def start(cls) -> GitQuery:
        query = cls()
        if not (_CHECKOUT / ".git").exists():
            return query
        for args in (_GIT_COMMIT, _GIT_STATUS):
            try:
                query._procs.append(subprocess.Popen(
                    ["git", "-C", str(_CHECKOUT), *args], stdin=subprocess.DEVNULL,
                    stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
                    env={**os.environ, "GIT_OPTIONAL_LOCKS": "0"}))
            except OSError:
                query._procs.append(None)
        return query

    def result(self) -> tuple[str | None, bool | None]:
        """(commit, dirty) as :func:`collect_provenance` records them."""
        try:
            if not self._procs:
                return None, None
            outputs = [self._output(p) for p in self._procs]
        finally:
            self.close()
        commit, status = outputs
        if commit is None:
            return None, None
        return commit, None if status is None else bool(status)

    @staticmethod
    def _output(proc: subprocess.Popen[str] | None) -> str | None:
        if proc is None:
            return None
        try:
            out, _ = proc.communicate(timeout=5)
        except (OSError, subprocess.SubprocessError):
            return None
        return out.strip() if proc.returncode == 0 else None

    def close(self) -> None:
        """Stop (if still running: SIGTERM, which git answers by removing its lock files; SIGKILL
        after 5 s) and reap the git processes."""
        procs, self._procs = self._procs, []
        for proc in procs:
            if proc is None:
                continue
            if proc.poll() is None:
                proc.terminate()
            try:
                proc.communicate(timeout=5)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.communicate()


def _cpu_model(cpuinfo: Path = Path("/proc/cpuinfo")) -> str | None:
    """The first 'model name' of ``cpuinfo``, else ``platform.processor()``, else None."""
    try:
        for line in cpuinfo.read_text(encoding="utf-8", errors="replace").splitlines():
            key, sep, value = line.partition(":")
            if sep and key.strip() == "model name" and value.strip():
                return value.strip()
    except OSError:
        pass
    return platform.processor().strip() or None


def _cpu_features() -> list[str] | None:
    """The vector extensions numpy detected and uses (its ``__cpu_features__`` that are true)."""
    try:
        umath = importlib.import_module("numpy._core._multiarray_umath")
    except ImportError:
        return None
    features: dict[str, bool] = getattr(umath, "__cpu_features__", {})
    return [name for name, on in features.items() if on] or None


def _blas() -> tuple[str | None, str | None, str | None]:
    """(library, version, kernel) of the BLAS numpy calls.

    threadpoolctl reads them from the loaded library (OpenBLAS: its selected ``architecture``);
    without it, numpy's build configuration gives the library and version, no kernel.
    """
    import numpy  # loads numpy's BLAS, so threadpoolctl finds it

    try:
        from threadpoolctl import threadpool_info

        pools: list[dict[str, Any]] = [p for p in threadpool_info() if p.get("user_api") == "blas"]
    except Exception:  # a broken threadpoolctl must not stop a run
        pools = []
    for pool in pools:
        if pool.get("internal_api") == "openblas":
            return "openblas", pool.get("version"), pool.get("architecture")
    if pools:
        pool = pools[0]
        return pool.get("internal_api"), pool.get("version"), pool.get("architecture")
    try:
        config: Any = numpy.show_config(mode="dicts")
        blas = config["Build Dependencies"]["blas"]
        return blas.get("name"), blas.get("version"), None
    except Exception:
        return None, None, None


@functools.cache
def machine_provenance() -> dict[str, Any]:
    """The machine fields of :class:`Provenance`, collected once per process."""
    blas, blas_version, kernel = _blas()
    return {
        "pinocchio": _version("pin"),
        "cpu_model": _cpu_model(),
        "cpu_features": _cpu_features(),
        "blas": blas,
        "blas_version": blas_version,
        "blas_kernel": kernel,
    }


def static_provenance() -> dict[str, Any]:
    """The :class:`Provenance` fields that do not depend on the run (all but ``git_commit``,
    ``git_dirty`` and ``command``): package versions, platform and :func:`machine_provenance`.
    The same in a process forked from this one (:mod:`jacolab.run.crosscheck_worker` collects
    them there, beside the run)."""
    return {
        "jacolab": _version("jacolab"),
        "python": sys.version.split()[0],
        "numpy": _version("numpy"),
        "pybullet": _version("pybullet"),
        "pydantic": _version("pydantic"),
        "platform": platform.platform(),
        **machine_provenance(),
    }


def collect_provenance(command: str, git: GitQuery | None = None,
                       static: dict[str, Any] | None = None) -> Provenance:
    """Versions of jacolab, Python, numpy, pybullet, Pinocchio, pydantic; platform; the CPU and
    its vector extensions; numpy's BLAS and its kernel (``static``: :func:`static_provenance`
    collected earlier, else collected now); git commit and dirty (from ``git``, started
    earlier, else asked now)."""
    commit, dirty = (git or GitQuery.start()).result()
    return Provenance(git_commit=commit, git_dirty=dirty, command=command,
                      **(static if static is not None else static_provenance()))
