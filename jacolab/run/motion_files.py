"""Recorded joint trajectories read from files: CSV, NumPy (.npz / .npy) and ROS 2 bags.

Every reader returns a :class:`RecordedMotion`: tick times ``t_s`` (s, starting at 0) and joint
positions ``q_rad`` (ticks x arm joints, in the arm's :attr:`joint_names` order; radians for
revolute joints, metres for prismatic ones), plus a :class:`~jacolab.record.models.MotionSource`
saying where they came from. Columns are matched to the arm **by joint name**; names that are not
arm joints (a gripper) are ignored and listed; an arm joint that is missing is an error naming it.

Formats:

* **CSV** (``.csv``, columns separated by ``,``, ``;`` or a tab, found from the header; a
  spreadsheet's UTF-8 byte-order mark is ignored): a header row of joint names, one row per
  sample; a ``t`` column (or
  ``t_s``, ``time``, ``time_s``: :data:`TIME_COLUMNS`) gives the sample time in seconds,
  otherwise ``--rate HZ`` gives ``t_k = k / rate``.
* **.npz**: arrays ``q`` (samples x columns), ``joint_names`` (one name per column) and ``t``
  (s; or ``--rate``).
* **.npy**: a structured array whose field names are joint names (and optionally a time field
  named as in CSV), or a
  plain 2-D array whose columns are the arm joints in chain order (then ``--rate`` is needed).
* **ROS 2 bag** (a bag folder with ``metadata.yaml``, or its ``.db3`` / ``.mcap`` file; sqlite3
  and MCAP storage), read with the pure-Python ``rosbags`` package: every
  ``sensor_msgs/msg/JointState`` message on ``topic``, in whatever joint order each message
  lists; the time is ``header.stamp`` (the bag's receive time when every stamp is zero).

Bad data raises :class:`~jacolab.errors.MotionError` (exit 2): fewer than two samples, a time that
does not increase (duplicate or backwards), a NaN or infinite value; each message names the row.
Limits and gaps are measured, not refused: see :func:`limit_labels` and :func:`gap_labels`.
"""

from __future__ import annotations

import csv
import hashlib
import io
import math
import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from jacolab.errors import MotionError
from jacolab.files import ARCHIVE_READ_ERRORS
from jacolab.record.models import FailureLabel, MotionFormat, MotionSource, finite_or_none
from jacolab.run.motion_inputs import (
    check_physical,
    check_shifted_times,
    decode_csv,
    names_array,
    numeric_array,
    require_regular,
    sniff,
)

FloatArray = NDArray[np.float64]

DEFAULT_TOPIC = "/joint_states"
DEFAULT_MAX_GAP_FACTOR = 3.0
TIME_COLUMN = "t"
TIME_COLUMNS = ("t", "t_s", "time", "time_s")
"""Column (CSV) or field (.npy) names read as the sample time in seconds, in any letter case.
A name that may hold other units (``timestamp``, ``stamp``: often nanoseconds) is not one."""
BAG_STORAGE = {".db3": "rosbag2-sqlite3", ".mcap": "rosbag2-mcap"}
JOINT_STATE = "sensor_msgs/msg/JointState"


@dataclass(frozen=True)
class RecordedMotion:
    """A joint trajectory: ``t_s`` (s, first sample at 0), ``q_rad`` (ticks x arm joints)."""

    t_s: FloatArray
    q_rad: FloatArray
    source: MotionSource


@dataclass(frozen=True)
class _Raw:
    """What a format reader found before checks: times (or None), names, values, extras."""

    t_s: FloatArray | None
    names: list[str]
    values: FloatArray
    fmt: MotionFormat
    time_source: str
    topic: str | None = None
    extras: tuple[str, ...] | None = None


def motion_sha256(path: Path) -> str:
    """SHA-256 of a motion file; of a bag folder, of its storage files' bytes in name order."""
    digest = hashlib.sha256()
    files = _bag_storage_files(path) if path.is_dir() else [path]
    for f in files:
        require_regular(f)
        with open(f, "rb") as fh:
            for block in iter(lambda: fh.read(1 << 20), b""):
                digest.update(block)
    return digest.hexdigest()


def _bag_storage_files(folder: Path) -> list[Path]:
    files = sorted(p for p in folder.iterdir() if p.suffix in BAG_STORAGE and p.is_file())
    for f in files:
        sniff(f, f.suffix)
    if not files:
        raise MotionError(f"The bag folder {folder} holds no .db3 or .mcap storage file.")
    return files


