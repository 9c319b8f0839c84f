"""The ``jacolab`` command: thin Typer commands, argument plumbing only.

Owns: option declarations, exit codes, progress bars. May import every other layer; nothing
imports it. Heavy imports (PyBullet, matplotlib) happen inside the commands that need them, so
``jacolab --help`` stays instant.
"""

from __future__ import annotations

from jacolab.cli import lab_commands, record_commands, scale_commands  # noqa: F401  (registers the commands)
from jacolab.cli.app import app, stderr_console

__all__ = ["app", "main"]


def main() -> None:
    """Console-script entry point (Ctrl-C outside a command, e.g. during start-up, exits 130)."""
    try:
        app()
    except KeyboardInterrupt:
        stderr_console().print("Interrupted: nothing was written.")
        raise SystemExit(130) from None
