"""The cross-check: every preset agrees, and each deliberate convention mistake is caught and named.

The mistakes are made for real (Pinocchio asked for LOCAL or WORLD axes, PyBullet asked for the
Jacobian at the tool link's centre of mass), never simulated by editing numbers.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from jacolab.crosscheck.cross_check import EXACT_TOL, build_panel, cross_check, crosscheck_failures
from jacolab.crosscheck.finite_diff import fd_jacobian
from jacolab.kinematics.so3 import so3_log
from jacolab.record.io import parse_record, to_json
from jacolab.record.models import EvidenceRecord
from jacolab.robot.kinematic import KinematicArm
from jacolab.robot.pinocchio_model import PinocchioJacobian
from jacolab.robot.sources import PRESETS, resolve_urdf


def _arm(name: str, tool: str | None = None) -> KinematicArm:
    preset = PRESETS[name]
    return KinematicArm(resolve_urdf(preset.urdf), tool or preset.tool_link)


@pytest.fixture(scope="module")
def ur5() -> Iterator[KinematicArm]:
    with _arm("ur5") as arm:
        yield arm


@pytest.fixture(scope="module")
def kuka() -> Iterator[KinematicArm]:
    with _arm("kuka") as arm:  # lbr_iiwa_link_7: centre of mass 0.02 m from the frame origin
        yield arm


def test_every_preset_agrees(preset_arm: tuple[str, KinematicArm]) -> None:
    name, arm = preset_arm
    section = cross_check(arm, build_panel(arm, seed=7, n_random=10), seed=7)
    pairs = {p.pair: p for p in section.pairs}
    assert section.verdict == "agree", section.summary
    exact = pairs["pybullet vs pinocchio"]
    assert max(exact.max_abs_linear or 1, exact.max_abs_angular or 1) < 1e-12
    fd = pairs["pybullet vs finite_difference"]
    assert fd.tolerance_linear is not None and fd.tolerance_linear < 2e-4
    assert section.panel_size == 10 and section.seed == 7
    assert (section.closed_form is not None) == (name in ("ur5", "planar"))
    assert not section.diagnoses and not crosscheck_failures(section)


@pytest.mark.parametrize("reference", ["LOCAL", "WORLD"])
@pytest.mark.parametrize("robot", ["ur5", "kuka"])
def test_wrong_pinocchio_reference_is_caught_and_named(
    robot: str, reference: str, ur5: KinematicArm, kuka: KinematicArm
) -> None:
    arm = ur5 if robot == "ur5" else kuka
    section = cross_check(arm, build_panel(arm, seed=1, n_random=8), seed=1,
                          pinocchio_reference=reference)  # type: ignore[arg-type]
    assert section.verdict == "disagree"
    bad = [p for p in section.pairs if not p.agree]
    assert {p.pair for p in bad} == {"pybullet vs pinocchio", "pinocchio vs finite_difference"}
    (diagnosis,) = section.diagnoses
    assert diagnosis.startswith("pinocchio disagrees")
    assert f"mistake {reference} " in diagnosis
    assert all(p.diagnosis == diagnosis for p in bad)
    labels = crosscheck_failures(section)
    assert labels and all(f.category == "evaluation" for f in labels)
    assert all(reference in f.message for f in labels)


def test_jacobian_at_the_centre_of_mass_is_caught_and_named(kuka: KinematicArm) -> None:
    section = cross_check(kuka, build_panel(kuka, seed=2, n_random=8), seed=2,
                          pybullet_point="com")
    assert section.verdict == "disagree"
    assert math.isclose(section.tool_com_offset_m, 0.02, rel_tol=1e-6)
    (diagnosis,) = section.diagnoses
    assert diagnosis.startswith("pybullet disagrees")
    assert "mistake COM " in diagnosis and "centre of mass" in diagnosis
    assert {p.pair for p in section.pairs if not p.agree} == {
        "pybullet vs pinocchio", "pybullet vs finite_difference"}


def test_centre_of_mass_blind_spot_is_stated(ur5: KinematicArm) -> None:
    section = cross_check(ur5, build_panel(ur5, seed=3, n_random=4), seed=3,
                          pybullet_point="com")
    assert section.tool_com_offset_m == 0.0
    assert section.verdict == "agree"
    assert "cannot show on this link" in section.summary


def test_determinant_pair_on_ur5(ur5: KinematicArm) -> None:
    section = cross_check(ur5, build_panel(ur5, seed=4, n_random=8), seed=4)
    (det,) = [p for p in section.pairs if p.quantity == "determinant"]
    assert det.agree and det.max_abs_det is not None and det.max_abs_det < EXACT_TOL


def test_finite_difference_step_is_chosen_for_float32(kuka: KinematicArm) -> None:
    q = np.array([0.3, 0.5, -0.2, 1.0, 0.4, -0.7, 0.9])
    kuka.set_q(q)
    exact = kuka.jacobian()
    good = np.abs(fd_jacobian(kuka, q, 1e-2) - exact).max()
    tiny = np.abs(fd_jacobian(kuka, q, 1e-6) - exact).max()
    assert good < 1e-4 < tiny  # float32 FK: a tiny step is ruined by rounding


def test_so3_log_inverts_a_rotation() -> None:
    axis = np.array([1.0, -2.0, 0.5]) / np.linalg.norm([1.0, -2.0, 0.5])
    for angle in (1e-9, 1e-3, 0.4, 2.5):
        k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        rot = np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k
        assert np.allclose(so3_log(rot), angle * axis, atol=1e-12)


BRANCHED = """<?xml version="1.0"?>
<robot name="branched">
  <link name="base_link">{inertial}</link>
  <link name="side_link">{inertial}</link>
  <link name="upper">{inertial}</link>
  <link name="fore">{inertial}</link>
  <link name="tip">{inertial}</link>
  <joint name="a_side_joint" type="revolute"><parent link="base_link"/><child link="side_link"/>
    <origin xyz="0 0.3 0"/><axis xyz="1 0 0"/><limit lower="-1" upper="1" velocity="1" effort="1"/>
  </joint>
  <joint name="j1" type="revolute"><parent link="base_link"/><child link="upper"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" velocity="1" effort="1"/>
  </joint>
  <joint name="j2" type="continuous"><parent link="upper"/><child link="fore"/>
    <origin xyz="0.4 0 0"/><axis xyz="0 0 1"/></joint>
  <joint name="tip_joint" type="fixed"><parent link="fore"/><child link="tip"/>
    <origin xyz="0.3 0 0"/></joint>