def _display_path(path: Path) -> str:
    """``path`` relative to the working directory when it lies below it, else absolute."""
    absolute = path.resolve()
    try:
        return absolute.relative_to(Path.cwd().resolve()).as_posix()
    except ValueError:
        return os.path.relpath(absolute) if absolute.anchor == Path.cwd().anchor else str(absolute)


def _times_from_rate(n: int, rate_hz: float | None, path: Path) -> FloatArray:
    if rate_hz is None:
        raise MotionError(
            f"The motion file {path} has no time column or array (named "
            f"{', '.join(TIME_COLUMNS)}, in seconds): give its sample rate with --rate HZ (then "
            "t_k = k / rate), or add the sample times in seconds."
        )
    if not (math.isfinite(rate_hz) and rate_hz > 0):
        raise MotionError(f"--rate {rate_hz!r} must be a positive number of samples per second.")
    return np.arange(n, dtype=np.float64) / rate_hz


CSV_DELIMITERS = ",;\t"
"""Column separators a CSV may use (spreadsheets write ``;`` where ``,`` is the decimal mark)."""


def _delimiter(header: str) -> str:
    """The header line's column separator: the one of :data:`CSV_DELIMITERS` it uses most
    (``,`` when it uses none: a single column)."""
    counts = {d: header.count(d) for d in CSV_DELIMITERS}
    best = max(counts, key=lambda d: counts[d])
    return best if counts[best] else ","


def _read_csv(path: Path) -> _Raw:
    # utf-8-sig: a spreadsheet's byte-order mark is not part of the first column's name
    sniff(path, ".csv")
    with open(path, "rb") as fh:
        text = decode_csv(fh.read(), path)
    delimiter = _delimiter(text.split("\n", 1)[0])
    try:
        rows = list(csv.reader(io.StringIO(text, newline=""), delimiter=delimiter))
    except csv.Error as exc:  # a field over csv.field_size_limit(), a NUL byte
        raise MotionError(f"The CSV file {path} cannot be split into rows and columns ({exc}); "
                          "it must hold a header row of joint names, then one row of numbers "
                          "per sample.") from None
    if not rows:
        raise MotionError(f"The CSV file {path} is empty; it needs a header row of joint names.")
    header = [h.strip() for h in rows[0]]
    body = [r for r in rows[1:] if any(cell.strip() for cell in r)]
    values = np.empty((len(body), len(header)), dtype=np.float64)
    for i, row in enumerate(body):
        if len(row) != len(header):
            raise MotionError(f"Row {i + 1} of {path} has {len(row)} values but the header names "
                              f"{len(header)} columns ({', '.join(header)}).")
        try:
            values[i] = [float(x) for x in row]
        except ValueError:
            comma = (" Its columns are separated by ';' and it holds ',': write numbers with a "
                     "decimal point (1.5, not 1,5)." if delimiter == ";" and
                     any("," in x for x in row) else "")
            raise MotionError(f"Row {i + 1} of {path} holds a value that is not a number: "
                              f"{row!r}.{comma}") from None
    return _split_time(values, header, "csv", "column", path)


def _split_time(values: FloatArray, names: Sequence[str], fmt: MotionFormat, what: str,
                path: Path) -> _Raw:
    """Take the time column (:data:`TIME_COLUMNS`) out of ``values``; ``what`` names its kind
    (``column``, ``field``) in the record's ``time_source``."""
    names = list(names)
    found = [i for i, n in enumerate(names) if n.strip().lower() in TIME_COLUMNS]
    if len(found) > 1:
        raise MotionError(f"The motion file {path} has {len(found)} time columns "
                          f"({', '.join(names[i] for i in found)}); keep one, in seconds.")
    if found:
        i = found[0]
        return _Raw(values[:, i].copy(), names[:i] + names[i + 1:],
                    np.delete(values, i, axis=1), fmt, f"{names[i]} {what} (s)")
    return _Raw(None, names, values, fmt, "--rate")


def _load_failed(path: Path, exc: Exception) -> MotionError:
    """A NumPy load error as one message; an object array is refused, never unpickled."""
    if "allow_pickle" in str(exc):
        return MotionError(f"{path} holds an object array (Python objects, which loading would "
                           "unpickle: running code from the file); refused. Save plain numeric "
                           "arrays: q (float), joint_names (text) and t (float).")
    return MotionError(f"{path} cannot be read as a NumPy file ({type(exc).__name__}: {exc}); "
                       "write it with numpy.savez (.npz: q, joint_names, t) or numpy.save (.npy).")


