"""A record's URDF names are input, never a place to write: an edited ``robot.urdf_file`` or
``robot.urdf_copy`` naming an absolute or ``..`` path is refused by reproduce and animate before
anything is written, a copy that is not gzip says so, and the unpacked copy lives in a private
temporary folder that is gone when the command ends (error or not)."""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import pytest

from jacolab.cli.app import app
from tests.run.cli_runner import CliRunner
from tests.run.test_portable import (  # noqa: F401  (fixtures)
    custom_record,
    custom_record_made_once,
)
from tests.text import prose


@pytest.fixture
def elsewhere(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """Machine B: a working folder without the URDF, and a private TMPDIR to look into."""
    machine_b = tmp_path / "machine_b"
    machine_b.mkdir()
    tmpdir = tmp_path / "tmpdir"
    tmpdir.mkdir()
    monkeypatch.chdir(machine_b)
    monkeypatch.setenv("TMPDIR", str(tmpdir))
    monkeypatch.setattr(tempfile, "tempdir", None)
    return tmpdir


def _edit(path: Path, **robot: str) -> None:
    data = json.loads(path.read_text())
    data["robot"].update(robot)
    path.write_text(json.dumps(data))


def _invoke(*args: str) -> tuple[int, str]:
    result = CliRunner().invoke(app, list(args))
    assert result.exception is None or isinstance(result.exception, SystemExit), result.exception
    return result.exit_code, prose(result.output)


@pytest.mark.parametrize("command", ["reproduce", "animate"])
@pytest.mark.parametrize("where", ["absolute", "dotdot"])
def test_a_urdf_file_naming_a_path_is_refused_and_never_written(
        custom_record, elsewhere: Path, tmp_path: Path, command: str, where: str) -> None:  # noqa: F811
    path, _ = custom_record
    victim = tmp_path / "victim.urdf"
    name = str(victim) if where == "absolute" else "../../../../victim.urdf"
    _edit(path, urdf_file=name)
    args = [command, str(path)] + (["--no-save"] if command == "reproduce" else
                                   ["--out", str(tmp_path / "x.gif")])
    code, text = _invoke(*args)
    assert code == 2, text
    assert "is not a plain file name" in text
    assert not victim.exists()
    assert not (tmp_path / "x.gif").exists()
    assert not any(elsewhere.iterdir())


def test_a_urdf_copy_leading_outside_the_record_folder_is_refused(
        custom_record, elsewhere: Path, tmp_path: Path) -> None:  # noqa: F811
    path, _ = custom_record
    _edit(path, urdf_copy="../../../../../etc/passwd")
    code, text = _invoke("reproduce", str(path), "--no-save")
    assert code == 2, text
    assert "leads outside its folder" in text


def test_a_copy_that_is_not_gzip_is_called_that(custom_record, elsewhere: Path) -> None:  # noqa: F811
    path, _ = custom_record
    (path.parent / "urdf" / "my_xarm.urdf.gz").write_text("<robot/>")
    code, text = _invoke("animate", str(path))
    assert code == 2, text
    assert "is not a readable gzip file" in text
    assert not any(elsewhere.iterdir())


def test_the_unpacked_copy_is_removed_after_reproduce_and_animate(
        custom_record, elsewhere: Path, tmp_path: Path) -> None:  # noqa: F811
    path, _ = custom_record
    code, text = _invoke("reproduce", str(path), "--no-save")
    assert code == 0, text
    assert "used the record's copy" in text
    assert not any(elsewhere.iterdir()), list(elsewhere.iterdir())
    code, text = _invoke("animate", str(path), "--out", str(tmp_path / "a.gif"), "--frames", "2")
    assert code == 0, text
    assert (tmp_path / "a.gif").is_file()
    assert not any(elsewhere.iterdir()), list(elsewhere.iterdir())
