"""Sub-tick crossings and the refined minimum: exact on closed forms, checked by Pinocchio."""

from __future__ import annotations

import math

import numpy as np
import pytest

from jacolab.kinematics.closed_forms import planar_jacobian
from jacolab.kinematics.metrics import stacked_metrics
from jacolab.kinematics.refine import (
    crossing_fraction,
    golden_section_min,
    numerical_rank,
    path_point,
    refine_along_path,
)
from jacolab.robot.planar import PLANAR_L1_M, PLANAR_L2_M
from jacolab.run.events import find_events


def test_interpolated_crossing_of_a_linear_sigma_min_is_the_analytic_crossing() -> None:
    # sigma_min falls linearly with the elbow angle: sigma = a + b * elbow; every threshold c is
    # crossed at elbow (c - a) / b exactly, whatever the tick spacing
    elbow = np.concatenate([np.linspace(90.0, 30.0, 7), np.linspace(27.0, 0.0, 11)])
    a, b = 0.001, 0.002
    sigma = a + b * elbow
    t_s = np.linspace(0.0, 1.7, elbow.size)
    metrics = stacked_metrics(np.stack([np.diag([1.0, s]) for s in sigma]), task_speed=0.1,
                              velocity_limits_rad_s=np.array([3.0, 3.0]))
    thresholds = [0.15, 0.05, 0.0123]
    events, outcomes = find_events("full", metrics, thresholds, t_s, elbow)
    for c, event, outcome in zip(thresholds, events, outcomes, strict=True):
        exact = (c - a) / b
        assert event.elbow_deg_interpolated == pytest.approx(exact, abs=1e-12)
        assert outcome.first_down_elbow_deg_interpolated == event.elbow_deg_interpolated
        k = event.tick
        assert elbow[k] <= exact <= elbow[k - 1]  # the tick value is past it, by up to one step
        assert event.elbow_deg == elbow[k]
        # time is interpolated with the same fraction of the step
        f = (exact - elbow[k - 1]) / (elbow[k] - elbow[k - 1])
        assert event.t_s_interpolated == pytest.approx(t_s[k - 1] + f * (t_s[k] - t_s[k - 1]))


def test_crossing_fraction_upward_and_degenerate() -> None:
    assert crossing_fraction(0.01, 0.03, 0.02) == pytest.approx(0.5)  # upward
    assert crossing_fraction(0.05, 0.05, 0.05) == 1.0  # no step: the tick value stands


def test_golden_section_finds_a_v_shaped_minimum_inside_its_bracket() -> None:
    x_star = 0.123456789
    found = golden_section_min(lambda x: abs(x - x_star), -1.0, 1.0, xtol=1e-14, x0=0.0)
    lo, hi = found.bracket
    assert lo <= x_star <= hi and hi - lo <= 1e-14 * 2
    assert abs(found.x - x_star) <= hi - lo
    # each step shrinks the bracket by 0.618: the count follows from the widths
    assert found.evaluations <= 3 + math.ceil(math.log(2.0 / 1e-14) / math.log(1 / 0.618034))