def _read_npz(path: Path) -> _Raw:
    sniff(path, ".npz")
    try:
        return _npz_arrays(path)
    except MotionError:
        raise
    except ARCHIVE_READ_ERRORS as exc:
        raise _load_failed(path, exc) from None


def _npz_arrays(path: Path) -> _Raw:
    with np.load(path, allow_pickle=False) as data:
        missing = [k for k in ("q", "joint_names") if k not in data.files]
        if missing:
            raise MotionError(f"The .npz file {path} lacks the array(s) {', '.join(missing)}; it "
                              f"needs q (samples x joints), joint_names and t (s). It has: "
                              f"{', '.join(data.files) or '(nothing)'}.")
        q = numeric_array(data["q"], "q", path)
        names = names_array(data["joint_names"], path)
        t = numeric_array(data["t"], "t", path).ravel() if "t" in data.files else None
    if q.ndim == 1:
        q = q.reshape(-1, 1)
    if q.ndim != 2 or q.shape[1] != len(names):
        raise MotionError(f"In {path}, q has shape {q.shape} but joint_names names {len(names)} "
                          "joints; q must be samples x joints.")
    if t is not None and t.shape[0] != q.shape[0]:
        raise MotionError(f"In {path}, t has {t.shape[0]} samples but q has {q.shape[0]}.")
    return _Raw(t, names, q, "npz", "t array (s)" if t is not None else "--rate")


def _read_npy(path: Path, arm_joints: Sequence[str]) -> _Raw:
    sniff(path, ".npy")
    try:
        data = np.load(path, allow_pickle=False)
    except ARCHIVE_READ_ERRORS as exc:
        raise _load_failed(path, exc) from None
    if data.dtype.names:
        names = list(data.dtype.names)
        if data.ndim == 0:
            data = data.reshape(1)
        values = np.column_stack([numeric_array(data[n], f"field {n!r}", path).ravel()
                                  for n in names])
        return _split_time(values, names, "npy", "field", path)
    q = numeric_array(data, "the array", path)
    if q.ndim != 2 or q.shape[1] != len(arm_joints):
        raise MotionError(
            f"The .npy file {path} holds a plain array of shape {q.shape}; without joint names it "
            f"must be samples x {len(arm_joints)} columns in the arm's joint order "
            f"({', '.join(arm_joints)}). Or save a structured array whose fields are joint names "
            "(and t), or an .npz with t, q, joint_names."
        )
    return _Raw(None, list(arm_joints), q, "npy", "--rate")


def _bag_folder(path: Path) -> Path:
    if path.is_dir():
        return path
    if (path.parent / "metadata.yaml").is_file():
        return path.parent
    raise MotionError(f"{path} is a {path.suffix} file without the metadata.yaml of its ROS 2 bag "
                      f"beside it; give the bag folder (the one holding metadata.yaml).")


