"""Catalogue rows for ``jacolab node`` (issue 20): its sim, duration, rate, controller, bag path
and port, each refused before the node opens a Zenoh session or a bag. Appended to
:data:`tests.catalogue_cases.CASES` (same Case machinery)."""

from __future__ import annotations

import socket
from collections.abc import Callable
from pathlib import Path

from tests.catalogue_cases import Case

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
]
