"""Catalogue rows for ``jacolab node`` (issue 20): its sim, duration, rate, controller, bag path
and port, each refused before the node opens a Zenoh session or a bag; and SIGINT / SIGTERM to a
running node (a child process, real signals). Appended to :data:`tests.catalogue_cases.CASES`
(same Case machinery)."""

from __future__ import annotations

import json
import signal
import socket
import subprocess
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from tests.catalogue_cases import HANG_GUARD_S, Case, _popen

NODE = "jacolab node: sim, duration, rate, controller, bag and port"


def node_args(*args: str) -> Callable[[Path], list[str]]:
    """``jacolab node ARGS`` with a fresh bag path under the case's folder."""
    def setup(tmp: Path) -> list[str]:
        return ["node", *args, *(["--bag", str(tmp / "bag")] if "--bag" not in args else [])]
    return setup


def existing_bag(tmp: Path) -> list[str]:
    (tmp / "bag").mkdir()
    return ["node", "--duration", "1", "--bag", str(tmp / "bag")]


def taken_port(tmp: Path) -> list[str]:
    """A port held by a listening socket on 127.0.0.1 for the rest of the process (the case's
    command runs in this process, so the socket is still open)."""
    holder = socket.socket()
    holder.bind(("127.0.0.1", 0))
    holder.listen()
    _HELD.append(holder)
    return ["node", "--duration", "1", "--bag", str(tmp / "bag"), "--port",
            str(holder.getsockname()[1])]


_HELD: list[socket.socket] = []


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _wait_listening(port: int, proc: subprocess.Popen[bytes]) -> None:
    """Until the node's Zenoh session listens on 127.0.0.1:port (polling a TCP connect; the
    hang guard bounds it, nothing is asserted about time)."""
    end = time.monotonic() + HANG_GUARD_S
    while time.monotonic() < end and proc.poll() is None:
        with socket.socket() as probe:
            if probe.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.05)
    raise AssertionError("the node never listened")


def signal_running_node(sig: int) -> Callable[[Path], tuple[int, str]]:
    """``jacolab node --duration 600`` in a child, signalled once it has published 5
    ``joint_states`` (a Zenoh subscriber on loopback sees them: the loop is ticking and has the
    2 ticks a record needs, no race, no sleep in the test's logic). Checks what the signal must
    leave: the bag closed (its metadata.yaml), a record labelled ``evaluation/interrupted``
    naming the signal, the JSON summary with ``interrupted`` and ``stop_signal``."""
    def runner(tmp: Path) -> tuple[int, str]:
        import zenoh

        from jacolab.live.node import KEYS, zenoh_config
        from jacolab.record.io import load_record

        port = _free_port()
        proc = _popen(["node", "--duration", "600", "--bag", str(tmp / "bag"), "--port",
                       str(port), "--record", str(tmp / "recs")], tmp,
                      stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        try:
            _wait_listening(port, proc)
            ticking, seen = threading.Event(), [0]

            def count(_sample: Any) -> None:  # a record needs 2 ticks: wait for the 5th state
                seen[0] += 1
                if seen[0] >= 5:
                    ticking.set()

            with zenoh.open(zenoh_config(connect_port=port)) as session:
                sub = session.declare_subscriber(KEYS["joint_states"], count)
                assert ticking.wait(HANG_GUARD_S), "the node never published"
                sub.undeclare()
            proc.send_signal(sig)
            out, err = proc.communicate(timeout=HANG_GUARD_S)
        finally:
            if proc.poll() is None:
                proc.kill()
        summary: dict[str, Any] = json.loads(out)
        name = signal.Signals(sig).name
        assert summary["interrupted"] is True and summary["stop_signal"] == name, summary
        assert (tmp / "bag" / "metadata.yaml").is_file(), "the bag was not closed"
        record = load_record(Path(summary["record"]) / "record.json")
        (label,) = [f for f in record.failures if f.code == "interrupted"]
        assert name in label.message and label.value == summary["ticks"], label
        return proc.returncode, (err + out).decode(errors="replace")
    return runner

def _drive_without_node(tmp: Path) -> tuple[int, str]:
    """The client (``drive_line``, what ``jacolab node --drive line`` calls) with no node on its
    port: it publishes nothing and says so once its wait for a subscriber runs out (0.5 s here,
    10 s from the command line)."""
    from jacolab.errors import JacolabError
    from jacolab.live.node import drive_line

    try:
        drive_line(port=_free_port(), duration_s=0.1, match_timeout_s=0.5)
    except JacolabError as e:
        return 2, str(e)
    return 0, "drove without a node"


NODE_CASES = [
    Case(NODE, "node-unknown-sim", "`--sim ur5`", 2, "the node simulates: panda",
         node_args("--sim", "ur5", "--duration", "1")),
    Case(NODE, "node-zero-duration", "`--duration 0`", 2, "must be in (0, 3600]",
         node_args("--duration", "0")),
    Case(NODE, "node-rate-too-high", "`--rate 5000`", 2, "must be in [1, 2000]",
         node_args("--duration", "1", "--rate", "5000")),
    Case(NODE, "node-unknown-controller", "`--controller foo`", 2, "Valid controllers: pinv",
         node_args("--duration", "1", "--controller", "foo")),
    Case(NODE, "node-bag-exists", "a `--bag` path that exists", 2, "never overwrites a bag",
         existing_bag),
    Case(NODE, "node-port-taken", "`--port` held by another listener on 127.0.0.1", 2,
         "port", taken_port),
    Case(NODE, "node-sigint", "SIGINT (Ctrl-C) to a running `jacolab node` (once it "
         "publishes): the bag closed, the record labelled interrupted, the summary printed", 130,
         "Interrupted after", mode="custom", runner=signal_running_node(signal.SIGINT)),
    Case(NODE, "node-sigterm", "SIGTERM to a running `jacolab node` (the same)", 143,
         "Terminated (SIGTERM) after", mode="custom",
         runner=signal_running_node(signal.SIGTERM)),
    Case(NODE, "node-drive-without-node", "`--drive line` with no node listening on its port "
         "(twists were put into nothing)", 2, "No node subscribes to cmd_vel", mode="api",
         runner=_drive_without_node),
]