def _read_bag(path: Path, topic: str, arm_joints: Sequence[str]) -> _Raw:
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    folder = _bag_folder(path)
    suffixes = {p.suffix for p in _bag_storage_files(folder)}
    fmt: MotionFormat = "rosbag2-mcap" if ".mcap" in suffixes else "rosbag2-sqlite3"
    try:
        reader = AnyReader([folder], default_typestore=get_typestore(Stores.ROS2_HUMBLE))
        reader.open()
    except Exception as exc:  # rosbags raises its own types for unreadable bags
        raise MotionError(f"The ROS 2 bag {folder} cannot be read ({exc}).") from None
    try:
        conns = [c for c in reader.connections if c.topic == topic]
        if not conns:
            listed = ", ".join(f"{c.topic} ({c.msgtype})" for c in reader.connections)
            raise MotionError(f"The bag {folder} has no topic {topic!r}; its topics: "
                              f"{listed or '(none)'}. Choose one with --topic.")
        wrong = [c.msgtype for c in conns if c.msgtype != JOINT_STATE]
        if wrong:
            raise MotionError(f"Topic {topic!r} in {folder} carries {wrong[0]}, not {JOINT_STATE}.")
        columns = {name: i for i, name in enumerate(arm_joints)}
        stamps: list[int] = []
        received: list[int] = []
        rows: list[FloatArray] = []
        maps: dict[tuple[str, ...], tuple[NDArray[np.intp], NDArray[np.intp]]] = {}
        extras: set[str] = set()
        for m, (conn, timestamp, raw) in enumerate(_messages(reader, conns, folder)):
            try:
                msg: Any = reader.deserialize(raw, conn.msgtype)
            except Exception as exc:  # rosbags' own errors for a malformed message
                raise MotionError(f"JointState message {m} on {topic} in {folder} cannot be "
                                  f"decoded ({type(exc).__name__}: {exc}); the bag is "
                                  "corrupted.") from None
            names = tuple(msg.name)
            if names not in maps:
                twice = sorted({n for n in names if names.count(n) > 1})
                if twice:
                    raise MotionError(
                        f"JointState message {m} on {topic} in {folder} lists the joint(s) "
                        f"{', '.join(twice)} more than once ({', '.join(names)}); each joint "
                        "may appear once per message.")
                missing = [n for n in arm_joints if n not in names]
                if missing:
                    raise MotionError(
                        f"JointState message {m} on {topic} in {folder} lacks the arm joint(s) "
                        f"{', '.join(missing)}; it lists {', '.join(names) or '(no names)'}.")
                src = [i for i, n in enumerate(names) if n in columns]
                maps[names] = (np.array([columns[names[i]] for i in src], dtype=np.intp),
                               np.array(src, dtype=np.intp))
                extras.update(n for n in names if n not in columns)
            dst, src_idx = maps[names]
            position = np.asarray(msg.position, dtype=np.float64)
            if position.shape[0] != len(names):
                raise MotionError(f"JointState message {m} on {topic} in {folder} has "
                                  f"{position.shape[0]} positions for {len(names)} names.")
            row = np.empty(len(arm_joints), dtype=np.float64)
            row[dst] = position[src_idx]
            rows.append(row)
            stamps.append(msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec)
            received.append(int(timestamp))
    finally:
        reader.close()
    ns = np.array(stamps if any(stamps) else received, dtype=np.int64)
    values = np.array(rows, dtype=np.float64).reshape(len(rows), len(arm_joints))
    t = (ns - ns[0]).astype(np.float64) * 1e-9 if ns.size else np.empty(0)
    what = "header.stamp" if any(stamps) else "bag receive time (every header.stamp is zero)"
    return _Raw(t, list(arm_joints), values, fmt, what, topic, tuple(sorted(extras)))


def _messages(reader: Any, conns: list[Any], folder: Path) -> Iterator[tuple[Any, int, bytes]]:
    """``reader.messages`` with a damaged storage file (a corrupted MCAP chunk, a broken sqlite
    page) turned into one MotionError naming the bag."""
    it = reader.messages(connections=conns)
    m = 0
    while True:
        try:
            item = next(it)
        except StopIteration:
            return
        except Exception as exc:  # rosbags, zstd, lz4, sqlite3: each its own types
            raise MotionError(
                f"The ROS 2 bag {folder} is damaged: reading stopped after {m} message(s) "
                f"({type(exc).__name__}: {exc}). Re-record it, or repair it (e.g. `mcap "
                "recover` for an MCAP file).") from None
        m += 1
        yield item


