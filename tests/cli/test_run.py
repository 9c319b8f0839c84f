"""The jacolab command: end to end in a subprocess, and every bad input through CliRunner or a
warm child (:mod:`tests.warm`: a real process, its own stdout and stderr)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from jacolab.cli.app import app
from jacolab.record.io import load_record
from jacolab.record.models import RECORD_FILE
from jacolab.spec.choices import BYTES_PER_TICK, DEFAULT_MAX_TICKS
from tests import warm
from tests.processes import read_stderr_until
from tests.text import prose

runner = CliRunner()
JACOLAB = [sys.executable, "-m", "jacolab"]  # this checkout's code (the cwd is on sys.path)


def _invoke(*args: str):
    result = runner.invoke(app, list(args))
    print(result.output)  # shown by pytest when an assertion fails
    return result


def test_run_lab_ur5_end_to_end_in_a_subprocess(tmp_path: Path) -> None:
    out = tmp_path / "records"
    done = subprocess.run([*JACOLAB, "run", "lab-ur5", "--out", str(out)], capture_output=True,
                          text=True, timeout=120, check=False)
    print(done.stdout, done.stderr)
    assert done.returncode == 0
    assert "pybullet build time" not in prose(done.stdout + done.stderr)
    records = list(out.rglob(RECORD_FILE))
    assert len(records) == 1
    assert str(records[0]) in done.stdout
    record = load_record(records[0])
    assert record.provenance.command.startswith("jacolab run lab-ur5")
    for artifact in record.artifacts:
        assert (records[0].parent / artifact.path).is_file()
    assert {a.name for a in record.artifacts} == {"sigma_w", "kappa", "full_vs_position",
                                                  "velocity_ellipse"}
    printed = prose(done.stdout)
    assert "first downward crossing" in printed and "Failure labels" in printed


def test_quiet_prints_only_the_path(tmp_path: Path) -> None:
    result = _invoke("run", "lab-kuka", "--duration", "0.3", "--out", str(tmp_path), "-q",
                     "--no-plots")
    assert result.exit_code == 0
    path = Path(result.output.strip())
    assert path.name == RECORD_FILE and path.is_file()
    assert load_record(path).artifacts == []


def test_flags_reach_the_record(tmp_path: Path) -> None:
    result = _invoke("run", "lab-ur5", "--elbow-from", "60", "--elbow-to", "0", "--rate", "200",
                     "--duration", "1", "--seed", "7", "--threshold", "0.04", "-t", "0.03",
                     "--jacobian", "full", "--out", str(tmp_path), "-q", "--no-plots")
    assert result.exit_code == 0
    config = load_record(result.output.strip()).config
    assert (config.elbow_from_deg, config.rate_hz, config.seed) == (60.0, 200.0, 7)
    assert config.thresholds == [0.04, 0.03] and config.jacobian == "full"


def test_custom_urdf_with_posture(tmp_path: Path) -> None:
    from jacolab.robot.sources import PRESETS, resolve_urdf

    urdf = resolve_urdf(PRESETS["ur5"].urdf)
    result = _invoke("run", "--urdf", str(urdf), "--tool-link", "tool0", "--elbow-joint",
                     "elbow_joint", "--posture", "0,-1.2,1.5,-1,1.2,0.4", "--duration", "0.5",
                     "--out", str(tmp_path), "-q", "--no-plots")
    assert result.exit_code == 0
    record = load_record(result.output.strip())
    assert record.lab == "custom-ur5_robot"
    assert record.config.posture_rad["wrist_3_joint"] == 0.4
    assert record.config.elbow_from_deg == 90.0


def test_labs_lists_every_lab() -> None:
    result = _invoke("labs")
    assert result.exit_code == 0
    for name in ("lab-ur5", "lab-kuka", "lab-panda"):
        assert name in result.output


def test_schema_prints_json_schema() -> None:
    result = _invoke("schema")
    assert result.exit_code == 0
    schema = json.loads(result.output)
    assert schema["title"] == "EvidenceRecord"
    assert schema["discriminator"]["propertyName"] == "kind"
    # every shipped kind, the plan records too (they were missing: the union was typed out)
    import jacolab.record.plan  # noqa: F401  (registers the plan kind)
    from jacolab.record.models import RECORD_KINDS

    assert set(schema["discriminator"]["mapping"]) == {"sweep", "motion", "servo", "plan"}
    assert set(RECORD_KINDS) == {"sweep", "motion", "servo", "plan"}


def test_help_does_not_import_pybullet_or_matplotlib() -> None:
    code = ("import sys, jacolab.cli.app; "
            "assert 'pybullet' not in sys.modules and 'matplotlib' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=60)


def _urdf_missing_link(tmp_path: Path) -> list[str]:
    from jacolab.robot.sources import PRESETS, resolve_urdf

    return ["--urdf", str(resolve_urdf(PRESETS["ur5"].urdf)), "--tool-link", "hand",
            "--elbow-joint", "elbow_joint"]


BAD_INPUTS = {
    "unknown lab": (["run", "lab-r2d2"], ["'lab-r2d2'", "lab-ur5"]),
    "negative threshold": (["run", "lab-ur5", "-t", "-0.05"], ["--threshold", "-0.05"]),
    "zero threshold": (["run", "lab-ur5", "-t", "0"], ["--threshold", "must be > 0"]),
    "nan threshold": (["run", "lab-ur5", "-t", "nan"], ["--threshold", "finite"]),
    "inf threshold": (["run", "lab-ur5", "-t", "inf"], ["--threshold", "finite"]),
    "zero rate": (["run", "lab-ur5", "--rate", "0"], ["--rate", "must be > 0"]),
    "negative duration": (["run", "lab-ur5", "--duration", "-3"], ["--duration", "-3"]),
    "bad kind": (["run", "lab-ur5", "--jacobian", "angular"], ["'angular'", "'position'"]),
    "elbow out of limits": (["run", "lab-ur5", "--elbow-from", "270"],
                            ["270 deg", "elbow_joint", "[-180, 180]"]),
    "bad elbow-to": (["run", "lab-ur5", "--elbow-to", "straight"], ["'straight'", "upper_limit"]),
    "bad posture": (["run", "lab-ur5", "--posture", "0,a"], ["'0,a'", "radians"]),
    "missing urdf": (["run", "--urdf", "/nonexistent/arm.urdf", "--tool-link", "t",
                      "--elbow-joint", "e"], ["/nonexistent/arm.urdf", "does not exist"]),
    "no lab at all": (["run"], ["Name a lab", "lab-ur5"]),
    "negative length scale": (["run", "lab-ur5", "--length-scale", "-1"],
                              ["--length-scale", "must be >= 0.001", "got -1"]),
}


@pytest.mark.parametrize("case", sorted(BAD_INPUTS))
def test_bad_input_is_one_paragraph_and_nonzero(case: str, tmp_path: Path) -> None:
    args, needles = BAD_INPUTS[case]
    result = _invoke(*args, "--out", str(tmp_path / "out"))
    assert result.exit_code != 0
    assert "Traceback" not in result.output
    text = prose(result.output)
    for needle in needles:
        assert needle in text
    assert not (tmp_path / "out").exists() or not list((tmp_path / "out").rglob(RECORD_FILE))


def test_unknown_link_and_joint_list_valid_names(tmp_path: Path) -> None:
    args = _urdf_missing_link(tmp_path)
    result = _invoke("run", *args, "--out", str(tmp_path))
    assert result.exit_code == 2
    text = prose(result.output)
    assert "'hand'" in text and "tool0" in text and "Valid link names" in text
    args[3] = "tool0"
    args[5] = "knee"
    result = _invoke("run", *args, "--out", str(tmp_path))
    assert result.exit_code == 2
    text = prose(result.output)
    assert "'knee'" in text and "elbow_joint" in text and "shoulder_pan_joint" in text


def test_unparsable_urdf_and_bad_toml(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    broken = tmp_path / "broken.urdf"
    broken.write_text("<robot name='x'><link name='a'>")
    result = _invoke("run", "--urdf", str(broken), "--tool-link", "a", "--elbow-joint", "j",
                     "--out", str(tmp_path))
    assert result.exit_code == 2 and "could not parse" in prose(result.output)
    labs = tmp_path / "labs"
    labs.mkdir()
    (labs / "lab-x.toml").write_text("robot = 'ur5'\ncolour = 'red'\n")
    monkeypatch.setenv("JACOLAB_LABS", str(labs))
    result = _invoke("run", "lab-x", "--out", str(tmp_path))
    assert result.exit_code == 2
    assert "unknown key 'colour'" in prose(result.output) and "lab-x.toml" in result.output


def test_unwritable_output_folder(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x")
    for out in (blocker, blocker / "sub"):
        result = _invoke("run", "lab-ur5", "--duration", "0.1", "--out", str(out), "--no-plots")
        assert result.exit_code == 2, out
        assert str(blocker) in prose(result.output)
        assert "Traceback" not in result.output


def test_errors_go_to_stderr_with_a_clean_stdout(tmp_path: Path) -> None:
    env = {**os.environ, "COLUMNS": "200"}
    done = warm.run(["run", "lab-nope"], text=True, env=env)
    assert done.returncode == 2
    assert done.stdout == ""
    assert "Unknown lab 'lab-nope'" in prose(done.stderr) and "Traceback" not in done.stderr


def test_ctrl_c_mid_run_leaves_no_record(tmp_path: Path) -> None:
    """SIGINT once the progress bar shows the sweep ticking (rich draws it on a pipe with
    TTY_COMPATIBLE=1 and TTY_INTERACTIVE=1): by then the CLI's handlers are installed, which a
    fixed sleep cannot promise on a busy machine (a signal during interpreter start-up kills it
    outright), and at its first update (tick 100) 199 900 of 200 000 ticks are still to go, so
    the signal lands mid-run."""
    import signal

    out = tmp_path / "records"
    env = {**os.environ, "TTY_COMPATIBLE": "1", "TTY_INTERACTIVE": "1"}
    proc = subprocess.Popen([*JACOLAB, "run", "lab-ur5", "--duration", "200", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    seen = read_stderr_until(proc, b"ticking")
    proc.send_signal(signal.SIGINT)
    raw_out, raw_err = proc.communicate(timeout=60)
    stdout, stderr = raw_out.decode(errors="replace"), (seen + raw_err).decode(errors="replace")
    print(stdout, stderr)
    assert b"ticking" in seen, "the run ended before its progress bar was drawn"
    assert proc.returncode == 130
    assert "Interrupted" in stderr and "Traceback" not in stderr
    assert not out.exists() or not list(out.rglob(RECORD_FILE))


def test_a_file_that_is_not_xml_gets_one_paragraph_and_a_clean_stdout(tmp_path: Path) -> None:
    """The URDF check refuses it before PyBullet's importer (which prints b3Error lines on
    stdout) ever sees it: one paragraph on stderr naming the file and the XML error."""
    broken = tmp_path / "broken.urdf"
    broken.write_text("this is not xml")
    done = warm.run(["run", "--urdf", str(broken), "--tool-link", "a", "--elbow-joint", "j"],
                    text=True)
    assert done.returncode == 2
    assert done.stdout == ""
    assert "b3Error" not in done.stderr
    message = prose(done.stderr)
    assert "not well-formed XML" in message and str(broken) in message


def test_continuous_joints_without_limits_run(tmp_path: Path) -> None:
    """A URDF that states no velocity limit (a continuous joint) is never 'over the limit';
    the record says null for it, and strict JSON still holds."""
    from jacolab.robot.sources import resolve_urdf

    text = resolve_urdf("generated:planar-2link").read_text()
    text = text.replace('type="revolute"', 'type="continuous"')
    text = "\n".join(line for line in text.splitlines() if "<limit " not in line)
    urdf = tmp_path / "continuous.urdf"
    urdf.write_text(text)
    result = _invoke("run", "--urdf", str(urdf), "--tool-link", "tool", "--elbow-joint",
                     "elbow_joint", "--posture", "0.6,0", "--jacobian", "position",
                     "--duration", "0.5", "--out", str(tmp_path / "out"), "-q", "--no-plots")
    assert result.exit_code == 0
    record = load_record(result.output.strip())
    assert record.robot.velocity_limit_rad_s == [None, None]
    assert not any(record.traces.kinds["position"].saturated[:-1])  # only the rank loss
    assert record.traces.kinds["position"].saturated[-1]


# --- issue 8: the options derive from one table, choices shown -----------------------------------


def test_help_lists_every_override_and_the_choices() -> None:
    from jacolab.spec.flags import OVERRIDES

    result = runner.invoke(app, ["run", "--help"], env={"COLUMNS": "250"})
    assert result.exit_code == 0
    for o in OVERRIDES:
        assert o.flag in result.output
    for choices in ("Choices: full, position, both.", "Choices: cosine, linear, ease-out.",
                    "Choices: pinv, dls, dls-adaptive, scale."):
        assert choices in result.output
    assert "--max-ticks" in result.output


# --- issue 11: messages blame the right source, through the CLI ----------------------------------


def _no_traceback(result, *needles: str) -> str:
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    text = prose(result.output)
    for needle in needles:
        assert needle in text, needle
    return text


def test_a_lab_file_error_is_blamed_on_the_file_and_key(tmp_path: Path) -> None:
    lab = tmp_path / "lab-mine.toml"
    lab.write_text('robot = "ur5"\nduration_s = -1\n')
    text = _no_traceback(_invoke("run", str(lab), "--no-save"),
                         f"duration_s (from lab file {lab})", "got -1")
    assert "--duration" not in text and "command line" not in text
    env = {**os.environ, "COLUMNS": "300"}
    done = warm.run(["run", str(lab), "--no-save"], text=True, env=env)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert f"duration_s (from lab file {lab})" in prose(done.stderr)
    assert "--duration" not in done.stderr


def test_a_flag_error_is_blamed_on_the_flag_not_the_lab_file(tmp_path: Path) -> None:
    lab = tmp_path / "lab-mine.toml"
    lab.write_text('robot = "ur5"\nduration_s = 2.0\n')
    text = _no_traceback(_invoke("run", str(lab), "--rate", "1e-9", "--no-save"),
                         "rate_hz from --rate on the command line", "1e-09",
                         f"duration_s from lab file {lab}")
    assert "(top level)" not in text
    lab.write_text('robot = "ur5"\nelbow_from_deg = 270.0\n')
    text = _no_traceback(_invoke("run", str(lab), "--no-save"),
                         "elbow_from_deg = 270 deg", f"from lab file {lab}")
    assert "--elbow-from" not in text
    _no_traceback(_invoke("run", str(lab), "--elbow-from", "200", "--no-save"),
                  "200 deg (from --elbow-from on the command line)")


# --- issue 11: resource caps and numeric ranges --------------------------------------------------


def _continuous_planar(tmp_path: Path) -> Path:
    from jacolab.robot.sources import resolve_urdf

    text = resolve_urdf("generated:planar-2link").read_text()
    text = text.replace('type="revolute"', 'type="continuous"')
    text = "\n".join(line for line in text.splitlines() if "<limit " not in line)
    urdf = tmp_path / "continuous.urdf"
    urdf.write_text(text)
    return urdf


CAPPED_INPUTS = {
    "tick count from the duration": (["lab-ur5", "--duration", "1e9"],
                                      ["1,000,000,000,001 control ticks",
                                       f"cap of {DEFAULT_MAX_TICKS:,} ticks", "--max-ticks",
                                       "1e+09 s from --duration", "GB"]),
    "tick count over a lowered cap": (["lab-ur5", "--duration", "0.01", "--max-ticks", "5"],
                                      ["11 control ticks", "cap of 5 ticks"]),
    "tick count of a servo lab": (["lab-ur5-servo", "--duration", "600"],
                                  ["600,001 control ticks", "servo lab",
                                   f"{BYTES_PER_TICK['servo'] / 1e3:g} kB per tick"]),
    "rate": (["lab-ur5", "--rate", "1e12"], ["--rate", "got 1e+12", "1000000"]),
    "rate times duration overflows": (["lab-ur5", "--rate", "1e6", "--duration", "1e308"],
                                      ["overflows to infinity", "--duration", "--rate"]),
    "task speed": (["lab-ur5", "--task-speed", "1e308"],
                   ["--task-speed", "1e+308", "must be <= 100"]),
    "length scale": (["lab-ur5", "--length-scale", "1e308"],
                     ["--length-scale", "1e+308", "must be <= 1000"]),
    "negative seed": (["lab-ur5", "--seed", "-1"],
                      ["--seed", "got -1", "must be >= 0"]),
    "elbow angle": (["lab-ur5", "--elbow-from", "1e300"], ["--elbow-from", "1e+300 deg"]),
    "max ticks": (["lab-ur5", "--max-ticks", "0"], ["--max-ticks 0", "at least 2"]),
    "empty out": (["lab-ur5", "--out", ""], ["--out ''", "empty"]),
    "blank out": (["lab-ur5", "--out", "  "], ["--out '", "is empty"]),
    "controller": (["lab-ur5-servo", "--controller", "bogus"], ["'bogus'", "dls-adaptive"]),
    "damping": (["lab-ur5-servo", "--damping", "1e200"],
                ["servo.damping (from --damping on the command line)", "1e+200"]),
}


@pytest.mark.parametrize("case", sorted(CAPPED_INPUTS))
def test_out_of_range_numbers_exit_2_with_the_value(case: str, tmp_path: Path) -> None:
    args, needles = CAPPED_INPUTS[case]
    out = [] if "--out" in args else ["--out", str(tmp_path / "out")]
    _no_traceback(_invoke("run", *args, *out), *needles)
    assert not (tmp_path / "out").exists()
    assert not list(Path.cwd().glob("lab-ur5*"))  # --out "" wrote nothing into the cwd


def test_a_huge_posture_on_continuous_joints_is_refused(tmp_path: Path) -> None:
    urdf = _continuous_planar(tmp_path)
    args = ["run", "--urdf", str(urdf), "--tool-link", "tool", "--elbow-joint", "elbow_joint",
            "--jacobian", "position", "--duration", "0.05", "--no-save"]
    _no_traceback(_invoke(*args, "--posture", "1e300,0"), "--posture", "1e+300 rad", "100 rad")
    lab = tmp_path / "lab-cont.toml"
    lab.write_text(f'urdf = "{urdf}"\ntool_link = "tool"\nelbow_joint = "elbow_joint"\n'
                   'jacobian = "position"\nposture_rad = { shoulder_joint = -1e300 }\n')
    _no_traceback(_invoke("run", str(lab), "--no-save"),
                  f"posture_rad (from lab file {lab})", "shoulder_joint = -1e+300 rad")


def test_values_at_the_edges_of_the_ranges_run_to_a_finite_record(tmp_path: Path) -> None:
    """The largest task speed and length scale, and a posture of 100 rad on a continuous joint,
    still give a strict-JSON record (every number finite or an explained null)."""
    from jacolab.spec.choices import LENGTH_SCALE_RANGE_M, MAX_ABS_ANGLE_RAD, MAX_TASK_SPEED_MPS

    result = _invoke("run", "lab-ur5", "--task-speed", f"{MAX_TASK_SPEED_MPS}",
                     "--length-scale", f"{LENGTH_SCALE_RANGE_M[1]}", "--duration", "0.05",
                     "--out", str(tmp_path), "-q", "--no-plots")
    assert result.exit_code == 0
    record = load_record(result.output.strip())
    assert record.config.task_speed_mps == MAX_TASK_SPEED_MPS
    urdf = _continuous_planar(tmp_path)
    result = _invoke("run", "--urdf", str(urdf), "--tool-link", "tool", "--elbow-joint",
                     "elbow_joint", "--posture", f"{MAX_ABS_ANGLE_RAD},0", "--jacobian",
                     "position", "--duration", "0.05", "--out", str(tmp_path), "-q",
                     "--no-plots")
    assert result.exit_code == 0
    assert load_record(result.output.strip()).config.posture_rad == {
        "shoulder_joint": MAX_ABS_ANGLE_RAD}


def test_max_ticks_raises_the_cap(tmp_path: Path) -> None:
    args = ["run", "lab-kuka", "--duration", "0.01", "--rate", "1000", "--no-save", "-q"]
    _no_traceback(_invoke(*args, "--max-ticks", "10"), "11 control ticks", "cap of 10 ticks")
    assert _invoke(*args, "--max-ticks", "11").exit_code == 0
