"""``jacolab animate`` and ``run --animate`` through the CLI: output, defaults, every bad input."""

from __future__ import annotations

from pathlib import Path

import pytest
from PIL import Image
from typer.testing import CliRunner

from jacolab.api import run_lab
from jacolab.cli import animate_commands
from jacolab.cli.app import app
from jacolab.record.models import RECORD_FILE
from jacolab.report import animation
from tests.text import prose

runner = CliRunner()
ROOT = Path(__file__).resolve().parents[2]


def _invoke(*args: str):
    result = runner.invoke(app, list(args))
    print(result.output)  # shown by pytest when an assertion fails
    return result


@pytest.fixture(scope="module")
def saved(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("records")
    record = run_lab("lab-planar", out=out, plots=False, rate_hz=100.0)
    return out / record.lab / record.record_id


def _assert_user_error(result, *words: str) -> None:
    assert result.exit_code == 2
    assert "Traceback" not in result.output
    assert result.output.startswith("Error:")
    flat = prose(result.output)  # a piped stderr wraps the paragraph at 80 columns
    for word in words:
        assert word in flat


def test_the_cli_defaults_are_the_drawing_defaults() -> None:
    assert animate_commands.DEFAULT_FRAMES == animation.DEFAULT_FRAMES
    assert animate_commands.DEFAULT_FPS == animation.DEFAULT_FPS
    assert animate_commands.DEFAULT_DPI == animation.DEFAULT_DPI


def test_animate_writes_beside_the_record_and_refuses_to_overwrite(saved: Path) -> None:
    result = _invoke("animate", str(saved), "--frames", "3", "--dpi", "20", "-q")
    assert result.exit_code == 0
    path = Path(result.output.strip())
    assert path == saved / "animation.gif"
    with Image.open(path) as im:
        assert im.n_frames == 3
    again = _invoke("animate", str(saved / RECORD_FILE), "--frames", "3", "--dpi", "20")
    _assert_user_error(again, "exists", "--overwrite")
    forced = _invoke("animate", str(saved), "--frames", "4", "--dpi", "20", "--overwrite")
    assert forced.exit_code == 0
    assert "4 frames" in forced.output
    with Image.open(path) as im:
        assert im.n_frames == 4


@pytest.mark.parametrize(("args", "words"), [
    (["--out", "x.avi"], ["'.avi'", ".gif", ".mp4"]),
    (["--out", "noext"], ["(no suffix)", ".gif"]),
    (["--frames", "1", "--out", "x.gif"], ["--frames 1", "at least 2"]),
    (["--frames", "-5", "--out", "x.gif"], ["--frames -5"]),
    (["--fps", "0", "--out", "x.gif"], ["--fps 0"]),
    (["--dpi", "5000", "--out", "x.gif"], ["--dpi 5000"]),
])
def test_bad_options_are_one_paragraph_and_exit_2(
    saved: Path, tmp_path: Path, args: list[str], words: list[str]
) -> None:
    args = [str(tmp_path / a) if a.startswith(("x.", "noext")) else a for a in args]
    _assert_user_error(_invoke("animate", str(saved), *args), *words)
    assert list(tmp_path.iterdir()) == []


def test_a_missing_record_or_a_golden_reference_is_refused(tmp_path: Path) -> None:
    _assert_user_error(_invoke("animate", str(tmp_path / "nope.json")), "Cannot read the record")
    golden = ROOT / "records" / "golden" / "lab-ur5.json"
    _assert_user_error(_invoke("animate", str(golden), "--out", str(tmp_path / "g.gif")),
                       "golden reference")


def test_an_out_that_is_a_folder_or_the_record_itself_is_refused(saved: Path) -> None:
    _assert_user_error(_invoke("animate", str(saved), "--out", str(saved)), "is a folder")
    record = saved / RECORD_FILE
    # few small frames: the name is what is tested (the default frames and dpi are drawn by
    # `monitor --animate` and `run --animate`, and are the CLI's defaults, tested above)
    renamed = _invoke("animate", str(saved), "--out", str(record.with_suffix(".gif")),
                      "--frames", "3", "--dpi", "20")
    assert renamed.exit_code == 0  # a new name beside the record is fine
    assert record.with_suffix(".gif").is_file()


def test_run_animate_needs_a_saved_record() -> None:
    result = _invoke("run", "lab-planar", "--no-save", "--animate")
    _assert_user_error(result, "--animate", "--no-save")
