"""``jacolab node``: a singularity-aware Cartesian controller on the MuJoCo Panda, over Zenoh.

Loopback only: one Zenoh peer session listening on ``tcp/127.0.0.1:PORT`` with multicast and
gossip scouting **off** (:func:`zenoh_config`), no DDS, no rclpy. ROS 2-style key names, CDR
payloads of standard ROS 2 message types (``rosbags`` serializes them; byte-identical to rclpy's):

========================  ==================================  =========================
key                       type                                direction
========================  ==================================  =========================
``cmd_vel``               ``geometry_msgs/msg/Twist``         in: the tool twist (m/s, rad/s, world)
``joint_states``          ``sensor_msgs/msg/JointState``      out: measured q (rad), qd (rad/s)
``joint_commands``        ``std_msgs/msg/Float64MultiArray``  out: the clamped qd command (rad/s)
``singularity_status``    ``diagnostic_msgs/msg/DiagnosticStatus``  out: sigma_min, w, kappa,
                                                              mode, margin, rejected twists
========================  ==================================  =========================

Per control period at ``rate_hz`` (500 Hz default) against :class:`~jacolab.robot.mujoco_plant.
MujocoPlant`: take the twists received since the last period, then the timed controller tick
(:class:`jacolab.live.tick.ControllerTick`, bit-identical to :func:`jacolab.servo.control.
control`: measure, ``mj_jacSite`` Jacobian, SVD and law on the latest accepted twist, a clip to
each joint's velocity limit, send), then step, publish, and write every message (the received
twists too) to a ROS 2 bag (MCAP), streamed to disk. A twist that is not finite or whose linear
part exceeds :data:`MAX_LINEAR_MPS` or angular part :data:`MAX_ANGULAR_RAD_S` is **rejected and
counted**; the node keeps its last accepted command and says so in the status. ``duration_s``
bounds the run; Ctrl-C (SIGINT) or SIGTERM ends it at the next period (the bag is closed either
way, and the summary says ``interrupted`` and which signal). The record is ``jacolab monitor``'s
record of the bag's ``/joint_states`` (the joint trace MuJoCo reached).
"""

from __future__ import annotations

import collections
import contextlib
import dataclasses
import gc
import json
import math
import signal
import socket
import struct
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from jacolab.errors import SpecError, require_extra
from jacolab.live.cdr import CDR_LE, Float64ArrayCdr, JointStateCdr, diagnostic_status_cdr

DEFAULT_PORT = 7447
DEFAULT_RATE_HZ = 500.0
MAX_LINEAR_MPS = 2.0
"""Largest accepted |v| of a twist (m/s): twice the Panda's rated Cartesian speed (1.7 m/s)."""
MAX_ANGULAR_RAD_S = 5.0
"""Largest accepted |omega| of a twist (rad/s): above the Panda's 2.5 rad/s rated rotation."""
MATCH_TIMEOUT_S = 10.0
"""The client publishes only once Zenoh reports a subscriber matching its ``cmd_vel`` publisher
(what is put before Zenoh has routed the node's subscriber is dropped: 6 of the first 85 twists
with a fixed 0.3 s wait, more on a loaded machine); it gives up after this long (s)."""
KEYS = {"cmd_vel": "cmd_vel", "joint_states": "joint_states",
        "joint_commands": "joint_commands", "status": "singularity_status"}
TYPES = {"cmd_vel": "geometry_msgs/msg/Twist", "joint_states": "sensor_msgs/msg/JointState",
         "joint_commands": "std_msgs/msg/Float64MultiArray",
         "status": "diagnostic_msgs/msg/DiagnosticStatus"}


def import_zenoh() -> Any:
    """The ``zenoh`` module, or an error naming the ``live`` extra."""
    return require_extra("zenoh", "live", "jacolab node", "Zenoh, PyPI's eclipse-zenoh")


