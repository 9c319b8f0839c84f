"""Output that fits an 80-column terminal: no line longer than 80, no word split across lines.

Each output is rendered at 200 columns and at 80; every token (a run of non-space, non-border
characters) printed at 80 columns must also be printed at 200, so none was cut or folded. The
run summaries are rendered from one record twice (the same numbers); command outputs that
rerun something have their record ids and wall times normalised.
"""

from __future__ import annotations

import io
import os
import re
from collections.abc import Callable
from pathlib import Path

import pytest
from rich.console import Console

from jacolab.api import run_lab
from jacolab.cli.app import WordWrapConsole
from jacolab.record.models import EvidenceRecord
from jacolab.report.crosscheck_table import print_crosscheck
from jacolab.report.run_summary import print_run_summary
from jacolab.run.check import check_arm
from tests import warm
from tests.conftest import SHARED_RUNS

NARROW, WIDE = 80, 200
BORDERS = re.compile(r"[\u2500-\u257f…]+")  # box drawing; the ellipsis counts as a cut
VARYING = [(re.compile(r"\d{8}T\d{6}Z-[0-9a-f]{6}"), "ID"),  # record ids of reruns
           (re.compile(r"\d+(\.\d+)?"), "N")]  # numbers: wall times, counts of a resumed sweep


def _tokens(text: str) -> list[str]:
    out = []
    for token in BORDERS.sub(" ", text).split():
        for pattern, repl in VARYING:
            token = pattern.sub(repl, token)
        out.append(token)
    return out


def _check(narrow: str, wide: str | None) -> None:
    print(narrow)
    long = [line for line in narrow.splitlines() if len(line.rstrip()) > NARROW]
    assert not long, f"lines over {NARROW} columns: {long}"
    assert "…" not in narrow, "a cell was truncated"
    if wide is None:
        return
    known = set(_tokens(wide))
    cut = [t for t in _tokens(narrow) if t not in known]
    assert not cut, f"tokens split or cut at {NARROW} columns: {cut}"


def _render(draw: Callable[[Console], None], width: int) -> str:
    buf = io.StringIO()
    draw(WordWrapConsole(file=buf, width=width, highlight=False, color_system=None))
    return buf.getvalue()


@pytest.fixture(scope="module", params=["lab-ur5", "lab-planar", "lab-ur5-servo"])
def record(request: pytest.FixtureRequest) -> EvidenceRecord:
    if request.param in SHARED_RUNS:  # the session's run (conftest.py)
        return request.getfixturevalue(SHARED_RUNS[request.param])
    return run_lab(request.param, out=None)


def test_run_summary_fits_80_columns(record: EvidenceRecord) -> None:
    saved = Path("records") / record.lab / record.record_id / "record.json"

    def draw(console: Console) -> None:
        print_run_summary(record, console, saved)

    _check(_render(draw, NARROW), _render(draw, WIDE))


def test_check_tables_fit_80_columns() -> None:
    section = check_arm("ur5").section

    def draw(console: Console) -> None:
        print_crosscheck(section, console, postures=True)

    _check(_render(draw, NARROW), _render(draw, WIDE))


def _cli(args: list[str], width: int, cwd: Path) -> str:
    """stdout of ``jacolab ARGS`` in a child process run in ``cwd`` (a warm child, not CliRunner
    after a chdir: a sweep's forkserver would keep that folder for the rest of the session)."""
    env = {**os.environ, "PYTHONPATH": str(REPO), "COLUMNS": str(width)}
    done = warm.run(args, cwd=cwd, env=env, text=True)
    assert done.returncode in (0, 1), done.stdout + done.stderr
    return done.stdout


@pytest.fixture(scope="module")
def saved(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """A folder holding a saved lab-planar record, and the record's short path relative to it
    (the commands run there, so paths fit a line)."""
    root = tmp_path_factory.mktemp("width")
    record = run_lab("lab-planar", out=root / "records", duration_s=0.5)
    return root, Path("records") / record.lab / record.record_id / "record.json"


GOLDEN = Path("records") / "golden" / "lab-planar.json"
REPO = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("args", [
    ["labs"],
    ["check", "planar"],
    ["validate", "records"],
    ["reproduce", "RECORD", "--no-save"],
    ["reproduce", str(GOLDEN), "--no-save"],
    ["run", "lab-planar", "--no-save", "--duration", "0.5"],
    ["sweep", "lab-planar", "--grid", "seed=0:2", "--workers", "1", "--out", "records"],
])
def test_command_output_fits_80_columns(args: list[str], saved: tuple[Path, Path]) -> None:
    root, record = saved
    cwd = REPO if str(GOLDEN) in args else root
    args = [str(record) if a == "RECORD" else a for a in args]
    # a rerun's informational columns (latency, timestamps) differ from run to run, and so does
    # the list of them that reproduce prints: only the widths are compared there
    varying = args[0] == "reproduce" and "RECORD" not in args and str(GOLDEN) not in args
    _check(_cli(args, NARROW, cwd), None if varying else _cli(args, WIDE, cwd))
