"""``jacolab golden --update`` writes only to --dir or to the current checkout's records/golden;
a failing check ends with the exact command that would update those goldens.

Every test works in tmp folders (monkeypatch.chdir); the real records/golden is only read.
"""

from __future__ import annotations

import hashlib
import json
import shlex
from pathlib import Path

import pytest
from typer.testing import CliRunner

from jacolab._data import golden_dir
from jacolab.cli.app import app
from jacolab.errors import OutputError
from jacolab.rerun import golden_target
from jacolab.rerun.golden import update_goldens
from jacolab.rerun.golden_target import checkout_golden_dir, update_command, update_folder
from tests.text import prose

runner = CliRunner()


def _clone(root: Path, name: str = "jacolab", golden: bool = True) -> Path:
    """A folder that looks like a jacolab checkout (pyproject.toml + records/golden/)."""
    root.mkdir(parents=True, exist_ok=True)
    (root / "pyproject.toml").write_text(f'[project]\nname = "{name}"\nversion = "0"\n')
    if golden:
        (root / "records" / "golden").mkdir(parents=True)
    return root


def _shipped_digest() -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(golden_dir().glob("*.json"))}


def test_a_checkout_is_a_jacolab_pyproject_beside_records_golden(tmp_path: Path) -> None:
    assert checkout_golden_dir(_clone(tmp_path / "a")) == (tmp_path / "a" / "records" / "golden")
    assert checkout_golden_dir(_clone(tmp_path / "b", name="myproject")) is None
    assert checkout_golden_dir(_clone(tmp_path / "c", golden=False)) is None
    (tmp_path / "d").mkdir()
    (tmp_path / "d" / "pyproject.toml").write_text("[project\nname = ")  # not TOML
    assert checkout_golden_dir(tmp_path / "d") is None
    assert checkout_golden_dir(tmp_path) is None  # parents of a checkout are not one


def test_update_outside_a_checkout_refuses_naming_the_folder_and_dir(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    before = _shipped_digest()
    with pytest.raises(OutputError) as info:
        update_folder(None)
    msg = str(info.value)
    assert str(golden_dir()) in msg and "--dir PATH" in msg and str(tmp_path.resolve()) in msg
    with pytest.raises(OutputError):
        update_goldens(["lab-planar"])  # the API refuses too, before running anything
    result = runner.invoke(app, ["golden", "--update", "lab-planar"])
    assert result.exit_code == 2 and "Traceback" not in result.output, result.output
    assert "Not writing golden references" in prose(result.output)
    assert _shipped_digest() == before


def test_update_from_a_second_clone_writes_that_clone_only(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    clone = _clone(tmp_path / "second-clone")
    monkeypatch.chdir(clone)
    before = _shipped_digest()
    result = runner.invoke(app, ["golden", "--update", "lab-planar"])
    assert result.exit_code == 0, result.output
    target = clone.resolve() / "records" / "golden"
    assert prose(f"Writing golden references to {target}") in prose(result.output)
    assert json.loads((target / "lab-planar.json").read_text())["lab"] == "lab-planar"
    assert _shipped_digest() == before  # the installed package's goldens are untouched
    assert runner.invoke(app, ["validate", str(target)]).exit_code == 0  # and consistent
    # a subfolder of the clone is not its root: refused
    (clone / "docs").mkdir()
    monkeypatch.chdir(clone / "docs")
    assert runner.invoke(app, ["golden", "--update", "lab-planar"]).exit_code == 2


def test_update_with_dir_writes_there_from_anywhere(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    assert update_folder(tmp_path / "x") == tmp_path / "x"


def test_update_command_names_dir_and_labs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    folder = tmp_path / "my goldens"
    cmd = update_command(["lab-ur5"], folder)
    assert shlex.split(cmd) == ["jacolab", "golden", "--update", "lab-ur5", "--dir", str(folder)]
    quoted = shlex.quote(str(folder))
    assert update_command(None, folder) == f"jacolab golden --update --dir {quoted}"
    # the shipped goldens, from the checkout that holds them: no --dir needed
    monkeypatch.setattr(golden_target, "golden_dir", lambda: tmp_path / "records" / "golden")
    _clone(tmp_path)
    assert update_command(["lab-ur5"], None) == "jacolab golden --update lab-ur5"
    # ... from elsewhere: cd to that checkout first (an editable install's checkout)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    assert update_command(None, None) == (f"cd {shlex.quote(str(tmp_path.resolve()))} && "
                                          "jacolab golden --update")


def test_a_failing_check_ends_with_the_update_command(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    folder = tmp_path / "golden"
    assert runner.invoke(app, ["golden", "--update", "lab-planar", "--dir", str(folder)]
                         ).exit_code == 0
    path = folder / "lab-planar.json"
    data = json.loads(path.read_text())
    data["events"][0]["elbow_deg"] += 1e-3  # a crossing angle moved
    path.write_text(json.dumps(data))
    result = runner.invoke(app, ["golden", "lab-planar", "--dir", str(folder)])
    assert result.exit_code == 1, result.output
    last = result.output.strip().splitlines()[-1]
    expected = shlex.join(["jacolab", "golden", "--update", "lab-planar", "--dir", str(folder)])
    assert prose(result.output).endswith(expected), result.output
    assert last.endswith(expected[-20:])
