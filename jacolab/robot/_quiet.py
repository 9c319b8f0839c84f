"""Import PyBullet without its C-level ``pybullet build time`` banner.

``import pybullet`` prints from C straight to a file descriptor (stdout in the docs, stderr on
some builds), so ``contextlib.redirect_stdout`` cannot catch it. Descriptors 1 and 2 are pointed
at ``/dev/null`` for the duration of the import, and C's stdio buffers are flushed before they are
restored so nothing buffered leaks out later.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import sys
import tempfile
from collections.abc import Iterator
from types import ModuleType


def _flush_c_stdio() -> None:
    """Flush C's stdio buffers (``fflush(NULL)``)."""
    with contextlib.suppress(OSError, AttributeError):  # non-glibc platforms
        ctypes.CDLL(None).fflush(None)


def import_pybullet() -> ModuleType:
    """Return the ``pybullet`` module, imported with fds 1 and 2 silenced the first time."""
    if "pybullet" in sys.modules:
        return sys.modules["pybullet"]
    sys.stdout.flush()
    sys.stderr.flush()
    saved = {fd: os.dup(fd) for fd in (1, 2)}
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        for fd in saved:
            os.dup2(devnull, fd)
        import pybullet

        _flush_c_stdio()
    finally:
        for fd, copy in saved.items():
            os.dup2(copy, fd)
            os.close(copy)
        os.close(devnull)
    return pybullet


class CapturedText:
    """What a :func:`capture_output` block wrote to file descriptors 1 and 2."""

    text: str = ""


@contextlib.contextmanager
def capture_output() -> Iterator[CapturedText]:
    """Redirect fds 1 and 2 (C and Python alike) into one buffer for the block.

    PyBullet's C URDF importer prints its errors and warnings (``b3Error[...]``,
    ``b3Warning[...]``) on stdout; capturing them keeps stdout machine-readable and the terminal
    to one paragraph, and lets the caller quote the useful part.
    """
    captured = CapturedText()
    sys.stdout.flush()
    sys.stderr.flush()
    saved = {fd: os.dup(fd) for fd in (1, 2)}
    with tempfile.TemporaryFile() as sink:
        try:
            for fd in saved:
                os.dup2(sink.fileno(), fd)
            yield captured
        finally:
            _flush_c_stdio()
            sys.stdout.flush()
            sys.stderr.flush()
            for fd, copy in saved.items():
                os.dup2(copy, fd)
                os.close(copy)
            sink.seek(0)
            captured.text = sink.read().decode(errors="replace")
