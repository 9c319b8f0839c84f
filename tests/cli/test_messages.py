"""Bad input as a new user types it: one paragraph on stderr in the user's words, exit 2.

Each case runs ``python -m jacolab`` in a warm child process (:mod:`tests.warm`: real file
descriptors for stdout and stderr, its own cwd and environment): stdout stays
empty, stderr is one ``Error:`` paragraph holding the stated phrases, with no blank line, no
traceback, no usage box, and none of the library's own words (pydantic field paths such as
``'thresholds.0'``, "Input should be", "Value error", a "robot preset" where none was asked for).
"""

from __future__ import annotations

import functools
import json
import os
from pathlib import Path

import pytest

from jacolab.robot.sources import get_preset, resolve_urdf
from tests import warm
from tests.text import prose

ROOT = Path(__file__).resolve().parents[2]
UR5 = str(resolve_urdf(get_preset("ur5").urdf))
FOREIGN = ("Traceback", "Input should", "'thresholds.0'", "Value error", "name a robot preset",
           "╭", "Usage:")

CASES: dict[str, tuple[list[str], list[str]]] = {
    "unknown lab": (["run", "nope"], ["Unknown lab 'nope'", "lab-ur5", "jacolab labs"]),
    "no lab": (["run"], ["Name a lab", "lab-ur5", "--urdf PATH"]),
    "urdf alone": (["run", "--urdf", UR5],
                   ["custom arm needs urdf, tool_link and elbow_joint",
                    "missing: tool_link (--tool-link), elbow_joint (--elbow-joint)"]),
    "base link as tool": (["run", "--urdf", UR5, "--tool-link", "base_link", "--elbow-joint",
                           "elbow_joint"],
                          ["'base_link' is fixed to the URDF's root link 'world'",
                           "a link after the arm joints", "Choices:", "tool0"]),
    "root link as tool": (["run", "--urdf", UR5, "--tool-link", "world", "--elbow-joint",
                           "elbow_joint"], ["'world' is the URDF's root link", "tool0"]),
    "root link in check": (["check", "--urdf", UR5, "--tool-link", "base_link"],
                           ["URDF's root link 'world'", "Choices:"]),
    "negative threshold": (["run", "lab-ur5", "-t", "-1"],
                           ["thresholds (the first value, from --threshold on the command "
                            "line) must be > 0, got -1"]),
    "nan second threshold": (["run", "lab-ur5", "-t", "0.05", "-t", "nan"],
                             ["thresholds (the second value", "must be a finite number",
                              "got nan"]),
    "zero rate": (["run", "lab-ur5", "--rate", "0"],
                  ["rate_hz (from --rate on the command line) must be > 0, got 0"]),
    "rate not a number": (["run", "lab-ur5", "--rate", "abc"],
                          ["'--rate': 'abc' must be a number", "jacolab run -h"]),
    "seed not whole": (["run", "lab-ur5", "--seed", "1.5"], ["'1.5' must be a whole number"]),
    "negative seed": (["run", "lab-ur5", "--seed", "-4"], ["seed (from --seed", "must be >= 0",
                                                           "got -4"]),
    "unknown kind": (["run", "lab-ur5", "--jacobian", "angular"],
                     ["'angular' is not one of 'full', 'position', 'both'"]),
    "unknown option": (["run", "lab-ur5", "--tool", "base_link"],
                       ["No such option: --tool", "--tool-link", "jacolab run -h"]),
    "option without value": (["run", "lab-ur5", "-t"], ["Option '-t' requires an argument"]),
    "unknown command": (["runn"], ["No such command 'runn'", "Did you mean 'run'"]),
    "servo damping": (["run", "lab-ur5-servo", "--damping", "-1"],
                      ["servo.damping (from --damping on the command line) must be >= 0, "
                       "got -1"]),
    "servo perturbation": (["run", "lab-ur5-servo", "--perturb", "latency=-3"],
                           ["--perturb latency=-3", "must be >= 0, got -3", "Ranges:"]),
    "monitor without file": (["monitor"], ["Missing argument 'motion'", "jacolab monitor -h"]),
    "monitor without arm": (["monitor", "x.csv"], ["--robot NAME", "ur5", "--urdf PATH"]),
    "monitor custom arm half given": (["monitor", "x.csv", "--urdf", UR5, "--tool-link", "tool0"],
                                      ["missing: elbow_joint (--elbow-joint)"]),
    "unknown robot": (["check", "nope"], ["Unknown robot 'nope'", "ur5"]),
    "validate without records folder": (["validate"],
                                        ["No records/ folder here", "jacolab validate"]),
    "golden of an unknown lab": (["golden", "nope"], ["Unknown lab 'nope'", "lab-ur5"]),
    "missing record": (["reproduce", "nope.json"], ["Cannot read the record nope.json"]),
    "record with a wrong type": (["reproduce", "BAD_RECORD"],
                                 ["bad.json is not a valid EvidenceRecord",
                                  "seed must be a whole number, got 'zero'"]),
    "lab file with a bad threshold": (["run", "BAD_LAB"],
                                      ["thresholds (the first value, from lab file",
                                       "must be > 0, got -1"]),
}


@functools.cache
def _record_text() -> str:
    from jacolab.api import run_lab

    return run_lab("lab-planar", out=None, duration_s=0.2).model_dump_json()


def _files(tmp: Path) -> dict[str, str]:
    """The bad files some cases name: a record with ``seed = "zero"``, a lab with -1."""
    record = json.loads(_record_text())
    (tmp / "bad.json").write_text(json.dumps({**record, "seed": "zero"}), encoding="utf-8")
    (tmp / "lab-bad.toml").write_text('name = "lab-bad"\nrobot = "ur5"\nthresholds = [-1.0]\n',
                                      encoding="utf-8")
    return {"BAD_RECORD": str(tmp / "bad.json"), "BAD_LAB": str(tmp / "lab-bad.toml")}


@pytest.mark.parametrize("name", sorted(CASES))
def test_bad_input_gets_one_paragraph_in_users_words(name: str, tmp_path: Path) -> None:
    args, phrases = CASES[name]
    files = _files(tmp_path)
    args = [files.get(a, a) for a in args]
    env = {**os.environ, "PYTHONPATH": str(ROOT), "COLUMNS": "200"}
    env.pop("JACOLAB_LABS", None)
    done = warm.run(args, cwd=tmp_path, env=env, text=True)
    print(done.stdout, done.stderr)
    assert done.returncode == 2
    assert done.stdout == ""
    err = done.stderr
    assert err.startswith("Error: ") and err.endswith("\n") and "\n\n" not in err
    for phrase in phrases:
        assert phrase in prose(err), phrase
    for word in FOREIGN:
        assert word not in err, word
