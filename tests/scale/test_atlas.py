"""``jacolab atlas``: the UR5's singular sets fall where its closed form puts them."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import jacolab.cli  # noqa: F401  (registers every command)
from jacolab.cli.app import app
from jacolab.errors import OutputError
from jacolab.kinematics.closed_forms import ur5_det, ur5_factors
from jacolab.kinematics.metrics import jacobian_metrics
from jacolab.record.atlas import load_atlas
from jacolab.report.atlas_plot import plot_atlas
from jacolab.robot.kinematic import KinematicArm
from jacolab.scale.atlas import atlas_slice, compute_atlas, run_atlas
from tests.run.cli_runner import CliRunner
from tests.text import prose

JOINTS = ("elbow_joint", "wrist_2_joint")
N = 40


@pytest.fixture(scope="module")
def atlas(tmp_path_factory: pytest.TempPathFactory):
    out = tmp_path_factory.mktemp("atlas")
    _record, path = run_atlas("ur5", JOINTS, N, out=out, command="test", chunk_points=300,
                             write_plot=plot_atlas)
    return path, *load_atlas(path)


def _sign_changes(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    s = np.sign(values)
    return np.diff(s, axis=1) != 0, np.diff(s, axis=0) != 0


def test_full_det_changes_sign_exactly_where_the_closed_form_does(atlas) -> None:
    path, record, arrays = atlas
    q = atlas_slice("ur5", JOINTS, N).postures()
    closed = np.array([[ur5_det(q[i, j]) for j in range(N)] for i in range(N)])
    inner = (slice(1, -1), slice(1, -1))  # the axes end at +-pi, on the elbow and wrist sets
    assert np.abs(closed[inner]).min() > 1e-9  # an even grid never samples q = 0 itself
    closed = closed[inner]
    data_cols, data_rows = _sign_changes(arrays["full.det"][inner])
    form_cols, form_rows = _sign_changes(closed)
    assert form_cols.any() and form_rows.any()
    np.testing.assert_array_equal(data_cols, form_cols)
    np.testing.assert_array_equal(data_rows, form_rows)
    # each factor that changes sign inside the slice is a zero set the record names
    factors = {k: np.array([[ur5_factors(q[i, j])[k] for j in range(N)] for i in range(N)])
               for k in ("elbow", "wrist", "shoulder")}
    named = {z.kind: z.drawn for z in record.zero_sets}
    for kind, field in factors.items():
        assert named[kind] == bool(field.min() < 0 < field.max()), kind
    assert record.closed_form == "ur5-determinant"
    assert (path.parent / "atlas.png").stat().st_size > 0 and record.artifacts == ["atlas.png"]


def test_sigma_min_dips_exactly_at_the_closed_form_roots(atlas) -> None:
    """Along a row (wrist held) and a column (elbow held), the deep local minima of the full
    sigma_min sit on the grid cells that bracket a root of the closed-form factors."""
    _, _, arrays = atlas
    q = atlas_slice("ur5", JOINTS, N).postures()
    sigma = arrays["full.sigma_min"].astype(np.float64)
    factor = np.array([[ur5_det(q[i, j]) for j in range(N)] for i in range(N)])
    for line, form in ((sigma[N // 4], factor[N // 4]), (sigma[:, N // 3], factor[:, N // 3])):
        inner = np.arange(1, N - 1)
        minima = {int(k) for k in inner  # <=: a grid symmetric about the root ties its brackets
                  if line[k] <= line[k - 1] and line[k] <= line[k + 1]
                  and line[k] < 0.7 * np.median(line)}
        flips = np.flatnonzero(np.sign(form[1:-1][1:]) != np.sign(form[1:-1][:-1])) + 1
        brackets = [{int(k), int(k) + 1} for k in flips]
        assert brackets, "the slice crosses a singular set"
        assert all(any(m in b for b in brackets) for m in minima), (minima, brackets)
        assert all(b & minima for b in brackets), (minima, brackets)


def test_atlas_values_are_the_monitors_metrics(atlas) -> None:
    """Spot checks against the per-tick path: PyBullet's Jacobian, jacobian_metrics."""
    _, _record, arrays = atlas
    where = atlas_slice("ur5", JOINTS, N)
    q = where.postures()
    arm = KinematicArm(where.urdf_path, where.tool_link)
    for i, j in ((3, 5), (20, 17), (39, 0)):
        arm.set_q(q[i, j])
        jac = arm.jacobian()
        for kind, rows in (("full", slice(None)), ("position", slice(0, 3))):
            m = jacobian_metrics(jac[rows], task_speed=0.1,
                                 velocity_limits_rad_s=arm.limits.velocity_rad_s)
            assert arrays[f"{kind}.sigma_min"][i, j] == pytest.approx(m.sigma_min, rel=1e-5,
                                                                      abs=1e-12)
            assert arrays[f"{kind}.w"][i, j] == pytest.approx(m.w, rel=1e-5, abs=1e-12)
    arm.close()


