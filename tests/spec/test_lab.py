"""LabSpec loading, overrides, resolution against the URDF limits, and bad-input messages."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from jacolab.errors import SpecError, UnknownLabError, UnknownNameError
from jacolab.spec.catalog import lab_names
from jacolab.spec.lab import (
    DEFAULT_THRESHOLDS,
    LabSpec,
    custom_spec,
    load_lab,
    resolve_spec,
)

UR5_JOINTS = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
              "wrist_2_joint", "wrist_3_joint"]
UR5_LO = [-2 * math.pi, -2 * math.pi, -math.pi, -2 * math.pi, -2 * math.pi, -2 * math.pi]
UR5_HI = [-x for x in UR5_LO]


def test_the_required_labs_exist_and_validate() -> None:
    names = lab_names()
    for lab in ("lab-ur5", "lab-kuka", "lab-panda"):
        assert lab in names
        spec = load_lab(lab)
        assert spec.name == lab
        assert spec.description
    spec = load_lab("lab-ur5")
    assert spec.thresholds == sorted(DEFAULT_THRESHOLDS, reverse=True)
    assert (spec.duration_s, spec.rate_hz, spec.n_ticks) == (3.0, 1000.0, 3001)


def test_overrides_win_over_the_file() -> None:
    spec = load_lab("lab-ur5", {"thresholds": [0.03], "rate_hz": 500.0, "jacobian": "full",
                                "seed": None})
    assert spec.thresholds == [0.03]
    assert spec.rate_hz == 500.0
    assert spec.kinds == ("full",)
    assert spec.seed == 0  # None overrides are ignored


def test_unknown_lab_lists_the_labs() -> None:
    with pytest.raises(UnknownLabError) as info:
        load_lab("lab-r2d2")
    assert "'lab-r2d2'" in str(info.value)
    assert "lab-ur5" in str(info.value) and "lab-kuka" in str(info.value)


@pytest.mark.parametrize(
    ("overrides", "needle"),
    [
        ({"thresholds": [-0.05]}, "--threshold on the command line"),
        ({"thresholds": [0.0]}, "greater than 0"),
        ({"thresholds": [math.nan]}, "finite"),
        ({"thresholds": [math.inf]}, "finite"),
        ({"rate_hz": 0.0}, "--rate"),
        ({"duration_s": -1.0}, "--duration"),
        ({"jacobian": "angular"}, "'full', 'position' or 'both'"),
        ({"profile": "jerky"}, "--profile"),
    ],
)
def test_bad_overrides_name_the_flag_and_value(overrides: dict, needle: str) -> None:
    with pytest.raises(SpecError) as info:
        load_lab("lab-ur5", overrides)
    assert needle in str(info.value)
    assert "\n" not in str(info.value)


def test_bad_toml_and_unknown_key_name_the_file(tmp_path: Path,
                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("JACOLAB_LABS", str(tmp_path))
    (tmp_path / "lab-broken.toml").write_text('robot = "ur5"\nthresholds = [0.05,\n')
    (tmp_path / "lab-typo.toml").write_text('robot = "ur5"\nthreshold = [0.05]\n')
    with pytest.raises(SpecError) as info:
        load_lab("lab-broken")
    assert "lab-broken.toml" in str(info.value) and "not valid TOML" in str(info.value)
    with pytest.raises(SpecError) as info:
        load_lab("lab-typo")
    assert "unknown key 'threshold'" in str(info.value)
    assert "lab-typo.toml" in str(info.value)
    assert "thresholds" in str(info.value)  # the valid keys are listed


def _resolve(spec: LabSpec, posture: list[float] | None = None) -> LabSpec:
    return resolve_spec(spec, UR5_JOINTS, UR5_LO, UR5_HI, posture)


def test_resolution_fills_every_default() -> None:
    spec = _resolve(load_lab("lab-ur5"))
    assert spec.urdf == "example-robot-data:ur_description/urdf/ur5_robot.urdf"
    assert spec.tool_link == "tool0"
    assert spec.elbow_joint == "elbow_joint"
    assert set(spec.posture_rad) == set(UR5_JOINTS) - {"elbow_joint"}
    assert spec.latency_budget_s == pytest.approx(1e-3)
    assert spec.elbow_to_deg == 0.0
    assert _resolve(spec) == spec  # resolving a resolved spec changes nothing


def test_elbow_range_outside_the_limits_names_the_limit() -> None:
    with pytest.raises(SpecError) as info:
        _resolve(load_lab("lab-ur5", {"elbow_from_deg": 200.0}))
    message = str(info.value)
    assert "200 deg" in message and "elbow_joint" in message and "[-180, 180]" in message


def test_limit_keyword_resolves_to_the_urdf_limit() -> None:
    spec = _resolve(load_lab("lab-ur5", {"elbow_to_deg": "upper_limit", "elbow_from_deg": 90.0}))
    assert spec.elbow_to_deg == pytest.approx(180.0)


def test_posture_list_length_and_names_are_checked() -> None:
    with pytest.raises(SpecError, match="6 joints"):
        _resolve(load_lab("lab-ur5"), [0.0, 1.0])
    spec = _resolve(load_lab("lab-ur5"), [0.1, -1.2, 1.5, -1.0, 1.2, 0.4])
    assert spec.posture_rad["wrist_3_joint"] == 0.4
    assert "elbow_joint" not in spec.posture_rad
    with pytest.raises(UnknownNameError, match="'knee'"):
        _resolve(load_lab("lab-ur5").model_copy(update={"posture_rad": {"knee": 0.0}}))


def test_a_sweep_that_does_not_move_is_refused() -> None:
    with pytest.raises(SpecError, match="would not move"):
        _resolve(load_lab("lab-ur5", {"elbow_from_deg": 0.0}))


def test_custom_arm_needs_its_names() -> None:
    with pytest.raises(SpecError, match="urdf, tool_link and elbow_joint"):
        custom_spec({"urdf": "a.urdf"})