def zenoh_config(*, listen_port: int | None = None, connect_port: int | None = None) -> Any:
    """A peer config on loopback only: listen and/or connect on ``tcp/127.0.0.1:PORT``,
    multicast and gossip scouting off (no traffic beyond 127.0.0.1)."""
    zenoh = import_zenoh()
    conf = zenoh.Config()
    conf.insert_json5("mode", '"peer"')
    conf.insert_json5("scouting/multicast/enabled", "false")
    conf.insert_json5("scouting/gossip/enabled", "false")
    listen = [f"tcp/127.0.0.1:{listen_port}"] if listen_port is not None else []
    connect = [f"tcp/127.0.0.1:{connect_port}"] if connect_port is not None else []
    conf.insert_json5("listen/endpoints", json.dumps(listen))
    conf.insert_json5("connect/endpoints", json.dumps(connect))
    return conf


def check_port_free(port: int) -> None:
    """A SpecError (exit 2) naming ``port`` when 127.0.0.1:port cannot be bound."""
    if not 1 <= port <= 65535:
        raise SpecError(f"--port {port} is not a TCP port (1..65535).")
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        # as Zenoh binds: a port in TIME_WAIT after a finished node is free, a listener is not
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            probe.bind(("127.0.0.1", port))
        except OSError as exc:
            raise SpecError(
                f"Port {port} on 127.0.0.1 is taken ({exc.strerror}): another node or program "
                f"listens there. Stop it or give another --port.") from None


def typestore() -> Any:
    """rosbags' ROS 2 Humble type store (the standard message definitions)."""
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_HUMBLE)


def twist_bytes(ts: Any, linear: Any, angular: Any) -> bytes:
    """CDR bytes of a ``geometry_msgs/msg/Twist``."""
    vec, twist = ts.types["geometry_msgs/msg/Vector3"], ts.types["geometry_msgs/msg/Twist"]
    msg = twist(linear=vec(*map(float, linear)), angular=vec(*map(float, angular)))
    return bytes(ts.serialize_cdr(msg, TYPES["cmd_vel"]))


def check_twist(v: np.ndarray) -> str | None:
    """Why the twist ``[v; omega]`` is refused, or None when it is accepted."""
    values = [float(x) for x in v]
    if not all(math.isfinite(x) for x in values):
        return "not finite"
    linear, angular = math.hypot(*values[:3]), math.hypot(*values[3:])
    if linear > MAX_LINEAR_MPS:
        return f"|v| {linear:.3g} m/s > {MAX_LINEAR_MPS:g} m/s"
    if angular > MAX_ANGULAR_RAD_S:
        return f"|omega| {angular:.3g} rad/s > {MAX_ANGULAR_RAD_S:g} rad/s"
    return None


_TWIST_CDR_BYTES = 4 + 6 * 8
"""A little-endian CDR ``geometry_msgs/msg/Twist``: the encapsulation header, six float64."""


def parse_twist(ts: Any, data: bytes) -> tuple[np.ndarray, str | None]:
    """The twist ``[v; omega]`` in a ``cmd_vel`` payload and why it is refused (None: accepted).

    rosbags' own CDR layout (header ``00 01 00 00``, six float64) is read with ``struct``, what
    ``deserialize_cdr`` reads from it; any other payload goes through rosbags."""
    if len(data) == _TWIST_CDR_BYTES and data[:4] == CDR_LE:
        v = np.array(struct.unpack_from("<6d", data, 4), dtype=np.float64)
    else:
        try:
            msg = ts.deserialize_cdr(data, TYPES["cmd_vel"])
            v = np.array([msg.linear.x, msg.linear.y, msg.linear.z,
                          msg.angular.x, msg.angular.y, msg.angular.z], dtype=np.float64)
        except Exception:  # a payload that is no Twist
            return np.zeros(6), "not a CDR geometry_msgs/msg/Twist"
    return v, check_twist(v)


class _Inbox:
    """``cmd_vel`` payloads as they arrive, stamped: Zenoh's callback thread only appends to a
    deque (atomic under the GIL, no lock, no parsing), so it holds the GIL for microseconds
    and never contends with the controller; the node's thread takes them between ticks."""

    def __init__(self) -> None:
        self.queue: collections.deque[tuple[int, bytes]] = collections.deque()

    def on_sample(self, sample: Any) -> None:
        self.queue.append((time.time_ns(), sample.payload.to_bytes()))