def test_an_edited_array_file_is_refused(atlas, tmp_path: Path) -> None:
    path, _record, arrays = atlas
    copy = tmp_path / path.parent.name
    copy.mkdir()
    (copy / "atlas.json").write_text(path.read_text())
    np.savez(copy / "atlas.npz", **{**arrays, "full.w": arrays["full.w"] * 2})
    with pytest.raises(OutputError, match="SHA-256"):
        load_atlas(copy / "atlas.json")


def test_bad_joint_exits_2(tmp_path: Path) -> None:
    result = CliRunner().invoke(app, ["atlas", "ur5", "--joints", "elbow_joint,wrist_9",
                                      "--grid", "8", "--out", str(tmp_path)])
    assert result.exit_code == 2
    assert "wrist_9" in result.output and "wrist_2_joint" in result.output


def test_chunks_on_worker_processes_give_the_same_arrays() -> None:
    here = compute_atlas("ur5", JOINTS, 24, chunk_points=100)
    pool = compute_atlas("ur5", JOINTS, 24, chunk_points=100, workers=2)
    assert pool.engine == "local x2" and here.engine == "in-process"
    assert set(pool.arrays) == set(here.arrays)
    for name, values in here.arrays.items():
        np.testing.assert_array_equal(pool.arrays[name], values)


def test_atlas_figure_is_drawn_from_the_record(atlas) -> None:
    """Log colours; the sigma_min maps' contour levels are the lab's thresholds inside the data;
    the lab's sweep is an arrow from its start to its end at the held wrist angle."""
    from matplotlib.colors import LogNorm

    from jacolab.report.atlas_plot import draw_atlas
    from jacolab.scale.atlas import zero_set_fields
    from jacolab.spec.lab import load_lab

    _, record, arrays = atlas
    lab = load_lab("lab-ur5")  # the shipped lab of the ur5 preset
    assert record.thresholds == lab.thresholds and record.thresholds_source == "lab-ur5"
    fig = draw_atlas(record, arrays, zero_set_fields(atlas_slice("ur5", JOINTS, N)))
    maps = [ax for ax in fig.axes if ax.get_images()]
    assert len(maps) == 4
    assert all(isinstance(ax.get_images()[0].norm, LogNorm) for ax in maps)
    contours = [c for ax in maps for c in ax.collections if c.get_gid() == "threshold-contour"]
    expected = [sorted(c for c in record.thresholds
                       if arrays[f"{kind}.sigma_min"].min() < c < arrays[f"{kind}.sigma_min"].max())
                for kind in ("full", "position")]
    assert [sorted(c.levels) for c in contours] == expected and expected[0]
    labels = sorted(float(t.get_text()) for ax in maps for t in ax.texts
                    if t.get_gid() == "threshold-label")
    assert labels == sorted(c for levels in expected for c in levels)
    path = record.sweep_path
    assert path is not None and path.lab == "lab-ur5" and path.elbow_joint == JOINTS[0]
    assert (path.from_deg, path.to_deg) == (lab.elbow_from_deg, lab.elbow_to_deg)
    held = record.posture_rad[record.joint_names.index(JOINTS[1])]
    assert path.other_deg == pytest.approx(np.degrees(held))
    arrows = [t for ax in maps for t in ax.texts if t.get_gid() == "sweep-path"]
    assert len(arrows) == 4
    for arrow in arrows:
        assert arrow.xy == (path.to_deg, path.other_deg)
        assert arrow.xyann == (path.from_deg, path.other_deg)


