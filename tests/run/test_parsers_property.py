"""Property tests of the input parsers touched for issue 21: arbitrary bytes or structures in,
either a valid result or the project's own JacolabError out; never another exception, and
nothing written beside the input."""

from __future__ import annotations

import io
import tempfile
import zipfile
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from jacolab.errors import JacolabError
from jacolab.run.motion_files import read_motion
from jacolab.scale.grid import parse_grid

NAMES = ["a", "b"]
FAST = settings(max_examples=60, deadline=None,
                suppress_health_check=[HealthCheck.too_slow])


def _read(name: str, data: bytes) -> None:
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / name
        path.write_bytes(data)
        try:
            motion = read_motion(path, NAMES, rate_hz=None)
        except JacolabError:
            pass
        else:  # a valid result is a valid trajectory
            assert motion.q_rad.shape == (motion.t_s.shape[0], 2)
            assert np.all(np.isfinite(motion.q_rad)) and np.all(np.diff(motion.t_s) > 0)
        assert sorted(p.name for p in Path(folder).iterdir()) == [name]


CELL = st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr),
                 st.text(max_size=4), st.sampled_from(["", "1e300", "-0", "nan", "1,5"]))


@FAST
@given(st.binary(max_size=400))
def test_csv_of_any_bytes(data: bytes) -> None:
    _read("m.csv", data)


@FAST
@given(st.lists(st.lists(CELL, min_size=0, max_size=4), max_size=6),
       st.sampled_from([",", ";", "\t"]), st.sampled_from(["utf-8", "utf-16", "utf-16-le"]))
def test_csv_of_any_table(rows: list[list[str]], sep: str, encoding: str) -> None:
    text = "\n".join(sep.join(r) for r in [["t", "a", "b"], *rows])
    try:
        data = text.encode(encoding)
    except UnicodeEncodeError:
        return
    _read("m.csv", data)


@FAST
@given(st.binary(max_size=300))
def test_npz_and_npy_of_any_bytes(data: bytes) -> None:
    _read("m.npz", data)
    _read("m.npy", b"\x93NUMPY" + data)


ARRAYS = st.sampled_from([
    np.zeros((3, 2)), np.zeros((3, 2)) + 1j, np.array([["x", "y"]] * 3), np.zeros((3, 2), bool),
    np.zeros(0), np.full((3, 2), 1e300), np.arange(6.0).reshape(3, 2), np.array(1.0),
])


@FAST
@given(ARRAYS, st.sampled_from([np.array(NAMES), np.array([1, 2]), np.array(["a"]),
                                np.array(["a", "a"])]),
       st.one_of(st.none(), ARRAYS))
def test_npz_of_any_arrays(q: np.ndarray, names: np.ndarray, t: np.ndarray | None) -> None:
    buffer = io.BytesIO()
    arrays = {"q": q, "joint_names": names} | ({} if t is None else {"t": t})
    np.savez(buffer, **arrays)  # type: ignore[arg-type]
    _read("m.npz", buffer.getvalue())
    damaged = bytearray(buffer.getvalue())
    damaged[len(damaged) // 2] ^= 0xFF
    _read("m.npz", bytes(damaged))
    zipped = io.BytesIO()
    with zipfile.ZipFile(zipped, "w") as z:
        z.writestr("q.npy", bytes(damaged[:64]))
    _read("m.npz", zipped.getvalue())


@FAST
@given(st.lists(st.text(max_size=30), max_size=4))
def test_grid_of_any_items(items: list[str]) -> None:
    try:
        grid = parse_grid(items)
    except JacolabError:
        return
    assert grid and all(grid.values())
    n = 1
    for values in grid.values():
        n *= len(values)
    assert n <= 1000


@FAST
@given(st.integers(-10**20, 10**20), st.integers(-10**20, 10**20), st.integers(-5, 10**6))
def test_grid_ranges_never_materialise_a_huge_list(a: int, b: int, step: int) -> None:
    try:
        grid = parse_grid([f"seed={a}:{b}:{step}"])
    except JacolabError:
        return
    assert 1 <= len(grid["seed"]) <= 1000
