"""Tables that fit the terminal (issue 18, item 10): ``compare`` no wider than ``COLUMNS`` (and
80 columns when piped with no terminal, where it used to lay out 220), notes in the run tables
broken only between phrases, and ``--wide`` showing every column at full width.
"""

from __future__ import annotations

import io
import os
from pathlib import Path

import numpy as np
import pytest
from rich.cells import cell_len
from typer.testing import CliRunner

from jacolab.api import run_lab, run_motion
from jacolab.cli.app import WordWrapConsole, app
from jacolab.record.models import EvidenceRecord
from jacolab.report.fit import mark_wide, pack_phrases
from jacolab.report.run_summary import crossings_table, print_run_summary
from tests import warm
from tests.conftest import SHARED_RUNS

REPO = Path(__file__).resolve().parents[2]
UR5_JOINTS = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
              "wrist_2_joint", "wrist_3_joint"]


def _longest(text: str) -> int:
    return max((cell_len(line.rstrip()) for line in text.splitlines()), default=0)


def _csv(path: Path, degrees: bool) -> Path:
    t = np.linspace(0.0, 0.5, 51)
    q = np.zeros((t.size, 6))
    q[:, 1], q[:, 2], q[:, 3], q[:, 4] = -0.6, np.linspace(1.2, 0.02, t.size), -0.3, 0.5
    values = np.degrees(q) if degrees else q
    lines = [",".join(["t", *UR5_JOINTS])]
    lines += [",".join(repr(float(x)) for x in (ti, *row))
              for ti, row in zip(t, values, strict=True)]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def pairs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[str, str]]:
    """Record pairs to compare: a UR5 motion in radians vs in degrees (long hashes, motion rows),
    two lab-planar sweeps at different rates (aligned), a sweep vs a motion."""
    root = tmp_path_factory.mktemp("fit")
    found: dict[str, list[str]] = {}
    for degrees in (False, True):
        r = run_motion(_csv(root / f"m{degrees}.csv", degrees), out=root / f"m{degrees}",
                       plots=False, robot="ur5", name="ur5-motion", degrees=degrees)
        found.setdefault("motion", []).append(str(root / f"m{degrees}" / r.lab / r.record_id))
    for rate in (50.0, 70.0):
        r = run_lab("lab-planar", out=root / f"p{rate}", plots=False, duration_s=0.5,
                    rate_hz=rate)
        found.setdefault("rates", []).append(str(root / f"p{rate}" / r.lab / r.record_id))
    r = run_lab("lab-ur5", out=root / "sweep", plots=False, duration_s=0.5, rate_hz=100.0)
    found["kinds"] = [found["motion"][0], str(root / "sweep" / r.lab / r.record_id)]
    return {name: (a, b) for name, (a, b) in found.items()}


@pytest.mark.parametrize("width", [80, 100])
@pytest.mark.parametrize("name", ["motion", "rates", "kinds"])
def test_compare_fits_columns(name: str, width: int,
                              pairs: dict[str, tuple[str, str]]) -> None:
    result = CliRunner(env={"COLUMNS": str(width)}).invoke(app, ["compare", *pairs[name]])
    print(result.stdout)
    assert result.exit_code in (0, 1)
    assert _longest(result.stdout) <= width


def test_compare_piped_without_a_terminal_fits_80_columns(
        pairs: dict[str, tuple[str, str]]) -> None:
    """No COLUMNS and no terminal on stdin, stdout or stderr: 80 columns (it was laid out for
    220, lines of 209 and more), and --wide lays it out for every column."""
    env = {k: v for k, v in os.environ.items() if k not in ("COLUMNS", "LINES")}
    env["PYTHONPATH"] = str(REPO)
    for wide, check in (([], lambda n: n <= 80), (["--wide"], lambda n: n > 100)):
        # a warm child (tests/warm.py): fds 0, 1 and 2 are files, no terminal anywhere
        done = warm.run(["compare", *pairs["motion"], *wide], env=env, text=True)
        print(done.stdout)
        assert done.returncode == 1
        assert check(_longest(done.stdout)), (wide, _longest(done.stdout))


