"""Records: whatever the model (and the consistency checks) accept round-trips unchanged.

A real small record (lab-planar, 0.05 s, not saved) is perturbed at one random leaf with a random
value; if :func:`parse_record` accepts the result, :func:`save_record` then :func:`load_record`
must give back an equal record; if not, the refusal must be a ``RecordError`` (never another
exception).
"""

from __future__ import annotations

import copy
import functools
import json
import tempfile
from pathlib import Path
from typing import Any

from hypothesis import event, given, settings
from hypothesis import strategies as st

from jacolab.errors import OutputError, RecordError
from jacolab.record.io import load_record, parse_record, save_record
from jacolab.record.models import record_model


@functools.cache
def base_json() -> dict[str, Any]:
    from jacolab.api import run_lab

    record = run_lab("lab-planar", out=None, plots=False, duration_s=0.05)
    return json.loads(record.model_dump_json())


def _leaves(node: Any, path: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    if isinstance(node, dict):
        return [p for k, v in node.items() for p in _leaves(v, (*path, k))] or [path]
    if isinstance(node, list):
        return [p for i, v in enumerate(node) for p in _leaves(v, (*path, i))] or [path]
    return [path]


@functools.cache
def leaf_paths() -> list[tuple[Any, ...]]:
    return [p for p in _leaves(base_json()) if p]


values = st.one_of(
    st.none(), st.booleans(), st.integers(-(2**63), 2**63), st.floats(allow_nan=False,
                                                                       allow_infinity=False),
    st.sampled_from([0.0, -0.0, 5e-324, 1e308, -1e308, 1.0 + 2**-52]),
    st.text(max_size=20), st.sampled_from(["../x", "/etc", ".hidden", "a" * 300, "lab-ok"]),
    st.lists(st.floats(-1e3, 1e3), max_size=3),
)


def _set(data: dict[str, Any], path: tuple[Any, ...], value: Any) -> None:
    node: Any = data
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value


@settings(max_examples=40, deadline=None)
@given(st.data())
def test_accepted_records_round_trip(data: st.DataObject) -> None:
    doc = copy.deepcopy(base_json())
    for _ in range(data.draw(st.integers(1, 2))):
        path = data.draw(st.sampled_from(leaf_paths()))
        _set(doc, path, data.draw(values))
    text = json.dumps(doc)
    try:
        record = parse_record(text, "perturbed")
    except RecordError:
        event("refused")
        return  # refused with a message naming the field: fine
    event("accepted")
    with tempfile.TemporaryDirectory() as tmp:
        try:
            saved = save_record(record, Path(tmp))
        except OutputError:
            return  # e.g. a name the model accepts but the file system cannot hold
        again = load_record(saved)
    assert again == record
    assert again.model_dump_json() == record.model_dump_json()


def test_the_unperturbed_record_round_trips(tmp_path: Path) -> None:
    data = base_json()
    record = record_model(data["kind"]).model_validate(data)
    assert load_record(save_record(record, tmp_path)) == record


def _depth(node: Any) -> int:
    if isinstance(node, dict):
        return 1 + max((_depth(v) for v in node.values()), default=0)
    if isinstance(node, list):
        return 1 + max((_depth(v) for v in node), default=0)
    return 0


json_values = st.recursive(
    st.one_of(st.none(), st.booleans(), st.integers(), st.text(alphabet='[]{}"\\ ab', max_size=6)),
    lambda inner: st.one_of(st.lists(inner, max_size=3),
                            st.dictionaries(st.text(alphabet="[]{}ab", max_size=3), inner,
                                            max_size=3)),
    max_leaves=30,
)


@settings(max_examples=150, deadline=None)
@given(json_values, st.integers(0, 12))
def test_depth_guard_agrees_with_the_parsed_depth(value: Any, limit: int) -> None:
    from jacolab.record.io import json_too_deep

    text = json.dumps(value)
    assert json_too_deep(text, limit) == (_depth(value) > limit)
