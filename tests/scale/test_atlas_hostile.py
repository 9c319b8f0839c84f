"""Atlases as input (issue 21): they hash their figures as well as their arrays, and a loaded
atlas agrees with itself (array shapes are the axes' grid, values finite and in the stated
ranges); a held posture outside the joint limits and a prismatic axis are refused up front."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from jacolab.errors import OutputError, SpecError
from jacolab.files import file_sha256
from jacolab.record.atlas import load_atlas
from jacolab.record.validate import validate_file
from jacolab.report.atlas_plot import plot_atlas
from jacolab.scale.atlas import atlas_slice, run_atlas

JOINTS = ("shoulder_joint", "elbow_joint")


@pytest.fixture(scope="module")
def atlas(tmp_path_factory: pytest.TempPathFactory) -> Path:
    _record, path = run_atlas("planar", JOINTS, 6, out=tmp_path_factory.mktemp("atlas"),
                              command="test", write_plot=plot_atlas)
    return path


def test_an_atlas_states_the_hash_of_each_figure(atlas: Path) -> None:
    record, _arrays = load_atlas(atlas)
    assert record.artifacts == ["atlas.png"]
    assert record.artifacts_sha256 == {"atlas.png": file_sha256(atlas.with_name("atlas.png"))}
    result = validate_file(atlas)
    assert result.ok and not result.notes


def test_a_hash_for_a_figure_it_does_not_list_is_a_problem(atlas: Path, tmp_path: Path) -> None:
    copy = tmp_path / "a" / atlas.parent.name
    shutil.copytree(atlas.parent, copy)
    data = json.loads((copy / "atlas.json").read_text())
    data["artifacts_sha256"]["ghost.png"] = "0" * 64
    (copy / "atlas.json").write_text(json.dumps(data))
    result = validate_file(copy / "atlas.json")
    assert not result.ok and "'ghost.png', which is not one of the figures" in result.problems[0]


def test_a_stated_range_that_is_not_the_arrays_is_refused(atlas: Path, tmp_path: Path) -> None:
    copy = tmp_path / "b" / atlas.parent.name
    shutil.copytree(atlas.parent, copy)
    data = json.loads((copy / "atlas.json").read_text())
    data["arrays"][0]["max"] *= 2
    (copy / "atlas.json").write_text(json.dumps(data))
    with pytest.raises(OutputError, match=r"but .* states"):
        load_atlas(copy / "atlas.json")


def test_the_held_posture_is_checked_against_the_limits() -> None:
    with pytest.raises(SpecError) as err:
        atlas_slice("panda", ("panda_joint2", "panda_joint6"), 4, [0.0] * 7)
    assert "holds panda_joint4 of panda at 0 rad, outside its URDF limits [-3.0718, -0.0698]" \
        in str(err.value)
    where = atlas_slice("panda", ("panda_joint2", "panda_joint6"), 4)  # the preset's posture
    assert where.posture_rad[3] < 0


def test_a_swept_joint_is_never_checked_as_held() -> None:
    q = [0.0, 0.0, 0.0, -1.0, 0.0, 1.5, 0.0]
    where = atlas_slice("panda", ("panda_joint4", "panda_joint6"), 4, q)
    assert np.all(where.axis_a.values() <= -0.06)
