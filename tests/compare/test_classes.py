"""Tolerance classes, both directions: rounding-level changes pass, real changes are caught.

Each test edits a copy of a real record (one lab-ur5 sweep, one pinv servo run that reaches the
elbow singularity, both run once per module) and compares it with the original through
:func:`jacolab.compare.pair.compare_pair`, the code ``compare``, ``reproduce`` and ``golden``
share.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from jacolab.compare.classes import allowance, context_from_flat
from jacolab.compare.flatten import flatten
from jacolab.compare.pair import PairComparison, Tolerance, compare_pair
from jacolab.record.columns import (
    KAPPA_ILL_CONDITIONED,
    NOISE_FLOOR_REL,
    RULES,
    ToleranceClass,
    canonical,
    first_ill_conditioned_tick,
    rule_for,
)
from jacolab.record.io import LoadedRecord
from jacolab.record.models import EvidenceRecord

Data = dict[str, Any]


@pytest.fixture(scope="module")
def sweep(ur5_record: EvidenceRecord) -> EvidenceRecord:
    """The session's lab-ur5 run (conftest.py); records are frozen, each test edits a copy."""
    return ur5_record


@pytest.fixture(scope="module")
def servo_pinv() -> EvidenceRecord:
    """The UR5 servo lab under plain pinv: it drives into the elbow singularity."""
    from jacolab.run.lab import run_lab

    return run_lab("lab-ur5-servo", out=None, servo={"controller": "pinv"})


def _edited(record: EvidenceRecord, change: Callable[[Data], None]) -> PairComparison:
    data = record.model_dump(mode="json")
    change(data)
    other = EvidenceRecord.model_validate(data)
    return compare_pair(LoadedRecord(Path("a"), record), LoadedRecord(Path("b"), other),
                        Tolerance())


def _healthy_tick(record: EvidenceRecord, kind: str = "full") -> int:
    """A tick far from the rank loss: sigma_min above half its largest value."""
    smin = record.traces.kinds[kind].sigma_min
    return next(t for t, v in enumerate(smin) if v > 0.5 * max(smin))


def _rank_loss_tick(record: EvidenceRecord) -> int:
    return record.summary[0].min_sigma_min_tick


def test_a_one_percent_change_of_a_well_conditioned_sigma_min_is_different_naming_column_and_tick(
    sweep: EvidenceRecord,
) -> None:
    tick = _healthy_tick(sweep)

    def change(d: Data) -> None:
        d["traces"]["kinds"]["full"]["sigma_min"][tick] *= 1.01

    pair = _edited(sweep, change)
    assert not pair.equivalent
    (column,) = [c for c in pair.differing if c.path == "traces.kinds.full.sigma_min"]
    assert column.index == (tick,) and column.tclass == "noise_floor"
    assert pair.first_tick_difference is column


def test_a_sigma_min_at_an_exact_rank_loss_is_rounding_whatever_its_bits(
    sweep: EvidenceRecord,
) -> None:
    tick = _rank_loss_tick(sweep)
    assert sweep.traces.kinds["full"].rank[tick] < 6  # an exact rank loss
    for value in (0.0, 8.01e-17, 4.95e-17):
        def change(d: Data, v: float = value) -> None:
            d["traces"]["kinds"]["full"]["sigma_min"][tick] = v
            d["traces"]["kinds"]["full"]["sigma"][tick][-1] = v
            d["summary"][0]["min_sigma_min"] = v

        pair = _edited(sweep, change)
        assert pair.equivalent, [(c.path, c.detail) for c in pair.differing]
    # ... but not a value far above the floor: 1e-6 is a real, if small, sigma_min
    pair = _edited(sweep, lambda d: d["traces"]["kinds"]["full"]["sigma_min"].__setitem__(
        tick, 1e-6))
    assert not pair.equivalent


def test_the_location_of_a_flat_minimum_moves_within_its_curvature_allowance_only(
    sweep: EvidenceRecord,
) -> None:
    refined = sweep.summary[1].refined  # the position kind: a smooth minimum
    assert refined is not None and sweep.summary[1].kind == "position"
    path = "summary[position].refined.elbow_deg"
    ctx = context_from_flat(flatten(sweep.model_dump(mode="json")))
    allowed = float(allowance(path, refined.elbow_deg, ctx, 1e-9, 1e-12))  # type: ignore[arg-type]
    tight = 1e-12 + 1e-9 * abs(refined.elbow_deg)
    assert tight < allowed < 0.01 * abs(refined.elbow_deg)  # wider than rtol, far below 1%
    near = _edited(sweep, lambda d: d["summary"][1]["refined"].update(
        elbow_deg=refined.elbow_deg + 0.5 * allowed))
    assert near.equivalent, [(c.path, c.detail) for c in near.differing]
    far = _edited(sweep, lambda d: d["summary"][1]["refined"].update(
        elbow_deg=refined.elbow_deg * 1.01))
    assert [c.path for c in far.differing] == [path]
    assert far.differing[0].tclass == "extremum_location"


def test_a_label_is_compared_by_its_fields_never_by_its_text(sweep: EvidenceRecord) -> None:
    assert sweep.failures
    text = _edited(sweep, lambda d: d["failures"][0].update(
        message=d["failures"][0]["message"].replace("e-17", "e-16")))
    assert text.equivalent
    moved = _edited(sweep, lambda d: d["failures"][0].update(tick=(d["failures"][0]["tick"] or 0)
                                                             + 1))
    assert not moved.equivalent and moved.differing[0].path.endswith(".tick")