@dataclass(frozen=True)
class NodeResult:
    """What a node run did (printed by the CLI as one JSON object)."""

    bag: str
    ticks: int
    rate_hz: float
    late_ticks: int
    tick_p50_us: float
    tick_p99_us: float
    twists_received: int
    twists_rejected: int
    interrupted: bool
    controller: str
    min_sigma_min: float
    record: str | None = None
    tick_max_us: float = math.nan
    tick_cpu_p50_us: float = math.nan
    """The tick's own CPU time (``time.thread_time_ns``): preemption does not inflate it."""
    tick_cpu_p99_us: float = math.nan
    stop_signal: str | None = None
    """``SIGINT`` or ``SIGTERM`` when a signal ended the run, else None."""


@contextlib.contextmanager
def _session(port: int) -> Iterator[Any]:
    zenoh = import_zenoh()
    try:
        session = zenoh.open(zenoh_config(listen_port=port))
    except zenoh.ZError as exc:
        raise SpecError(f"Port {port} on 127.0.0.1: Zenoh cannot listen there ({exc}).") from None
    try:
        yield session
    finally:
        session.close()


@contextlib.contextmanager
def _signals_stop(stop: threading.Event) -> Iterator[list[int]]:
    """In the main thread, for the whole run: SIGINT and SIGTERM set ``stop`` (and are listed)
    instead of raising, so the loop ends at the top of a control period, never inside a bag
    write, and a second Ctrl-C while the bag closes and the record is written is ignored.
    The previous handlers come back afterwards. Elsewhere (a thread): nothing changes."""
    received: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield received
        return

    def handler(signum: int, frame: object) -> None:
        received.append(signum)
        stop.set()

    old = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield received
    finally:
        for s, h in old.items():
            signal.signal(s, signal.SIG_DFL if h is None else h)


def node_lab() -> Any:
    """lab-panda-mujoco-servo, whose posture, controller parameters and physics the node uses."""
    from jacolab.spec.lab import load_lab

    lab = load_lab("lab-panda-mujoco-servo")
    assert lab.servo is not None
    return lab


def control_params(lab: Any = None) -> Any:
    """The node's controller parameters: its lab's ``[servo]`` table (``lab``: :func:`node_lab`,
    loaded when not given)."""
    from jacolab.servo.control import ControlParams

    return ControlParams.from_servo((lab or node_lab()).servo)


GC_EVERY_TICKS = 250
"""The loop runs with the automatic garbage collector off (a collection could land inside a
timed tick) and what setup built frozen (``gc.freeze``: never scanned again); it collects the
young generations itself about every this many ticks, after a period's work when at least
:data:`GC_SLACK_S` of the period is left, and after :data:`GC_FORCE_AFTER_TICKS` more ticks
whatever the slack (a machine so loaded that no period has slack still frees its garbage)."""
GC_SLACK_S = 0.0008
GC_FORCE_AFTER_TICKS = 1000


def run_node(
    *, sim: str = "panda", duration_s: float, bag: Path, controller: str = "dls-adaptive",
    rate_hz: float = DEFAULT_RATE_HZ, port: int = DEFAULT_PORT,
    stop: threading.Event | None = None, record: Path | None = None,
) -> NodeResult:
    """Run the node (module docstring) for ``duration_s`` (s) of wall time at ``rate_hz``.

    ``stop`` (set from another thread) ends it early like Ctrl-C. ``record``: a records folder
    to save the run's record in (:func:`write_node_record`; None: no record). Refuses an
    existing ``bag`` path, a taken port and an unknown sim or controller (SpecError, exit 2).
    Run in the main thread, SIGINT (Ctrl-C) and SIGTERM end it at the next control period
    (:attr:`NodeResult.stop_signal` names the signal); the bag is closed and the record written.
    """
    stop = stop if stop is not None else threading.Event()
    with _signals_stop(stop) as signals:
        result = _run_node(sim=sim, duration_s=duration_s, bag=bag, controller=controller,
                           rate_hz=rate_hz, port=port, stop=stop, record=record,
                           signals=signals)
    return result