def read_motion(
    path: str | Path,
    joint_names: Sequence[str],
    *,
    topic: str | None = None,
    rate_hz: float | None = None,
) -> RecordedMotion:
    """Read the trajectory at ``path`` for an arm with ``joint_names`` (chain order).

    ``rate_hz`` gives the sample times of files without a time column (``t_k = k / rate_hz``);
    it is an error together with a time column, or for a bag. ``topic`` is the bag topic
    (default :data:`DEFAULT_TOPIC`); it is an error for a file that is not a bag.
    """
    path = Path(path)
    if not path.exists():
        raise MotionError(f"The motion file {path} does not exist; give a .csv, .npz, .npy file "
                          "or a ROS 2 bag folder.")
    suffix = path.suffix.lower()
    if not path.is_dir():
        require_regular(path)
    if path.is_dir() or suffix in BAG_STORAGE:
        raw = _read_bag(path, DEFAULT_TOPIC if topic is None else topic, joint_names)
        path = _bag_folder(path)
    elif topic is not None:
        raise MotionError(f"--topic {topic} applies to ROS 2 bags only; {path} is a "
                          f"{suffix or 'suffix-less'} file, whose joints are matched by their "
                          "column or array names. Drop --topic, or give a bag folder "
                          "(sqlite3 or MCAP) or its .db3 / .mcap file.")
    elif suffix == ".csv":
        raw = _read_csv(path)
    elif suffix == ".npz":
        raw = _read_npz(path)
    elif suffix == ".npy":
        raw = _read_npy(path, joint_names)
    else:
        raise MotionError(f"Unknown motion file type {path.name!r}; valid: .csv, .npz, .npy, a ROS "
                          "2 bag folder (sqlite3 or MCAP storage), or its .db3 / .mcap file.")
    if raw.t_s is not None and rate_hz is not None:
        raise MotionError(f"{path} has its own sample times ({raw.time_source}); --rate "
                          f"{rate_hz:g} would contradict them. Drop --rate.")
    names = raw.names
    missing = [n for n in joint_names if n not in names]
    if missing:
        raise MotionError(f"The motion {path} lacks the arm joint(s) {', '.join(missing)}; it "
                          f"has {', '.join(names) or '(no joints)'}. The arm's joints: "
                          f"{', '.join(joint_names)}. Columns are matched by joint name: "
                          "rename them to these names (a time column may be named "
                          f"{', '.join(TIME_COLUMNS)}).")
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise MotionError(f"The motion {path} names the joint(s) {', '.join(dup)} more than once.")
    ignored = raw.extras if raw.extras is not None else [n for n in names if n not in joint_names]
    q = raw.values[:, [names.index(n) for n in joint_names]]
    n = q.shape[0]
    if n < 2:
        raise MotionError(f"The motion {path} has {n} sample(s); monitoring needs at least two "
                          "(a start and an end).")
    t = raw.t_s if raw.t_s is not None else _times_from_rate(n, rate_hz, path)
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow is refused just below
        _check_values(path, t, q, joint_names)
        shifted = t - t[0]
    check_physical(path, q, joint_names)
    check_shifted_times(path, t, shifted)
    t = shifted
    steps = np.diff(t)
    source = MotionSource(
        format=raw.fmt, path=_display_path(path), sha256=motion_sha256(path),
        topic=raw.topic, time_source=raw.time_source, rate_hz_given=rate_hz,
        joint_names=list(joint_names), ignored_joints=list(ignored), n_ticks=n,
        duration_s=float(t[-1]), median_step_s=float(np.median(steps)),
        min_step_s=float(steps.min()), max_step_s=float(steps.max()),
        rate_hz=float(1.0 / np.median(steps)), max_gap_factor=None,
    )
    return RecordedMotion(t_s=t, q_rad=np.ascontiguousarray(q), source=source)


def _check_values(path: Path, t: FloatArray, q: FloatArray, joint_names: Sequence[str]) -> None:
    bad_t = np.flatnonzero(~np.isfinite(t))
    if bad_t.size:
        k = int(bad_t[0])
        raise MotionError(f"Sample {k} of {path} has the time {float(t[k])!r}; every time must "
                          "be a finite number of seconds.")
    bad = np.argwhere(~np.isfinite(q))
    if bad.size:
        k, j = (int(x) for x in bad[0])
        rows = np.unique(bad[:, 0])
        raise MotionError(f"Sample {k} of {path} has {joint_names[j]} = {float(q[k, j])!r} "
                          f"({rows.size} sample(s) hold NaN or infinite positions); remove or "
                          "fill those rows.")
    steps = np.diff(t)
    back = np.flatnonzero(steps <= 0)
    if back.size:
        k = int(back[0]) + 1
        what = "repeats" if steps[k - 1] == 0 else "goes backwards from"
        raise MotionError(f"The time of sample {k} of {path} ({float(t[k])!r} s) {what} the time "
                          f"of sample {k - 1} ({float(t[k - 1])!r} s); times must strictly "
                          f"increase ({back.size} such step(s) in the file).")


def looks_like_degrees(q_rad: FloatArray, lower: FloatArray, upper: FloatArray,
                       revolute: Sequence[bool] | None = None) -> bool:
    """True when ``q_rad`` (ticks x joints, read as radians) looks like degrees: some limited
    revolute joint goes beyond one turn (|q| > 2 pi, more than a radian file of a limited arm
    holds) and the whole motion read as degrees (each revolute value x pi/180) lies inside
    every limit. ``revolute`` marks the columns that are angles (default: all)."""
    angle = np.ones(q_rad.shape[1], dtype=bool) if revolute is None else np.asarray(revolute)
    limited = (lower < upper) & angle
    if not limited.any() or not (np.abs(q_rad[:, limited]) > 2.0 * math.pi).any():
        return False
    as_degrees = np.where(angle, np.radians(q_rad), q_rad)
    return not (((as_degrees < lower) | (as_degrees > upper)) & (lower < upper)).any()


