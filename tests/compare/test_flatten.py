"""flatten (records as named columns) and compare_values (tolerance, nulls, shapes), no runs."""

from __future__ import annotations

import math

from jacolab.compare.flatten import flatten, leaf_key, section
from jacolab.compare.pair import ABSENT, Tolerance, compare_values, is_informational

TOL = Tolerance(rtol=1e-9, atol=1e-12)


def test_dicts_become_dotted_names_and_lists_of_scalars_one_column() -> None:
    flat = flatten({"a": {"b": 1, "c": [1.0, 2.0]}, "q": [[1, 2], [3, 4]], "e": {}})
    assert flat == {"a.b": 1, "a.c": [1.0, 2.0], "q": [[1, 2], [3, 4]], "e": {}}


def test_lists_of_objects_are_named_by_identity_with_repeats_counted() -> None:
    events = [{"kind": "full", "threshold": 0.05, "direction": "down", "tick": 3},
              {"kind": "full", "threshold": 0.05, "direction": "down", "tick": 9},
              {"kind": "position", "threshold": 0.05, "direction": "up", "tick": 4}]
    flat = flatten({"events": events, "rows": [{"x": 1}, {"x": 2}]})
    assert flat["events[#]"] == 3
    assert flat["events[full,0.05,down].tick"] == 3
    assert flat["events[full,0.05,down#2].tick"] == 9
    assert flat["events[position,0.05,up].tick"] == 4
    assert flat["rows[1].x"] == 2


def test_unknown_sections_flatten_without_knowing_their_shape() -> None:
    flat = flatten({"servo": {"outcome": {"halted": True}, "trace": {"q": [[0.1], [0.2]]}}})
    assert flat == {"servo.outcome.halted": True, "servo.trace.q": [[0.1], [0.2]]}


def test_names_helpers() -> None:
    assert leaf_key("summary[full].min_w") == "min_w"
    assert leaf_key("outcomes[full,0.05]") == "outcomes"
    assert section("traces.kinds.full.w") == "traces" and section("events[0].tick") == "events"


def test_numbers_within_tolerance_are_close_and_outside_different() -> None:
    assert compare_values(1.0, 1.0, TOL).status == "same"
    close = compare_values(1.0, 1.0 + 5e-10, TOL)
    assert close.status == "close" and close.max_rel is not None and close.max_rel < 1e-9
    far = compare_values(1.0, 1.0 + 1e-8, TOL)
    assert far.status == "different" and "1 vs 1.00000001" in far.detail
    assert compare_values(0.0, 5e-13, TOL).status == "close"  # atol near zero


def test_null_equals_only_null() -> None:
    assert compare_values(None, None, TOL).status == "same"
    assert compare_values(None, 1.0, TOL).status == "different"
    assert compare_values([1.0, None], [1.0, None], TOL).status == "same"
    res = compare_values([1.0, None, 3.0], [1.0, 2.0, 3.0], TOL)
    assert res.status == "different" and res.index == (1,) and "null vs 2" in res.detail
    assert math.isinf(res.excess)


def test_arrays_report_first_index_max_errors_and_shape() -> None:
    a = [[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]]
    b = [[1.0, 2.0], [3.0, 4.5], [5.0, 6.5]]
    res = compare_values(a, b, TOL)
    assert res.status == "different" and res.index == (1, 1)
    assert res.max_abs == 0.5 and res.max_rel == 0.5 / 4.0
    assert "2 of 6" in res.detail
    assert compare_values([1.0, 2.0], [1.0], TOL).detail == "[1, 2] vs [1]"


def test_strings_bools_and_absent_columns() -> None:
    assert compare_values("full", "full", TOL).status == "same"
    assert compare_values("full", "both", TOL).status == "different"
    assert compare_values(True, 1, TOL).status == "different"  # a bool is not a number
    assert compare_values([True, False], [True, True], TOL).index == (1,)
    assert compare_values(["a", "b"], ["a", "b"], TOL).status == "same"
    missing = compare_values(ABSENT, 3, TOL)
    assert missing.status == "missing" and missing.differs and "reference" in missing.detail


def test_what_never_decides() -> None:
    for path in ("record_id", "created_at", "provenance.numpy", "latency.p95_s",
                 "artifacts[sigma_w].sha256", "failures_note", "config.description",
                 "crosscheck.wall_time_s", "servo.latency.p50_s"):
        assert is_informational(path), path
    for path in ("config.thresholds", "traces.kinds.full.sigma_min", "seed",
                 "config.servo.perturb.latency_ticks", "robot.urdf_sha256"):
        assert not is_informational(path), path
