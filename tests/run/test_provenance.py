"""Provenance says where a record was computed, and failure labels carry their measured figure."""

from __future__ import annotations

import importlib.metadata
import math
import platform
import re
from pathlib import Path

import pytest

from jacolab.record.models import EvidenceRecord, FailureLabel, finite_or_none
from jacolab.run import provenance
from jacolab.run.provenance import _cpu_model, collect_provenance, machine_provenance


def test_provenance_names_the_cpu_its_extensions_the_blas_kernel_and_pinocchio() -> None:
    p = collect_provenance("test")
    assert p.pinocchio == importlib.metadata.version("pin")
    assert p.cpu_model
    assert p.cpu_features and all(isinstance(f, str) for f in p.cpu_features)
    if platform.machine() in ("x86_64", "AMD64"):
        assert "SSE2" in p.cpu_features  # the x86-64 baseline
    # numpy's wheels bundle OpenBLAS; its kernel is picked per CPU when numpy loads
    assert p.blas == "openblas" and p.blas_version and p.blas_kernel
    assert p.model_dump(mode="json")["cpu_features"] == p.cpu_features  # strict JSON


def test_the_machine_part_is_collected_once_per_process() -> None:
    assert machine_provenance() is machine_provenance()
    assert provenance.machine_provenance.cache_info().hits >= 1


def test_cpu_model_reads_cpuinfo_and_falls_back_to_platform(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    info = tmp_path / "cpuinfo"
    info.write_text("processor\t: 0\nmodel name\t: Example CPU 9000\nflags\t: sse2\n")
    assert _cpu_model(info) == "Example CPU 9000"
    monkeypatch.setattr(platform, "processor", lambda: "x86_64")
    info.write_text("processor\t: 0\n")
    assert _cpu_model(info) == "x86_64"
    assert _cpu_model(tmp_path / "missing") == "x86_64"
    monkeypatch.setattr(platform, "processor", lambda: "")
    assert _cpu_model(tmp_path / "missing") is None


def test_a_record_carries_the_machine_fields(ur5_record: EvidenceRecord) -> None:
    p = ur5_record.provenance
    assert p.blas_kernel == machine_provenance()["blas_kernel"]
    assert p.cpu_model == machine_provenance()["cpu_model"]


def test_finite_or_none_keeps_labels_strict_json() -> None:
    assert finite_or_none(None) is None
    assert finite_or_none(math.inf) is None and finite_or_none(math.nan) is None
    assert finite_or_none(0.25) == 0.25
    with pytest.raises(ValueError, match="finite"):
        FailureLabel(category="control", code="x", message="m", value=math.inf)


def _printed(label: FailureLabel) -> list[float]:
    return [float(x) for x in re.findall(r"-?\d+(?:\.\d+)?(?:e[-+]?\d+)?", label.message)]


def test_every_label_of_a_run_carries_the_figure_its_message_prints(
    ur5_record: EvidenceRecord,
) -> None:
    measured = [f for f in ur5_record.failures if f.code != "latency_over_budget"]
    assert measured
    names = {d.name for d in ur5_record.metrics.definitions}
    for label in measured:
        assert label.value is not None and label.quantity, label
        # the value is the number the sentence prints (to the digits it prints)
        assert any(math.isclose(label.value, x, rel_tol=5e-3, abs_tol=1e-300)
                   for x in _printed(label)), (label.value, label.message)
        if label.code == "rank_deficient":
            assert label.quantity == "sigma_min" and label.quantity in names
            kind = next(k for k in ur5_record.traces.kinds if k == label.kind)
            assert label.tick is not None
            assert label.value == ur5_record.traces.kinds[kind].sigma_min[label.tick]


def test_a_joint_speed_label_holds_the_joint_speed(ur5_record: EvidenceRecord) -> None:
    label = next((f for f in ur5_record.failures if f.code == "joint_speed_over_limit"), None)
    if label is None:
        pytest.skip("this run has no joint_speed_over_limit label")
    assert label.quantity == "joint_speed_rad_s"
    assert label.value is None or f"{label.value:.4g} rad/s" in label.message
