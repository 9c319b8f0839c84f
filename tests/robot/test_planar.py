"""The planar two-link arm: a deterministic generated URDF, PyBullet against the closed form, and
the worked example's identities (never its textbook numbers)."""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

import numpy as np
import pytest

from jacolab.api import run_lab
from jacolab.files import file_sha256
from jacolab.kinematics.closed_forms import planar_jacobian
from jacolab.record.io import parse_record, to_json
from jacolab.record.models import EvidenceRecord
from jacolab.robot.kinematic import KinematicArm
from jacolab.robot.planar import (
    PLANAR_JOINTS,
    PLANAR_L1_M,
    PLANAR_L2_M,
    WORKED_EXAMPLE_ELBOW_DEG,
    planar_urdf_text,
    write_planar_urdf,
)
from jacolab.robot.sources import PRESETS, resolve_urdf

L1, L2 = PLANAR_L1_M, PLANAR_L2_M


def test_generated_urdf_is_deterministic_and_cached(tmp_path: Path,
                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("JACOLAB_CACHE", str(tmp_path / "cache"))
    assert planar_urdf_text() == planar_urdf_text()
    path = resolve_urdf(PRESETS["planar"].urdf)
    assert path.parent == (tmp_path / "cache").resolve()
    sha = hashlib.sha256(planar_urdf_text().encode()).hexdigest()
    assert file_sha256(path) == sha
    assert write_planar_urdf() == path and file_sha256(path) == sha
    path.write_text("stale")
    assert file_sha256(write_planar_urdf()) == sha


def test_other_lengths_give_other_bytes() -> None:
    assert planar_urdf_text(0.5, 0.4) != planar_urdf_text(0.6, 0.4)
    with pytest.raises(ValueError):
        planar_urdf_text(0.0, 0.4)


def test_pybullet_matches_the_closed_form() -> None:
    with KinematicArm(resolve_urdf(PRESETS["planar"].urdf), PRESETS["planar"].tool_link) as arm:
        assert tuple(arm.joint_names) == PLANAR_JOINTS
        arm.set_q(np.zeros(2))
        assert np.allclose(arm.tool_pose()[0], [L1 + L2, 0.0, 0.0], atol=1e-6)
        for q in np.random.default_rng(5).uniform(-math.pi, math.pi, size=(20, 2)):
            arm.set_q(q)
            assert np.abs(arm.jacobian() - planar_jacobian(q, L1, L2)).max() < 1e-12


@pytest.fixture(scope="module")
def planar_record() -> EvidenceRecord:
    return run_lab("lab-planar", out=None)


def test_lab_planar_monitors_position_rows_and_crosschecks(planar_record: EvidenceRecord) -> None:
    assert planar_record.config.jacobian == "position"
    assert planar_record.robot.urdf_source == "generated:planar-2link"
    cross = planar_record.crosscheck
    assert cross is not None and cross.verdict == "agree"
    assert {p.pair for p in cross.pairs} >= {
        "analytic vs pybullet", "analytic vs finite_difference",
        "analytic vs pybullet (determinant)"}
    assert not [f for f in planar_record.failures if f.category == "evaluation"]
    # the sweep really reaches the singularity the closed form predicts (sin q2 = 0)
    assert planar_record.summary[0].min_rank == 1


def test_worked_example_identities(planar_record: EvidenceRecord) -> None:
    cross = planar_record.crosscheck
    assert cross is not None and cross.worked_example is not None
    ex = cross.worked_example
    assert math.isclose(ex.q1_deg, 35.0)
    rows = {(r.elbow_deg, r.method): r for r in ex.rows}
    assert sorted({r.elbow_deg for r in ex.rows}) == sorted(WORKED_EXAMPLE_ELBOW_DEG)
    fd_tol = next(p.tolerance_linear for p in cross.pairs
                  if p.pair == "analytic vs finite_difference")
    assert fd_tol is not None
    for deg in WORKED_EXAMPLE_ELBOW_DEG:
        w = L1 * L2 * abs(math.sin(math.radians(deg)))
        an, fd, pb = (rows[(deg, m)] for m in ("analytic", "finite_difference", "pybullet"))
        for r in (an, fd, pb):
            assert math.isclose(r.sigma_min * r.sigma_max, r.w, rel_tol=1e-12, abs_tol=1e-18)
        assert math.isclose(an.w, w, rel_tol=1e-12, abs_tol=1e-15)
        assert math.isclose(pb.w, an.w, rel_tol=1e-9, abs_tol=1e-12)
        assert abs(fd.sigma_min - an.sigma_min) < fd_tol * 2
        assert abs(fd.sigma_max - an.sigma_max) < fd_tol * 2
        if deg == 0.0:
            for r in (an, fd, pb):
                assert r.rank == 1 and r.kappa is None and r.joint_speed_rad_s is None
        else:
            assert an.joint_speed_rad_s is not None and an.kappa is not None
            assert math.isclose(an.joint_speed_rad_s, ex.task_speed_mps / an.sigma_min)
            assert math.isclose(an.kappa, an.sigma_max / an.sigma_min)


def test_planar_record_round_trips(planar_record: EvidenceRecord) -> None:
    text = to_json(planar_record)
    assert "NaN" not in text and "Infinity" not in text
    assert parse_record(text) == planar_record
