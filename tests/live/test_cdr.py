"""The node's fast CDR encoders against rosbags, byte for byte (random values and strings)."""

from __future__ import annotations

import numpy as np

from jacolab.live.cdr import Float64ArrayCdr, JointStateCdr, diagnostic_status_cdr
from jacolab.live.node import TYPES, typestore

NAMES = [f"panda_joint{i}" for i in range(1, 8)]


def test_joint_state_and_float64_array_match_rosbags() -> None:
    ts = typestore()
    js, hdr, stamp = (ts.types[n] for n in ("sensor_msgs/msg/JointState", "std_msgs/msg/Header",
                                            "builtin_interfaces/msg/Time"))
    arr, layout = (ts.types[n] for n in ("std_msgs/msg/Float64MultiArray",
                                         "std_msgs/msg/MultiArrayLayout"))
    js_cdr, arr_cdr = JointStateCdr(ts, NAMES, "panda_link0"), Float64ArrayCdr(ts, 7)
    rng = np.random.default_rng(20)
    for _ in range(100):
        q, qd = rng.normal(size=7), rng.normal(size=7) * 1e-300
        ns = int(rng.integers(0, 2**31 * 10**9))
        ref = ts.serialize_cdr(js(header=hdr(stamp=stamp(sec=ns // 10**9, nanosec=ns % 10**9),
                                             frame_id="panda_link0"),
                                  name=NAMES, position=q, velocity=qd, effort=np.zeros(0)),
                               TYPES["joint_states"])
        assert js_cdr.encode(ns, q, qd) == bytes(ref)
        ref = ts.serialize_cdr(arr(layout=layout(dim=[], data_offset=0), data=q),
                               TYPES["joint_commands"])
        assert arr_cdr.encode(q) == bytes(ref)
        assert ts.deserialize_cdr(js_cdr.encode(ns, q, qd), TYPES["joint_states"]).name == NAMES


def test_diagnostic_status_matches_rosbags() -> None:
    ts = typestore()
    status, kv = (ts.types[n] for n in ("diagnostic_msgs/msg/DiagnosticStatus",
                                        "diagnostic_msgs/msg/KeyValue"))
    rng = np.random.default_rng(21)
    for _ in range(200):
        words = ["ab\u00e9c"[: int(rng.integers(0, 5))] * int(rng.integers(0, 4))
                 for _ in range(3 + 2 * 4)]
        values = [(words[3 + 2 * i], words[4 + 2 * i]) for i in range(int(rng.integers(0, 5)))]
        level = int(rng.integers(0, 4))
        ref = ts.serialize_cdr(status(level=level, name=words[0], message=words[1],
                                      hardware_id=words[2],
                                      values=[kv(key=k, value=v) for k, v in values]),
                               TYPES["status"])
        assert diagnostic_status_cdr(level, words[0], words[1], words[2], values) == bytes(ref)
