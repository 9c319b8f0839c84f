"""jacolab node over real Zenoh sessions on 127.0.0.1 (scouting off): no mocks of the transport."""

from __future__ import annotations

import json
import math
import socket
import sys
import threading
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from jacolab.cli.app import app
from jacolab.errors import MissingExtraError, SpecError
from jacolab.live.node import (
    NodeResult,
    drive_line,
    run_node,
    twist_bytes,
    typestore,
    zenoh_config,
)
from jacolab.record.io import load_record
from jacolab.record.validate import validate_file
from jacolab.run.motion_lab import run_motion
from tests.run.cli_runner import CliRunner


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_the_config_is_loopback_only_with_scouting_off() -> None:
    text = str(zenoh_config(listen_port=7447))
    for fragment in ('"tcp/127.0.0.1:7447"',):
        assert fragment in text.replace(" ", "")
    conf = json.loads(zenoh_config(connect_port=9).get_json("scouting"))
    assert conf["multicast"]["enabled"] is False and conf["gossip"]["enabled"] is False


@pytest.fixture(scope="module")
def node_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[NodeResult, Path, int]:
    bag = tmp_path_factory.mktemp("node") / "bag"
    port = free_port()
    ts = typestore()
    bad = [twist_bytes(ts, (math.nan, 0.0, 0.0), (0.0, 0.0, 0.0)),
           twist_bytes(ts, (50.0, 0.0, 0.0), (0.0, 0.0, 0.0)), b"not a twist"]
    out: dict[str, NodeResult] = {}
    node = threading.Thread(target=lambda: out.setdefault(
        "r", run_node(duration_s=1.5, bag=bag, port=port)))
    node.start()  # drive_line waits until the node's subscriber matches: no sleep, no race
    sent = drive_line(port=port, duration_s=0.8, extra=bad)
    node.join(timeout=30)
    return out["r"], bag, sent


def test_the_node_runs_rejects_bad_twists_and_writes_a_bag(
        node_run: tuple[NodeResult, Path, int]) -> None:
    result, bag, sent = node_run
    assert result.ticks == 750 and not result.interrupted
    assert result.twists_rejected == 3  # NaN, 50 m/s, garbage
    assert 0 < result.twists_received <= sent
    assert (bag / "metadata.yaml").is_file()


def test_jacolab_monitor_reads_the_nodes_bag(node_run: tuple[NodeResult, Path, int]) -> None:
    _, bag, _ = node_run
    record = run_motion(bag, robot="panda", out=None)
    q = np.array(record.traces.q_rad)
    assert q.shape == (750, 7)
    elbow = np.array(record.traces.elbow_deg)
    assert elbow[-1] > elbow[0] + 1.0  # the line command straightened the elbow


def test_an_existing_bag_path_is_refused(tmp_path: Path) -> None:
    (tmp_path / "bag").mkdir()
    with pytest.raises(SpecError, match="exists"):
        run_node(duration_s=0.1, bag=tmp_path / "bag", port=free_port())


def test_a_taken_port_exits_2_naming_it(tmp_path: Path) -> None:
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        result = CliRunner().invoke(app, ["node", "--duration", "0.1", "--bag",
                                          str(tmp_path / "b"), "--port", str(port)])
    assert result.exit_code == 2, result.output
    assert f"Port {port}" in result.output
    assert not (tmp_path / "b").exists()


class StopAfter(threading.Event):
    """A stop event that is set from the ``n``-th look on: the node stops after ``n - 1``
    control periods whatever the machine's load (no race with the node's start-up)."""

    def __init__(self, n: int) -> None:
        super().__init__()
        self.looks, self.n = 0, n

    def is_set(self) -> bool:
        self.looks += 1
        return self.looks >= self.n or super().is_set()


def test_a_stop_closes_the_bag_and_says_interrupted(tmp_path: Path) -> None:
    stop = StopAfter(150)
    result = run_node(duration_s=30.0, bag=tmp_path / "bag", port=free_port(), stop=stop)
    assert result.interrupted and result.ticks == 149 and result.stop_signal is None
    assert (tmp_path / "bag" / "metadata.yaml").is_file()


def test_without_zenoh_the_message_names_the_live_extra(
        monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setitem(sys.modules, "zenoh", None)
    with pytest.raises(MissingExtraError, match=r"pip install 'jacolab\[live\]'"):
        run_node(duration_s=0.1, bag=tmp_path / "bag", port=free_port())


def _check_node_record(folder: Path, result: NodeResult) -> Any:
    checked = validate_file(folder / "record.json")
    assert checked.ok and checked.problems == [], checked.problems
    record = load_record(folder / "record.json")
    lat = record.latency
    assert lat.measured.startswith("the node's controller tick")
    assert lat.n_samples == result.ticks and lat.budget_s == pytest.approx(1.0 / result.rate_hz)
    assert lat.p50_s == pytest.approx(result.tick_p50_us * 1e-6)
    assert lat.p50_s <= lat.p95_s <= lat.max_s and 0 <= lat.over_budget <= result.ticks
    assert len(record.traces.q_rad) == result.ticks  # the joint trace MuJoCo reached
    return record


def test_a_driven_run_writes_a_valid_record_with_the_tick_timing(tmp_path: Path) -> None:
    port = free_port()
    out: dict[str, NodeResult] = {}
    node = threading.Thread(target=lambda: out.setdefault("r", run_node(
        duration_s=1.0, bag=tmp_path / "bag", port=port, record=tmp_path / "records")))
    node.start()
    drive_line(port=port, duration_s=0.5)
    node.join(timeout=60)
    result = out["r"]
    assert result.record is not None and not result.interrupted
    record = _check_node_record(Path(result.record), result)
    assert record.lab == "node-panda" and record.kind == "motion"
    assert "interrupted" not in [f.code for f in record.failures]
    assert record.motion is not None and record.motion.n_ticks == result.ticks


def test_a_stopped_run_records_that_it_was_interrupted(tmp_path: Path) -> None:
    result = run_node(duration_s=30.0, bag=tmp_path / "bag", port=free_port(),
                      stop=StopAfter(200), record=tmp_path / "records")
    assert result.interrupted and result.record is not None
    record = _check_node_record(Path(result.record), result)
    (label,) = [f for f in record.failures if f.code == "interrupted"]
    assert label.category == "evaluation" and label.value == result.ticks
    assert f"after {result.ticks} of 15000 ticks" in label.message


def test_the_cli_writes_a_record_unless_no_record(tmp_path: Path) -> None:
    for flags, expect in ((["--record", str(tmp_path / "recs")], True), (["--no-record"], False)):
        bag = tmp_path / f"bag{expect}"
        result = CliRunner().invoke(app, ["node", "--duration", "0.2", "--bag", str(bag),
                                          "--port", str(free_port()), *flags])
        assert result.exit_code == 0, result.output
        summary = json.loads(result.output)
        assert (summary["record"] is not None) == expect
    assert len(list((tmp_path / "recs" / "node-panda").glob("*/record.json"))) == 1