def test_a_closed_loop_is_compared_up_to_its_first_ill_conditioned_tick(
    servo_pinv: EvidenceRecord,
) -> None:
    """The shipped loops stop before kappa reaches KAPPA_ILL_CONDITIONED (pinv on the UR5 peaks
    near 1e4, and near 9.8e6 even with its safety stop held off for 100 s), so the other run
    here loses rank at a chosen tick: its control kappa is unbounded from there on."""
    assert servo_pinv.servo is not None
    assert first_ill_conditioned_tick(servo_pinv.servo.trace.control_kappa) is None
    ill = len(servo_pinv.traces.t_s) // 2
    before = ill // 2

    def singular_from(d: Data) -> None:
        trace = d["servo"]["trace"]
        trace["control_kappa"][ill:] = [None] * (len(trace["control_kappa"]) - ill)

    def late(d: Data) -> None:
        singular_from(d)
        for row in d["servo"]["trace"]["qd_measured_rad_s"][ill:]:
            row[0] = row[0] * 1.1 + 0.1
        for row in d["traces"]["q_rad"][ill:]:
            row[2] += 1e-3

    assert _edited(servo_pinv, singular_from).equivalent
    after = _edited(servo_pinv, late)
    assert after.equivalent, [(c.path, c.detail) for c in after.differing]

    def early(d: Data) -> None:
        singular_from(d)
        row = d["servo"]["trace"]["qd_measured_rad_s"][before]
        row[0] = row[0] * 1.01 + 1e-3
        # and, in another column, an outcome moved by 1%
        d["servo"]["outcome"]["peak_joint_speed_ratio"] *= 1.01

    first = {c.path: c for c in _edited(servo_pinv, early).differing}
    assert sorted(first) == ["servo.outcome.peak_joint_speed_ratio",
                             "servo.trace.qd_measured_rad_s"], sorted(first)
    qd = first["servo.trace.qd_measured_rad_s"]
    assert qd.tclass == "closed_loop" and qd.index == (before, 0)


def test_last_bits_of_every_class_pass_and_one_percent_of_every_tight_value_fails(
    sweep: EvidenceRecord,
) -> None:
    """Every float column of a sweep: moved by 1e-15 relative (rounding) it is equivalent;
    the well-conditioned ones moved by 1% differ."""
    flat = flatten(sweep.model_dump(mode="json"))
    ctx = context_from_flat(flat)
    tick = _healthy_tick(sweep)
    checked = 0
    for path, value in flat.items():
        rule = rule_for(path)
        if not isinstance(value, float) or rule.how == "text" or value == 0.0:
            continue
        allowed = float(allowance(path, value, ctx, 1e-9, 1e-12))  # type: ignore[arg-type]
        assert allowed >= 1e-15 * abs(value), path
        # a finite-difference residual is single-precision rounding itself: at its own floor
        if rule.tclass in (ToleranceClass.WELL_CONDITIONED, ToleranceClass.NOISE_FLOOR) and \
                abs(value) > 1e3 * NOISE_FLOOR_REL and rule.how != "fd_residual":
            assert allowed < 0.01 * abs(value), (path, value, allowed)
            checked += 1
    assert checked > 20
    # each column is judged on its own (its class, its allowance): the three columns are edited
    # in one copy, and each one is looked for among the differing columns by name
    columns = ("traces.kinds.position.sigma_min", "traces.kinds.full.w", "traces.q_rad")

    def nudge(d: Data, f: float) -> None:
        for c in columns:
            node: Any = d
            *parents, leaf = c.split(".")
            for key in parents:
                node = node[key]
            row = node[leaf][tick]
            node[leaf][tick] = [x * f for x in row] if isinstance(row, list) else row * f

    rounding = _edited(sweep, lambda d: nudge(d, 1 + 1e-15))
    assert rounding.equivalent, [(c.path, c.detail) for c in rounding.differing]
    real = {c.path for c in _edited(sweep, lambda d: nudge(d, 1.01)).differing}
    for column in columns:
        assert column in real, (column, sorted(real))


def test_every_rule_of_the_registry_names_a_class_an_allowance_and_a_reason() -> None:
    hows = {"normwise", "singular_values", "sigma_min", "w", "over_sigma_min",
            "singular_vector", "residual", "crosscheck_residual", "fd_residual", "location",
            "trace", "twist_fk", "outcome", "label_value", "text"}
    for rule in RULES:
        assert rule.how in hows and rule.reason and isinstance(rule.tclass, ToleranceClass)
    assert canonical("samples.servo.tool_pos_m") == ("servo.trace.tool_pos_m", None)
    assert canonical("whole_run.traces.kinds.full.w.min") == ("traces.kinds.full.w", "min")
    assert rule_for("samples.traces.kinds.full.sigma_min").tclass == ToleranceClass.NOISE_FLOOR
    assert rule_for("summary[full].refined.t_s").tclass == ToleranceClass.EXTREMUM_LOCATION
    assert rule_for("failures[full,rank_deficient,control].message").how == "text"
    assert first_ill_conditioned_tick([3.0, 10.0, None]) == 2
    assert first_ill_conditioned_tick([3.0, 2 * KAPPA_ILL_CONDITIONED]) == 1
    assert first_ill_conditioned_tick([3.0]) is None
