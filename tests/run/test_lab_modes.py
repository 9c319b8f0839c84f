"""The lab-mode seam: a new kind of run is one module and one registry entry.

The toy mode below lives in this test module only: it registers itself and its record kind,
runs through the one :func:`jacolab.run.modes.execute` (URDF, model, monitor, assembly, save),
and its record loads back, validates and is frozen, without any change to the package.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pydantic
import pytest

from jacolab.errors import SpecError
from jacolab.record.io import load_record
from jacolab.record.models import (
    RECORD_KINDS,
    EvidenceRecord,
    ServoRecord,
    SweepRecord,
    register_record_kind,
)
from jacolab.record.validate import validate_paths
from jacolab.run.assemble import latency_summary, threshold_sections, velocity_ellipses
from jacolab.run.modes import MODES, LabSession, Measured, execute, get_mode, register_mode
from jacolab.run.monitor import run_sweep
from jacolab.spec.lab import LabSpec, load_lab, resolve_spec


class ToyRecord(EvidenceRecord):
    """A record kind of the toy mode: a sweep's sections, its own kind."""

    kind: Literal["toy"] = "toy"
    servo: None = None
    motion: None = None


class ToyMode:
    """Straighten the elbow linearly in 40 ticks, measured by the real monitor loop."""

    name = "toy"
    record_kind = "toy"
    spec_section: str | None = None
    record_sections: tuple[str, ...] = ()
    figures: tuple[str, ...] = ()

    def check(self, spec: LabSpec, options: Mapping[str, Any]) -> None:
        if options:
            raise SpecError(f"the toy mode takes no options, got {sorted(options)}")

    def measure(self, session: LabSession) -> Measured:
        arm = session.arm
        spec = resolve_spec(session.spec, arm.joint_names, arm.limits.lower_rad.tolist(),
                            arm.limits.upper_rad.tolist(), session.posture)
        n, e = 40, arm.joint_index(spec.elbow_joint)
        q0 = np.array([spec.posture_rad.get(name, 0.0) for name in arm.joint_names])
        q_rad = np.tile(q0, (n, 1))
        q_rad[:, e] = np.radians(np.linspace(spec.elbow_from_deg, spec.elbow_to_deg, n))
        t_s = np.linspace(0.0, 1.0, n)
        sweep = run_sweep(arm, q_rad, spec.kinds, task_speed=spec.task_speed_mps,
                          rank_rtol=spec.rank_rtol)
        elbow_deg = session.elbow_deg(spec, q_rad)
        return Measured(
            spec=spec, t_s=t_s, q_rad=q_rad, metrics=sweep.kinds,
            crossings=threshold_sections(spec, sweep.kinds, t_s, elbow_deg),
            latency=latency_summary(sweep.latency_ns, spec.latency_budget_s, "toy loop"),
            ellipses=velocity_ellipses(sweep, elbow_deg, spec.kinds[0], "toy start"),
            failures=[], jacobians=sweep.jacobians)


@pytest.fixture
def toy() -> Iterator[ToyMode]:
    mode = ToyMode()
    register_record_kind(ToyRecord)
    register_mode(mode)
    yield mode
    MODES.pop("toy", None)
    RECORD_KINDS.pop("toy", None)


def test_a_toy_mode_registers_runs_saves_and_validates_without_touching_the_package(
    toy: ToyMode, tmp_path: Path
) -> None:
    record = execute("toy", load_lab("lab-planar"), out=tmp_path, command="toy test")
    assert isinstance(record, ToyRecord) and record.kind == "toy"
    assert len(record.traces.t_s) == 40 and record.crosscheck is not None
    path = tmp_path / record.lab / record.record_id / "record.json"
    loaded = load_record(path)
    assert isinstance(loaded, ToyRecord) and loaded == record
    (result,) = validate_paths([path])
    assert result.ok, result
    with pytest.raises(SpecError, match="no options"):
        execute("toy", load_lab("lab-planar"), options={"x": 1})