def _run_node(
    *, sim: str, duration_s: float, bag: Path, controller: str, rate_hz: float, port: int,
    stop: threading.Event, record: Path | None, signals: list[int],
) -> NodeResult:
    from rosbags.rosbag2 import StoragePlugin, Writer

    from jacolab.live.tick import ControllerTick
    from jacolab.robot.engines import open_model
    from jacolab.robot.plant import open_plant
    from jacolab.robot.sources import PRESETS, resolve_urdf
    from jacolab.spec.servo import check_controller

    if sim != "panda":
        raise SpecError(f"--sim {sim!r} is not simulated; the node simulates: panda (MuJoCo).")
    check_controller(controller)
    if not (math.isfinite(duration_s) and 0 < duration_s <= 3600):
        raise SpecError(f"--duration {duration_s!r} s must be in (0, 3600].")
    if not (math.isfinite(rate_hz) and 1 <= rate_hz <= 2000):
        raise SpecError(f"--rate {rate_hz!r} Hz must be in [1, 2000].")
    bag = Path(bag)
    if bag.exists() or bag.is_symlink():
        raise SpecError(f"The bag path {bag} exists; jacolab node never overwrites a bag. Give a "
                        "new path (the bag is a folder rosbags creates).")
    check_port_free(port)
    preset = PRESETS["panda"]
    urdf = resolve_urdf(preset.urdf)
    lab = node_lab()
    params = control_params(lab)
    dt = 1.0 / rate_hz
    ts = typestore()
    inbox = _Inbox()
    received = rejected = 0
    reason: str | None = None
    with _session(port) as session, \
            open_plant("mujoco", urdf, preset.tool_link, time_step_s=dt,
                       gravity_mps2=lab.servo.gravity_mps2) as plant, \
            open_model("mujoco", urdf, preset.tool_link) as model, \
            Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        names = plant.joint_names
        plant.reset(start_posture(names, lab))
        tick = ControllerTick(plant, model, controller, params, plant.limits.velocity_rad_s)
        js_cdr = JointStateCdr(ts, names, "panda_link0")
        cmd_cdr = Float64ArrayCdr(ts, len(names))
        margin_text = f"{params.margin:g}"
        conns = {k: writer.add_connection("/" + KEYS[k], TYPES[k], typestore=ts) for k in KEYS}
        pubs = {k: session.declare_publisher(KEYS[k]) for k in ("joint_states",
                                                                "joint_commands", "status")}
        out_keys = [(pubs[k], conns[k]) for k in ("joint_states", "joint_commands", "status")]
        cmd_vel_conn = conns["cmd_vel"]
        queue = inbox.queue
        sub = session.declare_subscriber(KEYS["cmd_vel"], inbox.on_sample)
        n_ticks = max(1, round(duration_s * rate_hz))
        work_ns = np.zeros(n_ticks, dtype=np.int64)
        cpu_ns = np.zeros(n_ticks, dtype=np.int64)
        late = 0
        interrupted = False
        min_sigma = math.inf
        k = 0
        perf_ns, cpu_time_ns = time.perf_counter_ns, time.thread_time_ns
        clock, sleep = time.perf_counter, time.sleep
        raw: list[tuple[int, bytes]] = []
        gc.freeze()  # what setup built is never scanned again (until the run ends)
        next_gc = GC_EVERY_TICKS
        gc_was_enabled = gc.isenabled()
        gc.disable()
        t0_ns = time.time_ns()
        start = clock()
        try:
            with tick.errstate():
                for k in range(n_ticks):
                    if stop.is_set():
                        interrupted = True
                        break
                    # the period's input: the twists received since the last one (untimed)
                    while queue:
                        stamp, data = queue.popleft()
                        received += 1
                        raw.append((stamp, data))
                        v, why = parse_twist(ts, data)
                        if why is None:
                            tick.twist[:] = v
                        else:
                            rejected += 1
                            reason = why
                    # the controller tick (timed): measure, Jacobian, SVD + law, clip, command
                    c_begin = cpu_time_ns()
                    t_begin = perf_ns()
                    tick.run()
                    t_end = perf_ns()
                    c_end = cpu_time_ns()
                    work_ns[k] = t_end - t_begin
                    cpu_ns[k] = c_end - c_begin
                    # outside the tick: the plant's step, the status, publishing, the bag
                    tick.measure_rates()
                    plant.step()
                    s_min = tick.s_min
                    min_sigma = min(min_sigma, s_min)
                    sigma = tick.sigma.tolist()
                    kappa = math.inf if tick.kappa is None else tick.kappa  # rcond cut
                    stamp_ns = t0_ns + round(k * dt * 1e9)
                    status = diagnostic_status_cdr(
                        0 if tick.status == "pinv" else 1, "jacolab/singularity",
                        f"{tick.status}; rejected twists: {rejected}"
                        + (f" (last: {reason}; keeping the last accepted command)"
                           if reason else ""),
                        "mujoco-panda",
                        [("sigma_min", f"{s_min:.6g}"), ("w", f"{math.prod(sigma):.6g}"),
                         ("kappa", f"{kappa:.6g}"), ("mode", str(tick.status)),
                         ("margin", margin_text), ("rejected", str(rejected))])
                    payloads = (js_cdr.encode(stamp_ns, tick.q, tick.qd),
                                cmd_cdr.encode(tick.sent), status)
                    for (pub, conn), data in zip(out_keys, payloads, strict=True):
                        pub.put(data)
                        writer.write(conn, stamp_ns, data)
                    for stamp, data in raw:
                        writer.write(cmd_vel_conn, stamp, data)
                    raw.clear()
                    deadline = start + (k + 1) * dt
                    now = clock()
                    if k >= next_gc and (deadline - now > GC_SLACK_S
                                         or k >= next_gc + GC_FORCE_AFTER_TICKS):
                        gc.collect(1)
                        next_gc = k + GC_EVERY_TICKS
                        now = clock()
                    if now > deadline:
                        late += 1
                    else:
                        sleep(deadline - now)
                else:
                    k = n_ticks
        except KeyboardInterrupt:  # run outside the main thread (no handler): still clean
            interrupted = True
        finally:
            sub.undeclare()
            if gc_was_enabled:
                gc.enable()
            gc.unfreeze()
        ticks = k
    samples = work_ns[:max(ticks, 1)]
    cpu = cpu_ns[:max(ticks, 1)]
    stop_signal = signal.Signals(signals[0]).name if signals else None
    result = NodeResult(
        bag=str(bag), ticks=ticks, rate_hz=rate_hz, late_ticks=late,
        tick_p50_us=float(np.percentile(samples, 50)) / 1e3,
        tick_p99_us=float(np.percentile(samples, 99)) / 1e3,
        twists_received=received, twists_rejected=rejected, interrupted=interrupted,
        controller=controller, min_sigma_min=min_sigma,
        tick_max_us=float(samples.max()) / 1e3,
        tick_cpu_p50_us=float(np.percentile(cpu, 50)) / 1e3,
        tick_cpu_p99_us=float(np.percentile(cpu, 99)) / 1e3, stop_signal=stop_signal)
    if record is None or ticks < 2:
        return result
    saved = write_node_record(result, samples, record, requested_ticks=n_ticks, cpu_ns=cpu)
    return dataclasses.replace(result, record=str(saved))


