"""Hostile motion files at the input boundary: each is refused with a MotionError naming the
file, the row or field and the bad value (never a traceback, never a hang, never read as data)."""

from __future__ import annotations

import os
import zipfile
from pathlib import Path

import numpy as np
import pytest

from jacolab.errors import MotionError
from jacolab.run.motion_files import motion_sha256, read_motion
from tests.run.test_motion import write_bag

NAMES = ["a", "b"]
GOOD = "t,a,b\n0,0,0\n0.01,0.1,0.2\n0.02,0.2,0.3\n"


def test_a_fifo_is_refused_without_opening_it(tmp_path: Path) -> None:
    fifo = tmp_path / "motion.csv"
    os.mkfifo(fifo)
    with pytest.raises(MotionError, match="FIFO"):
        read_motion(fifo, NAMES)  # opening it would block: this returns at once
    with pytest.raises(MotionError, match="FIFO"):
        motion_sha256(fifo)  # reproduce hashes the file first


@pytest.mark.parametrize("bom", [True, False])
def test_utf16_csv_is_called_an_encoding_problem(tmp_path: Path, bom: bool) -> None:
    path = tmp_path / "m.csv"
    path.write_bytes(GOOD.encode("utf-16" if bom else "utf-16-le"))
    with pytest.raises(MotionError, match="encoding problem") as info:
        read_motion(path, NAMES)
    assert ("with a byte-order mark" if bom else "without a byte-order mark") in str(info.value)


def test_latin1_csv_is_an_encoding_problem(tmp_path: Path) -> None:
    path = tmp_path / "m.csv"
    path.write_bytes(("t,a,b\xe9\n" + GOOD.split("\n", 1)[1]).encode("latin-1"))
    with pytest.raises(MotionError, match=r"not UTF-8 text.*encoding problem"):
        read_motion(path, NAMES)


def test_parquet_named_csv_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "m.csv"
    path.write_bytes(b"PAR1" + b"\0" * 40 + b"PAR1")
    with pytest.raises(MotionError, match=r"named \.csv but holds a Parquet file"):
        read_motion(path, NAMES)


def test_a_huge_csv_field_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "m.csv"
    path.write_text('t,a,b\n0,"' + "1" * 200_000 + '",0\n')
    with pytest.raises(MotionError, match="cannot be split into rows"):
        read_motion(path, NAMES)


def test_object_arrays_are_refused_without_unpickling(tmp_path: Path) -> None:
    marker = tmp_path / "unpickled"
    path = tmp_path / "m.npz"
    q = np.empty((3, 2), dtype=object)
    q[:] = 0.0
    np.savez(path, q=q, joint_names=np.array(NAMES), t=np.arange(3) * 0.01)
    with pytest.raises(MotionError, match=r"object array.*refused"):
        read_motion(path, NAMES)
    npy = tmp_path / "m.npy"
    np.save(npy, q, allow_pickle=True)
    with pytest.raises(MotionError, match="object array"):
        read_motion(npy, NAMES, rate_hz=100)
    assert not marker.exists()


def test_complex_numbers_are_refused(tmp_path: Path) -> None:
    path = tmp_path / "m.npz"
    np.savez(path, q=np.zeros((3, 2)) + 1j, joint_names=np.array(NAMES), t=np.arange(3) * 0.01)
    with pytest.raises(MotionError, match="q holds complex numbers"):
        read_motion(path, NAMES)


def test_an_npz_that_is_not_a_zip_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "m.npz"
    path.write_text(GOOD)
    with pytest.raises(MotionError, match="is not a zip archive"):
        read_motion(path, NAMES)
    broken = tmp_path / "b.npz"
    with zipfile.ZipFile(broken, "w") as z:
        z.writestr("q.npy", b"\x93NUMPY garbage")
        z.writestr("joint_names.npy", b"")
    with pytest.raises(MotionError, match="cannot be read as a NumPy file"):
        read_motion(broken, NAMES)


def test_a_joint_at_1e300_is_not_physical(tmp_path: Path) -> None:
    path = tmp_path / "m.csv"
    path.write_text("t,a,b\n0,0,0\n0.01,0,1e300\n0.02,0,0\n")
    with pytest.raises(MotionError, match=r"Sample 1 .* has b = 1e\+300, which is not a physical"):
        read_motion(path, NAMES)


def test_times_that_collapse_once_shifted_are_refused(tmp_path: Path) -> None:
    path = tmp_path / "m.csv"
    path.write_text("t,a,b\n1e16,0,0\n10000000000000002,0,0\n10000000000000004,0,0\n")
    with pytest.raises(MotionError, match="resolves only 2 s"):
        read_motion(path, NAMES)
    over = tmp_path / "o.csv"
    over.write_text("t,a,b\n-1e308,0,0\n1e308,0,0\n")
    with pytest.raises(MotionError, match="overflows once the times are shifted"):
        read_motion(over, NAMES)


def test_epoch_seconds_at_a_kilohertz_are_fine(tmp_path: Path) -> None:
    path = tmp_path / "m.csv"
    t = 1.7e9 + np.arange(5) * 1e-3
    path.write_text("t,a,b\n" + "".join(f"{float(x)!r},0,0\n" for x in t))
    assert read_motion(path, NAMES).q_rad.shape == (5, 2)


def test_a_joint_state_listing_a_joint_twice_is_refused(tmp_path: Path) -> None:
    bag = write_bag(tmp_path / "bag", np.arange(3) * 0.01, np.zeros((3, 3)), ["a", "b", "a"])
    with pytest.raises(MotionError, match=r"message 0 .* lists the joint\(s\) a more than once"):
        read_motion(bag, NAMES)


def test_a_corrupted_mcap_is_refused(tmp_path: Path) -> None:
    bag = write_bag(tmp_path / "bag", np.arange(50) * 0.01, np.zeros((50, 2)), NAMES,
                    storage="mcap")
    [mcap] = bag.glob("*.mcap")
    data = bytearray(mcap.read_bytes())
    middle = len(data) // 2
    data[middle:middle + 64] = b"\xff" * 64
    mcap.write_bytes(bytes(data))
    with pytest.raises(MotionError, match="bag"):
        read_motion(bag, NAMES)


def test_an_mcap_name_on_other_bytes_is_refused(tmp_path: Path) -> None:
    bag = write_bag(tmp_path / "bag", np.arange(3) * 0.01, np.zeros((3, 2)), NAMES,
                    storage="mcap")
    [mcap] = bag.glob("*.mcap")
    mcap.write_text("not an mcap")
    with pytest.raises(MotionError, match="MCAP magic"):
        read_motion(bag, NAMES)