def test_refined_minimum_of_a_planar_sweep_through_the_straight_elbow_is_at_zero() -> None:
    # a planar two-link position Jacobian (closed form), elbow swept 5 -> -5 deg in ticks that
    # straddle 0 without landing on it: the sampled minimum is > 0, the refined one ~0 at elbow 0
    q1 = math.radians(35.0)
    elbow = np.radians(np.linspace(5.0, -5.0, 12))
    q = np.stack([np.full_like(elbow, q1), elbow], axis=1)

    def sv(qq: np.ndarray) -> np.ndarray:
        return np.linalg.svd(planar_jacobian(qq, PLANAR_L1_M, PLANAR_L2_M)[:3],
                             compute_uv=False)

    sampled = np.array([sv(x)[-1] for x in q])
    i = int(sampled.argmin())
    found = refine_along_path(sv, q[i - 1], q[i], q[i + 1])
    lo, hi = sorted(path_point(q[i - 1], q[i], q[i + 1], s)[1] for s in found.bracket_s)
    # the exact singular angle 0 lies in the final bracket, up to the angle where sigma_min,
    # ~ (l1 l2 / sigma_max) |q2| near the straight elbow, sinks into the SVD's rounding
    # eps * sigma_max (the search cannot tell values apart below it)
    floor = np.finfo(float).eps * found.sigma[0]
    noise_rad = floor * found.sigma[0] / (PLANAR_L1_M * PLANAR_L2_M)
    assert lo - noise_rad <= 0.0 <= hi + noise_rad
    assert abs(found.q_rad[1]) <= hi - lo + noise_rad
    bound = max(sv(np.array([q1, x]))[-1] for x in (lo, hi))
    assert found.sigma[-1] <= bound + floor
    assert found.sigma[-1] < 1e-12 * sampled[i]
    assert numerical_rank(found.sigma, 1e-10) == 1


def test_the_record_refines_a_planar_sweep_through_zero() -> None:
    from jacolab.run.lab import run_lab

    rec = run_lab("lab-planar", out=None, elbow_to_deg=-10.0, duration_s=0.5, rate_hz=97.0)
    s = rec.summary[0]
    r = s.refined
    assert r is not None and s.kind == "position"
    assert s.min_rank == 2 and s.min_sigma_min > 1e-4  # no tick lands on the straight elbow
    lo, hi = r.bracket_elbow_deg
    # as above: the bracket holds elbow 0 up to the SVD rounding floor's angle
    sigma_max = rec.traces.kinds["position"].sigma[s.min_sigma_min_tick][0]
    noise_deg = math.degrees(np.finfo(float).eps * sigma_max**2 / (PLANAR_L1_M * PLANAR_L2_M))
    assert lo - noise_deg <= 0.0 <= hi + noise_deg
    assert abs(r.elbow_deg) <= hi - lo + noise_deg
    assert r.rank == 1 and r.sigma_min < 1e-12 * s.min_sigma_min
    assert r.from_tick == s.min_sigma_min_tick - 1 and r.to_tick == s.min_sigma_min_tick + 1
    assert any(f.code == "rank_deficient_between_ticks" and "between ticks" in f.message
               for f in rec.failures)


def test_panda_refined_minimum_is_an_exact_rank_loss_by_pinocchio() -> None:
    from jacolab.robot.pinocchio_model import PinocchioJacobian
    from jacolab.robot.sources import resolve_urdf
    from jacolab.run.lab import run_lab

    rec = run_lab("lab-panda", out=None, jacobian="full")
    s = rec.summary[0]
    r = s.refined
    assert r is not None
    assert s.min_rank == 6 and r.rank == 5 and r.sigma_min < s.min_sigma_min
    # the refined angle lies between the ticks around the sampled minimum
    elbow = rec.traces.elbow_deg
    assert min(elbow[r.from_tick], elbow[r.to_tick]) <= r.elbow_deg
    assert r.elbow_deg <= max(elbow[r.from_tick], elbow[r.to_tick])
    from rich.console import Console

    from jacolab.report.run_summary import print_run_summary

    console = Console(record=True, width=120)
    print_run_summary(rec, console, None)
    shown = console.export_text()
    assert "exact rank loss between ticks" in shown and f"{r.elbow_deg:.4f}" in shown
    pin = PinocchioJacobian(resolve_urdf(rec.config.urdf), rec.config.tool_link,
                            rec.robot.joint_names)
    sigma = np.linalg.svd(pin.jacobian(r.q_rad), compute_uv=False)
    assert numerical_rank(sigma, rec.metrics.rank_rtol) == 5
    assert sigma[-1] <= rec.metrics.rank_rtol * sigma[0]
    assert any(f.code == "rank_deficient_between_ticks" for f in rec.failures)


