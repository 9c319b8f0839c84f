"""``validate --clean`` removes only staging folders jacolab can prove it made (its marker inside,
a real folder, a staging name, a dead process), never follows or removes a link, never touches a
user's own ``*.partial`` folder, and lists exactly what it removed."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

from typer.testing import CliRunner

from jacolab.cli.app import app
from jacolab.record.io import stale_partials
from jacolab.record.staging import MARKER, made_by_jacolab, write_marker
from tests.catalogue_cases import copied_record
from tests.text import prose


def _reaped() -> int:
    child = subprocess.Popen(["true"])
    child.wait()
    return child.pid


def _killed_staging(lab_folder: Path) -> Path:
    """What a SIGKILLed save leaves: a marked staging folder of a process that is gone."""
    staging = lab_folder / f".20260101T000000Z-abcdef.{_reaped()}.partial"
    staging.mkdir()
    write_marker(staging)
    (staging / "sigma_w.png").write_bytes(b"half a plot")
    return staging


def _clean(*args: str) -> tuple[int, str]:
    result = CliRunner().invoke(app, ["validate", "--clean", *args])
    assert result.exception is None or isinstance(result.exception, SystemExit)
    return result.exit_code, result.output


def test_only_the_marked_staging_folder_is_removed(tmp_path: Path) -> None:
    folder = copied_record(tmp_path)
    lab = folder.parent
    ours = _killed_staging(lab)
    backup = lab / ".backup.partial"  # a user's folder: no marker
    backup.mkdir()
    (backup / "notes.txt").write_text("mine")
    deep = tmp_path / "records" / "deep" / "tree"
    deep.mkdir(parents=True)
    draft = deep / f".draft.{_reaped()}.partial"  # named like ours, made by someone else
    draft.mkdir()
    (draft / "x").write_text("mine too")
    assert stale_partials(tmp_path / "records") == [ours]
    code, text = _clean(str(tmp_path / "records"))
    assert code == 0, text
    # prose: where the line breaks depends on the length of the temporary folder's path
    assert prose(f"REMOVED {ours}") in prose(text)
    assert text.count("REMOVED") == 1
    assert not ours.exists()
    assert (backup / "notes.txt").read_text() == "mine"
    assert (draft / "x").read_text() == "mine too"
    assert "1 stale staging folders removed" in text


def test_a_link_is_never_followed_nor_reported_removed(tmp_path: Path) -> None:
    folder = copied_record(tmp_path)
    outside = tmp_path / "outside"
    outside.mkdir()
    target = _killed_staging(outside)  # a marked folder elsewhere
    link = folder.parent / target.name
    link.symlink_to(target, target_is_directory=True)
    assert not made_by_jacolab(link)
    code, text = _clean(str(tmp_path / "records"))
    assert code == 0, text
    assert "REMOVED" not in text
    assert link.is_symlink() and (target / "sigma_w.png").is_file()


def test_a_marker_that_is_a_link_or_names_another_folder_is_no_proof(tmp_path: Path) -> None:
    staging = tmp_path / f".x.{_reaped()}.partial"
    staging.mkdir()
    other = tmp_path / "marker"
    other.write_text("jacolab staging folder v1\nfolder " + staging.name + "\n")
    (staging / MARKER).symlink_to(other)
    assert not made_by_jacolab(staging)
    (staging / MARKER).unlink()
    (staging / MARKER).write_text("jacolab staging folder v1\nfolder .y.1.partial\n")
    assert not made_by_jacolab(staging)


def test_json_lists_exactly_what_was_removed(tmp_path: Path) -> None:
    folder = copied_record(tmp_path)
    ours = _killed_staging(folder.parent)
    (folder.parent / ".backup.partial").mkdir()
    result = CliRunner().invoke(app, ["validate", "--clean", "--json", str(tmp_path / "records")])
    data = json.loads(result.output)
    assert data["removed"] == [str(ours)] and data["stale"] == []
    assert result.exit_code == 0


def test_a_saved_record_folder_keeps_no_marker(tmp_path: Path) -> None:
    folder = copied_record(tmp_path)
    assert not (folder / MARKER).exists()
