"""Issue 18 item 5: Panda records state that full extension is an exact rank loss only with
panda_joint5 = 0, and give the minimum the run actually reached (record and console)."""

from __future__ import annotations

import io

import pytest
from rich.console import Console

from jacolab.api import run_lab
from jacolab.report.run_summary import straight_elbow_lines
from tests.text import prose

PANDA_URDF = "example-robot-data:panda_description/urdf/panda.urdf"


def test_the_panda_lab_states_the_q5_condition_and_the_minimum_it_reached() -> None:
    record = run_lab("lab-panda", out=None)
    ext = record.full_extension
    assert ext is not None and ext.preset == "panda"
    assert ext.angle_deg == pytest.approx(-26.757268, abs=1e-6)
    assert ext.condition_joint == "panda_joint5" and ext.condition_rad == 0.0
    assert ext.condition_met is True and ext.run_rad == 0.0
    refined = next(s.refined for s in record.summary if s.kind == "full")
    assert refined is not None
    assert (ext.reached_sigma_min, ext.reached_rank, ext.reached_elbow_deg) == (
        refined.sigma_min, refined.rank, refined.elbow_deg)
    assert ext.reached_rank == 5 and ext.reached_sigma_min < 1e-12
    text = prose(" ".join(straight_elbow_lines(record)))
    assert "only with panda_joint5 = 0 rad" in text
    assert f"reached is {refined.sigma_min:.3g} (rank 5 of 6, an exact rank loss)" in text
    assert "full extension" in text


def test_a_panda_posture_off_the_condition_says_it_and_the_dip_it_reached() -> None:
    """With panda_joint5 = 0.3 rad the dip stays above zero: the record says the condition is
    not met and gives the (nonzero) minimum reached, at full rank."""
    record = run_lab("lab-panda", out=None, posture_rad={
        "panda_joint1": 0.0, "panda_joint2": 0.3, "panda_joint3": 0.0, "panda_joint5": 0.3,
        "panda_joint6": 1.8, "panda_joint7": 0.785})
    ext = record.full_extension
    assert ext is not None and ext.condition_met is False
    assert ext.run_rad == pytest.approx(0.3)
    assert ext.reached_rank == 6 and ext.reached_sigma_min == pytest.approx(4.19e-4, rel=0.01)
    console = Console(file=io.StringIO(), width=100)
    for line in straight_elbow_lines(record):
        console.print(line)
    text = prose(console.file.getvalue())  # type: ignore[attr-defined]
    assert "does not meet the condition" in text and "no exact rank loss" in text


def test_a_custom_run_of_the_panda_urdf_states_the_condition_too() -> None:
    record = run_lab(None, out=None, urdf=PANDA_URDF, tool_link="panda_link8",
                     elbow_joint="panda_joint4", duration_s=0.5)
    ext = record.full_extension
    assert ext is not None and ext.preset == "panda" and ext.condition_joint == "panda_joint5"
    assert record.straight_elbow is not None  # found on the model; the preset's agrees
    assert ext.angle_deg == pytest.approx(record.straight_elbow.angle_deg, abs=1e-6)


def test_other_presets_state_their_geometry_without_a_condition(ur5_record) -> None:
    ext = ur5_record.full_extension
    assert ext is not None and ext.preset == "ur5" and ext.condition is None
    assert ext.statement is None
