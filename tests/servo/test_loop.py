"""Closed-loop servo labs: physics runs, the safety monitor, perturbations, determinism, records.

Durations are shortened through overrides; the full labs run in the README's table script.
"""

from __future__ import annotations

import numpy as np
import pytest

from jacolab.api import run_lab
from jacolab.record.io import parse_record, to_json
from jacolab.record.models import EvidenceRecord
from jacolab.servo.loop import SafetyMonitor
from tests import warm
from tests.servo.runs import ur5_shipped_1_6s
from tests.text import prose

UR5 = "lab-ur5-servo"


def _run(controller: str, duration_s: float = 1.3, **servo: object) -> EvidenceRecord:
    return run_lab(UR5, out=None, duration_s=duration_s, servo={"controller": controller, **servo})


@pytest.fixture(scope="module")
def pinv(ur5_pinv: EvidenceRecord) -> EvidenceRecord:
    """``_run("pinv")``: the session's run (tests/servo/conftest.py), the same arguments."""
    return ur5_pinv


@pytest.fixture(scope="module")
def dls() -> EvidenceRecord:
    return _run("dls")


def _first_trip(over: list[bool], window: int) -> int | None:
    monitor = SafetyMonitor(window)  # the counter the closed loop itself halts the arm with
    return next((k for k, flag in enumerate(over) if monitor.update(flag)), None)


def test_safety_window_counts_consecutive_ticks() -> None:
    window = 50
    assert _first_trip([True] * window, window) is None           # 50 ticks = 50 ms: not longer
    assert _first_trip([True] * (window + 1), window) == window    # the 51st tick trips
    broken = [True] * 30 + [False] + [True] * 51
    assert _first_trip(broken, window) == 31 + window              # the streak restarts


def test_pinv_faults_at_the_elbow_singularity(pinv: EvidenceRecord) -> None:
    s = pinv.servo
    assert s is not None
    o = s.outcome
    assert o.faulted and o.fault_tick is not None
    sat = np.array(s.trace.saturated).any(axis=1)
    first = int(np.flatnonzero(sat)[0])
    # the monitor tripped exactly one window after the over-limit streak began, measured
    assert sat[first:o.fault_tick + 1].all() and o.fault_tick - first == s.window_ticks
    assert o.fault_elbow_deg is not None and abs(o.fault_elbow_deg) < 10.0
    assert o.peak_command_ratio > 1.0
    assert [f.tick for f in pinv.failures if f.code == "safety_stop"] == [o.fault_tick]
    sent = np.array(s.trace.qd_sent_rad_s)
    assert not sent[-1].any()                                        # halted: stopped by the end
    assert set(s.trace.status[o.fault_tick:]) == {"safety_stop"}
    assert o.time_to_stop_s is not None and o.time_to_stop_s > 0.0


def test_dls_slows_without_fault(dls: EvidenceRecord) -> None:
    o = dls.servo.outcome if dls.servo else None
    assert o is not None and not o.faulted
    assert o.peak_joint_speed_ratio < 1.0 and o.saturated_ticks == 0
    assert o.max_residual_cmd > 0.0                                  # damping costs task error
    assert not [f for f in dls.failures if f.code == "safety_stop"]


def test_adaptive_fallback_engages_below_the_margin() -> None:
    rec = ur5_shipped_1_6s()  # the shipped controller: dls-adaptive (shared with tests/run)
    s = rec.servo
    assert s is not None and rec.config.servo is not None
    assert rec.config.servo.controller == "dls-adaptive"
    k = s.outcome.fallback_tick
    assert k is not None
    margin = rec.config.servo.margin
    assert s.trace.control_sigma_min[k] < margin <= s.trace.control_sigma_min[k - 1]
    assert next(e.tick for e in s.events if e.code == "damped") == k


def test_scale_decelerates_and_logs_status() -> None:
    rec = _run("scale", duration_s=0.8)
    s = rec.servo
    assert s is not None
    assert "decelerate_approaching" in s.trace.status
    k = s.trace.status.index("decelerate_approaching")
    assert s.trace.control_kappa[k] > 17.0 >= s.trace.control_kappa[k - 1]
    assert 0.0 < s.trace.scale[k + 1] < 1.0