def degrees_refusal(path: str | Path, q_rad: FloatArray, joint_names: Sequence[str],
                    lower: FloatArray, upper: FloatArray) -> MotionError:
    """The MotionError for a motion that :func:`looks_like_degrees`: names the joint furthest
    outside its limits, its value, what it is in degrees, and ``--degrees``."""
    limited = lower < upper
    excess = np.where(limited, np.maximum(q_rad - upper, lower - q_rad), -np.inf)
    k, j = (int(x) for x in np.unravel_index(int(np.argmax(excess)), excess.shape))
    value = float(q_rad[k, j])
    return MotionError(
        f"The motion {path} looks like it holds degrees, not radians: {joint_names[j]} is "
        f"{value:.6g} at sample {k}, far outside its URDF limits [{lower[j]:.6g}, "
        f"{upper[j]:.6g}] rad, and read as degrees ({value:.6g} deg = "
        f"{math.radians(value):.6g} rad) every joint of the motion is inside its limits. "
        "jacolab reads radians (metres for a prismatic joint): pass --degrees (degrees=True in "
        "Python) to convert the revolute joints from degrees, or convert the file (radians = "
        "degrees x pi/180).")


def limit_labels(
    q_rad: FloatArray, joint_names: Sequence[str], lower: FloatArray, upper: FloatArray,
    t_s: FloatArray,
) -> list[FailureLabel]:
    """One ``state/joint_outside_limits`` label per arm joint whose position leaves its limits.

    Joints with ``lower >= upper`` (continuous, or unstated) have no position limit. The label
    gives the first tick outside, the value there, the limit, and how many ticks are outside.
    When some limited joint goes beyond one turn (|q| > 2 pi, more than a radian file of a
    limited arm holds) and the whole motion read as degrees (each value x pi/180) would lie
    inside every limit, each label also says the file probably holds degrees (jacolab reads
    radians).
    """
    labels = []
    limited = lower < upper
    outside = ((q_rad < lower) | (q_rad > upper)) & limited
    degrees = looks_like_degrees(q_rad, lower, upper)
    hint = (" Read as degrees, every joint of the motion would be inside its limits: the file "
            "probably holds degrees, and jacolab reads radians (metres for a prismatic joint); "
            "convert it (radians = degrees x pi/180)." if degrees else "")
    for j in (int(x) for x in np.flatnonzero(outside.any(axis=0))):
        ticks = np.flatnonzero(outside[:, j])
        k = int(ticks[0])
        value = float(q_rad[k, j])
        side, limit = ("below", lower[j]) if value < lower[j] else ("above", upper[j])
        labels.append(FailureLabel(
            category="state", code="joint_outside_limits", tick=k, kind=None,
            message=f"{joint_names[j]} is {value:.6g} at tick {k} (t = {t_s[k]:.6g} s), {side} "
            f"its URDF limit {limit:.6g} (range [{lower[j]:.6g}, {upper[j]:.6g}]); {ticks.size} "
            f"tick(s) outside. The motion cannot be executed as recorded.{hint}",
            value=finite_or_none(value), quantity="q_rad",
        ))
    return labels


def gap_labels(t_s: FloatArray, max_gap_factor: float) -> list[FailureLabel]:
    """``perception/sample_gap`` when a step exceeds ``max_gap_factor`` x the median step."""
    steps = np.diff(t_s)
    median = float(np.median(steps))
    gaps = np.flatnonzero(steps > max_gap_factor * median)
    if not gaps.size:
        return []
    k = int(gaps[0]) + 1
    worst = int(np.argmax(steps)) + 1
    return [FailureLabel(
        category="perception", code="sample_gap", tick=k, kind=None,
        message=f"{gaps.size} step(s) are longer than {max_gap_factor:g} x the median step "
        f"{median:.4g} s; the first ends at tick {k} (t = {t_s[k]:.6g} s, {steps[k - 1]:.4g} s), "
        f"the longest at tick {worst} ({steps[worst - 1]:.4g} s). Nothing is measured inside a "
        "gap: a singularity passed there would be missed.",
        value=finite_or_none(float(steps[k - 1])), quantity="sample_step_s",
    )]