</robot>
""".format(inertial='<inertial><origin xyz="0 0 0"/><mass value="1"/><inertia ixx="1e-3" '
           'ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/></inertial>')


def test_joints_are_matched_by_name_not_index(tmp_path: Path) -> None:
    urdf = tmp_path / "branched.urdf"
    urdf.write_text(BRANCHED)
    with KinematicArm(urdf, "tip") as arm:
        assert arm.joint_names == ["j1", "j2"]
        pin_jac = PinocchioJacobian(urdf, "tip", arm.joint_names)
        # Pinocchio puts the side branch first and gives the continuous j2 two q entries
        assert pin_jac._columns == [1, 2] and pin_jac.model.nq == 4
        section = cross_check(arm, build_panel(arm, seed=5, n_random=8), seed=5)
    assert section.verdict == "agree", section.summary


def test_every_run_record_carries_the_crosscheck(ur5_record: EvidenceRecord) -> None:
    cross = ur5_record.crosscheck
    assert cross is not None and cross.verdict == "agree"
    assert cross.n_random > 0 and cross.n_trajectory > 0 and cross.n_crossing > 0
    assert cross.panel_size == len(cross.panel) <= 60
    crossing_ticks = {p.tick for p in cross.panel if p.source == "crossing"}
    assert crossing_ticks <= {e.tick for e in ur5_record.events}
    for p in cross.panel:
        if p.tick is not None:
            assert p.q_rad == ur5_record.traces.q_rad[p.tick]
    assert cross.fd_step_rad == 1e-2
    text = to_json(ur5_record)
    assert "NaN" not in text and "Infinity" not in text
    assert parse_record(text) == ur5_record


def test_ur5_crossing_events_name_the_elbow(ur5_record: EvidenceRecord) -> None:
    assert ur5_record.events
    for e in ur5_record.events:
        assert e.singularity_kind == "elbow"
        assert len(e.v_min) == 6
