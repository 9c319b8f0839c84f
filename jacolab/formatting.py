"""How every printed figure and Markdown table is written: one number formatter, one table writer.

Bottom layer: imports nothing of jacolab. Tables in a terminal (:mod:`jacolab.report`), the
``jacolab compare`` table and Markdown, and the pages pasted by ``docs/*.py`` all go through
:func:`number` and :func:`markdown_table`, so a missing value, an infinity or a ``|`` in a cell
reads the same everywhere.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Literal

Notation = Literal["g", "e", "f"]
"""``g``: significant digits, shortest form; ``e``: significant digits, scientific;
``f``: digits after the decimal point."""

MISSING = "-"
"""What :func:`number` prints for ``None`` unless told otherwise."""


def number(
    value: float | None,
    digits: int = 3,
    notation: Notation = "g",
    *,
    none: str = MISSING,
    plus: bool = False,
) -> str:
    """Format one number for a table or a sentence.

    - ``None`` prints ``none`` (``"-"``; callers pass ``"unbounded"`` for an infinite kappa or
      joint-speed demand, which the records store as null).
    - ``notation="g"``: ``digits`` significant digits, trailing zeros dropped, scientific below
      1e-4 or from 10**digits on (Python's ``g``): ``number(0.0123456) == "0.0123"``.
    - ``notation="e"``: ``digits`` significant digits in scientific form, always
      ``digits - 1`` decimals: ``number(1.5e-4, 3, "e") == "1.50e-04"``.
    - ``notation="f"``: ``digits`` digits after the decimal point: ``number(2.0, 3, "f")``
      is ``"2.000"``.
    - Infinities print ``inf`` / ``-inf``, NaN prints ``nan`` (any notation).
    - A value that rounds to zero prints without a sign: ``-0.0`` gives ``"0"``, and
      ``-0.0004`` with ``(3, "f")`` gives ``"0.000"``.
    - ``plus=True`` writes the sign of positive values too (deltas: ``+2.17e-08``).

    ``value`` may be any real number (int, float, numpy scalar); it is formatted as a float.
    ``digits`` must be >= 1 for ``g`` and ``e``, >= 0 for ``f``; else :class:`ValueError`.
    """
    if notation not in ("g", "e", "f"):
        raise ValueError(f"notation {notation!r} is not one of 'g', 'e', 'f'")
    if digits < (0 if notation == "f" else 1):
        raise ValueError(f"digits={digits} is too small for notation {notation!r}")
    if value is None:
        return none
    x = float(value)
    sign = "+" if plus else ""
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return f"{sign}inf" if x > 0 else "-inf"
    precision = digits - 1 if notation == "e" else digits
    return format(x, f"{sign}z.{precision}{notation}")


def markdown_cell(text: str) -> str:
    """One cell's text made safe inside a Markdown table row: ``|`` becomes ``\\|`` (a literal
    bar, not a column break) and every line break becomes one space (a row is one line)."""
    return text.replace("|", "\\|").replace("\r\n", " ").replace("\r", " ").replace("\n", " ")


def _md_row(cells: Sequence[str]) -> str:
    return "|" + "|".join(f" {markdown_cell(c)} " if c else " " for c in cells) + "|"


def markdown_table(headers: Sequence[str], rows: Iterable[Sequence[str]]) -> str:
    """A GitHub Markdown table: header row, ``|---|`` separator, one line per row, no trailing
    newline. Every cell (headers too) goes through :func:`markdown_cell`; an empty cell is
    written ``| |``. Each row must have as many cells as ``headers`` (else :class:`ValueError`).
    """
    lines = [_md_row(headers), "|" + "---|" * len(headers)]
    for i, row in enumerate(rows):
        if len(row) != len(headers):
            raise ValueError(f"row {i} has {len(row)} cells, the header has {len(headers)}")
        lines.append(_md_row(row))
    return "\n".join(lines)
