"""The CI reproducibility check: every lab's golden record reproduces, and tampering shows.

Each ``records/golden/<lab>.json`` is rerun from its stored config and compared with the default
tolerance (rtol 1e-9, atol 1e-12). Kinematic replay and the closed-loop labs measured bit-exact
reproduction on this machine (max abs and rel error 0 over every column), so the tolerance only
leaves room for BLAS/platform rounding. A golden that is missing, no longer validates (the schema
changed) or reproduces differently (the code changed what it measures) fails with the command that
refreshes it; refresh only when the change is intended.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from jacolab.compare.golden import REFRESH_COMMAND, check_golden, golden_dir, golden_path
from jacolab.spec.catalog import lab_names

LABS = lab_names()


@pytest.mark.parametrize("lab", LABS)
def test_golden_record_reproduces(lab: str) -> None:
    check = check_golden(golden_path(lab))
    assert check.exit_code == 0, check.message()


def test_golden_records_were_written_by_the_code() -> None:
    for path in sorted(golden_dir().glob("*.json")):
        command = json.loads(path.read_text())["provenance"]["command"]
        assert command.startswith("jacolab golden --update"), (path, command)


def _tamper(tmp_path: Path) -> tuple[Path, int]:
    """A copy of the UR5 golden with one sigma_min value changed by 1e-6 (relative)."""
    data = json.loads(golden_path("lab-ur5").read_text())
    special = {e["tick"] for e in data["events"]} | {
        s[k] for s in data["summary"] for k in ("min_sigma_min_tick", "min_w_tick")}
    tick = next(k for k in range(1500, 3000) if k not in special)
    data["traces"]["kinds"]["full"]["sigma_min"][tick] *= 1 + 1e-6
    path = tmp_path / "golden" / "lab-ur5.json"
    path.parent.mkdir()
    path.write_text(json.dumps(data))
    return path, tick


def test_a_tampered_golden_fails_naming_the_number(tmp_path: Path) -> None:
    path, tick = _tamper(tmp_path)
    check = check_golden(path)
    message = check.message()
    assert check.exit_code == 1, message
    assert "traces.kinds.full.sigma_min" in message and f"tick {tick}" in message
    assert REFRESH_COMMAND in message


def test_a_missing_or_stale_golden_says_how_to_refresh(tmp_path: Path) -> None:
    missing = check_golden(tmp_path / "lab-nowhere.json")
    assert missing.exit_code == 2 and REFRESH_COMMAND in missing.message()
    stale = tmp_path / "lab-ur5.json"
    data = json.loads(golden_path("lab-ur5").read_text())
    data["a_field_from_an_older_schema"] = 1
    stale.write_text(json.dumps(data))
    check = check_golden(stale)
    assert check.exit_code == 2
    assert "stale or invalid" in check.message() and "a_field_from_an_older_schema" in (
        check.message())


def test_reproduce_cli_on_a_tampered_golden_through_a_subprocess(tmp_path: Path) -> None:
    path, tick = _tamper(tmp_path)
    done = subprocess.run([sys.executable, "-m", "jacolab", "reproduce", str(path), "--no-save"],
                          capture_output=True, text=True, timeout=300, check=False)
    print(done.stdout[-4000:], done.stderr[-2000:])
    assert done.returncode == 1
    assert "DIFFERENT" in done.stdout and "traces.kinds.full.sigma_min" in done.stdout
    assert f"tick {tick}" in done.stdout


def test_golden_update_writes_what_the_check_accepts(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from jacolab.cli.app import app

    runner = CliRunner()
    folder = tmp_path / "golden"
    made = runner.invoke(app, ["golden", "--update", "lab-planar", "--dir", str(folder)])
    print(made.output)
    assert made.exit_code == 0 and (folder / "lab-planar.json").is_file()
    checked = runner.invoke(app, ["golden", "lab-planar", "--dir", str(folder)])
    print(checked.output)
    assert checked.exit_code == 0 and "equivalent" in checked.output
    shutil.rmtree(folder)
    gone = runner.invoke(app, ["golden", "lab-planar", "--dir", str(folder)])
    assert gone.exit_code == 2 and "golden --update" in gone.output
