"""jacolab monitor on real files: a UR5 motion written as a ROS 2 bag (sqlite3, MCAP), CSV, .npz
and .npy gives the same record traces as the lab that generated it; every bad input is refused
or labelled; reproduce reruns from the file and refuses a changed one."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from jacolab.api import run_lab
from jacolab.cli.app import app
from jacolab.compare.pair import TIMING_FAILURE_CODES
from jacolab.errors import MotionError
from jacolab.record.io import load_record
from jacolab.record.models import RECORD_FILE, EvidenceRecord
from jacolab.rerun.reproduce import reproduce
from jacolab.run.motion_files import gap_labels, limit_labels, read_motion
from jacolab.run.motion_lab import run_motion
from tests.run.cli_runner import CliRunner
from tests.text import prose

runner = CliRunner()
GRIPPER = "robotiq_finger_joint"
T0_NS = 1_700_000_000_123_456_789  # a real-looking epoch stamp: times are taken relative to it


def _invoke(*args: str):
    result = runner.invoke(app, list(args))
    print(result.output)
    return result


@pytest.fixture(scope="module")
def lab() -> EvidenceRecord:
    """A short lab-ur5 sweep: the reference the recorded motions must reproduce."""
    return run_lab("lab-ur5", out=None, plots=False, duration_s=0.3)


def _tq(record: EvidenceRecord) -> tuple[np.ndarray, np.ndarray, list[str]]:
    return (np.array(record.traces.t_s), np.array(record.traces.q_rad),
            list(record.robot.joint_names))


def write_bag(folder: Path, t_s: np.ndarray, q: np.ndarray, names: list[str], *,
              storage: str = "sqlite3", topic: str = "/joint_states", seed: int = 0) -> Path:
    """A ROS 2 bag of JointState messages, written with rosbags' own writer: each message lists
    the arm joints in a different (shuffled) order, plus a gripper joint that is not on the arm."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    js, header, stamp = (ts.types[n] for n in ("sensor_msgs/msg/JointState",
                                               "std_msgs/msg/Header",
                                               "builtin_interfaces/msg/Time"))
    rng = np.random.default_rng(seed)
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    empty = np.zeros(0, dtype=np.float64)
    with Writer(folder, version=9, storage_plugin=plugin) as writer:
        conn = writer.add_connection(topic, "sensor_msgs/msg/JointState", typestore=ts)
        for k in range(t_s.shape[0]):
            ns = T0_NS + round(t_s[k] * 1e9)
            order = rng.permutation(len(names) + 1)
            listed = [*names, GRIPPER]
            values = [*q[k], 0.02]
            msg = js(header=header(stamp=stamp(sec=ns // 10**9, nanosec=ns % 10**9),
                                   frame_id="base_link"),
                     name=[listed[i] for i in order],
                     position=np.array([values[i] for i in order], dtype=np.float64),
                     velocity=empty, effort=empty)
            writer.write(conn, ns, ts.serialize_cdr(msg, "sensor_msgs/msg/JointState"))
    return folder


def write_csv(path: Path, t_s: np.ndarray | None, q: np.ndarray, names: list[str]) -> Path:
    header = ([] if t_s is None else ["t"]) + names
    lines = [",".join(header)]
    for k in range(q.shape[0]):
        row = ([] if t_s is None else [t_s[k]]) + list(q[k])
        lines.append(",".join(repr(float(x)) for x in row))
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def _assert_same_traces(a: EvidenceRecord, b: EvidenceRecord, tol: float = 1e-12) -> float:
    """Largest absolute difference over every numeric trace column; assert it is <= tol."""
    worst = 0.0
    ta, tb = a.traces, b.traces
    pairs = [(ta.t_s, tb.t_s), (ta.q_rad, tb.q_rad), (ta.elbow_deg, tb.elbow_deg)]
    for kind in ta.kinds:
        ka, kb = ta.kinds[kind], tb.kinds[kind]
        pairs += [(ka.sigma, kb.sigma), (ka.sigma_min, kb.sigma_min), (ka.w, kb.w),
                  (ka.u_min, kb.u_min), (ka.rank, kb.rank)]
        assert ka.saturated == kb.saturated
        assert [x is None for x in ka.kappa] == [x is None for x in kb.kappa]
    for x, y in pairs:
        worst = max(worst, float(np.max(np.abs(np.array(x, float) - np.array(y, float)))))
    assert worst <= tol
    return worst


@pytest.mark.parametrize("fmt", ["rosbag2-sqlite3", "rosbag2-mcap", "csv", "npz", "npy"])
def test_recorded_lab_motion_gives_the_lab_traces(fmt: str, lab: EvidenceRecord,
                                                  tmp_path: Path) -> None:
    t, q, names = _tq(lab)
    if fmt.startswith("rosbag2"):
        path = write_bag(tmp_path / "ur5_bag", t, q, names, storage=fmt.split("-")[1])
    elif fmt == "csv":
        path = write_csv(tmp_path / "ur5.csv", t, q[:, ::-1], names[::-1])  # columns reordered
    elif fmt == "npz":
        path = tmp_path / "ur5.npz"
        cols = [*names[::-1], GRIPPER]
        np.savez(path, t=t, q=np.column_stack([q[:, ::-1], np.zeros(len(t))]),
                 joint_names=np.array(cols))
    else:
        path = tmp_path / "ur5.npy"
        dtype = [("t", "f8"), *((n, "f8") for n in names[::-1])]
        arr = np.empty(len(t), dtype=dtype)
        arr["t"] = t
        for j, n in enumerate(names):
            arr[n] = q[:, j]
        np.save(path, arr)
    rec = run_motion(path, robot="ur5", out=None)
    diff = _assert_same_traces(lab, rec)
    print(f"{fmt}: max trace difference vs lab-ur5 = {diff:.3g}")
    assert rec.lab == path.stem
    assert rec.motion is not None and rec.motion.format == fmt
    assert rec.motion.n_ticks == len(t) and rec.motion.duration_s == pytest.approx(t[-1])
    assert rec.motion.rate_hz == pytest.approx(lab.config.rate_hz)
    if fmt.startswith("rosbag2") or fmt == "npz":
        assert rec.motion.ignored_joints == [GRIPPER]
    # the same crossings, outcomes and failure labels as the lab
    assert [(e.kind, e.threshold, e.direction, e.tick) for e in rec.events] == \
        [(e.kind, e.threshold, e.direction, e.tick) for e in lab.events]
    # but for the wall-clock ones: a loaded machine (a parallel test run) can push either run's
    # per-tick latency over its budget
    assert {f.code for f in rec.failures} - TIMING_FAILURE_CODES == \
        {f.code for f in lab.failures} - TIMING_FAILURE_CODES


def test_monitor_cli_prints_the_run_summary_and_reproduces(lab: EvidenceRecord, tmp_path: Path,
                                                           monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    t, q, names = _tq(lab)
    write_bag(Path("ur5_mcap"), t, q, names, storage="mcap")
    result = _invoke("monitor", "ur5_mcap", "--robot", "ur5", "--no-plots", "--out", "records")
    assert result.exit_code == 0
    for line in ("first downward crossing", "Extremes over the run", "Failure labels",
                 "Per-tick latency", "Closest approach to a joint position limit"):
        assert line in result.output
    [saved] = Path("records").rglob(RECORD_FILE)
    stored = load_record(saved)
    assert stored.motion is not None and stored.motion.path == "ur5_mcap"
    again = reproduce(saved, save=False)
    assert again.exit_code == 0 and again.new.motion == stored.motion
    # the file changes: reproduce refuses and names both hashes
    t2 = t.copy()
    q2 = q.copy()
    q2[5, 0] += 1e-3
    import shutil

    shutil.rmtree("ur5_mcap")
    write_bag(Path("ur5_mcap"), t2, q2, names, storage="mcap")
    result = _invoke("reproduce", str(saved), "--no-save")
    assert result.exit_code == 2
    assert stored.motion.sha256 in result.output.replace("\n", "")
    from jacolab.run.motion_files import motion_sha256

    assert motion_sha256(Path("ur5_mcap")) in result.output.replace("\n", "")


def test_a_motion_record_reproduces_from_another_folder(lab: EvidenceRecord, tmp_path: Path,
                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    """motion.path is relative to the folder the record was made in; reproduce also looks from
    the folder holding the records folder, and the path is where, not what (sha256 decides)."""
    made = tmp_path / "project"
    made.mkdir()
    monkeypatch.chdir(made)
    t, q, names = _tq(lab)
    write_csv(Path("ur5.csv"), t, q, names)
    assert _invoke("monitor", "ur5.csv", "--robot", "ur5", "--no-plots").exit_code == 0
    [saved] = Path("records").rglob(RECORD_FILE)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    again = reproduce(made / saved, save=False)
    assert again.exit_code == 0, again.comparison.differing
    assert again.new.motion is not None and again.new.motion.path != "ur5.csv"
    (made / "ur5.csv").unlink()
    result = _invoke("reproduce", str(made / saved), "--no-save")
    assert result.exit_code == 2
    assert f"not found from {elsewhere} or from {made}" in prose(result.output)


def test_monitor_cli_needs_an_arm(tmp_path: Path) -> None:
    result = _invoke("monitor", str(tmp_path / "x.csv"))
    assert result.exit_code == 2 and "--robot" in result.output


# ---- bad input: each one a clear error (exit 2) or a label --------------------------------------

NAMES = ["a", "b"]


def _csv(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "m.csv"
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize(("text", "needle"), [
    ("t,a,b\n0,0,0\n0.1,0,0\n0.1,0,0\n", "repeats"),
    ("t,a,b\n0,0,0\n0.2,0,0\n0.1,0,0\n", "goes backwards"),
    ("t,a,b\n0,0,0\n0.1,nan,0\n", "NaN"),
    ("t,a,b\n0,0,0\n", "1 sample(s)"),
    ("t,a\n0,0\n0.1,0\n", "lacks the arm joint(s) b"),
    ("t,a,b\n0,0,zero\n0.1,0,0\n", "not a number"),
    ("t,a,b\n0,0\n", "has 2 values"),
    ("", "empty"),
])
def test_bad_csv_is_refused_naming_the_problem(tmp_path: Path, text: str, needle: str) -> None:
    with pytest.raises(MotionError, match=None) as err:
        read_motion(_csv(tmp_path, text), NAMES)
    print(err.value)
    assert needle in str(err.value)
    assert err.value.exit_code == 2


def test_rate_is_needed_without_times_and_refused_with_them(tmp_path: Path) -> None:
    path = _csv(tmp_path, "a,b\n0,0\n1,1\n2,2\n")
    with pytest.raises(MotionError, match="--rate"):
        read_motion(path, NAMES)
    motion = read_motion(path, NAMES, rate_hz=4.0)
    assert motion.t_s.tolist() == [0.0, 0.25, 0.5] and motion.source.time_source == "--rate"
    with pytest.raises(MotionError, match="Drop --rate"):
        read_motion(_csv(tmp_path, "t,a,b\n0,0,0\n1,1,1\n"), NAMES, rate_hz=4.0)


@pytest.mark.parametrize("name", ["t", "t_s", "time", "Time", "time_s"])
def test_a_time_column_is_found_by_any_of_its_usual_names(tmp_path: Path, name: str) -> None:
    motion = read_motion(_csv(tmp_path, f"a,{name},b\n0,0.5,0\n1,0.75,1\n"), NAMES)
    assert motion.t_s.tolist() == [0.0, 0.25]  # from the first sample, in seconds
    assert motion.q_rad.tolist() == [[0.0, 0.0], [1.0, 1.0]]
    assert motion.source.time_source == f"{name} column (s)"


@pytest.mark.parametrize(("name", "text"), [
    ("spreadsheet byte-order mark", "\ufefftime,a,b\r\n0,0,0\r\n0.5,1,1\r\n"),
    ("semicolons", "time;a;b\n0;0;0\n0.5;1;1\n"),
    ("tabs", "time\ta\tb\n0\t0\t0\n0.5\t1\t1\n"),
])
def test_spreadsheet_csv_dialects_read_the_same(tmp_path: Path, name: str, text: str) -> None:
    path = tmp_path / "m.csv"
    path.write_bytes(text.encode("utf-8"))
    motion = read_motion(path, NAMES)
    assert motion.t_s.tolist() == [0.0, 0.5], name
    assert motion.q_rad.tolist() == [[0.0, 0.0], [1.0, 1.0]], name


def test_decimal_commas_are_refused_with_what_to_write(tmp_path: Path) -> None:
    with pytest.raises(MotionError) as err:
        read_motion(_csv(tmp_path, "t;a;b\n0;0;0\n0,5;1,5;1\n"), NAMES)
    assert "write numbers with a decimal point (1.5, not 1,5)" in str(err.value)


def test_two_time_columns_or_none_are_refused_naming_the_names(tmp_path: Path) -> None:
    with pytest.raises(MotionError) as err:
        read_motion(_csv(tmp_path, "t,time,a,b\n0,0,0,0\n1,1,1,1\n"), NAMES)
    assert "2 time columns (t, time); keep one" in str(err.value)
    with pytest.raises(MotionError) as err:
        read_motion(_csv(tmp_path, "timestamp,a,b\n0,0,0\n1,1,1\n"), NAMES)
    text = str(err.value)
    assert "no time column or array (named t, t_s, time, time_s, in seconds)" in text
    with pytest.raises(MotionError) as err:
        read_motion(_csv(tmp_path, "t,q0,q1\n0,0,0\n1,1,1\n"), NAMES)
    assert "lacks the arm joint(s) a, b; it has q0, q1" in str(err.value)
    assert "matched by joint name: rename them" in str(err.value)


def test_unknown_missing_and_shapeless_files(tmp_path: Path) -> None:
    with pytest.raises(MotionError, match="does not exist"):
        read_motion(tmp_path / "nope.csv", NAMES)
    (tmp_path / "m.txt").write_text("x")
    with pytest.raises(MotionError, match="Unknown motion file type"):
        read_motion(tmp_path / "m.txt", NAMES)
    np.save(tmp_path / "m.npy", np.zeros((4, 3)))
    with pytest.raises(MotionError, match="plain array of shape"):
        read_motion(tmp_path / "m.npy", NAMES, rate_hz=10)
    np.savez(tmp_path / "m.npz", q=np.zeros((4, 2)))
    with pytest.raises(MotionError, match="joint_names"):
        read_motion(tmp_path / "m.npz", NAMES)


def test_bag_problems_are_named(tmp_path: Path) -> None:
    t = np.arange(4) * 0.01
    q = np.zeros((4, 2))
    bag = write_bag(tmp_path / "bag", t, q, NAMES)
    with pytest.raises(MotionError, match=r"no topic '/other'.*joint_states"):
        read_motion(bag, NAMES, topic="/other")
    with pytest.raises(MotionError, match=r"lacks the arm joint.*c"):
        read_motion(bag, [*NAMES, "c"])
    with pytest.raises(MotionError, match="Drop --rate"):
        read_motion(bag, NAMES, rate_hz=100)
    motion = read_motion(next(bag.glob("*.db3")), NAMES)  # the storage file also names the bag
    assert motion.source.path.endswith("bag") and motion.source.time_source == "header.stamp"
    dup = write_bag(tmp_path / "dup", np.array([0, 0.01, 0.01]), np.zeros((3, 2)), NAMES)
    with pytest.raises(MotionError, match=r"sample 2 .* repeats"):
        read_motion(dup, NAMES)


def test_joints_outside_limits_and_gaps_are_labelled(lab: EvidenceRecord, tmp_path: Path) -> None:
    t, q, names = _tq(lab)
    t = t.copy()
    q = q.copy()
    e = names.index("elbow_joint")
    upper = lab.robot.upper_rad[e]
    q[40:45, e] = upper + 0.1  # outside the URDF limit for 5 ticks
    t[200:] += 0.01  # one 11 ms step among 1 ms steps
    rec = run_motion(write_csv(tmp_path / "bad.csv", t, q, names), robot="ur5", out=None)
    [state] = [f for f in rec.failures if f.code == "joint_outside_limits"]
    assert state.category == "state" and state.tick == 40
    assert "elbow_joint" in state.message and "5 tick(s)" in state.message
    [gap] = [f for f in rec.failures if f.code == "sample_gap"]
    assert gap.tick == 200 and gap.category == "perception"
    rec_loose = run_motion(tmp_path / "bad.csv", robot="ur5", out=None, max_gap_factor=20)
    assert not [f for f in rec_loose.failures if f.code == "sample_gap"]


def test_label_functions_directly() -> None:
    t = np.array([0.0, 0.1, 0.2, 0.6, 0.7])
    [gap] = gap_labels(t, 3.0)
    assert gap.tick == 3 and "1 step(s)" in gap.message
    assert gap_labels(t, 5.0) == []
    q = np.array([[0.0, 5.0], [2.0, 5.0]])
    labels = limit_labels(q, ["a", "b"], np.array([-1.0, 0.0]), np.array([1.0, 0.0]), t[:2])
    assert [lb.tick for lb in labels] == [1]  # b: lower == upper, no position limit
    assert "a is 2 at tick 1" in labels[0].message
    assert "degrees" not in labels[0].message  # 2 rad is a plausible angle, only out of range
    in_degrees = np.array([[0.0, 0.0], [45.0, 0.0]])  # 45 deg = 0.785 rad: inside [-1, 1]
    [label] = limit_labels(in_degrees, ["a", "b"], np.array([-1.0, 0.0]), np.array([1.0, 0.0]),
                           t[:2])
    assert "the file probably holds degrees, and jacolab reads radians" in label.message


def test_bad_gap_factor_is_refused(tmp_path: Path) -> None:
    path = _csv(tmp_path, "t,a,b\n0,0,0\n1,1,1\n")
    with pytest.raises(MotionError, match="max-gap-factor"):
        run_motion(path, robot="ur5", max_gap_factor=0.5, out=None)


def test_record_without_motion_still_loads(lab: EvidenceRecord) -> None:
    data = json.loads(lab.model_dump_json())
    data.pop("motion")
    assert EvidenceRecord.model_validate(data).motion is None


def test_limit_distance_per_tick_matches_a_plain_loop(lab: EvidenceRecord, tmp_path: Path) -> None:
    t, q, names = _tq(lab)
    rec = run_motion(write_csv(tmp_path / "m.csv", t, q, names), robot="ur5", out=None)
    lo, hi = np.array(lab.robot.lower_rad), np.array(lab.robot.upper_rad)
    assert rec.joint_limits is not None
    dist, joint = rec.joint_limits.distance, rec.joint_limits.joint
    assert len(dist) == len(joint) == len(t)
    for k in (0, 17, len(t) - 1):
        per_joint = [min(q[k, j] - lo[j], hi[j] - q[k, j]) for j in range(len(names))]
        assert dist[k] == pytest.approx(min(per_joint), abs=1e-15)
        assert joint[k] == int(np.argmin(per_joint))
    a = rec.joint_limits.closest
    assert a.distance == min(dist) and a.tick == int(np.argmin(dist))
    assert a.t_s == rec.traces.t_s[a.tick] and a.joint == names[joint[a.tick]]


def test_a_motion_above_the_tick_cap_is_refused_before_the_loop(tmp_path: Path) -> None:
    names = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
             "wrist_2_joint", "wrist_3_joint"]
    rows = "".join(f"{k * 0.001},0,-1,1.2,-1,1.5,0\n" for k in range(40))
    path = _csv(tmp_path, "t," + ",".join(names) + "\n" + rows)
    with pytest.raises(MotionError, match=r"40 samples, above the cap of 30 ticks.*--max-ticks"):
        run_motion(path, robot="ur5", max_ticks=30, out=None)
    result = CliRunner().invoke(app, ["monitor", str(path), "--robot", "ur5", "--max-ticks", "30",
                                      "--no-save"])
    assert result.exit_code == 2 and "--max-ticks" in result.output, result.output
    assert run_motion(path, robot="ur5", max_ticks=40, out=None).traces.t_s[-1] == 0.039


def test_a_motion_in_degrees_is_refused_and_degrees_converts(lab: EvidenceRecord,
                                                             tmp_path: Path,
                                                             monkeypatch: pytest.MonkeyPatch
                                                             ) -> None:
    """Issue 18 item 7: a file in degrees is refused (exit 2) naming --degrees; --degrees reads
    it as the radian file it stands for, and the record says so and reproduces."""
    monkeypatch.chdir(tmp_path)
    t, q, names = _tq(lab)
    write_csv(Path("deg.csv"), t, np.degrees(q), names)
    result = _invoke("monitor", "deg.csv", "--robot", "ur5", "--no-save")
    assert result.exit_code == 2
    text = prose(result.output)
    assert "looks like it holds degrees" in text and "--degrees" in text
    assert "Traceback" not in result.output
    result = _invoke("monitor", "deg.csv", "--robot", "ur5", "--degrees", "--no-plots",
                     "--out", "records")
    assert result.exit_code == 0
    [saved] = Path("records").rglob(RECORD_FILE)
    stored = load_record(saved)
    assert stored.motion is not None and stored.motion.angle_unit == "deg"
    _assert_same_traces(lab, stored, tol=1e-9)
    again = reproduce(saved, save=False)
    assert again.exit_code == 0
    rad = run_motion(write_csv(Path("rad.csv"), t, q, names), robot="ur5", out=None)
    assert rad.motion is not None and rad.motion.angle_unit == "rad"
