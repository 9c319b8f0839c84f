"""Property tests of the remaining readers (issue 21): the record reader, the lab TOML reader, the
sweep-summary reader and the atlas reader. Arbitrary bytes, or a real file's JSON with one leaf
replaced, go in; out comes either a valid result or the project's own JacolabError, never
another exception, and nothing is written beside the input."""

from __future__ import annotations

import atexit
import contextlib
import copy
import functools
import json
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from jacolab.errors import JacolabError
from jacolab.record.atlas import load_atlas
from jacolab.record.io import load_one
from jacolab.record.sweep import load_summary
from jacolab.spec.lab import load_lab_file

FAST = settings(max_examples=60, suppress_health_check=[HealthCheck.too_slow,
                                                        HealthCheck.function_scoped_fixture])

JSON_LEAF = st.one_of(
    st.none(), st.booleans(), st.integers(min_value=-(2**70), max_value=2**70),
    st.floats(allow_nan=False, allow_infinity=False), st.text(max_size=12),
    st.sampled_from(["../../x", "/etc/passwd", "", "nan", "1e999"]),
    st.lists(st.integers(), max_size=3), st.dictionaries(st.text(max_size=3), st.integers(),
                                                         max_size=2))


def _leaves(node: Any, path: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    if isinstance(node, dict):
        return [p for k, v in node.items() for p in _leaves(v, (*path, k))] or [path]
    if isinstance(node, list):
        return [p for i, v in enumerate(node[:4]) for p in _leaves(v, (*path, i))] or [path]
    return [path]


def _replaced(data: Any, path: tuple[Any, ...], value: Any) -> Any:
    out = copy.deepcopy(data)
    if not path:
        return value
    node = out
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return out


def _read_in_fresh_folder(files: dict[str, bytes], main: str,
                          read: Callable[[Path], object]) -> None:
    """Write ``files`` into a fresh folder, ``read(folder / main)``: a result or a JacolabError;
    afterwards the folder holds exactly the files written (the reader wrote nothing)."""
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "x"
        folder.mkdir()
        for name, data in files.items():
            (folder / name).write_bytes(data)
        with contextlib.suppress(JacolabError):
            read(folder / main)
        assert sorted(p.name for p in folder.iterdir()) == sorted(files)
        assert sorted(p.name for p in Path(tmp).iterdir()) == ["x"]


# ---- records --------------------------------------------------------------------------------

@functools.cache
def _record_json() -> dict[str, Any]:
    from jacolab.api import run_lab

    return json.loads(run_lab("lab-planar", out=None, plots=False, duration_s=0.02)
                      .model_dump_json())


@FAST
@given(st.binary(max_size=500))
def test_record_reader_on_any_bytes(data: bytes) -> None:
    _read_in_fresh_folder({"record.json": data}, "record.json", load_one)


@FAST
@given(st.recursive(JSON_LEAF, lambda kids: st.one_of(
    st.lists(kids, max_size=3), st.dictionaries(st.text(max_size=8), kids, max_size=3)),
    max_leaves=12))
def test_record_reader_on_any_json(value: Any) -> None:
    _read_in_fresh_folder({"record.json": json.dumps(value).encode()}, "record.json", load_one)


@FAST
@given(st.data())
def test_record_reader_on_a_record_with_one_leaf_replaced(data: st.DataObject) -> None:
    base = _record_json()
    path = data.draw(st.sampled_from(_leaves(base)))
    edited = _replaced(base, path, data.draw(JSON_LEAF))
    _read_in_fresh_folder({"record.json": json.dumps(edited).encode()}, "record.json", load_one)


# ---- lab TOML files ---------------------------------------------------------------------------

TOML_VALUE = st.one_of(
    st.integers(min_value=-(10**20), max_value=10**20).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(
        lambda f: "nan" if f != f else ("inf" if f == float("inf") else
                                        "-inf" if f == float("-inf") else repr(f))),
    st.text(max_size=10).map(json.dumps), st.sampled_from(
        ["true", "[]", "[1, 2]", "{}", '"../../x"', '"planar"', '"ur5"', "[[[[1]]]]",
         '"upper_limit"', "1979-05-27T07:32:00Z"]))
LAB_KEYS = st.sampled_from(["name", "robot", "urdf", "tool_link", "elbow_joint", "duration_s",
                            "rate_hz", "thresholds", "jacobian", "seed", "posture_deg",
                            "elbow_to_deg", "mode", "max_ticks", "rows", "engine", "nonsense"])


@FAST
@given(st.binary(max_size=300))
def test_lab_reader_on_any_bytes(data: bytes) -> None:
    _read_in_fresh_folder({"lab.toml": data}, "lab.toml", load_lab_file)


@FAST
@given(st.dictionaries(LAB_KEYS, TOML_VALUE, max_size=6))
@example(table={"urdf": '"\\u0000"'})  # found by hypothesis: a NUL in the path was a ValueError
def test_lab_reader_on_any_keys(table: dict[str, str]) -> None:
    text = 'robot = "planar"\nduration_s = 0.05\n' if "robot" not in table else ""
    text += "".join(f"{k} = {v}\n" for k, v in table.items())
    _read_in_fresh_folder({"lab.toml": text.encode()}, "lab.toml", load_lab_file)


# ---- sweep summaries --------------------------------------------------------------------------

@functools.cache
def _summary_json() -> dict[str, Any]:
    from jacolab.scale.sweep import run_grid

    out = Path(tempfile.mkdtemp(prefix="jacolab-prop-sweep-"))
    atexit.register(shutil.rmtree, out, ignore_errors=True)  # no leftover in $TMPDIR
    _summary, path = run_grid("lab-planar", {"duration_s": [0.02]}, out=out, workers=1)
    return json.loads(path.read_text())


@FAST
@given(st.binary(max_size=400))
def test_sweep_reader_on_any_bytes(data: bytes) -> None:
    _read_in_fresh_folder({"sweep.json": data}, "sweep.json", load_summary)


@FAST
@given(st.data())
def test_sweep_reader_and_validate_on_a_summary_with_one_leaf_replaced(
        data: st.DataObject) -> None:
    from jacolab.record.validate import validate_sweep

    base = _summary_json()
    path = data.draw(st.sampled_from(_leaves(base)))
    edited = json.dumps(_replaced(base, path, data.draw(JSON_LEAF))).encode()
    _read_in_fresh_folder({"sweep.json": edited}, "sweep.json", load_summary)
    _read_in_fresh_folder({"sweep.json": edited}, "sweep.json", validate_sweep)


# ---- atlases ----------------------------------------------------------------------------------

@functools.cache
def _atlas_files() -> dict[str, bytes]:
    from jacolab.scale.atlas import run_atlas

    out = Path(tempfile.mkdtemp(prefix="jacolab-prop-atlas-"))
    atexit.register(shutil.rmtree, out, ignore_errors=True)  # no leftover in $TMPDIR
    _record, path = run_atlas("planar", ("shoulder_joint", "elbow_joint"), 4, out=out,
                              command="test")
    return {p.name: p.read_bytes() for p in path.parent.iterdir()}


@FAST
@given(st.binary(max_size=400), st.binary(max_size=400))
def test_atlas_reader_on_any_bytes(atlas: bytes, npz: bytes) -> None:
    _read_in_fresh_folder({"atlas.json": atlas, "atlas.npz": npz}, "atlas.json", load_atlas)


@FAST
@given(st.data())
def test_atlas_reader_on_an_atlas_with_one_leaf_replaced(data: st.DataObject) -> None:
    files = _atlas_files()
    base = json.loads(files["atlas.json"])
    path = data.draw(st.sampled_from(_leaves(base)))
    edited = {**files, "atlas.json": json.dumps(_replaced(base, path, data.draw(JSON_LEAF)))
              .encode()}
    _read_in_fresh_folder(edited, "atlas.json", load_atlas)


@FAST
@given(st.integers(min_value=0), st.binary(min_size=1, max_size=8))
def test_atlas_reader_on_a_damaged_arrays_file_whose_hash_was_updated(
        at: int, junk: bytes) -> None:
    import hashlib

    files = _atlas_files()
    npz = bytearray(files["atlas.npz"])
    start = at % len(npz)
    npz[start:start + len(junk)] = junk
    record = json.loads(files["atlas.json"])
    record["arrays_sha256"] = hashlib.sha256(bytes(npz)).hexdigest()
    _read_in_fresh_folder({**files, "atlas.npz": bytes(npz),
                           "atlas.json": json.dumps(record).encode()}, "atlas.json", load_atlas)