@pytest.mark.parametrize("q5", [0.0, 0.3])
def test_panda_dip_is_an_exact_rank_loss_only_with_q5_zero(q5: float) -> None:
    from jacolab.robot.sources import get_preset
    from jacolab.run.lab import run_lab

    posture = {**get_preset("panda").posture_rad, "panda_joint5": q5}
    rec = run_lab("lab-panda", out=None, jacobian="full", posture_rad=posture)
    r = rec.summary[0].refined
    assert r is not None and rec.summary[0].min_rank == 6
    if q5 == 0.0:
        assert r.rank == 5
    else:  # the search, not the tick spacing, decides: the refined minimum keeps full rank
        assert r.rank == 6 and r.sigma_min > 0.5 * rec.summary[0].min_sigma_min


def test_refine_applies_to_a_monitored_motion_and_a_servo_run(tmp_path) -> None:
    # a recorded UR5 motion through its straight elbow (5 -> -5 deg in 12 samples, none at 0)
    # and a short closed-loop run: the refined minimum is searched on the model between the ticks
    from jacolab.robot.sources import get_preset
    from jacolab.run.lab import run_lab
    from jacolab.run.motion_lab import run_motion
    from tests.run.test_motion import write_csv

    preset = get_preset("ur5")
    names = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
             "wrist_2_joint", "wrist_3_joint"]
    elbow = np.radians(np.linspace(5.0, -5.0, 12))
    q = np.array([[preset.posture_rad.get(n, 0.0) if n != "elbow_joint" else e for n in names]
                  for e in elbow])
    rec = run_motion(write_csv(tmp_path / "m.csv", np.arange(12) * 0.01, q, names), robot="ur5",
                     out=None, jacobian="full")
    s = rec.summary[0]
    assert s.refined is not None and s.min_rank == 6
    assert s.refined.rank == 5 and s.refined.sigma_min < 1e-12 * s.min_sigma_min
    assert rec.traces.t_s[s.refined.from_tick] <= s.refined.t_s <= rec.traces.t_s[
        s.refined.to_tick]
    servo = run_lab("lab-ur5-servo", out=None, duration_s=0.2)
    for summary in servo.summary:
        r = summary.refined
        assert r is not None and r.sigma_min <= summary.min_sigma_min
        assert r.model == "PyBullet calculateJacobian"


def test_consistency_catches_an_edited_refined_minimum_and_crossing(ur5_record) -> None:
    from jacolab.compare.flatten import flatten
    from jacolab.compare.pair import is_informational
    from jacolab.record.consistency import consistency_problems

    # copies of the parts edited below (the session's record stays as it is); the traces are
    # shared (a deep copy of the whole record cost ~0.2 s)
    rec = ur5_record.model_copy(update={
        "summary": [s.model_copy(deep=True) for s in ur5_record.summary],
        "events": [e.model_copy(deep=True) for e in ur5_record.events]})
    assert consistency_problems(rec) == []
    columns = flatten(rec.model_dump(mode="json"))
    assert "summary[full].refined.sigma_min" in columns
    assert "events[full,0.05,down].elbow_deg_interpolated" in columns
    assert is_informational("summary[full].refined.evaluations")
    assert not is_informational("summary[full].refined.sigma_min")
    s = rec.summary[1]
    assert s.refined is not None
    s.refined.sigma_min = 2 * s.min_sigma_min
    s.refined.elbow_deg = 45.0
    rec.events[0].elbow_deg_interpolated = rec.events[0].elbow_deg + 5.0
    problems = " ".join(consistency_problems(rec))
    assert "refined.sigma_min" in problems and "refined.elbow_deg" in problems
    assert "elbow_deg_interpolated" in problems


def test_engine_pinocchio_refines_on_pinocchio() -> None:
    from jacolab.run.lab import run_lab

    rec = run_lab("lab-ur5", out=None, engine="pinocchio", duration_s=0.2, jacobian="full")
    r = rec.summary[0].refined
    assert r is not None and "Pinocchio" in r.model
