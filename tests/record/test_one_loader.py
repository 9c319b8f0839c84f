"""jacolab.load_record rejects what `jacolab validate` rejects: one loader, one set of checks."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

import jacolab
from jacolab.api import run_lab
from jacolab.errors import RecordError
from jacolab.record.io import save_record, to_json
from jacolab.record.models import SCHEMA_VERSION, EvidenceRecord
from tests import warm

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def planar() -> EvidenceRecord:
    return run_lab("lab-planar", out=None, duration_s=0.2)


def _edit(path: tuple[str, ...], value: Any) -> Callable[[dict[str, Any]], None]:
    def apply(data: dict[str, Any]) -> None:
        node = data
        for key in path[:-1]:
            node = node[int(key)] if isinstance(node, list) else node[key]
        node[path[-1]] = value
    return apply


BROKEN: dict[str, Callable[[dict[str, Any]], None]] = {
    # pydantic accepts each of these; only the consistency checks catch them
    "summary extreme edited": _edit(("summary", "0", "min_sigma_min"), 1e-3),
    "lab renamed": _edit(("lab",), "lab-other"),
    "seed changed": _edit(("seed",), 7),
    # and these the schema or the JSON reader refuses
    "newer schema": _edit(("schema_version",), SCHEMA_VERSION + 1),
    "unknown field": _edit(("surprise",), 1),
    "wrong type": _edit(("traces", "t_s"), "soon"),
}


@pytest.mark.parametrize("case", sorted(BROKEN))
def test_the_api_and_validate_reject_the_same_broken_record(
    planar: EvidenceRecord, tmp_path: Path, case: str
) -> None:
    data = json.loads(to_json(planar))
    BROKEN[case](data)
    path = tmp_path / "record.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    with pytest.raises(RecordError):
        jacolab.load_record(path)
    done = warm.run(["validate", str(path)], cwd=ROOT, text=True)
    assert done.returncode != 0 and "Traceback" not in done.stderr, done.stdout + done.stderr


def test_truncated_and_nan_files_are_refused_by_both(
    planar: EvidenceRecord, tmp_path: Path
) -> None:
    text = to_json(planar)
    for name, bad in (("cut", text[: len(text) // 3]),
                      ("nan", text.replace('"sigma_min":[', '"sigma_min":[NaN,', 1))):
        path = tmp_path / name / "record.json"
        path.parent.mkdir()
        path.write_text(bad, encoding="utf-8")
        with pytest.raises(RecordError):
            jacolab.load_record(path)
        done = warm.run(["validate", str(path)], cwd=ROOT, text=True)
        assert done.returncode != 0 and "Traceback" not in done.stderr


def test_a_record_the_code_wrote_loads_through_both(planar: EvidenceRecord, tmp_path: Path) -> None:
    path = save_record(planar, tmp_path)
    assert jacolab.load_record(path) == planar
    done = warm.run(["validate", str(path)], cwd=ROOT, text=True)
    assert done.returncode == 0, done.stdout + done.stderr


def test_a_folder_of_records_is_refused_naming_the_newest(planar: EvidenceRecord,
                                                          tmp_path: Path) -> None:
    first = save_record(planar, tmp_path)
    later = planar.model_copy(update={"record_id": "29991231T235959Z-ffffff"})
    newest = save_record(later, tmp_path)
    lab_folder = first.parent.parent
    with pytest.raises(RecordError) as err:
        jacolab.load_record(lab_folder)
    text = str(err.value)
    assert f"{lab_folder} is not a record folder (no record.json in it); it holds 2 record(s)" \
        in text
    assert f"e.g. the newest, {newest.parent}." in text
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(RecordError, match=r"without a record\.json in it or below it"):
        jacolab.load_record(empty)


def test_a_lab_name_given_as_a_record_says_a_record_is_wanted(
    planar: EvidenceRecord, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    with pytest.raises(RecordError) as err:
        jacolab.load_record("lab-planar")
    assert "'lab-planar' is a lab name, not a record" in str(err.value)
    assert "make one with `jacolab run lab-planar`" in str(err.value)
    saved = save_record(planar, tmp_path / "records")
    with pytest.raises(RecordError) as err:
        jacolab.load_record("lab-planar")
    assert f"the newest here is {saved.parent.relative_to(tmp_path)}." in str(err.value)
    with pytest.raises(RecordError) as err:
        jacolab.load_record("no-such-lab")
    assert "lab name" not in str(err.value)
