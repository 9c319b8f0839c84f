"""The safety stop: coordinated (one common factor) against per-joint braking, measured.

Every figure compared here comes from two short physics runs of the same lab; nothing is typed in.
"""

from __future__ import annotations

import numpy as np
import pytest

from jacolab.api import run_lab
from jacolab.errors import SpecError
from jacolab.record.models import EvidenceRecord
from jacolab.record.servo import SafetyStop
from jacolab.servo.analysis import DIRECTION_MIN_SPEED, line_geometry
from jacolab.servo.stop import LEAD_GAIN, MIN_LEAD, Stop
from jacolab.spec.choices import STOP_MODES
from jacolab.spec.servo import merge_servo
from tests import warm

UR5 = "lab-ur5-servo"
DURATION_S = 1.3  # pinv trips near 1.13 s and the arm is at rest before 1.3 s
DEFAULT_STOP = "coordinated"


def _pinv(stop: str) -> EvidenceRecord:
    return run_lab(UR5, out=None, duration_s=DURATION_S,
                   servo={"controller": "pinv", "stop": stop})


@pytest.fixture(scope="module")
def runs(ur5_pinv: EvidenceRecord, ur5_pinv_per_joint: EvidenceRecord,
         ) -> dict[str, EvidenceRecord]:
    """One run per stop mode, made once per session (tests/servo/conftest.py): the default
    mode's without a ``stop``, so it also shows which mode is the default; any other mode's
    here, with the same arguments."""
    shared = {DEFAULT_STOP: ur5_pinv, "per-joint": ur5_pinv_per_joint}
    assert all(r.config.duration_s == DURATION_S for r in shared.values())
    return {mode: shared[mode] if mode in shared else _pinv(mode) for mode in STOP_MODES}


def _stop(record: EvidenceRecord) -> SafetyStop:
    assert record.servo is not None
    stop = record.servo.outcome.safety_stop
    assert stop is not None
    return stop


def test_stop_mode_is_recorded_and_default_is_coordinated(runs) -> None:
    # runs[DEFAULT_STOP] was run without a stop mode: its recorded mode is the default
    for mode, record in runs.items():
        assert record.config.servo is not None and record.config.servo.stop == mode
        assert _stop(record).mode == mode
    named = run_lab(UR5, out=None, duration_s=0.05,
                    servo={"controller": "pinv", "stop": DEFAULT_STOP})
    assert named.config.servo is not None and named.config.servo.stop == DEFAULT_STOP


def test_both_runs_are_identical_until_the_stop(runs) -> None:
    coord, per = runs["coordinated"], runs["per-joint"]
    k = _stop(coord).tick
    assert _stop(per).tick == k
    q_c, q_p = np.array(coord.traces.q_rad), np.array(per.traces.q_rad)
    assert np.array_equal(q_c[:k + 1], q_p[:k + 1])             # the stop mode acts from k on
    assert _stop(coord).deviation_at_stop_m == _stop(per).deviation_at_stop_m


def test_stop_fields_agree_with_the_trace(runs) -> None:
    for record in runs.values():
        s, stop = record.servo, _stop(record)
        assert s is not None and stop.at_rest and stop.rest_tick is not None
        _, deviation = line_geometry(np.array(s.trace.tool_pos_m), np.array(s.direction))
        assert stop.deviation_at_stop_m == pytest.approx(deviation[stop.tick], abs=1e-12)
        assert stop.deviation_at_rest_m == pytest.approx(deviation[stop.rest_tick], abs=1e-12)
        assert stop.deviation_after_stop_m == pytest.approx(
            stop.deviation_at_rest_m - stop.deviation_at_stop_m)
        assert stop.stopping_time_s == pytest.approx((stop.rest_tick - stop.tick) * s.dt_s)
        qd = np.abs(np.array(s.trace.qd_measured_rad_s[stop.rest_tick]))
        ratio = record.config.servo.stop_speed_ratio
        assert np.all(qd < ratio * np.array(s.velocity_limit_rad_s))      # at rest, as defined
        pos = np.array(s.trace.tool_pos_m)[stop.tick:stop.rest_tick + 1]
        assert stop.stopping_distance_m >= stop.stop_displacement_m > 0.0
        assert stop.stop_displacement_m == pytest.approx(np.linalg.norm(pos[-1] - pos[0]))