def test_compare_wide_shows_every_column(pairs: dict[str, tuple[str, str]]) -> None:
    narrow = CliRunner(env={"COLUMNS": "80"}).invoke(app, ["compare", *pairs["motion"]])
    wide = CliRunner(env={"COLUMNS": "80"}).invoke(app, ["compare", *pairs["motion"], "--wide"])
    assert "one record per line" in narrow.stdout  # the long hashes are stacked at 80
    assert "one record per line" not in wide.stdout
    assert _longest(wide.stdout) > 80


def _render(record: EvidenceRecord, width: int, wide: bool = False) -> str:
    buf = io.StringIO()
    console = WordWrapConsole(file=buf, width=width, highlight=False, color_system=None)
    print_run_summary(record, mark_wide(console) if wide else console, None)
    return buf.getvalue()


@pytest.fixture(scope="module", params=["lab-ur5", "lab-ur5-servo"])
def lab_record(request: pytest.FixtureRequest) -> EvidenceRecord:
    """The session's default run of the lab (tests/conftest.py; read only here)."""
    record: EvidenceRecord = request.getfixturevalue(SHARED_RUNS[request.param])
    return record


@pytest.mark.parametrize("width", [80, 100])
def test_run_table_notes_never_break_mid_phrase(lab_record: EvidenceRecord, width: int) -> None:
    table = crossings_table(lab_record)
    notes = [str(c) for c in next(c for c in table.columns if c.header == "note")._cells]
    phrases = [p for note in notes for p in note.split(", ") if " " in p]
    assert any(p == "elbow singularity" for p in phrases)  # the phrase of the issue
    text = _render(lab_record, width)
    print(text)
    for phrase in set(phrases):  # every row's phrase is whole on one line
        assert text.count(phrase) >= phrases.count(phrase), phrase
    assert _longest(text) <= width


def test_wide_run_summary_shows_every_column(lab_record: EvidenceRecord) -> None:
    narrow, wide = _render(lab_record, 80), _render(lab_record, 80, wide=True)
    header = next(line for line in wide.splitlines() if " thresh " in line)
    assert " t s " in header and " w " in header  # the columns dropped at 80 are back
    assert " t s " not in next(line for line in narrow.splitlines() if " thresh " in line)
    assert _longest(wide) > 80


def test_pack_phrases() -> None:
    assert pack_phrases("elbow singularity, over limit", 18) == "elbow singularity,\nover limit"
    assert pack_phrases("elbow singularity, over limit", 40) == "elbow singularity, over limit"
    assert pack_phrases("a, b, c", 5) == "a, b,\nc"


@pytest.mark.parametrize("command", ["run", "monitor", "compare"])
def test_wide_is_an_option(command: str) -> None:
    result = CliRunner(env={"COLUMNS": "200"}).invoke(app, [command, "--help"])
    assert "--wide" in result.stdout


@pytest.mark.parametrize("width", [80, 100])
def test_crosscheck_pairs_stay_whole_on_one_line(lab_record: EvidenceRecord, width: int) -> None:
    """Each cross-check row is one line at 80 columns: its pair (``PyBullet vs Pinocchio``) and
    its tolerance (``8.29e-05/1.43e-04``) are never split, as they were one word a line."""
    from jacolab.report.crosscheck_table import METHOD_LABEL

    assert lab_record.crosscheck is not None
    text = _render(lab_record, width)
    rows = [line for line in text.splitlines() if " vs " in line and line.rstrip().endswith(
        ("agree", "DISAGREE"))]
    assert len(rows) == len(lab_record.crosscheck.pairs)
    for pair, row in zip(lab_record.crosscheck.pairs, rows, strict=True):
        assert row.startswith(f"{METHOD_LABEL[pair.method_a]} vs {METHOD_LABEL[pair.method_b]} ")
        if pair.quantity == "jacobian" and pair.tolerance_linear != pair.tolerance_angular:
            assert f"{pair.tolerance_linear:.2e}/{pair.tolerance_angular:.2e}" in row
    assert _longest(text) <= width
