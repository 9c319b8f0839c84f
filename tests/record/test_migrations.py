"""Schema evolution: the migration registry, and loading records of older and newer versions.

No record of an older schema version exists yet (SCHEMA_VERSION is 1, the first), so the
migration path is tested with a **synthetic** version-0 record derived from a current one: a
registered step 0 -> 1 undoes a made-up old layout (latency in milliseconds under ``latency_ms``,
no ``failures_note``). Replace it with a committed real old record when the schema first changes.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from jacolab.compare.pair import Tolerance, compare_pair
from jacolab.errors import RecordError, SchemaVersionError
from jacolab.record import migrations
from jacolab.record.io import LoadedRecord, load_one, parse_loaded, parse_record, to_json
from jacolab.record.migrations import Migration, migrate, oldest_readable
from jacolab.record.models import SCHEMA_VERSION, EvidenceRecord


def _v0_to_v1(data: dict[str, Any]) -> dict[str, Any]:
    latency = data.pop("latency_ms")
    data["latency"] = {k: (v / 1e3 if k.endswith("_s") else v) for k, v in latency.items()}
    data["failures_note"] = "migrated from schema version 0 (no failures note)."
    return data


SYNTHETIC_STEP = Migration(0, "synthetic: latency_ms -> latency (s); failures_note added",
                           ("latency", "failures_note"), _v0_to_v1)


def _as_v0(record: EvidenceRecord) -> dict[str, Any]:
    """The current record rewritten in the made-up version-0 layout."""
    data = json.loads(to_json(record))
    data["schema_version"] = 0
    latency = data.pop("latency")
    data["latency_ms"] = {k: (v * 1e3 if k.endswith("_s") else v) for k, v in latency.items()}
    del data["failures_note"]
    return data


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


def test_synthetic_v0_record_migrates_to_the_current_record(
    with_v0: None, ur5_record: EvidenceRecord, tmp_path: Path
) -> None:
    path = tmp_path / "old.json"
    path.write_text(json.dumps(_as_v0(ur5_record)))
    loaded = load_one(path)
    assert loaded.source_version == 0 and [m.from_version for m in loaded.migrations] == [0]
    assert loaded.record.schema_version == SCHEMA_VERSION
    assert loaded.record.latency.p50_s == pytest.approx(ur5_record.latency.p50_s, rel=1e-12)
    assert loaded.record.traces == ur5_record.traces
    # record.parse_record goes through the same registry
    assert parse_record(path.read_text(), str(path)).traces == ur5_record.traces


def test_compare_marks_migrated_columns_not_comparable(
    with_v0: None, ur5_record: EvidenceRecord
) -> None:
    old = parse_loaded(json.dumps(_as_v0(ur5_record)), Path("old.json"))
    new = LoadedRecord(Path("new.json"), ur5_record)
    pair = compare_pair(old, new, Tolerance())
    assert pair.equivalent  # latency and failures_note never decide; traces are equal
    assert "failures_note" not in pair.not_comparable  # informational, shown only
    # a migration that rewrote a deciding column makes it not comparable, named by the step
    step = Migration(0, "synthetic: elbow trace rebuilt", ("traces.elbow_deg",), _v0_to_v1)
    old.migrations = [step]
    pair = compare_pair(old, new, Tolerance())
    assert "schema v0 vs v1" in pair.not_comparable["traces.elbow_deg"]
    column = next(c for c in pair.columns if c.path == "traces.elbow_deg")
    assert column.status == "not_comparable"
