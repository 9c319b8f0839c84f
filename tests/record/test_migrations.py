"""Schema evolution: the migration registry, and loading records of older and newer versions.

The real path is tested with a **real** schema-v1 record, ``data/v1/lab-planar/<id>/record.json``
(44 KB): ``jacolab run lab-planar --rate 20 --no-plots`` written by jacolab at commit 1957def,
the last v1 release; and a **real** schema-v2 record, ``data/v2/lab-planar/<id>/record.json``
(46 KB), the same command written by jacolab at commit f7ec317, the last v2 commit. The
registry mechanics (chains, failing steps) use small synthetic steps.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from jacolab.compare.pair import Tolerance, compare_pair
from jacolab.errors import RecordError, SchemaVersionError
from jacolab.record import migrations
from jacolab.record.io import LoadedRecord, load_one
from jacolab.record.migrations import MIGRATIONS, Migration, migrate, oldest_readable
from jacolab.record.models import SCHEMA_VERSION, EvidenceRecord


def _v0_to_v1(data: dict[str, Any]) -> dict[str, Any]:
    latency = data.pop("latency_ms")
    data["latency"] = {k: (v / 1e3 if k.endswith("_s") else v) for k, v in latency.items()}
    data["failures_note"] = "migrated from schema version 0 (no failures note)."
    return data


SYNTHETIC_STEP = Migration(0, "synthetic: latency_ms -> latency (s); failures_note added",
                           ("latency", "failures_note"), _v0_to_v1)


@pytest.fixture
def with_v0(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(migrations.MIGRATIONS, 0, SYNTHETIC_STEP)


def test_current_version_is_returned_unchanged() -> None:
    data = {"schema_version": SCHEMA_VERSION, "x": 1}
    out, steps = migrate(data, "r.json", SCHEMA_VERSION)
    assert out is data and steps == []


def test_chain_of_steps_applies_in_order() -> None:
    calls: list[int] = []

    def step(v: int) -> Migration:
        def apply(d: dict[str, Any]) -> dict[str, Any]:
            calls.append(v)
            d[f"v{v + 1}"] = True
            return d
        return Migration(v, f"step {v}", (), apply)

    registry = {1: step(1), 2: step(2)}
    out, steps = migrate({"schema_version": 1}, "r.json", 3, registry)
    assert calls == [1, 2] and out["schema_version"] == 3 and out["v2"] and out["v3"]
    assert [s.to_version for s in steps] == [2, 3]
    assert oldest_readable(3, registry) == 1


def test_newer_version_fails_naming_both_versions() -> None:
    with pytest.raises(SchemaVersionError) as info:
        migrate({"schema_version": 9}, "new.json", 1)
    assert "new.json" in str(info.value) and "9" in str(info.value) and "(1)" in str(info.value)


def test_older_version_without_migration_fails_naming_both_versions() -> None:
    with pytest.raises(SchemaVersionError) as info:
        migrate({"schema_version": 0}, "old.json", 1, registry={})
    msg = str(info.value)
    assert "old.json" in msg and "schema_version 0" in msg and "version 1" in msg
    assert "no migration from 0 to 1" in msg


def test_missing_or_non_integer_version_names_the_field() -> None:
    for bad in ({}, {"schema_version": "1"}, {"schema_version": True}):
        with pytest.raises(RecordError, match="schema_version"):
            migrate(bad, "r.json", 1)


def test_a_failing_step_names_the_versions(with_v0: None) -> None:
    with pytest.raises(RecordError) as info:
        migrate({"schema_version": 0}, "broken.json", 1)
    assert "0 -> 1" in str(info.value) and "broken.json" in str(info.value)


def test_register_refuses_a_second_step_from_the_same_version(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(migrations, "MIGRATIONS", {})
    migrations.register(0, "first")(lambda d: d)
    with pytest.raises(ValueError, match="already exists"):
        migrations.register(0, "second")(lambda d: d)


V1_RECORD = (Path(__file__).parent / "data" / "v1" / "lab-planar" / "20261213T170638Z-f7d68a"
             / "record.json")


def test_a_real_v1_record_loads_through_the_v1_to_v2_and_v2_to_v3_steps() -> None:
    loaded = load_one(V1_RECORD)
    assert loaded.source_version == 1
    assert [m.from_version for m in loaded.migrations] == [1, 2, 3, 4]
    assert loaded.record.kind == "sweep"  # read off its sections by v3 -> v4
    assert loaded.record.schema_version == SCHEMA_VERSION == 5
    # the fields v2 added were never measured by v1: they stay null, not invented
    assert all(e.elbow_deg_interpolated is None for e in loaded.record.events)
    assert all(s.refined is None for s in loaded.record.summary)
    assert loaded.record.robot.velocity_limit_source == "urdf"
    assert loaded.record.provenance.blas_kernel is None
    assert all(f.value is None and f.quantity is None for f in loaded.record.failures)


V2_RECORD = (Path(__file__).parent / "data" / "v2" / "lab-planar" / "20261222T064606Z-9d01b2"
             / "record.json")
V3_FIELDS = ("pinocchio", "cpu_model", "cpu_features", "blas", "blas_version", "blas_kernel")


def test_a_real_v2_record_loads_through_the_v2_to_v3_step_with_the_new_fields_null() -> None:
    raw = json.loads(V2_RECORD.read_text())
    assert raw["schema_version"] == 2 and raw["failures"]  # a real v2 file, with labels
    loaded = load_one(V2_RECORD)
    assert loaded.source_version == 2 and [m.from_version for m in loaded.migrations] == [2, 3, 4]
    record = loaded.record
    assert record.schema_version == SCHEMA_VERSION == 5
    # never measured by v2: left null, not invented (nor parsed back from the message)
    assert all(getattr(record.provenance, name) is None for name in V3_FIELDS)
    assert [f.code for f in record.failures] == [f["code"] for f in raw["failures"]]
    assert all(f.value is None and f.quantity is None for f in record.failures)
    assert record.provenance.numpy == raw["provenance"]["numpy"]  # the rest is kept as is


def test_reproducing_a_real_v2_record_marks_the_v3_fields_not_comparable() -> None:
    from jacolab.rerun.reproduce import reproduce

    pair = reproduce(V2_RECORD, save=False).comparison
    assert pair.equivalent, [c.path for c in pair.differing]
    values = [p for p in pair.not_comparable if p.startswith("failures[")
              and p.endswith((".value", ".quantity"))]
    assert values and all("schema v2 vs v5" in pair.not_comparable[p] for p in values)
    assert "schema v2 vs v5" in pair.not_comparable["provenance.blas_kernel"]


def test_reproducing_a_real_v1_record_is_equivalent_with_the_v2_fields_not_comparable(
    tmp_path: Path,
) -> None:
    from jacolab.rerun.reproduce import reproduce

    result = reproduce(V1_RECORD, save=False)
    pair = result.comparison
    assert pair.equivalent, [c.path for c in pair.differing]
    new_fields = [p for p in pair.not_comparable if p.endswith("elbow_deg_interpolated")]
    assert new_fields and all("schema v1 vs v5" in pair.not_comparable[p] for p in new_fields)
    assert any(p.startswith("summary[position].refined") for p in pair.not_comparable)
    # the traces v1 measured are compared, each by its tolerance class: bit for bit on the
    # machine that wrote the record, within rounding on another CPU or BLAS kernel
    traces = [c for c in pair.columns if c.path.startswith("traces.")]
    assert traces and all(c.status in ("same", "close") and c.tclass for c in traces)


def test_a_v1_servo_config_reruns_the_per_joint_stop_it_ran() -> None:
    data = {"schema_version": 1, "config": {"mode": "servo", "servo": {"controller": "pinv"}}}
    out, steps = migrate(data, "old.json", 2)
    assert out["config"]["servo"]["stop"] == "per-joint" and [s.from_version for s in steps] == [1]
    assert migrate(data, "old.json", 3)[0]["config"]["servo"]["stop"] == "per-joint"
    assert "stop" not in data["config"]["servo"]  # the input is not modified
    sweep = {"schema_version": 1, "config": {"mode": "sweep", "servo": None}}
    assert migrate(sweep, "old.json", 2)[0]["config"]["servo"] is None


def test_a_v2_servo_record_keeps_its_stop_mode() -> None:
    data = {"schema_version": 2, "config": {"servo": {"stop": "coordinated"}}}
    assert migrate(data, "new.json", 3)[0]["config"]["servo"]["stop"] == "coordinated"


def test_compare_marks_columns_a_migration_rewrote_not_comparable(
    ur5_record: EvidenceRecord,
) -> None:
    old = LoadedRecord(Path("old.json"), ur5_record, source_version=1)
    new = LoadedRecord(Path("new.json"), ur5_record)
    step = Migration(1, "synthetic: elbow trace rebuilt", ("traces.elbow_deg",), _v0_to_v1)
    old.migrations = [step]
    pair = compare_pair(old, new, Tolerance())
    assert "schema v1 vs v5" in pair.not_comparable["traces.elbow_deg"]
    column = next(c for c in pair.columns if c.path == "traces.elbow_deg")
    assert column.status == "not_comparable"
    assert "traces.q_rad" not in pair.not_comparable


def test_a_changed_pattern_matches_element_names_with_a_star() -> None:
    from jacolab.compare.pair import _under

    assert _under("events[full,0.05,down].t_s_interpolated", "events[*].t_s_interpolated")
    assert not _under("events[full,0.05,down].t_s", "events[*].t_s_interpolated")
    assert _under("summary[full].refined.sigma_min", "summary[*].refined")
    assert _under("summary[full].refined", "summary[*].refined")
    assert not _under("summary[full].refinedx", "summary[*].refined")
    assert _under("ellipses[near-singular: min full sigma_min = 0.0162].tick",
                  "ellipses[near-singular*]")
    assert not _under("ellipses[healthy (start of sweep)].tick", "ellipses[near-singular*]")
    assert _under("metrics.definitions[#]", "metrics.definitions")


def test_the_v3_to_v4_step_reads_the_kind_off_the_sections_once() -> None:
    """v4 states each record's kind; a v3 record's comes from the sections it has: the only
    place that still looks."""
    step = MIGRATIONS[3]
    assert step.changed == ("kind",)
    for sections, kind in (({"servo": {"x": 1}}, "servo"), ({"motion": {"x": 1}}, "motion"),
                           ({"servo": None, "motion": None}, "sweep"), ({}, "sweep")):
        assert step.apply({"schema_version": 3, **sections})["kind"] == kind
