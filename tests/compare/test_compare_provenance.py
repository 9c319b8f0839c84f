"""compare shows where two records were computed (CPU, vector extensions, BLAS kernel,
package versions) as information: it never changes the verdict."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from jacolab.cli.app import app
from jacolab.compare.environment import ENV_FIELDS, environment_differences, provenance_differences
from jacolab.compare.pair import Tolerance, compare_pair
from jacolab.record.io import LoadedRecord, load_one
from jacolab.record.models import EvidenceRecord
from jacolab.report.compare_render import verdict_lines
from tests.text import prose

runner = CliRunner()


@pytest.fixture(scope="module")
def pair_files(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """Two saved runs of the same lab; the second's provenance edited to another machine."""
    from jacolab.api import run_lab

    out = tmp_path_factory.mktemp("records")
    a = run_lab("lab-planar", out=out, plots=False, duration_s=0.2, rate_hz=100.0)
    path_a = out / a.lab / a.record_id / "record.json"
    data = json.loads(path_a.read_text())
    data["record_id"] = a.record_id[:-6] + "000000"
    p = data["provenance"]
    p.update(cpu_model="Intel(R) Xeon(R) Platinum 8375C", blas_kernel="SkylakeX",
             blas_version="0.3.30", pinocchio="4.0.0",
             cpu_features=[*(p["cpu_features"] or []), "AVX512F"])
    path_b = out / a.lab / data["record_id"] / "record.json"
    path_b.parent.mkdir()
    path_b.write_text(json.dumps(data))
    return path_a, path_b


def test_env_fields_include_where_it_was_computed() -> None:
    assert {"cpu_model", "cpu_features", "blas", "blas_version", "blas_kernel",
            "pinocchio"} <= set(ENV_FIELDS)


def test_provenance_differences_name_each_field(pair_files: tuple[Path, Path]) -> None:
    a, b = (load_one(p).record for p in pair_files)
    lines = provenance_differences(a.provenance, b.provenance)
    assert any(line.startswith("cpu_model: ") and "8375C" in line for line in lines)
    assert "blas_kernel: Haswell -> SkylakeX" in lines or any(
        line.startswith("blas_kernel:") and line.endswith("-> SkylakeX") for line in lines)
    assert "cpu_features: +AVX512F" in lines
    assert any(line.startswith("pinocchio:") for line in lines)
    assert environment_differences(a, b)[:len(lines)] == lines


def test_not_recorded_fields_say_so(pair_files: tuple[Path, Path]) -> None:
    a = load_one(pair_files[0]).record
    old = a.provenance.model_copy(update={"blas_kernel": None, "cpu_features": None})
    lines = provenance_differences(old, a.provenance)
    assert any(line.startswith("blas_kernel: (not recorded) -> ") for line in lines)
    assert any(line.startswith("cpu_features: (not recorded) -> ") for line in lines)


def test_provenance_differences_never_change_the_verdict(pair_files: tuple[Path, Path]) -> None:
    a, b = (load_one(p) for p in pair_files)
    pair = compare_pair(a, b, Tolerance())
    assert pair.equivalent, verdict_lines(pair)
    line = next(x for x in verdict_lines(pair) if x.startswith("Computed on"))
    assert "never deciding" in line and "blas_kernel" in line and "SkylakeX" in line


def test_same_machine_says_so(pair_files: tuple[Path, Path]) -> None:
    a = load_one(pair_files[0])
    same = LoadedRecord(a.path, a.record.model_copy(deep=True))
    line = next(x for x in verdict_lines(compare_pair(a, same, Tolerance()))
                if x.startswith("Computed on"))
    assert line.startswith("Computed on: the same CPU, BLAS kernel and package versions")


def _compare(*args: str) -> Any:
    result = runner.invoke(app, ["compare", *args])
    print(result.output)
    return result


def test_cli_compare_lists_the_machine_and_stays_equivalent(
    pair_files: tuple[Path, Path],
) -> None:
    result = _compare(*map(str, pair_files))
    assert result.exit_code == 0, result.output
    text = prose(result.output)
    assert "EQUIVALENT" in text and "Computed on (information, never deciding)" in text
    assert "SkylakeX" in text and "computed on: BLAS" in text


def test_cli_compare_json_lists_the_environment(pair_files: tuple[Path, Path]) -> None:
    result = _compare(*map(str, pair_files), "--format", "json")
    assert result.exit_code == 0
    verdict = json.loads(result.output)["verdicts"][0]
    assert verdict["equivalent"] is True
    assert "cpu_features: +AVX512F" in verdict["environment"]
    assert any(e.startswith("blas_kernel:") for e in verdict["environment"])


def test_a_record_is_saved_with_its_machine(pair_files: tuple[Path, Path]) -> None:
    record: EvidenceRecord = load_one(pair_files[0]).record
    assert record.provenance.blas_kernel and record.provenance.cpu_model
