"""``--json`` on every command that prints results (issue 18, item 11): stdout is exactly one
JSON object (``json.loads`` of the whole of it) whose first keys are ``command``,
``json_schema``, ``version`` and ``exit_code`` (the process's own exit code), then the results;
progress and notes go to stderr. A bad input under ``--json`` is still the one-paragraph error on
stderr with exit 2, and its object on stdout carries ``error``.

The results run in child processes, so stdout is the real file descriptor 1 (a C library printing
there, a worker process, a stray ``print`` would show): warm children (:mod:`tests.warm`, real fds
1 and 2, forked from a process that has imported jacolab and PyBullet). What only a cold
interpreter shows, PyBullet's banner on fd 1 at its first import (``jacolab.robot._quiet`` is
the one place that imports it), is tested cold in ``tests/cli/test_json.py`` (``run`` and
``check``). The errors run in-process.
"""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

from jacolab import __version__
from jacolab.api import run_lab
from jacolab.cli.app import app
from jacolab.report.json_summary import HEAD_KEYS, JSON_SCHEMA
from tests import warm

REPO = Path(__file__).resolve().parents[2]
UR5_JOINTS = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
              "wrist_2_joint", "wrist_3_joint"]


def _only_object(stdout: str, command: str, exit_code: int) -> dict[str, Any]:
    obj = json.loads(stdout)  # the whole of stdout: one object, nothing before or after
    assert isinstance(obj, dict)
    assert tuple(obj)[:4] == HEAD_KEYS
    assert (obj["command"], obj["json_schema"], obj["version"], obj["exit_code"]) == \
        (command, JSON_SCHEMA, __version__, exit_code)
    return obj


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A working folder with two lab-planar records and a UR5 motion file."""
    root = tmp_path_factory.mktemp("json-all")
    for _ in range(2):
        run_lab("lab-planar", out=root / "records", duration_s=0.3, plots=False)
    t = np.linspace(0.0, 0.3, 31)
    q = np.zeros((t.size, 6))
    q[:, 1], q[:, 2], q[:, 4] = -0.6, np.linspace(1.0, 0.1, t.size), 0.5
    lines = [",".join(["t", *UR5_JOINTS])]
    lines += [",".join(repr(float(x)) for x in (ti, *row)) for ti, row in zip(t, q, strict=True)]
    (root / "ur5.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")
    return root


def _records(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in (folder / "records").rglob("record.json"))


def _run(folder: Path, *args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    done = warm.run([*args, "--json"], cwd=folder, env=env, text=True)  # stdin: empty file
    print(done.stdout, done.stderr)
    return done


CASES: dict[str, list[str]] = {
    "run": ["run", "lab-planar", "--duration", "0.2", "--no-save"],
    "monitor": ["monitor", "ur5.csv", "--robot", "ur5", "--no-save", "--no-plots"],
    "compare": ["compare", "RECORD0", "RECORD1"],
    "validate": ["validate", "records"],
    "golden": ["golden", "lab-planar", "--dir", str(REPO / "records" / "golden")],
    "sweep": ["sweep", "lab-planar", "--grid", "seed=0:2", "--workers", "1", "--out", "sweeps"],
    "atlas": ["atlas", "ur5", "--joints", "elbow_joint,wrist_2_joint", "--grid", "8",
              "--out", "atlases"],
    "export": ["export", "RECORD0", "--out", "trace.csv"],
    "reproduce": ["reproduce", "RECORD0", "--no-save"],
    "check": ["check", "planar"],
    "labs": ["labs"],
    "plan": ["plan", "ur5", "--start", "0,-1,1,0,1,0", "--goal", "0.4,-1,0.6,0,1,0",
             "--iterations", "50", "--no-save"],
}
RESULT_KEYS = {"run": "record_id", "monitor": "motion", "compare": "verdicts",
               "validate": "files", "golden": "checks", "sweep": "runs", "atlas": "arrays",
               "export": "files", "reproduce": "equivalent", "check": "pairs", "labs": "labs",
               "plan": "paths"}


@pytest.mark.parametrize("command", sorted(CASES))
def test_results_are_the_one_object_on_stdout(command: str, folder: Path) -> None:
    if command == "plan" and importlib.util.find_spec("ompl") is None:
        pytest.skip("jacolab[plan] (OMPL) is not installed")
    records = _records(folder)
    args = [records[int(a[-1])] if a.startswith("RECORD") else a for a in CASES[command]]
    done = _run(folder, *args)
    assert done.returncode == 0, done.stderr
    obj = _only_object(done.stdout, command, done.returncode)
    assert obj[RESULT_KEYS[command]] not in (None, [], "")


ERRORS: dict[str, list[str]] = {
    "run": ["run", "no-such-lab"],
    "monitor": ["monitor", "no-such.csv", "--robot", "ur5"],
    "compare": ["compare", "a.json", "b.json", "--rtol", "-1"],
    "golden": ["golden", "no-such-lab"],
    "sweep": ["sweep", "lab-planar", "--grid", "bogus"],
    "atlas": ["atlas", "ur5", "--joints", "nope,elbow_joint", "--grid", "8"],
    "export": ["export", "no-such.json"],
    "reproduce": ["reproduce", "no-such.json"],
    "check": ["check", "no-such-robot"],
    "labs": ["labs", "--labs-dir", "/no/such/folder"],
    "plan": ["plan", "ur5", "--start", "a", "--goal", "0"],
    "usage": ["compare", "a.json", "--rtol", "abc"],  # a parsing error, before the command runs
}


@pytest.mark.parametrize("name", sorted(ERRORS))
def test_an_error_is_one_paragraph_on_stderr_and_one_object_on_stdout(
        name: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    args = ERRORS[name]
    result = CliRunner(env={"COLUMNS": "80"}).invoke(app, [*args, "--json"])
    print(result.stdout, result.stderr)
    assert result.exit_code == 2
    assert result.stderr.startswith("Error: ") and "\n\n" not in result.stderr.strip()
    obj = _only_object(result.stdout, args[0], 2)
    assert set(obj) == {*HEAD_KEYS, "error"}
    assert " ".join(obj["error"].split()) == " ".join(
        result.stderr.removeprefix("Error: ").split())


def test_validate_without_records_folder_under_json(tmp_path: Path,
                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    result = CliRunner().invoke(app, ["validate", "--json"])
    assert result.exit_code == 2
    assert "No records/ folder here" in _only_object(result.stdout, "validate", 2)["error"]
