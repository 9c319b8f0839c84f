"""Where ``jacolab golden --update`` may write, and the command that updates a golden folder.

An update writes only to the folder given with ``--dir``, or to the ``records/golden/`` folder of
the jacolab checkout in the current directory (it holds a ``pyproject.toml`` whose ``[project]
name`` is ``jacolab`` and a ``records/golden/`` folder). It never falls back to the goldens the
installed package reads (:func:`jacolab._data.golden_dir`): in a wheel that is
``site-packages/jacolab/_golden``, and in an editable install it is the checkout the install
points at, which is another clone when the command runs from a second one. Checking (no
``--update``) still reads the shipped goldens by default.
"""

from __future__ import annotations

import shlex
import tomllib
from collections.abc import Sequence
from pathlib import Path

from jacolab._data import golden_dir
from jacolab.errors import OutputError

CHECKOUT_GOLDEN = Path("records") / "golden"
PROJECT_NAME = "jacolab"


def checkout_golden_dir(cwd: Path | None = None) -> Path | None:
    """``<cwd>/records/golden`` when ``cwd`` (default: the current directory) is a jacolab
    checkout: a ``pyproject.toml`` with ``[project] name = "jacolab"`` beside a
    ``records/golden/`` folder; else None. Parent folders are not searched."""
    root = (cwd or Path.cwd()).resolve()
    folder = root / CHECKOUT_GOLDEN
    try:
        project = tomllib.loads((root / "pyproject.toml").read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return None
    name = project.get("project", {}).get("name") if isinstance(project, dict) else None
    return folder if name == PROJECT_NAME and folder.is_dir() else None


def update_folder(folder: Path | None, cwd: Path | None = None) -> Path:
    """The folder ``jacolab golden --update`` writes: ``folder`` (``--dir``) when given, else the
    current checkout's ``records/golden``; an :class:`~jacolab.errors.OutputError` (exit 2)
    naming the folder it would have written and how to give ``--dir`` otherwise."""
    if folder is not None:
        return folder
    found = checkout_golden_dir(cwd)
    if found is not None:
        return found
    here = (cwd or Path.cwd()).resolve()
    raise OutputError(
        f"Not writing golden references: {here} is not a jacolab checkout (no pyproject.toml "
        f"with [project] name = \"{PROJECT_NAME}\" beside a {CHECKOUT_GOLDEN}/ folder), and "
        f"without --dir `jacolab golden --update` would have written into {golden_dir()}, the "
        "golden references the installed jacolab reads (inside the installed package, or the "
        "checkout an editable install points at), which it never does. Run it from the root "
        "of the checkout whose goldens you mean to update, or name the folder: "
        "`jacolab golden --update --dir PATH`.")


def update_command(labs: Sequence[str] | None, folder: Path | None,
                   cwd: Path | None = None) -> str:
    """The exact command that updates the goldens a check just read.

    ``folder`` is the ``--dir`` given to the check (None: the shipped goldens). Without one the
    command needs no ``--dir`` when the current directory is the checkout holding them; for the
    checkout of an editable install it starts with ``cd`` to it; for goldens inside an installed
    wheel it names their folder with ``--dir`` (an explicit choice, never a default).
    """
    parts = ["jacolab", "golden", "--update", *(labs or ())]
    if folder is not None:
        return shlex.join([*parts, "--dir", str(folder)])
    shipped = golden_dir().resolve()
    here = checkout_golden_dir(cwd)
    if here is not None and here.resolve() == shipped:
        return shlex.join(parts)
    root = shipped.parent.parent
    if checkout_golden_dir(root) == shipped:  # an editable install: update from its checkout
        return f"cd {shlex.quote(str(root))} && {shlex.join(parts)}"
    return shlex.join([*parts, "--dir", str(shipped)])
