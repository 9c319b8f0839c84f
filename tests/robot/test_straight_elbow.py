"""Custom arms: joint types (a prismatic elbow is refused; prismatic joints elsewhere work and
the units note says so) and the straight elbow found on the model."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from jacolab.api import run_lab
from jacolab.errors import RobotModelError
from jacolab.robot.kinematic import KinematicArm
from jacolab.robot.sources import resolve_urdf

_INERTIA = ('<inertial><mass value="1"/><inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" '
            'iyz="0" izz="1e-3"/></inertial>')


def _joint(name: str, kind: str, parent: str, child: str, xyz: str, axis: str,
           limits: str) -> str:
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz}"/><axis xyz="{axis}"/><limit {limits} effort="10"/></joint>')


SLIDER_URDF = "\n".join([
    '<?xml version="1.0"?>', '<robot name="slider_arm">', '<link name="base"/>',
    *(f'<link name="{n}">{_INERTIA}</link>' for n in ("l1", "l2", "l3", "l4")),
    '<link name="tip"/>',
    _joint("turn", "revolute", "base", "l1", "0 0 0.1", "0 0 1",
           'lower="-3" upper="3" velocity="2"'),
    _joint("slide", "prismatic", "l1", "l2", "0 0 0.1", "0 0 1",
           'lower="0" upper="0.5" velocity="0.4"'),
    _joint("bend", "revolute", "l2", "l3", "0.3 0 0", "0 1 0",
           'lower="-2.5" upper="2.5" velocity="2"'),
    _joint("flex", "revolute", "l3", "l4", "0.3 0 0", "0 1 0",
           'lower="-2.5" upper="2.5" velocity="2"'),
    '<joint name="tool" type="fixed"><parent link="l4"/><child link="tip"/>'
    '<origin xyz="0.2 0 0"/></joint>',
    "</robot>",
])


@pytest.fixture
def slider(tmp_path: Path) -> Path:
    path = tmp_path / "slider_arm.urdf"
    path.write_text(SLIDER_URDF)
    return path


def test_a_prismatic_elbow_is_refused_naming_its_type(slider: Path) -> None:
    with pytest.raises(RobotModelError) as err:
        run_lab(None, out=None, plots=False, urdf=str(slider), tool_link="tip",
                elbow_joint="slide")
    text = str(err.value)
    assert "'slide' is prismatic" in text and "bend" in text and "flex" in text


def test_a_last_elbow_with_the_tool_on_its_axis_is_named(tmp_path: Path) -> None:
    """The elbow is the chain's last joint and the tool link's frame sits on its axis: the
    elbow cannot move the tool, and the message says so (it once raised IndexError)."""
    path = tmp_path / "on_axis.urdf"
    on_axis = SLIDER_URDF.replace('<origin xyz="0.2 0 0"/></joint>',
                                  '<origin xyz="0 0 0"/></joint>')
    path.write_text(on_axis)
    with pytest.raises(RobotModelError) as err:
        run_lab(None, out=None, plots=False, urdf=str(path), tool_link="tip", elbow_joint="flex")
    text = str(err.value)
    assert "of bend to tool link tip does not change with flex" in text
    assert "The tool link tip frame origin lies on the flex axis" in text
    assert "--straight-elbow DEG" in text


def test_prismatic_joints_elsewhere_work_and_the_units_note_says_so(slider: Path) -> None:
    rec = run_lab(None, out=None, plots=False, urdf=str(slider), tool_link="tip",
                  elbow_joint="flex", posture=[0.2, 0.25, 0.4, 0.0], elbow_from_deg=60,
                  elbow_to_deg=-10, duration_s=0.2, rate_hz=200, jacobian="position")
    note = rec.metrics.units_note
    assert "Prismatic arm joint(s) slide" in note and "m/s per m/s" in note
    assert rec.robot.joint_names == ["turn", "slide", "bend", "flex"]
    assert rec.crosscheck is not None and rec.crosscheck.verdict == "agree"
    with KinematicArm(slider, "tip") as arm:  # the slide's column: its axis, world z, in m/s/(m/s)
        assert arm.joint_types == ["revolute", "prismatic", "revolute", "revolute"]
        arm.set_q(np.array([0.2, 0.25, 0.4, 0.0]))
        assert np.allclose(arm.jacobian()[:, 1], [0, 0, 1, 0, 0, 0], atol=1e-12)


# ---- the straight elbow of a custom arm: xArm6, whose elbow (joint3) is not straight at 0 -----

XARM = "pybullet_data:xarm/xarm6_robot.urdf"


def _rpy_matrix(rpy: list[float]) -> np.ndarray:
    r, p, y = rpy
    rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    return rz @ ry @ rx


def _urdf_closed_form_straight_deg(path: Path, elbow: str, after: str) -> float:
    """From the URDF text alone: the shoulder (the elbow's parent joint frame) sees the wrist at
    xyz_e + R_e Rot(axis, q) xyz_after, so |d|^2 = const + 2 (R_e^T xyz_e) . Rot(q) xyz_after,
    largest at q = atan2(w x p . axis, w . p_perp) for w = R_e^T xyz_e, p = xyz_after."""
    import xml.etree.ElementTree as ET

    joints = {j.get("name"): j for j in ET.parse(path).getroot().findall("joint")}

    def origin(name: str) -> tuple[np.ndarray, np.ndarray]:
        o = joints[name].find("origin")
        assert o is not None
        xyz = np.array([float(x) for x in o.get("xyz", "0 0 0").split()])
        return xyz, _rpy_matrix([float(x) for x in o.get("rpy", "0 0 0").split()])

    ax = joints[elbow].find("axis")
    assert ax is not None
    axis = np.array([float(x) for x in ax.get("xyz", "1 0 0").split()])
    xyz_e, rot_e = origin(elbow)
    p = origin(after)[0]
    w = rot_e.T @ xyz_e
    w_perp = w - axis * (w @ axis)
    p_perp = p - axis * (p @ axis)
    return math.degrees(math.atan2(np.cross(p_perp, w_perp) @ axis, w_perp @ p_perp))


def test_xarm6_straight_elbow_matches_the_urdf_geometry_and_the_sigma_min_dip() -> None:
    from jacolab.robot.sources import resolve_urdf
    from jacolab.robot.straight_elbow import find_straight_elbow

    path = resolve_urdf(XARM)
    with KinematicArm(path, "link6") as arm:
        found = find_straight_elbow(arm, "joint3")
        found_deg = math.degrees(found.angle_rad)
        geometry_deg = _urdf_closed_form_straight_deg(path, "joint3", "joint4")
        # an independent numerical witness: where the full Jacobian's sigma_min is smallest
        # along a 0.001 deg sweep of joint3 over +-3 deg around the URDF angle, the other joints
        # at the custom sweep's default posture (zeros; the xArm6 wrist is not spherical, so in
        # other postures the dip moves by a fraction of a degree)
        grid = np.arange(geometry_deg - 3.0, geometry_deg + 3.0, 1e-3)
        dips = []
        for posture in (np.zeros(6), np.array([0.3, 0.2, 0.0, 0.4, 0.7, -0.2])):
            sigma_min = []
            for a in grid:
                posture[2] = math.radians(a)
                arm.set_q(posture)
                sigma_min.append(np.linalg.svd(arm.jacobian(), compute_uv=False)[-1])
            dips.append(float(grid[int(np.argmin(sigma_min))]))
    print(f"xArm6 joint3 straight: found {found_deg:.6f} deg, URDF geometry {geometry_deg:.6f} "
          f"deg, sigma_min dip {dips[0]:.4f} deg (default posture), {dips[1]:.4f} deg (generic)")
    assert abs(found_deg - geometry_deg) < 0.5
    assert abs(found_deg - dips[0]) < 0.5
    assert abs(found_deg) > 90  # not at 0: assuming 0 would sweep the wrong way
    assert found.shoulder_frame == "joint2" and found.wrist_frame == "joint4"


def test_xarm6_default_sweep_reaches_its_straight_elbow() -> None:
    rec = run_lab(None, out=None, plots=False, urdf=XARM, tool_link="link6",
                  elbow_joint="joint3", duration_s=0.3, rate_hz=500)
    info = rec.straight_elbow
    assert info is not None and info.source == "found" and "joint2" in info.method
    assert rec.traces.elbow_deg[-1] == pytest.approx(info.angle_deg, abs=1e-9)
    assert rec.config.straight_elbow_deg == info.angle_deg
    full = rec.traces.kinds["full"]
    assert int(np.argmin(full.sigma_min)) == len(full.sigma_min) - 1  # the dip is at the end
    assert full.sigma_min[-1] < 1e-6 * full.sigma[-1][0]
    assert not [f for f in rec.failures if f.code == "sweep_short_of_straight"]
    for ev in rec.events:
        near = abs(ev.elbow_deg - info.angle_deg) <= info.margin_deg
        assert ev.singularity_kind == ("elbow" if near else "unclassified")
    assert any(ev.singularity_kind == "elbow" for ev in rec.events)


def test_a_sweep_short_of_straight_is_a_planning_label_and_a_given_angle_is_recorded() -> None:
    rec = run_lab(None, out=None, plots=False, urdf=XARM, tool_link="link6",
                  elbow_joint="joint3", elbow_from_deg=-60, elbow_to_deg=-120, duration_s=0.1,
                  rate_hz=200)
    assert rec.straight_elbow is not None
    [label] = [f for f in rec.failures if f.code == "sweep_short_of_straight"]
    gap = abs(-120 - rec.straight_elbow.angle_deg)
    assert label.category == "planning" and f"{gap:.3g} deg short" in label.message
    given = run_lab(None, out=None, plots=False, urdf=XARM, tool_link="link6",
                    elbow_joint="joint3", straight_elbow_deg=-150.0, elbow_from_deg=-60,
                    elbow_to_deg=-150.0, duration_s=0.1, rate_hz=200)
    assert given.straight_elbow is not None and given.straight_elbow.source == "given"
    assert given.straight_elbow.angle_deg == -150.0
    assert ur5_has_no_straight_section()


def ur5_has_no_straight_section() -> bool:
    """Presets keep their stated angle and write no straight_elbow section (goldens unchanged)."""
    return run_lab("lab-ur5", out=None, plots=False, duration_s=0.05).straight_elbow is None


def test_bad_straight_elbow_flag() -> None:
    from jacolab.cli.app import app
    from tests.run.cli_runner import CliRunner

    result = CliRunner().invoke(app, ["run", "--urdf", XARM, "--tool-link", "link6",
                                      "--elbow-joint", "joint3", "--straight-elbow", "flat"])
    assert result.exit_code == 2 and "'flat'" in result.output


# ---------------------------------------------------------------- issue 18, items 1-4
PANDA_URDF = "example-robot-data:panda_description/urdf/panda.urdf"


def _cli(*args: str) -> str:
    from jacolab.cli.app import app
    from tests.run.cli_runner import CliRunner
    from tests.text import prose

    result = CliRunner(env={"COLUMNS": "200"}).invoke(app, list(args))
    print(result.output)
    assert result.exit_code == 0
    return prose(result.output)


def test_the_panda_auto_straight_elbow_is_full_extension_from_its_geometry() -> None:
    """Item 3: "auto" is the full extension, -(atan(a/d3) + atan(a/d5)) (FACTS.md), whatever
    the other joints; before, the joint-3 frame was taken as the shoulder (0.05 deg off)."""
    from jacolab.robot.sources import resolve_urdf
    from jacolab.robot.straight_elbow import find_straight_elbow

    a, d3, d5 = 0.0825, 0.316, 0.384
    formula = -math.degrees(math.atan(a / d3) + math.atan(a / d5))
    with KinematicArm(resolve_urdf(PANDA_URDF), "panda_link8") as arm:
        found = find_straight_elbow(arm, "panda_joint4")
        posture = np.array([0.4, -0.7, 1.1, 0.0, 0.6, 1.3, -0.5])
        other = find_straight_elbow(arm, "panda_joint4", posture)
    assert math.degrees(found.angle_rad) == pytest.approx(formula, abs=1e-6)
    assert math.degrees(other.angle_rad) == pytest.approx(formula, abs=1e-6)
    assert "full extension" in found.method and "panda_joint2" in found.method


def test_every_custom_run_prints_its_straight_elbow_and_its_source() -> None:
    """Item 1: the xArm6 custom run prints the angle it used and where it came from."""
    text = _cli("run", "--urdf", XARM, "--tool-link", "link6", "--elbow-joint", "joint3",
                "--duration", "0.1", "--no-save", "--no-plots")
    assert "Straight elbow: -156.5999 deg (joint3), found from the model's geometry" in text
    preset = _cli("run", "lab-ur5", "--duration", "0.05", "--no-save", "--no-plots")
    assert "Straight elbow: 0.0000 deg (elbow_joint), the ur5 preset's stated angle" in preset


def test_a_given_straight_elbow_far_from_the_geometry_is_a_warning() -> None:
    """Item 2: --straight-elbow 0 on the xArm6 (full extension -156.6 deg) warns, naming it."""
    rec = run_lab(None, out=None, plots=False, urdf=XARM, tool_link="link6",
                  elbow_joint="joint3", straight_elbow_deg=0.0, elbow_from_deg=-90,
                  elbow_to_deg=0.0, duration_s=0.1)
    [label] = [f for f in rec.failures if f.code == "straight_elbow_off_geometry"]
    assert label.category == "planning" and "-156.6 deg" in label.message
    assert label.value == pytest.approx(156.6, abs=1e-3)
    assert rec.straight_elbow is not None
    assert rec.straight_elbow.model_angle_deg == pytest.approx(-156.6, abs=1e-3)
    text = _cli("run", "--urdf", XARM, "--tool-link", "link6", "--elbow-joint", "joint3",
                "--straight-elbow", "0", "--elbow-from", "-90", "--elbow-to", "0",
                "--duration", "0.1", "--no-save", "--no-plots")
    assert "Warning: the given straight elbow is 156.6 deg from the model's geometry" in text
    near = run_lab(None, out=None, plots=False, urdf=XARM, tool_link="link6",
                   elbow_joint="joint3", straight_elbow_deg=-156.2, elbow_from_deg=-90,
                   elbow_to_deg=-156.2, duration_s=0.1)
    assert not [f for f in near.failures if f.code == "straight_elbow_off_geometry"]


def test_a_given_straight_elbow_alone_sets_the_sweeps_defaults_from_it() -> None:
    """The issue's own command, ``--straight-elbow 0`` and nothing else, on the xArm6: the
    sweep's defaults follow the given angle (from 90 deg off it, inside the limits, to it) as
    they follow a found one. It exited 2 ("elbow_from_deg = 90 deg (from the default) is
    outside the limits") instead of running and warning."""
    rec = run_lab(None, out=None, plots=False, urdf=XARM, tool_link="link6",
                  elbow_joint="joint3", straight_elbow_deg=0.0, duration_s=0.1)
    limits = _xarm_elbow_limits_deg()
    assert limits[0] <= -90.0 <= limits[1] < 90.0  # -90 deg from 0 is inside, +90 deg outside
    assert rec.config.elbow_to_deg == 0.0 and rec.config.elbow_from_deg == -90.0
    assert [f for f in rec.failures if f.code == "straight_elbow_off_geometry"]
    assert rec.straight_elbow is not None and rec.straight_elbow.model_angle_deg is not None
    off = abs(-100.0 - rec.straight_elbow.model_angle_deg)
    text = _cli("run", "--urdf", XARM, "--tool-link", "link6", "--elbow-joint", "joint3",
                "--straight-elbow", "-100", "--duration", "0.1", "--no-save", "--no-plots")
    assert f"Warning: the given straight elbow is {off:.1f} deg from the model's geometry" in text


def _xarm_elbow_limits_deg() -> tuple[float, float]:
    """joint3's URDF limits (deg), from the model."""
    arm = KinematicArm(resolve_urdf(XARM), "link6")
    try:
        i = arm.joint_index("joint3")
        return (math.degrees(arm.limits.lower_rad[i]), math.degrees(arm.limits.upper_rad[i]))
    finally:
        arm.close()


def test_a_rank_loss_away_from_full_extension_is_said_separately() -> None:
    """Item 3: in a posture whose 6xN rank loss is not at full extension, the summary says
    where it is (the xArm6 with q4 = q5 = 0.5 rad: 0.87 deg beyond)."""
    text = _cli("run", "--urdf", XARM, "--tool-link", "link6", "--elbow-joint", "joint3",
                "--posture", "0,0,0,0.5,0.5,0", "--elbow-from", "-120", "--elbow-to", "-170",
                "--duration", "1", "--no-save", "--no-plots")
    assert "Straight elbow: -156.5999 deg" in text
    assert ("In this run's posture the full 6xN Jacobian loses rank at elbow -157.46" in text
            and "0.866 deg from the straight elbow" in text)


def test_straight_elbow_auto_in_a_lab_file(tmp_path: Path) -> None:
    """Item 4: ``straight_elbow_deg = "auto"`` in a lab .toml, as on the command line; other
    text is refused naming both forms; --straight-elbow auto overrides a file's angle."""
    from jacolab.errors import SpecError
    from jacolab.spec.lab import load_lab_file

    lab = tmp_path / "xarm-auto.toml"
    body = (f'urdf = "{XARM}"\ntool_link = "link6"\nelbow_joint = "joint3"\n'
            "duration_s = 0.1\n")
    lab.write_text(body + 'straight_elbow_deg = "auto"\n')
    rec = run_lab(str(lab), out=None, plots=False)
    assert rec.straight_elbow is not None and rec.straight_elbow.source == "found"
    assert rec.straight_elbow.angle_deg == pytest.approx(-156.6, abs=1e-3)
    lab.write_text(body + 'straight_elbow_deg = "flat"\n')
    with pytest.raises(SpecError, match='neither "auto" nor an angle'):
        load_lab_file(lab)
    lab.write_text(body + "straight_elbow_deg = -150.0\nelbow_from_deg = -60.0\n")
    spec = load_lab_file(lab, {"straight_elbow_deg": "auto"})
    assert "straight_elbow_deg" not in spec.model_fields_set


def test_every_preset_states_the_straight_elbow_its_geometry_gives(
        preset_arm: tuple[str, KinematicArm]) -> None:
    """Item 3: a preset's straight elbow is the full extension the geometry finder gives on its
    URDF (the Panda's -(atan(a/d3) + atan(a/d5)) = -26.757 deg; the preset said 0 before)."""
    from jacolab.robot.sources import PRESETS
    from jacolab.robot.straight_elbow import find_straight_elbow

    name, arm = preset_arm
    preset = PRESETS[name]
    found = find_straight_elbow(arm, preset.elbow_joint)
    assert math.degrees(preset.straight_elbow_rad) == pytest.approx(
        math.degrees(found.angle_rad), abs=1e-6)


def test_the_panda_preset_custom_run_and_docs_agree_on_the_straight_elbow() -> None:
    """Item 3: the preset's angle, a custom run of the same URDF ("auto") and the docs' figure
    are the same, -26.757 deg to the printed digits; the lab files no longer say "near -27"."""
    from jacolab.robot.sources import PRESETS, resolve_urdf
    from jacolab.robot.straight_elbow import find_straight_elbow
    from jacolab.spec.catalog import lab_files

    preset = math.degrees(PRESETS["panda"].straight_elbow_rad)
    with KinematicArm(resolve_urdf(PANDA_URDF), "panda_link8") as arm:
        custom = math.degrees(find_straight_elbow(arm, "panda_joint4").angle_rad)
    assert f"{preset:.3f}" == f"{custom:.3f}" == "-26.757"
    root = Path(__file__).resolve().parents[2]
    for page in ("docs/labs.md", "docs/servo.md", "docs/monitor.md"):
        text = (root / page).read_text(encoding="utf-8")
        assert "-27 deg" not in text, page
    for lab in ("lab-panda", "lab-panda-servo", "lab-panda-mujoco-servo"):
        text = lab_files()[lab].read_text(encoding="utf-8")
        assert "-27 deg" not in text and "-26.757 deg" in text, lab
