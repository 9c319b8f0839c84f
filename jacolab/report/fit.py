"""Rich tables that fit the terminal without splitting a word.

Rich shrinks a too-wide table by narrowing its widest columns, below the longest word if need
be, and then truncates (``singular…``) or folds cells mid-word. :func:`fit_table` instead gives
every column at least its longest word, hands the remaining width to the columns that can
wrap, and drops the optional columns (least useful first) when even the words do not fit.

A column of notes (header ``note`` by default) holds phrases joined by ``", "``
(``elbow singularity, over limit``): there the unit that must not be split is the phrase, so
the column gets at least its longest phrase and its cells are broken only after a comma.

A console marked wide (:func:`mark_wide`, the commands' ``--wide``) shows every column at its
full width instead, however wide that is: nothing is dropped and nothing wraps.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from rich.cells import cell_len
from rich.console import Console
from rich.table import Table
from rich.text import Text

PHRASE_COLUMNS = ("note", "pair")
"""Headers of the columns whose cells are phrases joined by ``", "``, broken only between them
(a cross-check ``pair`` such as ``PyBullet vs Pinocchio`` is one phrase: never split)."""

PHRASE_SEP = ", "


def mark_wide(console: Console) -> Console:
    """Mark ``console`` so that the tables printed with :func:`print_fitted` (and the compare
    table) show every column at full width, wider than the console if need be."""
    console.jacolab_wide = True  # type: ignore[attr-defined]
    return console


def is_wide(console: Console) -> bool:
    """True for a console marked by :func:`mark_wide`."""
    return bool(getattr(console, "jacolab_wide", False))


def print_at_width(console: Console, renderable: object, width: int) -> None:
    """Print ``renderable`` laid out ``width`` cells wide, even wider than ``console`` (rich's
    own ``width=`` is capped at the console's)."""
    saved = console.width
    console.width = max(width, saved)
    try:
        console.print(renderable)
    finally:
        console.width = saved


def _plain(cell: object) -> str:
    return cell.plain if isinstance(cell, Text) else Text.from_markup(str(cell)).plain


def _phrases(line: str) -> list[str]:
    """The phrases of a notes line, each but the last with its comma (``elbow singularity,``)."""
    parts = line.split(PHRASE_SEP)
    return [p + "," for p in parts[:-1]] + parts[-1:]


def _words(cell: object, phrases: bool = False) -> tuple[int, int]:
    """(longest word, longest line) of a cell, in terminal cells; with ``phrases`` the longest
    phrase (text between ``", "``, with its comma) counts as its longest word."""
    plain = _plain(cell)
    lines = plain.splitlines() or [""]
    longest_line = max(cell_len(line) for line in lines)
    units = [p for line in lines for p in _phrases(line)] if phrases else plain.split()
    longest_word = max((cell_len(w.strip()) for w in units), default=0)
    return longest_word, longest_line


def pack_phrases(text: str, width: int) -> str:
    """``text`` (phrases joined by ``", "``) as lines of at most ``width`` cells, broken only
    after a comma; a phrase longer than ``width`` stays whole on its own line."""
    lines: list[str] = []
    for phrase in _phrases(text):
        if lines and cell_len(lines[-1]) + 1 + cell_len(phrase) <= width:
            lines[-1] += " " + phrase
        else:
            lines.append(phrase)
    return "\n".join(lines)


def _overhead(table: Table) -> int:
    """Border and padding cells of ``table`` outside its columns' content."""
    n = len(table.columns)
    borders = (n + 1) if table.box and table.show_edge else (n - 1 if table.box else 0)
    left, right = table.padding[3], table.padding[1]
    pads = n * (left + right)
    if not table.pad_edge:
        pads -= left + right
    return borders + pads


def _is_phrases(column: object) -> bool:
    return getattr(column, "header", None) in PHRASE_COLUMNS


def _needs(table: Table) -> tuple[list[int], list[int]]:
    """Per column: the longest word (phrase, in a notes column) and the longest line of its
    header and cells."""
    spans = [[_words(c.header), *(_words(cell, _is_phrases(c)) for cell in c._cells)]
             for c in table.columns]
    return [max(w for w, _ in s) for s in spans], [max(line for _, line in s) for s in spans]


def natural_width(table: Table) -> int:
    """The width ``table`` needs to show every cell on one line."""
    return sum(_needs(table)[1]) + _overhead(table)


def fits(table: Table, width: int) -> bool:
    """True when every column can have its longest word within ``width`` cells."""
    return sum(_needs(table)[0]) <= width - _overhead(table)


def fit_table(table: Table, width: int, drop: Sequence[str] = ()) -> Table:
    """Make ``table`` fit ``width`` cells with no word split across lines, in place.

    ``drop`` names columns (by header) that may be removed, first the least needed, when the
    longest words of all columns do not fit side by side. Returns ``table``.
    """
    droppable = list(drop)
    while True:
        least, most = _needs(table)
        room = width - _overhead(table)
        if sum(most) <= room:
            return table
        if sum(least) <= room or not droppable:
            break
        name = droppable.pop(0)
        table.columns[:] = [c for c in table.columns if c.header != name]
        for i, column in enumerate(table.columns):
            column._index = i
    spare = max(room - sum(least), 0)
    widths = list(least)
    # the spare width goes first to the columns that need least of it to stop wrapping at all
    for i in sorted(range(len(widths)), key=lambda i: most[i] - least[i]):
        give = min(most[i] - least[i], spare)
        widths[i] += give
        spare -= give
    for column, w in zip(table.columns, widths, strict=True):
        column.width = max(w, 1)
        if _is_phrases(column):
            column._cells[:] = [_packed(cell, column.width) for cell in column._cells]
    return table


def _packed(cell: Any, width: int) -> Any:
    """A notes cell broken between its phrases to ``width`` (a Text keeps its style)."""
    plain = _plain(cell)
    if cell_len(plain) <= width or "\n" in plain:
        return cell
    packed = pack_phrases(plain, width)
    return Text(packed, style=cell.style) if isinstance(cell, Text) else packed


def print_fitted(console: Console, table: Table, drop: Sequence[str] = ()) -> None:
    """Print ``table`` fitted to ``console``'s width (see :func:`fit_table`); on a console
    marked wide (:func:`mark_wide`), every column at full width."""
    if is_wide(console):
        print_at_width(console, table, natural_width(table))
        return
    console.print(fit_table(table, console.width, drop))
