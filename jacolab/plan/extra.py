"""The optional packages of the ``plan`` extra, imported with a one-line error when missing."""

from __future__ import annotations

import importlib
from types import ModuleType

from jacolab.errors import MissingExtraError


def require(module: str, needed_for: str, extra: str = "plan") -> ModuleType:
    """Import ``module`` (``"ompl"``, ``"gymnasium"``); a :class:`MissingExtraError` naming
    ``pip install 'jacolab[extra]'`` when it is not installed."""
    try:
        return importlib.import_module(module)
    except ImportError:
        raise MissingExtraError(module.split(".")[0], extra, needed_for) from None
