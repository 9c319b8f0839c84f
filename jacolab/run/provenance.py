"""Provenance of a run: package versions, platform, and the git state of the checkout."""

from __future__ import annotations

import importlib.metadata
import platform
import subprocess
import sys
from pathlib import Path

from jacolab.record.models import Provenance

_CHECKOUT = Path(__file__).resolve().parents[2]  # the source tree, when run from one


def _version(dist: str) -> str:
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


def _git(*args: str) -> str | None:
    try:
        done = subprocess.run(
            ["git", "-C", str(_CHECKOUT), *args], capture_output=True, text=True, timeout=5,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() if done.returncode == 0 else None


def collect_provenance(command: str) -> Provenance:
    """Versions of jacolab, Python, numpy, pybullet, pydantic; platform; git commit and dirty."""
    commit = _git("rev-parse", "HEAD") if (_CHECKOUT / ".git").exists() else None
    dirty = None
    if commit is not None:
        status = _git("status", "--porcelain", "--untracked-files=no")
        dirty = None if status is None else bool(status)
    return Provenance(
        jacolab=_version("jacolab"),
        python=sys.version.split()[0],
        numpy=_version("numpy"),
        pybullet=_version("pybullet"),
        pydantic=_version("pydantic"),
        platform=platform.platform(),
        git_commit=commit,
        git_dirty=dirty,
        command=command,
    )
