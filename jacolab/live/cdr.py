"""Fast CDR encoders for the node's per-tick messages, byte-identical to ``rosbags``.

The node publishes three messages a tick. Building rosbags message objects and serializing
them costs tens of microseconds each; the fixed-layout ones (``sensor_msgs/msg/JointState`` with
fixed names and frame, ``std_msgs/msg/Float64MultiArray`` of a fixed length) are serialized once
by rosbags into a template whose stamp and float64 runs are overwritten in place each tick, and
``diagnostic_msgs/msg/DiagnosticStatus`` (strings only) is encoded directly. The tests check
every encoder against ``rosbags`` byte for byte (little-endian CDR, ROS 2 Humble definitions).
"""

from __future__ import annotations

import struct
from typing import Any

import numpy as np

CDR_LE = b"\x00\x01\x00\x00"
"""The CDR encapsulation header rosbags (and rclpy) write: little-endian, no options."""
_SENTINEL = 1.0 + 2.0**-40
"""A float64 whose 8 bytes do not occur in a template's other fields."""


def _find_run(blob: bytes, values: np.ndarray) -> int:
    at = blob.find(values.astype("<f8").tobytes())
    if at < 0 or blob.find(values.astype("<f8").tobytes(), at + 1) >= 0:
        raise AssertionError("the CDR template's float64 run is not unique")
    return at


class JointStateCdr:
    """``sensor_msgs/msg/JointState`` with fixed ``names`` and ``frame_id``, empty effort: the
    stamp and the position / velocity runs are written into a template (rosbags serialized it)."""

    def __init__(self, ts: Any, names: list[str], frame_id: str) -> None:
        js, hdr, stamp = (ts.types[n] for n in ("sensor_msgs/msg/JointState",
                                                "std_msgs/msg/Header",
                                                "builtin_interfaces/msg/Time"))
        n = len(names)
        pos = _SENTINEL + np.arange(n, dtype=np.float64)
        vel = -pos
        msg = js(header=hdr(stamp=stamp(sec=0x11223344, nanosec=0x55667788), frame_id=frame_id),
                 name=list(names), position=pos, velocity=vel, effort=np.zeros(0))
        blob = bytes(ts.serialize_cdr(msg, "sensor_msgs/msg/JointState"))
        if blob[:4] != CDR_LE or struct.unpack_from("<iI", blob, 4) != (0x11223344, 0x55667788):
            raise AssertionError("unexpected JointState CDR layout")
        self._template = blob
        self._pos = _find_run(blob, pos)
        self._vel = _find_run(blob, vel)
        self._n = n

    def encode(self, stamp_ns: int, position: np.ndarray, velocity: np.ndarray) -> bytes:
        buf = bytearray(self._template)
        struct.pack_into("<iI", buf, 4, stamp_ns // 10**9, stamp_ns % 10**9)
        buf[self._pos:self._pos + 8 * self._n] = np.asarray(position, dtype="<f8").tobytes()
        buf[self._vel:self._vel + 8 * self._n] = np.asarray(velocity, dtype="<f8").tobytes()
        return bytes(buf)


class Float64ArrayCdr:
    """``std_msgs/msg/Float64MultiArray`` of ``n`` values, empty layout (``dim=[]``,
    ``data_offset=0``): the data run written into a template rosbags serialized."""

    def __init__(self, ts: Any, n: int) -> None:
        arr, layout = (ts.types[k] for k in ("std_msgs/msg/Float64MultiArray",
                                            "std_msgs/msg/MultiArrayLayout"))
        data = _SENTINEL + np.arange(n, dtype=np.float64)
        blob = bytes(ts.serialize_cdr(arr(layout=layout(dim=[], data_offset=0), data=data),
                                      "std_msgs/msg/Float64MultiArray"))
        self._head = blob[:_find_run(blob, data)]
        self._n = n

    def encode(self, data: np.ndarray) -> bytes:
        values = np.asarray(data, dtype="<f8")
        if values.shape != (self._n,):
            raise ValueError(f"expected {self._n} values, got shape {values.shape}")
        return self._head + values.tobytes()


def _put_string(body: bytearray, text: str) -> None:
    body += b"\x00" * (-len(body) % 4)
    raw = text.encode() + b"\x00"
    body += struct.pack("<I", len(raw))
    body += raw


def diagnostic_status_cdr(level: int, name: str, message: str, hardware_id: str,
                          values: list[tuple[str, str]]) -> bytes:
    """``diagnostic_msgs/msg/DiagnosticStatus`` (``byte level``, three strings, KeyValue[])."""
    body = bytearray(struct.pack("<B", level))
    for text in (name, message, hardware_id):
        _put_string(body, text)
    body += b"\x00" * (-len(body) % 4)
    body += struct.pack("<I", len(values))
    for key, value in values:
        _put_string(body, key)
        _put_string(body, value)
    return CDR_LE + bytes(body)
