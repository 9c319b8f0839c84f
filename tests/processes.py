"""Helpers for tests that drive ``jacolab`` as a real subprocess."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path


def read_stderr_until(proc: subprocess.Popen[bytes], marker: bytes) -> bytes:
    """Read ``proc``'s stderr until ``marker`` appears or the stream ends; return what was read.

    Used to signal a run once its progress bar shows it ticking (rich draws the bar on a pipe
    when ``TTY_COMPATIBLE=1`` and ``TTY_INTERACTIVE=1``): the bar is drawn after the CLI's
    signal handlers are installed, so no sleep and no race.
    """
    assert proc.stderr is not None
    seen = b""
    while marker not in seen:
        chunk = os.read(proc.stderr.fileno(), 4096)
        if not chunk:
            break
        seen += chunk
    return seen


def child_pids() -> set[int]:
    """Pids of this process's children (Linux /proc), zombies included."""
    me, found = os.getpid(), set()
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == me:
                found.add(int(entry.name))
    return found
