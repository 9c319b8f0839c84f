"""Portable custom records: the URDF's name, hash and a gzip copy travel with the record, so
reproduce works where the original path does not exist, and refuses a URDF that changed."""

from __future__ import annotations

import gzip
import shutil
from pathlib import Path

import pytest

from jacolab.cli.app import app
from jacolab.errors import RobotModelError
from jacolab.files import file_sha256
from jacolab.record.io import load_record
from jacolab.record.models import RECORD_FILE
from jacolab.record.validate import validate_file
from jacolab.rerun.reproduce import reproduce
from jacolab.robot.sources import resolve_urdf
from jacolab.run.lab import run_lab
from tests.run.cli_runner import CliRunner
from tests.text import prose

XARM = "pybullet_data:xarm/xarm6_robot.urdf"


@pytest.fixture(scope="session")
def custom_record_made_once(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder holding ``machine_a/my_xarm.urdf`` and ``records/``: the saved xArm6 record made
    from that URDF file by its relative path, with machine A as the working folder. Made once per
    test process; :func:`custom_record` gives each test its own copy to change."""
    base = tmp_path_factory.mktemp("portable")
    machine_a = base / "machine_a"
    machine_a.mkdir()
    shutil.copy(resolve_urdf(XARM), machine_a / "my_xarm.urdf")
    with pytest.MonkeyPatch.context() as patch:
        patch.chdir(machine_a)
        saved = run_lab(None, out=base / "records", urdf="my_xarm.urdf", tool_link="link6",
                        elbow_joint="joint3", duration_s=0.1, rate_hz=200)
    assert saved.robot.urdf_file == "my_xarm.urdf"
    return base


@pytest.fixture
def custom_record(custom_record_made_once: Path, tmp_path: Path,
                  monkeypatch: pytest.MonkeyPatch) -> tuple[Path, Path]:
    """A saved xArm6 record made from a URDF file in 'machine A's folder (a relative path), this
    test's own copy (folders, URDF and record bytes as made), with machine A as the working
    folder. (One run per process instead of one per test: 11 tests use it.)"""
    for name in ("machine_a", "records"):
        shutil.copytree(custom_record_made_once / name, tmp_path / name)
    monkeypatch.chdir(tmp_path / "machine_a")
    [path] = (tmp_path / "records").rglob(RECORD_FILE)
    return path, tmp_path / "machine_a" / "my_xarm.urdf"


def test_the_record_folder_holds_a_gzip_copy_with_the_urdf_hash(custom_record) -> None:
    path, urdf = custom_record
    record = load_record(path)
    assert record.robot.urdf_copy == "urdf/my_xarm.urdf.gz"
    copy = path.parent / record.robot.urdf_copy
    assert gzip.decompress(copy.read_bytes()) == urdf.read_bytes()
    assert record.robot.urdf_sha256 == file_sha256(urdf)
    [artifact] = [a for a in record.artifacts if a.name == "urdf_copy"]
    assert artifact.sha256 == file_sha256(copy)
    assert validate_file(path).ok, validate_file(path).problems


def test_reproduce_elsewhere_uses_the_copy(custom_record, tmp_path: Path,
                                          monkeypatch: pytest.MonkeyPatch) -> None:
    path, _ = custom_record
    machine_b = tmp_path / "machine_b"
    machine_b.mkdir()
    monkeypatch.chdir(machine_b)  # my_xarm.urdf does not exist here
    again = reproduce(path, save=True, out=tmp_path / "again")
    assert again.exit_code == 0
    assert any("used the record's copy" in line for line in again.environment)
    assert again.new.config.urdf == "my_xarm.urdf"  # stated as given, not the temp copy
    [saved] = (tmp_path / "again").rglob(RECORD_FILE)
    assert (saved.parent / "urdf" / "my_xarm.urdf.gz").is_file()  # the rerun is portable too


def test_reproduce_refuses_a_changed_urdf_naming_both_hashes(custom_record) -> None:
    path, urdf = custom_record
    old = file_sha256(urdf)
    urdf.write_text(urdf.read_text().replace('lower="-3.927"', 'lower="-3.9"'))
    result = CliRunner().invoke(app, ["reproduce", str(path), "--no-save"])
    print(result.output)
    text = prose(result.output)
    assert result.exit_code == 2
    assert old in text.replace(" ", "") and file_sha256(urdf) in text.replace(" ", "")


def test_a_tampered_copy_is_refused(custom_record, tmp_path: Path,
                                    monkeypatch: pytest.MonkeyPatch) -> None:
    path, urdf = custom_record
    record = load_record(path)
    assert record.robot.urdf_copy is not None
    copy = path.parent / record.robot.urdf_copy
    copy.write_bytes(gzip.compress(urdf.read_bytes() + b"\n<!-- edited -->\n", mtime=0))
    monkeypatch.chdir(tmp_path)
    with pytest.raises(RobotModelError, match=record.robot.urdf_sha256):
        reproduce(path, save=False)


def test_a_urdf_copied_without_its_meshes_loads_with_the_same_jacobian(tmp_path: Path) -> None:
    import numpy as np

    from jacolab.robot.kinematic import KinematicArm

    shutil.copy(resolve_urdf(XARM), tmp_path / "alone.urdf")
    q = np.array([0.3, -0.4, -1.2, 0.5, 0.9, -0.3])
    with KinematicArm(resolve_urdf(XARM), "link6") as full, \
            KinematicArm(tmp_path / "alone.urdf", "link6") as alone:
        assert full.geometry_note is None and alone.geometry_note is not None
        full.set_q(q)
        alone.set_q(q)
        assert np.array_equal(full.jacobian(), alone.jacobian())
        assert alone.joint_names == full.joint_names
