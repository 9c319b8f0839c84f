"""The labs end to end through the Python API: what each arm's sweep shows, measured."""

from __future__ import annotations

import math

import numpy as np
import pytest

from jacolab.api import run_lab
from jacolab.record.models import EvidenceRecord
from jacolab.spec.catalog import lab_names


def _outcomes(record: EvidenceRecord, kind: str) -> dict:
    return {o.threshold: o for o in record.outcomes if o.kind == kind}


def test_ur5_full_jacobian_loses_rank_and_position_does_not(ur5_record: EvidenceRecord) -> None:
    full = ur5_record.traces.kinds["full"]
    pos = ur5_record.traces.kinds["position"]
    assert ur5_record.traces.elbow_deg[-1] == 0.0
    assert full.rank[-1] == 5 and full.rank[0] == 6
    assert full.sigma_min[-1] < 1e-12
    assert full.sigma_min[-1] < ur5_record.config.rank_rtol * full.sigma[-1][0]
    assert min(pos.sigma_min) > 0.01  # bounded away from zero: the wrist offsets still move tool0
    assert set(pos.rank) == {3}


def test_ur5_thresholds_are_crossed_in_order(ur5_record: EvidenceRecord) -> None:
    full = _outcomes(ur5_record, "full")
    assert [full[c].outcome for c in (0.05, 0.02, 0.01)] == ["crossed"] * 3
    angles = [full[c].first_down_elbow_deg for c in (0.05, 0.02, 0.01)]
    ticks = [full[c].first_down_tick for c in (0.05, 0.02, 0.01)]
    assert angles == sorted(angles, reverse=True) and ticks == sorted(ticks)
    sigma_min = ur5_record.traces.kinds["full"].sigma_min
    for c, k in zip((0.05, 0.02, 0.01), ticks, strict=True):
        assert sigma_min[k - 1] >= c > sigma_min[k]


def test_ur5_event_values_match_the_trace(ur5_record: EvidenceRecord) -> None:
    trace = ur5_record.traces.kinds["full"]
    for ev in (e for e in ur5_record.events if e.kind == "full"):
        assert ev.sigma_min == trace.sigma_min[ev.tick]
        assert ev.w == trace.w[ev.tick]
        assert ev.demand_rad_s == pytest.approx(ur5_record.config.task_speed_mps / ev.sigma_min)
        assert ev.elbow_deg == ur5_record.traces.elbow_deg[ev.tick]
        assert ev.t_s == pytest.approx(ev.tick / ur5_record.config.rate_hz)


def test_ur5_failures_are_measured(ur5_record: EvidenceRecord) -> None:
    codes = {f.code: f for f in ur5_record.failures}
    assert codes["rank_deficient"].kind == "full"
    assert codes["rank_deficient"].tick == ur5_record.summary[0].min_rank_tick
    sat = codes["joint_speed_over_limit"]
    assert ur5_record.traces.kinds["full"].saturated[sat.tick]
    assert not any(ur5_record.traces.kinds["full"].saturated[: sat.tick])


def test_w_is_the_product_of_singular_values(ur5_record: EvidenceRecord) -> None:
    trace = ur5_record.traces.kinds["full"]
    for k in (0, 1000, 2000):
        assert trace.w[k] == pytest.approx(math.prod(trace.sigma[k]), rel=1e-12)


def test_latency_is_measured_against_the_budget(ur5_record: EvidenceRecord) -> None:
    lat = ur5_record.latency
    assert lat.n_samples == ur5_record.config.n_ticks
    assert 0 < lat.p50_s <= lat.p95_s <= lat.max_s
    assert lat.budget_s == pytest.approx(1.0 / ur5_record.config.rate_hz)


def test_kuka_lab_straightens_joint_4() -> None:
    record = run_lab("lab-kuka", out=None, duration_s=1.0)
    assert record.traces.kinds["full"].rank[-1] == 5
    assert len(record.robot.joint_names) == 7
    assert min(record.traces.kinds["position"].sigma_min) > 0.01


def test_panda_lab_passes_its_straight_elbow_and_sees_both_crossings() -> None:
    """The sweep to joint 4's upper limit passes full extension (-26.757 deg, inside the
    limits): no joint_limit_before_straight label (issue 18 item 3; it said 0 deg before)."""
    record = run_lab("lab-panda", out=None, duration_s=1.0)
    assert record.config.elbow_to_deg == pytest.approx(math.degrees(-0.0698))
    straight = record.config.straight_elbow_deg
    assert record.config.elbow_from_deg < straight < record.config.elbow_to_deg
    planning = [f for f in record.failures if f.category == "planning"]
    assert planning == []
    directions = {e.direction for e in record.events if e.kind == "full"}
    sigma_min = np.array(record.traces.kinds["full"].sigma_min)
    if sigma_min[-1] > sigma_min.min() * 10:  # it dips and recovers before the limit
        assert directions == {"down", "up"}