def test_coordinated_stop_reduces_the_deviation_added_after_the_stop(runs) -> None:
    coord, per = _stop(runs["coordinated"]), _stop(runs["per-joint"])
    assert 0.0 < coord.deviation_after_stop_m < per.deviation_after_stop_m
    assert coord.deviation_at_rest_m < per.deviation_at_rest_m
    # the tool decelerates: never faster than at the stop (per-joint speeds it up)
    assert coord.peak_tool_speed_after_stop_mps == coord.tool_speed_at_stop_mps
    assert per.peak_tool_speed_after_stop_mps > per.tool_speed_at_stop_mps


def test_coordinated_stop_keeps_q_dot_parallel_while_decelerating(runs) -> None:
    record = runs["coordinated"]
    s, stop = record.servo, _stop(record)
    assert s is not None and stop.rest_tick is not None
    k0, k1 = stop.tick, stop.rest_tick
    ref = np.array(stop.reference_qd_rad_s)
    r_hat = ref / np.linalg.norm(ref)
    sent = np.array(s.trace.qd_sent_rad_s)[k0:k1 + 1]
    # the commands: one common factor times the reference, never growing, down to zero
    factor = sent @ ref / (ref @ ref)
    assert np.allclose(sent, np.outer(factor, ref), rtol=0, atol=1e-12)
    assert np.all(np.diff(factor) <= 0.0) and factor[0] < 1.0 and factor[-1] == 0.0
    # the measured joint velocity: parallel to the reference while it slows down
    qd = np.array(s.trace.qd_measured_rad_s)[k0:k1 + 1]
    speed = np.linalg.norm(qd, axis=1)
    moving = speed >= DIRECTION_MIN_SPEED * np.linalg.norm(ref)
    cos = (qd @ r_hat)[moving] / speed[moving]
    assert moving.sum() > 10 and cos.min() > 0.995                 # within 6 degrees
    assert stop.max_off_direction_ratio < 0.05
    assert stop.min_direction_cos == pytest.approx(cos.min())
    along = qd @ r_hat
    assert np.all(np.diff(along) <= 1e-9)                        # decelerating, never speeding up
    # per-joint braking turns the joint velocity: the contrast the coordinated stop removes
    per = _stop(runs["per-joint"])
    assert per.min_direction_cos is not None and per.min_direction_cos < cos.min()
    assert per.max_off_direction_ratio > stop.max_off_direction_ratio


def test_stop_rule_waits_for_the_lagging_drive() -> None:
    limits = np.array([2.0, 2.0, 2.0])
    stop = Stop("coordinated", limits, dt_s=0.001, ramp_s=0.005)     # step at most 0.2 per tick
    first = stop.start(np.array([4.0, -1.0, 0.01]))                  # over the limit: scaled
    assert np.allclose(stop.reference, [2.0, -0.5, 0.005])
    assert np.allclose(first, (1 - MIN_LEAD) * stop.reference)       # first lead: MIN_LEAD
    # joint 0 lags (0.99 of its reference, joint 1 followed): the factor waits for joint 0
    again = stop.command(np.array([0.99 * 2.0, -0.98 * 0.5, 0.0]))
    lead = max(MIN_LEAD, LEAD_GAIN * 0.01)
    assert stop.scale == pytest.approx(0.99 - lead)
    assert np.allclose(again, stop.scale * stop.reference)
    # joint 2 is not leading (its reference is < 10% of the largest): its noise is ignored;
    # every leading drive followed, so the lead grows with their measured drop
    before = stop.scale
    stop.command(np.array([before * 2.0, -before * 0.5, 50.0]))
    assert stop.scale == pytest.approx(before - LEAD_GAIN * (0.99 - before))
    per = Stop("per-joint", limits, dt_s=0.001, ramp_s=0.005)
    assert not per.start(np.array([1.0, 1.0, 1.0])).any()


def test_bad_stop_mode_is_one_paragraph_naming_the_choices() -> None:
    with pytest.raises(SpecError) as info:
        merge_servo(None, {"stop": "brake"}, "labs/x.toml", {"servo.stop": "--stop"})
    text = str(info.value)
    assert "'brake'" in text and "--stop on the command line" in text
    assert all(mode in text for mode in STOP_MODES) and "\n" not in text
    done = warm.run(["run", UR5, "--no-save", "--stop", "brake"], text=True)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert all(mode in done.stderr for mode in STOP_MODES)