def test_your_own_urdf_maps_as_the_preset_does(tmp_path: Path) -> None:
    """--urdf PATH --tool-link NAME: the same file and posture as the ur5 preset give the same
    arrays, bit for bit, under the arm's own name; a lab .toml file works as a lab name."""
    from jacolab.robot.sources import PRESETS, resolve_urdf

    preset = compute_atlas("ur5", JOINTS, 12)
    posture = list(preset.where.posture_rad)
    urdf = tmp_path / "my_ur5.urdf"
    urdf.write_bytes(resolve_urdf(PRESETS["ur5"].urdf).read_bytes())
    mine = compute_atlas(None, JOINTS, 12, posture=posture, urdf=str(urdf), tool_link="tool0")
    assert mine.where.robot == "custom-my_ur5" and mine.where.thresholds_source == \
        "jacolab defaults"
    for name, values in preset.arrays.items():
        np.testing.assert_array_equal(mine.arrays[name], values)
    lab = tmp_path / "my-lab.toml"
    lab.write_text('robot = "ur5"\nthresholds = [0.04]\n', encoding="utf-8")
    result = CliRunner().invoke(app, ["atlas", str(lab), "--joints", ",".join(JOINTS),
                                      "--grid", "8", "--out", str(tmp_path / "out"), "-q"])
    assert result.exit_code == 0, result.output
    record, _arrays = load_atlas(Path(result.output.strip()))
    assert record.robot == "my-lab" and record.thresholds == [0.04]
    assert Path(result.output.strip()).parent.parent.name == "my-lab"


@pytest.mark.parametrize(("args", "phrase"), [
    ([], "Name the arm: a robot preset"),
    (["ur5", "--urdf", "X.urdf", "--tool-link", "tool0"], "not both"),
    (["--urdf", "X.urdf"], "missing: --tool-link NAME"),
])
def test_a_custom_arm_atlas_needs_its_urdf_and_tool_link(args: list[str], phrase: str,
                                                         tmp_path: Path) -> None:
    result = CliRunner().invoke(app, ["atlas", *args, "--joints", ",".join(JOINTS), "--grid",
                                      "8", "--out", str(tmp_path)])
    assert result.exit_code == 2
    assert phrase in prose(result.output) and "Traceback" not in result.output


def test_validate_checks_an_atlas_arrays_and_figure(atlas, tmp_path: Path) -> None:
    import shutil

    path, record, _arrays = atlas
    copy = tmp_path / "records" / "atlas" / record.robot / path.parent.name
    shutil.copytree(path.parent, copy)
    ok = CliRunner().invoke(app, ["validate", str(tmp_path / "records")])
    assert ok.exit_code == 0, ok.output
    assert f"(atlas of ur5, {JOINTS[0]} x {JOINTS[1]}, {N} x {N} points, arrays and 1 " \
        "figure(s) intact)" in prose(ok.output)
    (copy / "atlas.png").unlink()
    with np.load(copy / "atlas.npz") as data:
        edited = {k: data[k] for k in data.files}
    edited["full.w"] = edited["full.w"] * 2
    np.savez(copy / "atlas.npz", **edited)
    bad = CliRunner().invoke(app, ["validate", str(tmp_path / "records")])
    assert bad.exit_code == 2
    assert "INVALID" in bad.output and "SHA-256" in prose(bad.output)
