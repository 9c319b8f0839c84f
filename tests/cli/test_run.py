"""The jacolab command: end to end in a subprocess, and every bad input through CliRunner."""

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

runner = CliRunner()
JACOLAB = str(Path(sys.executable).with_name("jacolab"))


def _invoke(*args: str):
    result = runner.invoke(app, list(args))
    print(result.output)  # shown by pytest when an assertion fails
    return result


def test_run_lab_ur5_end_to_end_in_a_subprocess(tmp_path: Path) -> None:
    out = tmp_path / "records"
    done = subprocess.run([JACOLAB, "run", "lab-ur5", "--out", str(out)], capture_output=True,
                          text=True, timeout=120, check=False)
    print(done.stdout, done.stderr)
    assert done.returncode == 0
    assert "pybullet build time" not in done.stdout + done.stderr
    records = list(out.rglob(RECORD_FILE))
    assert len(records) == 1
    assert str(records[0]) in done.stdout
    record = load_record(records[0])
    assert record.provenance.command.startswith("jacolab run lab-ur5")
    for artifact in record.artifacts:
        assert (records[0].parent / artifact.path).is_file()
    assert {a.name for a in record.artifacts} == {"sigma_w", "kappa", "full_vs_position",
                                                  "velocity_ellipse"}
    assert "first downward crossing" in done.stdout and "Failure labels" in done.stdout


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
    assert json.loads(result.output)["title"] == "EvidenceRecord"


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
    "zero threshold": (["run", "lab-ur5", "-t", "0"], ["--threshold", "greater than 0"]),
    "nan threshold": (["run", "lab-ur5", "-t", "nan"], ["--threshold", "finite"]),
    "inf threshold": (["run", "lab-ur5", "-t", "inf"], ["--threshold", "finite"]),
    "zero rate": (["run", "lab-ur5", "--rate", "0"], ["--rate", "greater than 0"]),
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
                              ["--length-scale", "greater than 0"]),
}


@pytest.mark.parametrize("case", sorted(BAD_INPUTS))
def test_bad_input_is_one_paragraph_and_nonzero(case: str, tmp_path: Path) -> None:
    args, needles = BAD_INPUTS[case]
    result = _invoke(*args, "--out", str(tmp_path / "out"))
    assert result.exit_code != 0
    assert "Traceback" not in result.output
    text = " ".join(result.output.split())
    for needle in needles:
        assert needle in text
    assert not (tmp_path / "out").exists() or not list((tmp_path / "out").rglob(RECORD_FILE))


def test_unknown_link_and_joint_list_valid_names(tmp_path: Path) -> None:
    args = _urdf_missing_link(tmp_path)
    result = _invoke("run", *args, "--out", str(tmp_path))
    assert result.exit_code == 2
    text = " ".join(result.output.split())
    assert "'hand'" in text and "tool0" in text and "Valid link names" in text
    args[3] = "tool0"
    args[5] = "knee"
    result = _invoke("run", *args, "--out", str(tmp_path))
    assert result.exit_code == 2
    text = " ".join(result.output.split())
    assert "'knee'" in text and "elbow_joint" in text and "shoulder_pan_joint" in text


def test_unparsable_urdf_and_bad_toml(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    broken = tmp_path / "broken.urdf"
    broken.write_text("<robot name='x'><link name='a'>")
    result = _invoke("run", "--urdf", str(broken), "--tool-link", "a", "--elbow-joint", "j",
                     "--out", str(tmp_path))
    assert result.exit_code == 2 and "could not parse" in result.output
    labs = tmp_path / "labs"
    labs.mkdir()
    (labs / "lab-x.toml").write_text("robot = 'ur5'\ncolour = 'red'\n")
    monkeypatch.setenv("JACOLAB_LABS", str(labs))
    result = _invoke("run", "lab-x", "--out", str(tmp_path))
    assert result.exit_code == 2
    assert "unknown key 'colour'" in result.output and "lab-x.toml" in result.output


def test_unwritable_output_folder(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x")
    for out in (blocker, blocker / "sub"):
        result = _invoke("run", "lab-ur5", "--duration", "0.1", "--out", str(out), "--no-plots")
        assert result.exit_code == 2, out
        assert str(blocker) in " ".join(result.output.split())
        assert "Traceback" not in result.output


def test_errors_go_to_stderr_with_a_clean_stdout(tmp_path: Path) -> None:
    env = {**os.environ, "COLUMNS": "200"}
    done = subprocess.run([JACOLAB, "run", "lab-nope"], capture_output=True, text=True,
                          env=env, timeout=60, check=False)
    assert done.returncode == 2
    assert done.stdout == ""
    assert "Unknown lab 'lab-nope'" in done.stderr and "Traceback" not in done.stderr


def test_ctrl_c_mid_run_leaves_no_record(tmp_path: Path) -> None:
    import signal
    import time

    out = tmp_path / "records"
    proc = subprocess.Popen([JACOLAB, "run", "lab-ur5", "--duration", "200", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(2.0)  # a 200 s sweep at 1 kHz takes far longer than this to finish
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=60)
    print(stdout, stderr)
    assert proc.returncode == 130
    assert "Interrupted" in stderr and "Traceback" not in stderr
    assert not out.exists() or not list(out.rglob(RECORD_FILE))


def test_urdf_importer_noise_is_folded_into_the_message(tmp_path: Path) -> None:
    """PyBullet's C importer prints b3Error lines on stdout; they must land in the one paragraph."""
    broken = tmp_path / "broken.urdf"
    broken.write_text("this is not xml")
    done = subprocess.run([JACOLAB, "run", "--urdf", str(broken), "--tool-link", "a",
                           "--elbow-joint", "j"], capture_output=True, text=True, timeout=60,
                          check=False)
    assert done.returncode == 2
    assert done.stdout == ""
    assert "b3Error" not in done.stderr
    assert "XML_ERROR" in done.stderr and str(broken) in " ".join(done.stderr.split())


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
