"""Typer's ``CliRunner``, with the Click command built from the Typer app once per process.

``typer.testing.CliRunner.invoke(app, ...)`` converts the whole app into a Click command
(``typer.main.get_command``: every command's parameters, help and defaults) on every call, about
25 ms of CPU each time. :class:`CliRunner` builds it once per app and set of registered commands
and groups, then runs Typer's own ``invoke`` with it: the same isolation, arguments, exit code and
output. The command is never changed by a run (Click keeps a run's values in its context).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import typer
import typer.main
import typer.testing

_BUILT: dict[tuple[int, int, int], Any] = {}


def click_command(app: typer.Typer) -> Any:
    """``typer.main.get_command(app)``, built once per app and set of registered commands."""
    key = (id(app), len(app.registered_commands), len(app.registered_groups))
    if key not in _BUILT:
        _BUILT[key] = typer.main.get_command(app)
    return _BUILT[key]


class CliRunner(typer.testing.CliRunner):
    """``typer.testing.CliRunner`` whose :meth:`invoke` reuses :func:`click_command`."""

    def invoke(self, app: typer.Typer, args: str | Sequence[str] | None = None,
               *rest: Any, **kwargs: Any) -> typer.testing.Result:
        built = click_command(app)
        original = typer.testing._get_command
        typer.testing._get_command = lambda _app: built  # type: ignore[assignment]
        try:
            return super().invoke(app, args, *rest, **kwargs)
        finally:
            typer.testing._get_command = original
