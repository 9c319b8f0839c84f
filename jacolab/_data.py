"""The data folders shipped beside the code: lab files and golden references.

In a wheel (or an editable install) they are the package data ``jacolab._labs`` and
``jacolab._golden``, mapped by ``pyproject.toml`` from the source tree's ``labs/`` and
``records/golden/`` and located through the import system (:func:`importlib.util.find_spec`).
When the source tree itself is first on ``sys.path`` (running from a checkout), the import system
finds ``jacolab`` there, where those two packages do not exist under ``jacolab/``: then the same
folders are read from the tree.

Bottom layer: imports nothing of jacolab.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

_SOURCE_TREE = Path(__file__).resolve().parent.parent


def _package_folder(package: str, tree_folder: str) -> Path:
    try:
        spec = importlib.util.find_spec(package)
    except ModuleNotFoundError:
        spec = None
    locations = list(spec.submodule_search_locations or []) if spec is not None else []
    # a data folder is a namespace package (no __init__.py): its one search location is it
    return Path(locations[0]) if locations else _SOURCE_TREE / tree_folder


def shipped_labs_dir() -> Path:
    """The folder of the lab TOML files that ship with jacolab."""
    return _package_folder("jacolab._labs", "labs")


def golden_dir() -> Path:
    """The folder of the golden references that ship with jacolab."""
    return _package_folder("jacolab._golden", "records/golden")
