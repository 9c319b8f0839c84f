"""The ``jacolab`` command: thin Typer commands, argument plumbing only.

Owns: option declarations, exit codes, progress bars. May import every other layer; nothing
imports it. Heavy imports (PyBullet, matplotlib) happen inside the commands that need them, so
``jacolab --help`` stays instant.
"""

from __future__ import annotations

import contextlib
import os
import sys

from jacolab.cli import (  # noqa: F401  (registers the commands)
    animate_commands,
    data_commands,
    lab_commands,
    monitor_commands,
    node_commands,
    plan_commands,
    record_commands,
    scale_commands,
)
from jacolab.cli.app import (
    OS_OUTPUT_ERRNOS,
    app,
    exit_without_teardown,
    install_signal_handlers,
    interrupt_exit,
    interrupted_by_signal,
    os_error_message,
    stderr_console,
    teardown_skipped,
)

__all__ = ["app", "main"]


def main() -> None:
    """Console-script entry point.

    SIGTERM is handled like Ctrl-C (exit 143, Ctrl-C 130; also outside a command, e.g. during
    start-up). A stdout that cannot take the output (``> /dev/full``: disk full; a closed pipe)
    is one paragraph on stderr and exit 2, not a traceback at interpreter shutdown. A command
    that asked for it (:func:`~jacolab.cli.app.skip_teardown`: ``run``) and succeeded ends
    without the interpreter's teardown (:func:`~jacolab.cli.app.exit_without_teardown`).
    """
    install_signal_handlers()
    code: int | str | None = 0
    try:
        app()
    except SystemExit as exc:
        code = exc.code
    except KeyboardInterrupt as exc:
        code = interrupt_exit(exc)
    except OSError as exc:
        if interrupted_by_signal():
            code = interrupt_exit(exc)
        elif exc.errno not in OS_OUTPUT_ERRNOS:
            raise
        else:
            stderr_console().print(os_error_message(exc), soft_wrap=True, markup=False)
            code = 2
    except Exception as exc:
        if not interrupted_by_signal():
            raise
        code = interrupt_exit(exc)
    try:
        sys.stdout.flush()
    except OSError as exc:
        _detach_stdout()
        if code in (0, None):
            stderr_console().print(os_error_message(exc), soft_wrap=True, markup=False)
            code = 2
    except KeyboardInterrupt as exc:
        code = interrupt_exit(exc)
    if code in (0, None) and teardown_skipped() and not interrupted_by_signal():
        exit_without_teardown(0)
    raise SystemExit(code)


def _detach_stdout() -> None:
    """Point fd 1 at /dev/null so the interpreter's final flush of stdout cannot fail again."""
    with contextlib.suppress(OSError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, 1)
        os.close(devnull)