TICK_MEASURED = ("the node's controller tick: measure q + mj_jacSite Jacobian + SVD and the "
                 "controller + clip + command (perf_counter_ns; cpu_*: thread_time_ns); taking "
                 "the received twists, reading qd for joint_states, the plant's step, the "
                 "status, publishing and the bag write are outside it")


def write_node_record(result: NodeResult, tick_ns: np.ndarray, out: Path, *,
                      requested_ticks: int, cpu_ns: np.ndarray | None = None) -> Path:
    """Save ``jacolab monitor``'s record of the node's bag under ``out`` with the node's tick
    timing as its ``latency`` (budget one control period) and, when Ctrl-C or the stop event
    ended the run, an ``evaluation/interrupted`` failure label. Returns the record folder."""
    from jacolab.record.io import save_record
    from jacolab.record.models import FailureLabel
    from jacolab.run.assemble import latency_failures, latency_summary
    from jacolab.run.events import failures_note
    from jacolab.run.motion_lab import run_motion

    rec = run_motion(result.bag, robot="panda", out=None, name="node-panda",
                     command="jacolab node")
    latency = latency_summary(np.asarray(tick_ns, dtype=np.int64), 1.0 / result.rate_hz,
                              TICK_MEASURED, late_ticks=result.late_ticks,
                              cpu_ns=None if cpu_ns is None else np.asarray(cpu_ns, np.int64))
    failures = [f for f in rec.failures if f.code != "latency_over_budget"]
    failures += latency_failures(latency)
    if result.interrupted:
        stopped_by = {"SIGINT": "SIGINT, Ctrl-C", "SIGTERM": "SIGTERM"}.get(
            result.stop_signal or "", "its stop event")
        failures.append(FailureLabel(
            category="evaluation", code="interrupted",
            message=f"The node was stopped ({stopped_by}) after {result.ticks} of "
            f"{requested_ticks} ticks ({result.ticks / result.rate_hz:.3g} of "
            f"{requested_ticks / result.rate_hz:.3g} s); the record covers only those.",
            value=float(result.ticks), quantity="ticks"))
    rec = rec.model_copy(update={"latency": latency, "failures": failures,
                                 "failures_note": failures_note(failures)})
    return save_record(rec, Path(out)).parent


