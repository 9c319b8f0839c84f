"""Flatten a record's JSON into named columns, so every section compares without knowing its shape.

Rules (applied recursively to ``record.model_dump(mode="json")``):

* a dict contributes ``prefix.key`` for each key;
* a list of scalars, or of (nested) lists of scalars, is **one column**: ``traces.kinds.full.sigma``
  holds all ticks, its first index is the tick;
* a list of objects contributes one entry per element, named by the element's identity fields
  (``kind``, ``threshold``, ``direction``, ``name``, ``label``, ``code``, ``category``,
  ``pair``, ``method``: those present and not null) so that records line up by meaning, not
  position: ``outcomes[full,0.05]``, ``metrics.definitions[sigma_min]``; a repeated identity gets
  ``#2``, ``#3``; elements with no identity field are named by index. Its length is ``<path>[#]``;
* every other value (number, string, bool, null) is one scalar column.

Sections added later (a ``crosscheck`` or ``servo`` section) are therefore compared automatically.
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import lru_cache
from itertools import chain
from typing import Any

IDENTITY_KEYS: tuple[str, ...] = ("kind", "threshold", "direction", "name", "label", "code",
                                  "category", "pair", "method")

Scalar = None | bool | int | float | str


def _is_scalar(value: Any) -> bool:
    return value is None or isinstance(value, bool | int | float | str)


_SCALAR_TYPES: frozenset[type] = frozenset({type(None), bool, int, float, str})


def _is_column(values: list[Any]) -> bool:
    """True for a list of scalars or of lists that are themselves columns.

    One level of nesting at a time: the set of element types of a level decides it when they
    are all plain JSON scalars (the common case, no per-element Python call); plain lists
    descend to the next level; any other type (a subclass) is judged element by element.
    """
    _, rest = descend_plain(values, _SCALAR_TYPES)
    return rest is None or _is_column_slow(rest)


def descend_plain(values: list[Any], plain: frozenset[type]) -> tuple[set[type], list[Any] | None]:
    """Walk a nested list one level at a time while every element's type is in ``plain`` or is
    a plain ``list`` (whose elements form the next level).

    Returns ``(seen, rest)``: the element types met on every level walked, and None when the
    walk reached the leaves, else the first level holding some other type (a subclass, a
    dict, ...), for the caller to judge element by element. The scalars of a mixed level are
    dropped from the next level: they were decided by their type."""
    seen: set[type] = set()
    level = values
    while True:
        kinds = set(map(type, level))
        seen |= kinds
        if kinds <= plain:
            return seen, None
        if list not in kinds or not kinds <= plain | {list}:
            return seen, level
        level = list(chain.from_iterable(
            level if len(kinds) == 1 else (v for v in level if type(v) is list)))


def _is_column_slow(values: list[Any]) -> bool:
    return all(_is_scalar(v) or (isinstance(v, list) and _is_column(v)) for v in values)


def _fmt_key(value: Any) -> str:
    return repr(value) if isinstance(value, float) else str(value)


def _element_names(items: list[Mapping[str, Any]]) -> list[str]:
    seen: dict[str, int] = {}
    names = []
    for i, item in enumerate(items):
        parts = [_fmt_key(item[k]) for k in IDENTITY_KEYS
                 if item.get(k) is not None and _is_scalar(item[k])]
        if not parts:
            names.append(str(i))
            continue
        base = ",".join(parts)
        seen[base] = seen.get(base, 0) + 1
        names.append(base if seen[base] == 1 else f"{base}#{seen[base]}")
    return names


def _walk(value: Any, path: str, out: dict[str, Any]) -> None:
    if isinstance(value, Mapping):
        if not value:
            out[path] = {}
        for key, item in value.items():
            _walk(item, f"{path}.{key}" if path else str(key), out)
    elif isinstance(value, list):
        if _is_column(value):
            out[path] = value
        elif all(isinstance(v, Mapping) for v in value):
            out[f"{path}[#]"] = len(value)
            for name, item in zip(_element_names(value), value, strict=True):
                _walk(item, f"{path}[{name}]", out)
        else:
            out[f"{path}[#]"] = len(value)
            for i, item in enumerate(value):
                _walk(item, f"{path}[{i}]", out)
    else:
        out[path] = value


def flatten(data: Mapping[str, Any]) -> dict[str, Any]:
    """Return ``{column name: value}`` for every leaf of ``data``, in document order."""
    out: dict[str, Any] = {}
    _walk(data, "", out)
    return out


PATH_CACHE_SIZE = 1 << 16
"""Column names whose parts are remembered (:func:`split_path`, :func:`leaf_key`): a record has
a few thousand, and the same names recur in every comparison of the same lab."""


def split_path(path: str) -> list[str]:
    """Split a column name at dots outside brackets: ``a[x,0.05].b`` -> ``["a[x,0.05]", "b"]``."""
    return list(_split_parts(path))


@lru_cache(maxsize=PATH_CACHE_SIZE)
def _split_parts(path: str) -> tuple[str, ...]:
    parts, depth, start = [], 0, 0
    for i, ch in enumerate(path):
        if ch == "[":
            depth += 1
        elif ch == "]":
            depth -= 1
        elif ch == "." and depth == 0:
            parts.append(path[start:i])
            start = i + 1
    parts.append(path[start:])
    return tuple(parts)


@lru_cache(maxsize=PATH_CACHE_SIZE)
def leaf_key(path: str) -> str:
    """The last field name of a column: ``summary[full].min_w`` -> ``min_w``."""
    return _split_parts(path)[-1].split("[", 1)[0]


@lru_cache(maxsize=PATH_CACHE_SIZE)
def parent(path: str) -> str:
    """The column name without its last field: ``outcomes[full,0.05].kind`` -> ``outcomes[...]``."""
    return ".".join(_split_parts(path)[:-1])


def section(path: str) -> str:
    """The top-level section of a column: ``traces.kinds.full.w`` -> ``traces``."""
    return path.split(".", 1)[0].split("[", 1)[0]
