"""The one number formatter and the one Markdown table writer (jacolab.formatting)."""

from __future__ import annotations

import math
import re
from decimal import Decimal
from typing import Any, cast

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from jacolab.formatting import Notation, markdown_cell, markdown_table, number

finite = st.floats(allow_nan=False, allow_infinity=False, width=64)


def _split_row(line: str) -> list[str]:
    """Cells of one Markdown table row, split the way GitHub does: at bars not escaped."""
    assert line.startswith("|") and line.endswith("|")
    cells = re.split(r"(?<!\\)\|", line[1:-1])
    return [c.strip().replace("\\|", "|") for c in cells]


# ---- number -----------------------------------------------------------------------------------


@pytest.mark.parametrize("notation", ["g", "e", "f"])
def test_none_prints_the_placeholder(notation: Notation) -> None:
    assert number(None, 3, notation) == "-"
    assert number(None, 3, notation, none="unbounded") == "unbounded"


@pytest.mark.parametrize("notation", ["g", "e", "f"])
def test_infinities_and_nan(notation: Notation) -> None:
    assert number(math.inf, 4, notation) == "inf"
    assert number(-math.inf, 4, notation) == "-inf"
    assert number(math.inf, 4, notation, plus=True) == "+inf"
    assert number(math.nan, 4, notation) == "nan"
    assert number(np.float64(np.inf)) == "inf"


def test_negative_zero_prints_without_sign() -> None:
    assert number(-0.0) == "0"
    assert number(-0.0, 3, "e") == "0.00e+00"
    assert number(-0.0004, 3, "f") == "0.000"  # rounds to zero: no sign
    assert number(-0.0006, 3, "f") == "-0.001"  # does not: keeps it
    assert number(np.float64(-0.0), 2, "f") == "0.00"
    assert number(-1e-300) == "-1e-300"  # tiny is not zero


@given(finite, st.integers(1, 12))
def test_g_and_e_keep_the_asked_significant_digits(x: float, digits: int) -> None:
    notations: tuple[Notation, ...] = ("g", "e")
    for notation in notations:
        text = number(x, digits, notation)
        # Independent reference: round x to `digits` significant digits with Decimal.
        exact = Decimal(x)
        if exact == 0:
            assert float(text) == 0.0 and not text.startswith("-")
            continue
        exponent = exact.adjusted() - digits + 1
        rounded = exact.quantize(Decimal(1).scaleb(exponent))
        assert Decimal(text) == rounded, (x, digits, notation, text)
        mantissa = text.lstrip("+-").split("e")[0].replace(".", "").lstrip("0")
        if notation == "e":  # scientific keeps trailing zeros: exactly `digits` digits
            assert len(mantissa) == digits, (x, digits, text)
        else:  # g drops trailing zeros: at most `digits`
            assert len(mantissa.rstrip("0") or "0") <= digits, (x, digits, text)


@given(finite, st.integers(0, 8))
def test_f_keeps_the_asked_decimals(x: float, digits: int) -> None:
    text = number(x, digits, "f")
    decimals = text.split(".")[1] if "." in text else ""
    assert len(decimals) == digits
    assert abs(float(text) - x) <= 0.5 * 10.0**-digits * (1 + 1e-9) + abs(x) * 1e-15


@given(finite.filter(lambda v: v != 0))
def test_plus_signs_positive_values_only(x: float) -> None:
    text = number(x, 3, plus=True)
    assert text[0] == ("+" if x > 0 else "-")
    assert text.lstrip("+") == number(x, 3)


def test_ints_and_numpy_scalars_format_as_floats() -> None:
    assert number(5) == "5"
    assert number(12345678) == "1.23e+07"
    assert number(np.float32(0.1), 3) == "0.1"
    assert number(np.int64(7), 2, "f") == "7.00"


@pytest.mark.parametrize(("digits", "notation"), [(0, "g"), (0, "e"), (-1, "f"), (3, "x")])
def test_bad_digits_or_notation_is_an_error(digits: int, notation: str) -> None:
    with pytest.raises(ValueError, match=repr(notation) if notation == "x" else "digits"):
        number(1.0, digits, cast(Any, notation))


# ---- markdown_table ---------------------------------------------------------------------------


def test_pipes_and_line_breaks_stay_inside_their_cell() -> None:
    headers = ["name", "a|b", "note"]
    rows = [["x | y", "1", "two\nlines"], ["", "|", "crlf\r\nand\rcr"]]
    text = markdown_table(headers, rows)
    lines = text.split("\n")
    assert len(lines) == 2 + len(rows)  # no cell broke a row
    assert lines[1] == "|---|---|---|"
    assert _split_row(lines[0]) == headers
    assert _split_row(lines[2]) == ["x | y", "1", "two lines"]
    assert _split_row(lines[3]) == ["", "|", "crlf and cr"]


@given(st.lists(st.lists(st.text(max_size=8), min_size=3, max_size=3), max_size=5))
def test_any_cell_text_round_trips(rows: list[list[str]]) -> None:
    text = markdown_table(["a", "b", "c"], rows)
    lines = text.split("\n")
    assert len(lines) == 2 + len(rows)
    for line, row in zip(lines[2:], rows, strict=True):
        if any("\\" in c for c in row):  # a literal backslash before a bar is ambiguous
            continue
        # what survives: the text with line breaks as spaces, outer whitespace trimmed
        assert _split_row(line) == [re.sub(r"\r\n|\r|\n", " ", c).strip() for c in row]


def test_empty_cells_and_shape() -> None:
    assert markdown_table(["", "row"], [["≠", "seed"]]) == "| | row |\n|---|---|\n| ≠ | seed |"
    assert markdown_table(["a"], []) == "| a |\n|---|"
    with pytest.raises(ValueError, match="row 1 has 1 cells, the header has 2"):
        markdown_table(["a", "b"], [["1", "2"], ["3"]])


def test_markdown_cell() -> None:
    assert markdown_cell("a|b\nc") == "a\\|b c"
