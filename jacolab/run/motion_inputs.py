"""The input boundary of recorded motion files: what a file is before any reader opens it.

Each check raises :class:`~jacolab.errors.MotionError` (exit 2) naming the file, the row or
field, the bad value and the valid form:

* :func:`require_regular` refuses a FIFO, device, socket or folder **before** it is opened
  (opening a FIFO for reading blocks until a writer appears: ``monitor`` and ``reproduce``
  would hang), by ``os.stat`` only.
* :func:`sniff` reads the first bytes (non-blocking) and refuses a file whose content is another
  format than its name says: Parquet, zip or NumPy bytes under a ``.csv`` name, a ``.npz`` that
  is not a zip, a bag storage file of the wrong kind. :func:`decode_csv` names an encoding
  problem (UTF-16 with or without a byte-order mark, or bytes that are not UTF-8).
* :func:`numeric_array` refuses object, complex, string and boolean arrays (an object array is
  refused without unpickling: every ``np.load`` here has ``allow_pickle=False``).
* :func:`check_physical` refuses joint positions beyond :data:`MAX_ABS_POSITION` (rad or m),
  naming the joint and the row; :func:`check_shifted_times` refuses times that are no longer
  finite or strictly increasing once shifted to start at 0 (offsets near 1e16 s, where a double
  has no sub-second digits left).
"""

from __future__ import annotations

import math
import os
import stat
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from jacolab.errors import MotionError

MAX_ABS_POSITION = 1.0e6
"""Largest |joint position| accepted (rad for a revolute joint, m for a prismatic one): about
160 000 turns. Beyond it a value is not a physical position (sin and cos of it keep fewer than
ten correct digits) but a corrupted sample or another unit."""

MAX_TIME_RESOLUTION_FRACTION = 1e-2
"""Times whose double-precision spacing exceeds this fraction of the smallest step lose digits."""

PARQUET = b"PAR1"
ZIP = b"PK\x03\x04"
EMPTY_ZIP = b"PK\x05\x06"
NPY = b"\x93NUMPY"
MCAP = b"\x89MCAP"
SQLITE = b"SQLite format 3\x00"
GZIP = b"\x1f\x8b"


def kind_of(mode: int) -> str:
    """What a non-regular file is, in words."""
    for test, name in ((stat.S_ISFIFO, "a FIFO (named pipe)"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISSOCK, "a socket"), (stat.S_ISDIR, "a folder")):
        if test(mode):
            return name
    return "not a regular file"


def require_regular(path: Path, what: str = "motion file") -> os.stat_result:
    """``os.stat`` of ``path`` if it is a regular file (links followed), else a MotionError:
    nothing is opened, so a FIFO cannot block."""
    try:
        info = os.stat(path)
    except OSError as exc:
        raise MotionError(f"Cannot read the {what} {path}: {exc.strerror}.") from None
    if not stat.S_ISREG(info.st_mode):
        raise MotionError(f"The {what} {path} is {kind_of(info.st_mode)}, not a regular file; "
                          "refused without opening it (give a .csv, .npz or .npy file, or a ROS "
                          "2 bag folder).")
    return info


def head(path: Path, n: int = 16) -> bytes:
    """The first ``n`` bytes of a regular file, read without blocking."""
    require_regular(path)
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    try:
        return os.read(fd, n)
    finally:
        os.close(fd)


def _looks_utf16(data: bytes) -> str | None:
    """``"with a byte-order mark"``/``"without a byte-order mark"`` for UTF-16 text, else None."""
    if data[:2] in (b"\xff\xfe", b"\xfe\xff"):
        return "with a byte-order mark"
    sample = data[:4096]
    if len(sample) >= 4:
        evens, odds = sample[0::2], sample[1::2]
        if evens.count(0) > 0.4 * len(evens) or odds.count(0) > 0.4 * len(odds):
            return "without a byte-order mark"
    return None


def sniff(path: Path, suffix: str) -> None:
    """Refuse a file whose first bytes say it is another format than its ``suffix``."""
    first = head(path)
    if suffix == ".csv":
        other = {PARQUET: "a Parquet file", ZIP: "a zip archive (an .npz, or a spreadsheet)",
                 NPY: "a NumPy .npy file", GZIP: "a gzip file", MCAP: "an MCAP bag",
                 SQLITE: "an SQLite database (a .db3 bag?)"}
        for magic, name in other.items():
            if first.startswith(magic):
                raise MotionError(
                    f"The motion file {path} is named .csv but holds {name} (its first bytes are "
                    f"{first[:8]!r}); a .csv must be text: a header row of joint names, then one "
                    "row of numbers per sample. Rename it to its real type, or export it as CSV.")
    elif suffix == ".npz" and not first.startswith((ZIP, EMPTY_ZIP)):
        raise MotionError(f"The .npz file {path} is not a zip archive (its first bytes are "
                          f"{first[:8]!r}); an .npz is what numpy.savez writes, holding the "
                          "arrays q, joint_names and t.")
    elif suffix == ".npy" and not first.startswith(NPY):
        raise MotionError(f"The .npy file {path} does not start with the NumPy header "
                          f"(its first bytes are {first[:8]!r}); an .npy is what numpy.save "
                          "writes.")
    elif suffix == ".mcap" and not first.startswith(MCAP):
        raise MotionError(f"The bag storage file {path} is named .mcap but does not start "
                          f"with the MCAP magic bytes (it starts {first[:8]!r}).")
    elif suffix == ".db3" and not first.startswith(SQLITE):
        raise MotionError(f"The bag storage file {path} is named .db3 but is not an SQLite "
                          f"database (it starts {first[:8]!r}).")


