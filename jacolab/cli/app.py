"""The Typer application, its consoles, and the one place user errors become exit codes.

Every :class:`~jacolab.errors.JacolabError` becomes a one-paragraph message on stderr and its
exit code (2 for bad input), Ctrl-C exit 130; never a traceback.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any, TypeVar

import typer
from rich.console import Console

from jacolab.errors import JacolabError

app = typer.Typer(
    name="jacolab",
    help="Jacobian singularity labs on real arm models, saved as reproducible evidence records.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

F = TypeVar("F", bound=Callable[..., Any])


def stdout_console() -> Console:
    return Console(highlight=False)


def stderr_console() -> Console:
    return Console(stderr=True, highlight=False)


def user_errors(func: F) -> F:
    """Turn a JacolabError into a message and exit code, and Ctrl-C into exit 130."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except JacolabError as exc:
            stderr_console().print(f"[bold red]Error:[/bold red] {exc}", soft_wrap=True)
            raise typer.Exit(exc.exit_code) from None
        except KeyboardInterrupt:
            stderr_console().print("Interrupted: nothing was written.")
            raise typer.Exit(130) from None

    return wrapper  # type: ignore[return-value]
