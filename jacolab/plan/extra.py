"""The optional packages of the ``plan`` extra, imported with a one-line error when missing."""

from __future__ import annotations

from types import ModuleType
from typing import cast

from jacolab.errors import require_extra


def require(module: str, needed_for: str, extra: str = "plan") -> ModuleType:
    """Import ``module`` (``"ompl"``, ``"gymnasium"``); a
    :class:`~jacolab.errors.MissingExtraError` naming
    ``pip install 'jacolab[extra]'`` when it is not installed."""
    return cast(ModuleType, require_extra(module, extra, needed_for))