def decode_csv(data: bytes, path: Path) -> str:
    """CSV bytes as text (UTF-8, a leading byte-order mark dropped), or a MotionError that names
    the encoding problem."""
    utf16 = _looks_utf16(data)
    if utf16 is not None:
        raise MotionError(
            f"The CSV file {path} is not UTF-8: it looks like UTF-16 text {utf16} (what some "
            "spreadsheets and Windows tools write as 'Unicode text'). This is an encoding "
            "problem, not bad data: save it as 'CSV UTF-8', or convert it, e.g. "
            f"`iconv -f UTF-16 -t UTF-8 {path.name} > out.csv`.")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise MotionError(
            f"The CSV file {path} is not UTF-8 text: {exc.reason} at byte {exc.start} "
            f"({data[exc.start:exc.start + 4]!r}). This is an encoding problem: save it as "
            "'CSV UTF-8' (plain ASCII joint names and numbers are UTF-8 too).") from None


def numeric_array(value: object, name: str, path: Path) -> NDArray[np.float64]:
    """``value`` (an array read from ``path``) as float64, refusing non-real dtypes by name."""
    array = np.asarray(value)
    kind = array.dtype.kind
    if kind in "fiu":
        return np.asarray(array, dtype=np.float64)
    words = {"c": "complex numbers", "O": "Python objects", "b": "booleans",
             "U": "text", "S": "bytes", "M": "dates", "m": "time deltas", "V": "raw records"}
    raise MotionError(f"In {path}, {name} holds {words.get(kind, kind)} (dtype {array.dtype}); "
                      f"{name} must hold real numbers (float or integer).")


def names_array(value: object, path: Path) -> list[str]:
    """``joint_names`` of an .npz: an array of text, one name per column."""
    array = np.asarray(value)
    if array.dtype.kind not in "US":
        raise MotionError(f"In {path}, joint_names holds dtype {array.dtype}; it must be an "
                          "array of text, one joint name per column of q.")
    return [n.decode("utf-8", "replace") if isinstance(n, bytes) else str(n)
            for n in array.ravel().tolist()]


def check_physical(path: Path, q: NDArray[np.float64], joint_names: Sequence[str]) -> None:
    """Refuse a finite joint position beyond :data:`MAX_ABS_POSITION`, naming joint and row."""
    big = np.argwhere(np.abs(q) > MAX_ABS_POSITION)
    if big.size:
        k, j = (int(x) for x in big[0])
        rows = np.unique(big[:, 0])
        raise MotionError(
            f"Sample {k} of {path} has {joint_names[j]} = {float(q[k, j])!r}, which is not a "
            f"physical joint position (|q| above {MAX_ABS_POSITION:g} rad or m; "
            f"{rows.size} sample(s) like it): a corrupted sample or another unit. Positions are "
            "radians (metres for a prismatic joint); remove or fix those rows.")


def check_shifted_times(path: Path, raw: NDArray[np.float64], shifted: NDArray[np.float64]
                        ) -> None:
    """Refuse times that overflow or collapse once shifted to start at 0 (``shifted = raw -
    raw[0]``): the record would hold repeated times the reader refuses elsewhere."""
    bad = np.flatnonzero(~np.isfinite(shifted))
    if bad.size:
        k = int(bad[0])
        raise MotionError(
            f"Sample {k} of {path} has the time {float(raw[k])!r} s, which overflows once the "
            f"times are shifted to start at 0 (the first is {float(raw[0])!r} s); times must be "
            "finite seconds whose span fits a double (below 1e300 s).")
    steps = np.diff(shifted)
    flat = np.flatnonzero(steps <= 0)
    top = float(np.max(np.abs(raw)))
    coarse = math.ulp(top) if top > 0 else 0.0
    smallest = float(np.min(np.diff(raw))) if raw.size > 1 else math.inf
    if flat.size or coarse > MAX_TIME_RESOLUTION_FRACTION * smallest:
        k = int(flat[0]) + 1 if flat.size else int(np.argmin(np.diff(raw))) + 1
        raise MotionError(
            f"The times of {path} start at {float(raw[0])!r} s: at that size a double resolves "
            f"only {coarse:.3g} s, too coarse for its steps (sample {k} is "
            f"{float(raw[k]) - float(raw[k - 1])!r} s after sample {k - 1}), so the times repeat "
            "or lose digits once shifted to start at 0. Subtract the first time before writing "
            "the file (or give seconds, not nanoseconds).")
