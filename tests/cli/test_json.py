"""``--json`` on run, monitor, check, validate, reproduce and labs: stdout is exactly one JSON
object (parsed with json.loads), exit codes as without --json, errors one paragraph on stderr
and an error object on stdout (tests/cli/test_json_every_command.py covers the other commands).

Child processes, so stdout is the real file descriptor 1 (PyBullet prints its banner there): a
cold ``python -m jacolab`` for ``run`` and ``check`` (the banner is printed when PyBullet is first
imported, and they import PyBullet and Pinocchio), warm children (:mod:`tests.warm`, real fds 1
and 2 too) for the rest."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from jacolab.record.io import load_record
from jacolab.report.json_summary import JSON_SCHEMA
from tests import warm

JACOLAB = [sys.executable, "-m", "jacolab"]
ROOT = Path(__file__).resolve().parents[2]


def _jacolab(*args: str, cwd: Path = ROOT, cold: bool = False
             ) -> subprocess.CompletedProcess[str]:
    if cold:
        done = subprocess.run([*JACOLAB, *args], capture_output=True, text=True, timeout=180,
                              check=False, cwd=cwd, env=_env())
    else:
        done = warm.run(args, cwd=cwd, env=_env(), text=True)
    print(done.stdout, done.stderr)
    return done


def _env() -> dict[str, str]:
    import os

    return {**os.environ, "PYTHONPATH": str(ROOT)}


def _json(done: subprocess.CompletedProcess[str], command: str) -> dict[str, Any]:
    obj = json.loads(done.stdout)  # the whole of stdout: one object, nothing before or after
    assert isinstance(obj, dict)
    assert obj["command"] == command and obj["json_schema"] == JSON_SCHEMA
    return obj


@pytest.fixture(scope="module")
def planar_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict[str, Any], Path]:
    out = tmp_path_factory.mktemp("json") / "records"
    done = _jacolab("run", "lab-planar", "--duration", "0.5", "--out", str(out), "--json",
                    cold=True)
    assert done.returncode == 0
    return _json(done, "run"), out


def test_run_json(planar_run: tuple[dict[str, Any], Path]) -> None:
    obj = planar_run[0]
    record = load_record(obj["record"])
    assert obj["lab"] == record.lab == "lab-planar"
    assert obj["record_id"] == record.record_id
    assert obj["n_ticks"] == len(record.traces.t_s)
    assert obj["outcomes"] == [o.model_dump(mode="json") for o in record.outcomes]
    assert obj["summary"][0]["min_sigma_min"] == record.summary[0].min_sigma_min
    assert sorted(Path(a).name for a in obj["artifacts"]) == sorted(
        Path(a.path).name for a in record.artifacts)
    assert all(Path(a).is_file() for a in obj["artifacts"])


def test_run_json_no_save() -> None:
    done = _jacolab("run", "lab-planar", "--duration", "0.2", "--no-save", "--json")
    assert done.returncode == 0
    obj = _json(done, "run")
    assert obj["record"] is None and obj["artifacts"] == []


def test_monitor_json(planar_run: tuple[dict[str, Any], Path], tmp_path: Path) -> None:
    record = load_record(planar_run[0]["record"])
    names = record.robot.joint_names
    lines = [",".join(["t", *names])]
    lines += [",".join(repr(x) for x in (t, *q))
              for t, q in zip(record.traces.t_s, record.traces.q_rad, strict=True)]
    motion = tmp_path / "planar.csv"
    motion.write_text("\n".join(lines) + "\n", encoding="utf-8")
    done = _jacolab("monitor", str(motion), "--robot", "planar", "--out", str(tmp_path / "r"),
                    "--no-plots", "--json")
    assert done.returncode == 0
    obj = _json(done, "monitor")
    assert obj["n_ticks"] == len(record.traces.t_s)
    assert obj["motion"]["format"] == "csv" and len(obj["motion"]["sha256"]) == 64
    assert load_record(obj["record"]).record_id == obj["record_id"]


def test_validate_json(planar_run: tuple[dict[str, Any], Path]) -> None:
    obj, out = planar_run
    done = _jacolab("validate", str(out), "--json")
    assert done.returncode == 0
    got = _json(done, "validate")
    assert (got["valid"], got["invalid"], got["stale"]) == (1, 0, [])
    assert got["files"][0]["record_id"] == obj["record_id"]


def test_validate_json_invalid_exits_2(tmp_path: Path) -> None:
    bad = tmp_path / "record.json"
    bad.write_text("{}", encoding="utf-8")
    done = _jacolab("validate", str(bad), "--json")
    assert done.returncode == 2
    got = _json(done, "validate")
    assert got["invalid"] == 1 and got["files"][0]["problems"]


def test_validate_defaults_to_records_and_json(planar_run: tuple[dict[str, Any], Path]) -> None:
    out = planar_run[1]
    done = _jacolab("validate", "--json", cwd=out.parent)
    assert done.returncode == 0
    assert _json(done, "validate")["valid"] == 1


def test_reproduce_json(planar_run: tuple[dict[str, Any], Path]) -> None:
    obj = planar_run[0]
    done = _jacolab("reproduce", obj["record"], "--no-save", "--json")
    assert done.returncode == 0
    got = _json(done, "reproduce")
    assert got["equivalent"] is True and got["exit_code"] == 0 and got["golden"] is False
    assert got["stored_record_id"] == obj["record_id"] and got["record"] is None


def test_reproduce_golden_json() -> None:
    done = _jacolab("reproduce", "records/golden/lab-planar.json", "--no-save", "--json")
    assert done.returncode == 0
    got = _json(done, "reproduce")
    assert got["golden"] is True and got["equivalent"] is True and got["lab"] == "lab-planar"


def test_check_json() -> None:
    done = _jacolab("check", "planar", "--json", cold=True)
    assert done.returncode == 0
    got = _json(done, "check")
    assert got["agree"] is True and got["pairs"]
    assert all(p["agree"] for p in got["pairs"])


def test_labs_json() -> None:
    done = _jacolab("labs", "--json")
    assert done.returncode == 0
    got = _json(done, "labs")
    names = [lab["name"] for lab in got["labs"]]
    assert "lab-ur5" in names and names == sorted(names)
    assert all(lab["error"] is None and lab["description"] for lab in got["labs"])


@pytest.mark.parametrize("args", [["run", "nope"], ["check", "nope"], ["reproduce", "nope.json"],
                                  ["monitor", "nope.csv", "--robot", "ur5"]])
def test_errors_under_json_are_one_paragraph_on_stderr(args: list[str]) -> None:
    done = _jacolab(*args, "--json")
    assert done.returncode == 2
    assert done.stderr.startswith("Error: ") and done.stderr.endswith(".\n")
    assert "\n\n" not in done.stderr  # one paragraph (wrapped at spaces to the width)
    got = _json(done, args[0])  # and the error as the one object on stdout
    assert got["exit_code"] == 2 and " ".join(got["error"].split()) == " ".join(
        done.stderr.removeprefix("Error: ").split())


def test_check_json_disagreement_keeps_exit_1() -> None:
    done = _jacolab("check", "ur5", "--mistake", "pinocchio-local", "--json")
    assert done.returncode == 1
    got = _json(done, "check")
    assert got["agree"] is False and got["verdict"] == "disagree"
    assert any(not p["agree"] for p in got["pairs"]) and got["diagnoses"]