def drive_line(
    *, port: int = DEFAULT_PORT, duration_s: float = 2.0, speed_mps: float = 0.1,
    direction: tuple[float, float, float] | None = None, rate_hz: float = 100.0,
    extra: list[bytes] | None = None, match_timeout_s: float = MATCH_TIMEOUT_S,
) -> int:
    """The client: publish a constant ``cmd_vel`` twist along a line for ``duration_s`` (s).

    ``direction`` (world, normalised) defaults to the node's outward line: from the Panda's
    shoulder pivot to its tool at the node's start posture, which straightens the elbow.
    ``extra`` payloads are published first (the tests send a NaN twist). Returns the number of
    twists sent. Connects to ``tcp/127.0.0.1:port``, scouting off, and publishes nothing until
    the node's subscriber matches (a SpecError after ``match_timeout_s`` s without one).
    """
    zenoh = import_zenoh()
    d = np.array(direction if direction is not None else outward_direction(), dtype=np.float64)
    d /= np.linalg.norm(d)
    ts = typestore()
    payload = twist_bytes(ts, d * speed_mps, (0.0, 0.0, 0.0))
    session = zenoh.open(zenoh_config(connect_port=port))
    sent = 0
    try:
        pub = session.declare_publisher(KEYS["cmd_vel"])
        waited = time.perf_counter() + match_timeout_s
        while not pub.matching_status.matching:  # the route to the node's subscriber
            if time.perf_counter() > waited:
                raise SpecError(
                    f"No node subscribes to {KEYS['cmd_vel']} on tcp/127.0.0.1:{port} (waited "
                    f"{match_timeout_s:g} s): start `jacolab node --sim panda` first, or give "
                    "the --port it listens on.")
            time.sleep(0.005)
        for data in extra or []:
            pub.put(data)
            sent += 1
        end = time.perf_counter() + duration_s
        while time.perf_counter() < end:
            pub.put(payload)
            sent += 1
            time.sleep(1.0 / rate_hz)
        pub.put(twist_bytes(ts, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)))  # stop
        sent += 1
    finally:
        session.close()
    return sent


def start_posture(names: list[str], lab: Any = None) -> np.ndarray:
    """The node's start: its lab's posture (``lab``: :func:`node_lab`, loaded when not given),
    the lab's elbow joint at its elbow_from_deg."""
    from jacolab.robot.sources import PRESETS

    lab = lab or node_lab()
    elbow = lab.elbow_joint or PRESETS[lab.robot].elbow_joint  # a preset lab names none itself
    posture = lab.posture_rad if isinstance(lab.posture_rad, dict) else {}
    return np.array([math.radians(lab.elbow_from_deg or 0.0) if n == elbow
                     else float(posture.get(n, 0.0)) for n in names])


def outward_direction() -> tuple[float, float, float]:
    """Shoulder pivot -> tool at the node's start posture (world): the servo lab's own outward
    line (:func:`jacolab.run.servo_lab.outward_line`)."""
    from jacolab.robot.plant import open_plant
    from jacolab.robot.sources import PRESETS, resolve_urdf
    from jacolab.run.servo_lab import outward_line

    lab = node_lab()
    preset = PRESETS["panda"]
    with open_plant("mujoco", resolve_urdf(preset.urdf), preset.tool_link,
                    time_step_s=1.0 / DEFAULT_RATE_HZ,
                    gravity_mps2=lab.servo.gravity_mps2) as plant:
        plant.reset(start_posture(plant.joint_names, lab))
        d = outward_line(plant)
    return (float(d[0]), float(d[1]), float(d[2]))