def test_overrides_change_the_run() -> None:
    record = run_lab("lab-ur5", out=None, jacobian="position", thresholds=[0.04],
                     elbow_from_deg=60.0, rate_hz=200.0, duration_s=1.0, seed=7)
    assert list(record.traces.kinds) == ["position"]
    assert record.config.thresholds == [0.04]
    assert record.traces.elbow_deg[0] == pytest.approx(60.0)
    assert len(record.traces.t_s) == 201
    assert record.seed == 7


@pytest.mark.parametrize("profile", ["linear", "ease-out", "cosine"])
def test_profiles_start_and_end_on_the_spec(profile: str) -> None:
    record = run_lab("lab-ur5", out=None, profile=profile, rate_hz=100.0, duration_s=1.0,
                     jacobian="full")
    elbow = np.array(record.traces.elbow_deg)
    assert elbow[0] == pytest.approx(90.0) and elbow[-1] == 0.0
    assert np.all(np.diff(elbow) <= 0)


def test_every_lab_runs() -> None:
    for name in lab_names():
        record = run_lab(name, out=None, duration_s=0.2, rate_hz=100.0)
        assert record.lab == name


def _joint_origin(urdf: str, joint: str) -> np.ndarray:
    import xml.etree.ElementTree as ET

    from jacolab.robot.sources import resolve_urdf

    root = ET.parse(resolve_urdf(urdf)).getroot()
    node = next(j for j in root.iter("joint") if j.get("name") == joint)
    return np.array([float(x) for x in node.find("origin").get("xyz").split()])


def test_panda_full_extension_is_where_the_offset_elbow_lines_up() -> None:
    """Closed form from the URDF: with elbow offset a and link lengths d3, d5, the shoulder-wrist
    distance is largest at q4 = -(atan(a / d3) + atan(a / d5)); the sweep's minimum of the full
    sigma_min must sit there (within the 1 kHz sampling of the cosine sweep)."""
    from jacolab.robot.sources import PRESETS

    urdf = PRESETS["panda"].urdf
    d3 = abs(_joint_origin(urdf, "panda_joint3")[1])
    a = abs(_joint_origin(urdf, "panda_joint4")[0])
    d5 = abs(_joint_origin(urdf, "panda_joint5")[1])
    extended_deg = -math.degrees(math.atan(a / d3) + math.atan(a / d5))
    record = run_lab("lab-panda", out=None, jacobian="full")
    s = record.summary[0]
    assert record.traces.elbow_deg[s.min_sigma_min_tick] == pytest.approx(extended_deg, abs=0.1)


def test_characteristic_length_scales_the_angular_rows() -> None:
    from jacolab.robot.kinematic import KinematicArm
    from jacolab.robot.sources import PRESETS, resolve_urdf

    length = 0.3
    record = run_lab("lab-ur5", out=None, duration_s=0.5, characteristic_length_m=length)
    assert record.metrics.row_order["full"][3:] == ["L*omega_x", "L*omega_y", "L*omega_z"]
    assert "L = 0.3 m" in record.metrics.units_note
    preset = PRESETS["ur5"]
    with KinematicArm(resolve_urdf(preset.urdf), preset.tool_link) as arm:
        for k in (0, 250, 500):
            arm.set_q(np.array(record.traces.q_rad[k]))
            jac = arm.jacobian()
            jac[3:] *= length
            np.testing.assert_allclose(record.traces.kinds["full"].sigma[k],
                                       np.linalg.svd(jac, compute_uv=False), rtol=1e-12)
            np.testing.assert_allclose(record.traces.kinds["position"].sigma[k],
                                       np.linalg.svd(jac[:3], compute_uv=False), rtol=1e-12)
    assert record.traces.kinds["full"].rank[-1] == 5  # a rank loss is a rank loss in any units


def test_characteristic_length_is_refused_by_servo_labs() -> None:
    from jacolab.errors import SpecError

    with pytest.raises(SpecError, match="sweep labs only"):
        run_lab("lab-ur5-servo", out=None, characteristic_length_m=0.3)
