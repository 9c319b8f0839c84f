"""Staging folders jacolab can prove it made, and their removal by ``validate --clean``.

A save builds its folder as ``.<record_id>.<pid>.partial`` (an atlas: ``.<record_id>.partial``)
beside the folder it becomes, and the first thing it writes inside is :data:`MARKER`, a small
file naming the folder and the process. ``jacolab validate --clean`` removes a folder only when
all of these hold, so a user's own ``.backup.partial`` (or ``.draft.123.partial`` deep in a
tree) is never touched:

* its name is ``.<safe record id>[.<pid>].partial`` and it is a real folder, not a symbolic link
  (links are never followed, nor removed);
* it holds :data:`MARKER` as a regular file (not a link) whose first line is :data:`MAGIC` and
  whose ``folder`` line repeats the folder's own name;
* the process named in its name is gone (a live save is not stale).

:func:`remove_staging` removes such a folder without following links inside it and returns
what it removed (or why not), so the command lists exactly what happened.
"""

from __future__ import annotations

import os
import re
import shutil
import stat
import sys
from pathlib import Path

MARKER = ".jacolab-staging"
"""The marker file a save writes first into its staging folder."""

MAGIC = "jacolab staging folder v1"
MAX_MARKER_BYTES = 4096
_NAME = re.compile(r"\.([A-Za-z0-9_-][A-Za-z0-9._-]{0,99}?)(?:\.(\d{1,10}))?\.partial")


def write_marker(staging: Path) -> None:
    """Write :data:`MARKER` into the (just made, empty) ``staging`` folder."""
    fd = os.open(staging / MARKER, os.O_WRONLY | os.O_CREAT | os.O_EXCL
                 | getattr(os, "O_NOFOLLOW", 0), 0o644)
    with os.fdopen(fd, "w", encoding="utf-8") as fh:
        fh.write(f"{MAGIC}\nfolder {staging.name}\npid {os.getpid()}\n")


def drop_marker(staging: Path) -> None:
    """Remove :data:`MARKER` just before the finished folder is renamed into place."""
    (staging / MARKER).unlink(missing_ok=True)


def is_staging_name(name: str) -> bool:
    """True when ``name`` has the form of a jacolab staging folder (``.<id>[.<pid>].partial``)."""
    return _NAME.fullmatch(name) is not None


def made_by_jacolab(folder: Path) -> bool:
    """True when ``folder`` is a real folder (not a link) named like a staging folder and holds
    jacolab's marker (a regular file naming this folder)."""
    if not is_staging_name(folder.name):
        return False
    try:
        if not stat.S_ISDIR(os.lstat(folder).st_mode):
            return False
        fd = os.open(folder / MARKER, os.O_RDONLY | os.O_NONBLOCK
                     | getattr(os, "O_NOFOLLOW", 0))
    except OSError:
        return False
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            return False
        text = os.read(fd, MAX_MARKER_BYTES).decode("utf-8", "replace")
    finally:
        os.close(fd)
    lines = text.splitlines()
    return len(lines) >= 2 and lines[0] == MAGIC and lines[1] == f"folder {folder.name}"


def remove_staging(folder: Path) -> str | None:
    """Remove a stale staging folder jacolab made; None when removed, else why it was not.

    Checked again just before removing (:func:`made_by_jacolab`); ``shutil.rmtree`` does not
    follow symbolic links inside the folder (it removes the links themselves).
    """
    if not made_by_jacolab(folder):
        return "not removed: it is no longer a staging folder jacolab made (no marker, or a link)"
    errors: list[str] = []

    def failed(_func: object, path: str, info: object) -> None:
        exc = info[1] if isinstance(info, tuple) else info
        errors.append(f"{path}: {getattr(exc, 'strerror', None) or exc}")

    if sys.version_info >= (3, 12):
        shutil.rmtree(folder, onexc=failed)
    else:
        shutil.rmtree(folder, onerror=failed)
    if errors or os.path.lexists(folder):
        return "not fully removed: " + "; ".join(errors[:3] or ["it is still there"])
    return None
