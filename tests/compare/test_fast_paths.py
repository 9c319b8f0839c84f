"""The fast paths of compare and golden give what the element-by-element paths give.

``_numeric`` and ``_is_column`` decide a level of a nested list by its set of element types,
``judge_column`` turns two numeric lists into arrays once, ``column_stats`` reduces plain numbers
as one array: each is checked here against the element-by-element definition on the values that
could make them diverge (nulls, NaN and inf, bools and strings among numbers, int and float
subclasses, list subclasses, ragged and empty lists) and, column by column, on edited records.
"""

from __future__ import annotations

import copy
import enum
import math
from typing import Any

import pytest

from jacolab.compare import flatten as flatten_mod
from jacolab.compare import golden as golden_mod
from jacolab.compare import pair as pair_mod
from jacolab.compare.classes import NOT_COMPARED, allowance, context_from_flat
from jacolab.compare.flatten import flatten
from jacolab.record.columns import rule_for


@pytest.fixture(scope="module")
def short_run() -> Any:
    """A short lab-ur5 run (0.2 s at 100 Hz: 21 ticks, every section present), not saved."""
    from jacolab.api import run_lab

    return run_lab("lab-ur5", out=None, duration_s=0.2, rate_hz=100.0)


class _Int(enum.IntEnum):
    ONE = 1


class _Float(float):
    pass


class _List(list):  # type: ignore[type-arg]
    pass


VALUES: list[Any] = [
    [], [[]], [[], []], [1.0, 2.0], [1, 2], [None], [None, None], [[None], [None, None]],
    [1.0, None], [[1.0, None], [None, 2.0]], [True], [1.0, True], [[1.0], [False]],
    [1.0, "a"], ["a", "b"], [[1.0, 2.0], [3.0]], [[1.0, [2.0, [3.0, None]]]],
    [math.nan, 1.0], [math.inf, -math.inf], [[math.inf], [None]], [_Int.ONE, 2.0],
    [_Float(1.5)], [_List([1.0, 2.0])], [[1.0], _List([None, "x"])], [1.0, {"a": 1}],
    [[1.0, 2.0], 3.0], [None, [None, [1]]], [b"x"], [1 + 2j],
]


def _numeric_reference(values: list[Any]) -> bool:
    """The definition: every leaf a number (not a bool) or null, at least one a number."""
    leaves: list[Any] = []

    def walk(v: list[Any]) -> None:
        for x in v:
            if isinstance(x, list):
                walk(x)
            else:
                leaves.append(x)

    walk(values)
    return any(x is not None for x in leaves) and all(
        x is None or (isinstance(x, int | float) and not isinstance(x, bool)) for x in leaves)


def _is_column_reference(values: list[Any]) -> bool:
    """The definition: a list of scalars or of lists that are themselves columns."""
    return all(x is None or isinstance(x, bool | int | float | str)
               or (isinstance(x, list) and _is_column_reference(x)) for x in values)


@pytest.mark.parametrize("values", VALUES, ids=[repr(v)[:40] for v in VALUES])
def test_numeric_and_is_column_agree_with_their_definitions(values: list[Any]) -> None:
    assert pair_mod._numeric(values) is _numeric_reference(values)
    assert pair_mod._numeric(values) is pair_mod._numeric_slow(values)
    assert flatten_mod._is_column(values) is _is_column_reference(values)


def test_a_record_flattens_as_the_definition_says(ur5_record: Any) -> None:
    data = ur5_record.model_dump(mode="json")
    flat = flatten(data)
    for path, value in flat.items():
        if isinstance(value, list):
            assert _is_column_reference(value), path
    # a list of objects is never a column: it contributes its length and named elements
    assert flat["events[#]"] == len(data["events"])
    assert "events" not in flat


STATS_VALUES: list[Any] = [
    [1.0, 2.0, 4.0], [1, 2, 4], [1.0, None, 3.0], [[1.0, 2.0], [None, 1.0], [3.0, 0.5]],
    [None, None], [[None, 1.0], [2.0, None]], [math.nan, 1.0], [[math.inf, 1.0], [2.0, 3.0]],
    [[1.0, 2.0], [3.0]], [True, False, True], [[True, False], [True, True]], ["a", "b", "a"],
    [1.0, True], [_Float(2.5), 1.0], [], [[], []], [0.1, 0.2, 0.3, 0.7, 1e-17, 1e17],
]


@pytest.mark.parametrize("values", STATS_VALUES, ids=[repr(v)[:40] for v in STATS_VALUES])
def test_column_stats_fast_path_equals_the_element_by_element_path(values: list[Any]) -> None:
    rows = [v if isinstance(v, list) else [v] for v in values]
    flat = [x for row in rows for x in row]
    try:
        slow: Any = golden_mod._column_stats_slow(rows, flat)
    except ValueError as exc:  # ragged rows: the fast path must not invent an answer
        with pytest.raises(type(exc)):
            golden_mod.column_stats(values)
        return
    fast = golden_mod.column_stats(values)
    assert repr(fast) == repr(slow)  # repr: NaN == NaN, and -0.0 vs 0.0 told apart


def test_column_stats_of_every_per_tick_column_of_a_run(ur5_record: Any) -> None:
    for name, values in golden_mod.per_tick_columns(ur5_record).items():
        rows = [v if isinstance(v, list) else [v] for v in values]
        flat = [x for row in rows for x in row]
        assert repr(golden_mod.column_stats(values)) == \
            repr(golden_mod._column_stats_slow(rows, flat)), name


