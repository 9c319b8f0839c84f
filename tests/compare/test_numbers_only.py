"""``jacolab compare --numbers-only`` and the numbers line of every verdict (issue 18, item 9).

The same UR5 motion written in radians and in degrees (``monitor --degrees``) gives records whose
numbers agree to rounding while their inputs differ (the file's hash, its angle unit): without
the flag the verdict is DIFFERENT and says the numbers are equivalent, naming what else differs;
with it the verdict is EQUIVALENT (exit 0) and names what it ignored. A change of the numbers
still decides under the flag, and the flag without a verdict (three records, no baseline) is an
error, exit 2.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from jacolab.api import run_motion
from jacolab.cli.app import app
from jacolab.compare.pair import Tolerance, compare_pair
from jacolab.record.columns import is_number_column
from jacolab.record.io import load_one
from tests.text import prose

RUNNER = CliRunner(env={"COLUMNS": "100"})
UR5_JOINTS = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
              "wrist_2_joint", "wrist_3_joint"]


def _motion(path: Path, *, degrees: bool, scale: float = 1.0) -> Path:
    """A 0.5 s UR5 motion at 100 Hz, elbow 1.2 -> 0.05 rad, in radians or degrees."""
    names = UR5_JOINTS
    t = np.linspace(0.0, 0.5, 51)
    q = np.zeros((t.size, len(names)))
    q[:, 1] = -0.6
    q[:, names.index("elbow_joint")] = np.linspace(1.2, 0.05, t.size) * scale
    q[:, 3] = -0.3
    q[:, 4] = 0.5
    values = np.degrees(q) if degrees else q
    lines = [",".join(["t", *names])]
    lines += [",".join(repr(float(x)) for x in (ti, *row)) for ti, row in zip(t, values,
                                                                             strict=True)]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def records(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("numbers")
    out: dict[str, Path] = {}
    for name, degrees, scale in (("rad", False, 1.0), ("deg", True, 1.0),
                                 ("other", False, 0.9)):
        motion = _motion(root / f"ur5-{name}.csv", degrees=degrees, scale=scale)
        record = run_motion(motion, out=root / name, plots=False, robot="ur5", name="ur5-motion",
                            degrees=degrees)
        out[name] = root / name / record.lab / record.record_id / "record.json"
    return out


def _compare(*args: str):
    result = RUNNER.invoke(app, ["compare", *args])
    print(result.stdout, result.stderr)
    return result


def test_numbers_columns() -> None:
    for path in ("traces.kinds.full.sigma_min", "events[full,0.05,down].elbow_deg",
                 "outcomes[full,0.05].outcome", "summary[full].min_w",
                 "failures[full,rank_deficient,control].tick", "servo.trace.qd_cmd_rad_s",
                 "servo.outcome.peak_joint_speed_ratio",
                 "samples.traces.kinds.full.w", "whole_run.traces.kinds.full.w.min"):
        assert is_number_column(path), path
    for path in ("config.rate_hz", "motion.sha256", "motion.angle_unit", "robot.urdf_sha256",
                 "provenance.numpy", "seed", "lab", "metrics.frame", "servo.controller",
                 "record_id"):
        assert not is_number_column(path), path


def test_radians_and_degrees_differ_only_outside_the_numbers(records: dict[str, Path]) -> None:
    pair = compare_pair(load_one(records["rad"]), load_one(records["deg"]), Tolerance())
    assert not pair.equivalent and pair.numbers_equivalent
    assert {c.path for c in pair.differing} == {"motion.sha256", "motion.angle_unit"}
    only = compare_pair(load_one(records["rad"]), load_one(records["deg"]), Tolerance(),
                        numbers_only=True)
    assert only.equivalent and only.numbers_only
    assert {c.path for c in only.ignored} >= {"motion.sha256", "motion.angle_unit"}


def test_without_the_flag_the_verdict_says_the_numbers_are_equal(
        records: dict[str, Path]) -> None:
    result = _compare(str(records["rad"]), str(records["deg"]))
    assert result.exit_code == 1
    text = prose(result.stdout)
    assert "DIFFERENT" in text
    line = text[text.index("The numbers are equivalent"):]
    assert "motion.sha256" in line and "motion.angle_unit" in line and "--numbers-only" in line


def test_numbers_only_compares_radians_and_degrees_equivalent(records: dict[str, Path]) -> None:
    result = _compare(str(records["rad"]), str(records["deg"]), "--numbers-only")
    assert result.exit_code == 0
    text = prose(result.stdout)
    assert "EQUIVALENT" in text and "numbers only" in text
    assert "Ignored by --numbers-only: 2 column(s) outside the numbers differ" in text
    assert "motion.angle_unit" in text


def test_numbers_only_json(records: dict[str, Path]) -> None:
    result = _compare(str(records["rad"]), str(records["deg"]), "--numbers-only", "--json")
    assert result.exit_code == 0
    data = json.loads(result.stdout)
    verdict = data["verdicts"][0]
    assert data["exit_code"] == 0 and verdict["equivalent"] and verdict["numbers_only"]
    assert {c["column"] for c in verdict["ignored"]} == {"motion.sha256", "motion.angle_unit"}


def test_numbers_only_still_catches_a_change_of_the_numbers(records: dict[str, Path]) -> None:
    result = _compare(str(records["rad"]), str(records["other"]), "--numbers-only")
    assert result.exit_code == 1
    assert "DIFFERENT" in result.stdout
    pair = compare_pair(load_one(records["rad"]), load_one(records["other"]), Tolerance(),
                        numbers_only=True)
    assert pair.differing and all(c.number for c in pair.differing)
    assert not pair.numbers_equivalent
    assert not math.isnan(pair.max_errors()[0])


def test_numbers_only_needs_a_verdict(records: dict[str, Path]) -> None:
    result = _compare(*(str(p) for p in records.values()), "--numbers-only")
    assert result.exit_code == 2
    assert "--numbers-only changes a verdict" in prose(result.stderr)
    assert "--baseline" in result.stderr