def test_an_unknown_mode_names_the_modes() -> None:
    with pytest.raises(SpecError, match=r"motion, .*servo, sweep"):
        get_mode("bogus")


@pytest.fixture(scope="module")
def saved(tmp_path_factory: pytest.TempPathFactory) -> dict[str, EvidenceRecord]:
    from jacolab.run.lab import run_lab

    out = tmp_path_factory.mktemp("records")
    found = {}
    for lab in ("lab-ur5", "lab-ur5-servo"):  # their kinds and models are read, not their ticks
        record = run_lab(lab, out=out, duration_s=0.05)
        found[lab] = load_record(out / lab / record.record_id / "record.json")
    return found


def test_sweep_and_servo_records_carry_their_kind_and_load_as_their_model(
    saved: dict[str, EvidenceRecord],
) -> None:
    sweep, servo = saved["lab-ur5"], saved["lab-ur5-servo"]
    assert (sweep.kind, servo.kind) == ("sweep", "servo")
    assert isinstance(sweep, SweepRecord) and isinstance(servo, ServoRecord)
    assert servo.servo.outcome is not None  # a ServoRecord always has its section


def test_a_loaded_record_is_frozen(saved: dict[str, EvidenceRecord]) -> None:
    record = saved["lab-ur5"]
    for field, value in (("lab", "other"), ("failures", []), ("kind", "servo")):
        with pytest.raises(pydantic.ValidationError, match="frozen"):
            setattr(record, field, value)
    changed = record.model_copy(update={"failures_note": "x"})
    assert changed.failures_note == "x" and record.failures_note != "x"


def test_a_record_whose_kind_disagrees_with_its_sections_is_refused(
    saved: dict[str, EvidenceRecord], tmp_path: Path
) -> None:
    import json

    from jacolab.errors import RecordError

    data = json.loads(saved["lab-ur5"].model_dump_json())
    for kind, words in (("servo", "servo"), ("bogus", "unknown record kind 'bogus'")):
        path = tmp_path / f"{kind}.json"
        path.write_text(json.dumps({**data, "kind": kind}))
        with pytest.raises(RecordError, match=words):
            load_record(path)


def test_at_most_three_modules_read_a_record_kind_off_its_optional_sections() -> None:
    """A record's kind is its ``kind`` field (or its model): code branches on that, not on
    whether ``servo`` or ``motion`` happens to be present."""
    import re

    import jacolab

    pattern = re.compile(r"(?<!config)(?<!spec)(?<!samples)\.(servo|motion) is (not )?None"
                         r"|get\(\"(servo|motion)\"\) is (not )?None")
    root = Path(jacolab.__file__).parent
    hits = sorted(str(p.relative_to(root)) for p in root.rglob("*.py")
                  if pattern.search(p.read_text(encoding="utf-8")))
    assert len(hits) <= 3, hits
    assert "record/migrations.py" in hits  # the v3 -> v4 step, the one place that must look


def test_the_record_docs_say_what_records_hold_about_joint_limits() -> None:
    """Issue 18 item 14: the docs (field description, docs/record.md, docs/monitor.md) must say
    what records hold: presets write joint_limits; only an arm with no limited joint has none.
    Fails when either the docs or the records drift."""
    from pathlib import Path

    from jacolab.api import run_lab
    from jacolab.record.models import EvidenceRecord

    root = Path(__file__).resolve().parents[2]
    described = EvidenceRecord.model_fields["joint_limits"].description or ""
    pages = [described, (root / "docs" / "record.md").read_text(encoding="utf-8"),
             (root / "docs" / "monitor.md").read_text(encoding="utf-8")]
    for text in pages:
        assert "null for preset labs" not in text and "Preset labs do not write" not in text
    assert "written for every run of an arm with position limits (presets" in described
    for lab in ("lab-planar", "lab-ur5"):
        rec = run_lab(lab, out=None, plots=False, duration_s=0.05)
        assert rec.joint_limits is not None, f"{lab}: the docs say presets write joint_limits"
