"""The README cannot drift from the code: commands, labs and the CI command it documents."""

from __future__ import annotations

import re
from pathlib import Path

from jacolab.cli.app import app
from jacolab.spec.catalog import lab_names

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text(encoding="utf-8")


def _bash_blocks() -> list[str]:
    return re.findall(r"```bash\n(.*?)```", README, re.S)


def test_the_first_two_commands_are_setup_run_and_tests() -> None:
    first, second = (block.strip() for block in _bash_blocks()[:2])
    assert first.endswith("jacolab run lab-ur5") and "pip install" in first
    assert "pytest" in second and "pip install" in second


def test_ci_runs_exactly_the_readme_test_command() -> None:
    second = _bash_blocks()[1].strip()
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert second in ci.splitlines()


def test_every_command_is_documented() -> None:
    names = [c.name or (c.callback.__name__ if c.callback else "") for c in
             app.registered_commands]
    assert names
    for name in names:
        assert f"jacolab {name}" in README, f"`jacolab {name}` is not in the README"


def test_every_lab_is_documented() -> None:
    for lab in lab_names():
        assert f"`{lab}`" in README, f"lab {lab} is not in the README"