def _judge_reference(ref: Any, other: Any, tol: Any, path: str, ctx: Any) -> Any:
    """``judge_column`` as one element-by-element route: the allowance from the raw JSON value,
    then ``compare_values`` on the raw lists."""
    if ref is pair_mod.ABSENT or other is pair_mod.ABSENT:
        return pair_mod.compare_values(ref, other, tol, path)
    rule = rule_for(path)
    numeric = (isinstance(ref, float) or (isinstance(ref, list) and pair_mod._numeric_slow(ref))) \
        and (pair_mod._is_number(other)
             or (isinstance(other, list) and pair_mod._numeric_slow(other)))
    allow = None
    not_compared = rule.how == "text"
    if numeric and not not_compared:
        try:
            allow = allowance(path, ref, ctx, tol.rtol, tol.atol, rule)
        except ValueError:
            allow = None
        else:
            not_compared = allow is NOT_COMPARED
    result = pair_mod.compare_values(ref, other, tol, path, None if not_compared else allow)
    result.tclass = rule.tclass.value if numeric or not_compared else "exact"
    if not_compared:
        result.informational = True
    return result


def _edits(data: dict[str, Any]) -> list[tuple[str, dict[str, Any]]]:
    kind = next(iter(data["traces"]["kinds"]))
    out = []

    def edit(name: str, change: Any) -> None:
        copied = copy.deepcopy(data)
        change(copied["traces"]["kinds"][kind], copied)
        out.append((name, copied))

    def scale(k: dict[str, Any], key: str, i: int, factor: float) -> None:
        k[key][i] = k[key][i] * factor

    edit("same", lambda k, d: None)
    edit("sigma rounding", lambda k, d: k["sigma"][10].__setitem__(0, k["sigma"][10][0]
                                                                  * (1 + 1e-15)))
    edit("w 1%", lambda k, d: scale(k, "w", 10, 1.01))
    edit("kappa null", lambda k, d: k["kappa"].__setitem__(5, None))
    edit("kappa inf", lambda k, d: k["kappa"].__setitem__(5, math.inf))
    edit("nan", lambda k, d: k["sigma_min"].__setitem__(3, math.nan))
    edit("ragged row", lambda k, d: k["sigma"].__setitem__(3, k["sigma"][3][:-1]))
    edit("null row", lambda k, d: k["sigma"].__setitem__(3, None))
    edit("bool in floats", lambda k, d: k["sigma"][7].__setitem__(2, True))
    edit("string in floats", lambda k, d: k["w"].__setitem__(7, "x"))
    edit("int in floats", lambda k, d: k["w"].__setitem__(7, 0))
    edit("shorter", lambda k, d: d["traces"].__setitem__("elbow_deg",
                                                         d["traces"]["elbow_deg"][:-1]))
    edit("scalar for list", lambda k, d: k.__setitem__("w", 1.0))
    edit("summary", lambda k, d: d["summary"][0].__setitem__(
        "min_sigma_min", d["summary"][0]["min_sigma_min"] + 1e-3))  # above the noise floor
    edit("fewer events", lambda k, d: d.__setitem__("events", d["events"][:-1]))
    return out


def test_judge_column_fast_path_equals_the_element_by_element_route(short_run: Any) -> None:
    data = short_run.model_dump(mode="json")
    ref = flatten(data)
    ctx = context_from_flat(ref)
    tol = pair_mod.Tolerance()
    verdicts = {}
    for name, edited in _edits(data):
        other = flatten(edited)
        columns = []
        for path in dict.fromkeys([*ref, *other]):
            x, y = ref.get(path, pair_mod.ABSENT), other.get(path, pair_mod.ABSENT)
            fast = pair_mod.judge_column(x, y, tol, path, ctx)
            slow = _judge_reference(x, y, tol, path, ctx)
            assert repr(fast) == repr(slow), (name, path)
            columns.append(fast)
        verdicts[name] = [c.path for c in columns if c.differs and not c.informational]
    # the edits are seen (so the comparison above covers differing columns, not only equal ones)
    assert verdicts["same"] == [] and verdicts["sigma rounding"] == []
    assert [n for n in verdicts if n not in ("same", "sigma rounding") and not verdicts[n]] == []


def _types_match_reference(x: Any, y: Any) -> bool:
    if isinstance(x, list) and isinstance(y, list):
        return len(x) == len(y) and all(_types_match_reference(a, b)
                                        for a, b in zip(x, y, strict=True))
    return type(x) is type(y) or (pair_mod._is_number(x) and pair_mod._is_number(y))


@pytest.mark.parametrize("x", VALUES, ids=[repr(v)[:40] for v in VALUES])
def test_types_match_agrees_with_its_definition(x: list[Any]) -> None:
    variants = [x, list(x), [float(v) if isinstance(v, int) and not isinstance(v, bool) else v
                             for v in x], [True if v == 1 else v for v in x], x[:-1],
                [[v] for v in x]]
    for y in variants:
        assert pair_mod._types_match(x, y) is _types_match_reference(x, y), y
        assert pair_mod._types_match(y, x) is _types_match_reference(y, x), y


def test_types_match_walks_list_subclasses() -> None:
    x, y = [_List([1.0])], [_List(["a"])]
    assert pair_mod._types_match(x, y) is _types_match_reference(x, y) is False