def test_record_is_strict_json_and_round_trips(pinv: EvidenceRecord) -> None:
    text = to_json(pinv)
    assert "NaN" not in text and "Infinity" not in text
    back = parse_record(text)
    assert back.model_dump() == pinv.model_dump()
    assert back.config.mode == "servo" and back.config.servo is not None
    assert isinstance(back.config.servo.direction, list)             # resolved to numbers
    assert len(text) < 4_000_000
    assert set(back.traces.kinds) == {"full", "position"}
    assert pinv.servo is not None and pinv.servo.force_duals
    d = pinv.servo.force_duals[0]
    assert d.force_ratio == pytest.approx(1.0 / d.sigma_min)          # square UR5 Jacobian


def test_identical_runs_are_bit_identical(dls: EvidenceRecord) -> None:
    again = _run("dls")
    assert again.servo is not None and dls.servo is not None
    q1, q2 = np.array(dls.traces.q_rad), np.array(again.traces.q_rad)
    p1, p2 = np.array(dls.servo.trace.tool_pos_m), np.array(again.servo.trace.tool_pos_m)
    assert np.max(np.abs(q1 - q2)) == 0.0 and np.max(np.abs(p1 - p2)) == 0.0


def test_perturbations_are_recorded_and_change_the_run(dls: EvidenceRecord) -> None:
    rec = _run("dls", perturb={"latency_ticks": 3, "encoder_noise_rad": 1e-3})
    servo = rec.config.servo
    assert servo is not None
    assert servo.perturb.latency_ticks == 3 and servo.perturb.encoder_noise_rad == 1e-3
    assert rec.servo is not None and dls.servo is not None
    assert rec.servo.trace.qd_cmd_rad_s != dls.servo.trace.qd_cmd_rad_s
    assert rec.servo.trace.status[0] == "dls"
    again = _run("dls", perturb={"latency_ticks": 3, "encoder_noise_rad": 1e-3})
    assert again.traces.q_rad == rec.traces.q_rad                    # seeded noise


def test_velocity_limit_scale_makes_dls_saturate() -> None:
    rec = _run("dls", duration_s=0.6, perturb={"velocity_limit_scale": 0.05})
    assert rec.servo is not None
    limits = np.array(rec.servo.velocity_limit_rad_s)
    assert np.allclose(limits, np.array(rec.robot.velocity_limit_rad_s) * 0.05)
    assert rec.servo.outcome.saturated_ticks > 0


def test_panda_servo_runs() -> None:
    rec = run_lab("lab-panda-servo", out=None, duration_s=0.3, servo={"controller": "pinv"})
    assert rec.servo is not None and rec.robot.name == "panda"
    assert len(rec.servo.trace.qd_cmd_rad_s[0]) == 7


def test_cli_rejects_bad_servo_input() -> None:
    for args in (["--controller", "nope"], ["--perturb", "latency=-1"], ["--perturb", "x"]):
        done = warm.run(["run", UR5, "--no-save", *args], text=True)
        assert done.returncode == 2, done.stderr
        assert "Traceback" not in done.stderr and "Error" in done.stderr  # ours or click's box
    done = warm.run(["run", "lab-ur5", "--no-save", "--controller", "pinv"], text=True)
    assert done.returncode == 2 and "servo labs only" in prose(done.stderr)


def test_compare_plot_overlays_servo_quantities(pinv: EvidenceRecord, dls: EvidenceRecord,
                                                tmp_path) -> None:
    from jacolab.record.io import LoadedRecord
    from jacolab.report.compare_plot import plot_overlays, what_differs

    loaded = [LoadedRecord(path=tmp_path / f"{r.record_id}.json", record=r) for r in (pinv, dls)]
    assert what_differs(loaded) == ["controller=pinv", "controller=dls"]
    written = plot_overlays(loaded, tmp_path / "overlay.png")
    assert [p.name for p in written] == ["overlay.png", "overlay-servo.png"]
    assert all(p.stat().st_size > 10_000 for p in written)


def test_wrist_task_reaches_the_wrist_singularity_and_names_it() -> None:
    record = run_lab("lab-ur5-wrist-servo", out=None, servo={"controller": "pinv"})
    assert record.servo is not None
    down = [e for e in record.events if e.kind == "full" and e.direction == "down"]
    assert down and {e.singularity_kind for e in down} == {"wrist"}
    q5 = np.array(record.traces.q_rad)[:, record.robot.joint_names.index("wrist_2_joint")]
    assert abs(q5[-1]) < abs(q5[0])  # the task turned the wrist toward q5 = 0
    assert record.servo.outcome.faulted  # pinv's demand grows past the limit near the wrist
