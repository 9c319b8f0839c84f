"""File plumbing every layer shares: content hashes and atomic replacement of one file.

Bottom layer: imports nothing of jacolab but :mod:`jacolab.errors`.
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import os
import re
import secrets
import struct
import zipfile
import zlib
from collections.abc import Iterator
from pathlib import Path

ARCHIVE_READ_ERRORS: tuple[type[Exception], ...] = (
    ValueError, OSError, EOFError, KeyError, RuntimeError, NotImplementedError, OverflowError,
    zipfile.BadZipFile, zlib.error, struct.error)
"""What numpy's ``np.load`` of a damaged .npz/.npy raises (zipfile: ``RuntimeError`` for a
member flagged encrypted, ``NotImplementedError`` for an unknown compression, ``struct.error``
for a cut header; numpy: ``ValueError`` for pickles and bad headers): every reader of one
turns these into its own error naming the file."""


def file_sha256(path: Path) -> str:
    """Return the hex SHA-256 of a file's bytes."""
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


@contextlib.contextmanager
def atomic_write(
    path: Path, *, overwrite: bool = True, keep_suffix: bool = False
) -> Iterator[Path]:
    """Yield a temporary sibling of ``path``; on success it is renamed onto ``path``.

    On any error or interrupt the temporary file is removed and ``path`` is left as it was.
    ``overwrite=False`` never replaces an existing ``path``: the finished file is hard-linked
    into place, which fails with :class:`FileExistsError` if ``path`` appeared meanwhile.
    ``keep_suffix`` ends the temporary name with ``path``'s suffix too (``.x.gif.1a2b.tmp.gif``),
    for writers that choose the file format by the name's suffix.
    """
    tail = path.suffix if keep_suffix else ""
    tmp = path.with_name(f".{path.name}.{secrets.token_hex(4)}.tmp{tail}")
    try:
        yield tmp
        if overwrite:
            os.replace(tmp, path)
        else:
            _link_no_clobber(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def _link_no_clobber(tmp: Path, path: Path) -> None:
    """Put ``tmp`` at ``path`` unless ``path`` exists (a hard link: atomic, never replaces);
    on a file system without hard links, a rename after checking ``path`` is absent."""
    try:
        os.link(tmp, path)
    except FileExistsError:
        raise
    except OSError:  # EPERM / ENOTSUP: no hard links here
        if os.path.lexists(path):
            raise FileExistsError(errno.EEXIST, "File exists", str(path)) from None
        os.replace(tmp, path)


SAFE_NAME_RULE = (
    "letters, digits, '-', '_' and '.', not starting with '.', at most 100 characters"
)
"""What a lab name or record id may hold: it becomes a folder name under ``--out``."""

_SAFE_NAME = re.compile(r"[A-Za-z0-9_-][A-Za-z0-9._-]{0,99}")


def unsafe_name_reason(name: str) -> str | None:
    """None when ``name`` is a safe single folder name (:data:`SAFE_NAME_RULE`), else why not.

    A safe name has no path separator, no ``..``, is not absolute and is short enough for every
    file system (NAME_MAX is 255 bytes; the staging folder adds a prefix and suffix).
    """
    if _SAFE_NAME.fullmatch(name):
        return None
    if not name:
        return "it is empty"
    if name.startswith("."):
        return "it starts with '.'"
    if len(name) > 100:
        return f"it is {len(name)} characters long"
    bad = sorted({c for c in name if not (c.isascii() and (c.isalnum() or c in "._-"))})
    return "it contains " + ", ".join(repr(c) for c in bad)


def is_inside(base: Path, path: Path) -> bool:
    """True when ``path``, with every symbolic link and ``..`` resolved, lies inside ``base``.

    A symbolic link loop or an unreadable component counts as outside.
    """
    try:
        return Path(path).resolve().is_relative_to(Path(base).resolve())
    except (OSError, RuntimeError):  # RuntimeError: symlink loop (Python 3.11)
        return False
