"""``--help`` of every command: units visible, every default shown; ``-h``, ``--version``."""

from __future__ import annotations

import functools
import re
import subprocess
import sys

import pytest
import typer.main
from typer.testing import CliRunner

import jacolab
from jacolab.cli.app import app

WIDE = CliRunner(env={"COLUMNS": "250"})  # one option per line: its help never wraps
GROUP = typer.main.get_command(app)
COMMANDS = sorted(GROUP.commands)  # type: ignore[attr-defined]
UNIT = re.compile(r"\[(?:deg|rad|s|m/s|m|Hz|ticks)\]")


@functools.cache  # the same screen each time: rendered once per command for the tests here
def _help(*args: str) -> str:
    result = WIDE.invoke(app, [*args, "--help"])
    assert result.exit_code == 0, result.output
    return result.output


def _option_rows(text: str) -> dict[str, str]:
    """``--flag`` -> its help row (and the rows continuing it) in a rich help panel."""
    rows: dict[str, str] = {}
    current = None
    for line in text.splitlines():
        m = re.match(r"│[\s*]+(-{1,2}[\w-]+)", line)
        if m:
            current = m[1]
            rows[current] = line
        elif current and line.startswith("│"):
            rows[current] += line
        else:
            current = None
    return rows


@pytest.mark.parametrize("command", COMMANDS)
def test_every_option_shows_its_default_and_its_units(command: str) -> None:
    text = _help(command)
    rows = _option_rows(text)
    cmd = GROUP.commands[command]  # type: ignore[attr-defined]
    options = [p for p in cmd.params if p.param_type_name == "option"]
    for param in options:
        row = rows.get(param.opts[0])
        assert row is not None, f"{command}: {param.opts[0]} is not in --help"
        assert "[default: " in row or "[required]" in row, f"{command} {param.opts[0]}: {row}"
        assert "((" not in row, f"{command} {param.opts[0]}: doubled parentheses in {row}"
        for unit in UNIT.findall(param.help or ""):
            assert unit in row, f"{command} {param.opts[0]}: {unit} eaten in {row}"
    assert "``" not in text, f"{command} --help shows reStructuredText backticks"


def test_units_are_visible_in_run_and_monitor_help() -> None:
    run = _help("run")
    for unit in ("[deg]", "[s]", "[m/s]", "[rad]", "[Hz]", "[m]"):
        assert unit in run, unit
    monitor = _help("monitor")
    for unit in ("[deg]", "[Hz]", "[m/s]", "[m]"):
        assert unit in monitor, unit
    assert "[rad]" in _help("atlas")


def test_lab_overrides_say_the_lab_file_decides() -> None:
    rows = _option_rows(_help("run"))
    assert "[default: (lab file)]" in rows["--elbow-from"]
    assert "[default: records]" in rows["--out"]
    assert "[default: (off)]" in rows["--quiet"]


@pytest.mark.parametrize("command", [None, *COMMANDS])
def test_dash_h_is_help(command: str | None) -> None:
    args = [command] if command else []
    short = WIDE.invoke(app, [*args, "-h"])
    assert short.exit_code == 0
    assert short.output == WIDE.invoke(app, [*args, "--help"]).output


def test_version_in_a_subprocess() -> None:
    for flag in ("--version", "-V"):
        done = subprocess.run([sys.executable, "-m", "jacolab", flag], capture_output=True,
                              text=True, timeout=60, check=False)
        assert done.returncode == 0
        assert done.stdout == f"jacolab {jacolab.__version__}\n"
        assert done.stderr == ""


def test_shell_completion_is_offered() -> None:
    text = _help()
    assert "--install-completion" in text and "--show-completion" in text


@pytest.mark.parametrize("command", [None, *COMMANDS])
def test_help_at_80_columns_cuts_no_word(command: str | None) -> None:
    args = [command] if command else []
    result = CliRunner(env={"COLUMNS": "80"}).invoke(app, [*args, "--help"])
    assert result.exit_code == 0
    assert "…" not in result.output, result.output
    assert max(len(line) for line in result.output.splitlines()) <= 80


def _help_tokens(text: str) -> set[str]:
    """Every whitespace-separated token of a rich help screen, box characters removed."""
    return set(re.sub(r"[│╭╮╰╯─]", " ", text).split())


@pytest.mark.parametrize("command", [None, *COMMANDS])
def test_help_has_no_bool_metavar_and_breaks_no_word_at_80_columns(command: str | None
                                                                   ) -> None:
    """Issue 18 item 12: flags show no ``<bool>`` type, and at 80 columns every word of every
    option's help and type stays whole on one line (none is folded mid-word)."""
    args = [command] if command else []
    narrow = CliRunner(env={"COLUMNS": "80"}).invoke(app, [*args, "--help"]).output
    assert "<bool>" not in narrow and "<bool>" not in _help(*args)
    tokens = _help_tokens(narrow)
    cmd = GROUP.commands[command] if command else GROUP  # type: ignore[attr-defined]
    for param in cmd.params:
        if getattr(param, "hidden", False):
            continue
        words = re.sub(r"\\(.)", r"\1", param.help or "").split()
        metavar = param.metavar if param.metavar else None
        for word in [*words, *([metavar] if metavar else [])]:
            assert word in tokens, f"{command} {param.opts[0]}: {word!r} is broken: {narrow}"
