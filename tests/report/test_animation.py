"""The animation of a sweep: drawn from the record's traces and its URDF's forward kinematics.

A real lab-ur5 record (200 Hz, so it is quick) is animated with few frames at a low dpi; what
each frame showed is read back from the GIF (Pillow) and from the drawn artists, and checked
against the record and against an independent model (PyBullet's forward kinematics, whereas the
animation's come from Pinocchio).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from jacolab.api import animate_record, run_lab
from jacolab.record.io import load_one
from jacolab.record.models import RECORD_FILE, EvidenceRecord
from jacolab.record.validate import artifact_problems
from jacolab.report.animation import LIT, AnimationInfo, nice_scale
from jacolab.robot.kinematic import KinematicArm
from jacolab.robot.sources import resolve_urdf
from jacolab.run.replay import frame_ticks, replay_record

FRAMES = 7
DPI = 30


@pytest.fixture(scope="module")
def saved(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("records")
    record = run_lab("lab-ur5", out=out, plots=False, rate_hz=200.0)
    return out / record.lab / record.record_id / RECORD_FILE


@pytest.fixture(scope="module")
def record(saved: Path) -> EvidenceRecord:
    return load_one(saved).record


@pytest.fixture(scope="module")
def drawn(saved: Path, tmp_path_factory: pytest.TempPathFactory) -> AnimationInfo:
    out = tmp_path_factory.mktemp("anim") / "sweep.gif"
    return animate_record(saved, out, frames=FRAMES, dpi=DPI)


def _frames(path: Path) -> list[np.ndarray]:
    with Image.open(path) as im:
        out = []
        for i in range(im.n_frames):
            im.seek(i)
            out.append(np.asarray(im.convert("RGB")).astype(int))
        return out


def test_the_gif_holds_the_requested_frames_at_the_requested_size(drawn: AnimationInfo) -> None:
    with Image.open(drawn.path) as im:
        assert im.format == "GIF"
        assert im.n_frames == FRAMES
        assert im.size == drawn.size_px == (round(10 * DPI), round(4.6 * DPI))
    assert not list(drawn.path.parent.glob(".*tmp*")), "a temporary file was left behind"


def test_frames_are_spread_over_the_sweep_first_and_last_tick_included(
    drawn: AnimationInfo, record: EvidenceRecord
) -> None:
    n = len(record.traces.t_s)
    assert drawn.ticks[0] == 0 and drawn.ticks[-1] == n - 1
    assert drawn.ticks == sorted(set(drawn.ticks))
    steps = np.diff(drawn.ticks)
    assert steps.max() - steps.min() <= 1


def test_the_cursor_follows_the_record_elbow_angles(
    drawn: AnimationInfo, record: EvidenceRecord
) -> None:
    expected = [record.traces.elbow_deg[k] for k in drawn.ticks]
    assert drawn.cursor_x == pytest.approx(expected, abs=1e-12)
    assert expected[0] == pytest.approx(record.config.elbow_from_deg)
    assert expected[-1] == pytest.approx(record.config.elbow_to_deg)


def test_the_drawn_tool_point_is_where_pybullet_puts_the_tool(
    drawn: AnimationInfo, record: EvidenceRecord
) -> None:
    """Pinocchio (the animation) against PyBullet (getLinkState, float32) at every frame."""
    with KinematicArm(resolve_urdf(record.robot.urdf_source), record.robot.tool_link) as arm:
        for k, tool in zip(drawn.ticks, drawn.tool_m, strict=True):
            arm.set_q(np.array(record.traces.q_rad[k]))
            assert tool == pytest.approx(arm.tool_pose()[0].tolist(), abs=1e-6)


def test_the_ellipsoid_semi_axes_are_the_record_position_singular_values(
    record: EvidenceRecord, saved: Path
) -> None:
    ticks = frame_ticks(len(record.traces.t_s), FRAMES)
    replay = replay_record(record, ticks, saved.parent)
    stored = np.array(record.traces.kinds["position"].sigma)[ticks]
    assert replay.semi_axes_mps == pytest.approx(stored, rel=1e-9, abs=1e-12)
    for k in range(len(ticks)):  # directions: orthonormal, and the record's weakest one
        u = replay.directions[k]
        assert u.T @ u == pytest.approx(np.eye(3), abs=1e-12)
        u_min = np.array(record.traces.kinds["position"].u_min[ticks[k]])
        assert abs(float(u[:, 2] @ u_min)) == pytest.approx(1.0, abs=1e-9)
    assert replay.note == ""


def _orange_pixels(frame: np.ndarray) -> int:
    rgb = np.array([255, 127, 14])  # tab:orange, the colour of a lit threshold
    return int((np.abs(frame - rgb).sum(axis=2) < 40).sum())


def test_thresholds_light_up_once_sigma_min_is_below_them(
    drawn: AnimationInfo, record: EvidenceRecord
) -> None:
    thresholds = record.config.thresholds
    for k, lit in zip(drawn.ticks, drawn.lit, strict=True):
        lowest = min(t.sigma_min[k] for t in record.traces.kinds.values())
        assert lit == [lowest < c for c in thresholds]
    assert drawn.lit[0] == [False] * len(thresholds)  # the UR5 starts healthy
    # the full Jacobian ends below every threshold (crossed downward, never back up)
    assert all(o.outcome == "crossed" and o.upward == 0 for o in record.outcomes
               if o.kind == "full")
    assert drawn.lit[-1] == [True] * len(thresholds)
    assert LIT["color"] == "tab:orange"
    first, last = _frames(drawn.path)[0], _frames(drawn.path)[-1]
    assert _orange_pixels(last) > 10 * max(_orange_pixels(first), 1)


def test_the_ellipsoid_scale_is_a_round_number_stated_in_the_info(drawn: AnimationInfo) -> None:
    mantissa = drawn.scale_m / 10 ** np.floor(np.log10(drawn.scale_m))
    assert round(mantissa, 9) in (1.0, 2.0, 2.5, 5.0)
    assert nice_scale(0.37) == pytest.approx(0.25)
    assert nice_scale(0.999) == pytest.approx(0.5)


def test_run_animate_lists_the_gif_among_the_record_artifacts(tmp_path: Path) -> None:
    record = run_lab("lab-planar", out=tmp_path, plots=False, rate_hz=100.0, animate=True)
    path = tmp_path / record.lab / record.record_id / RECORD_FILE
    loaded = load_one(path)
    assert [a.name for a in loaded.record.artifacts] == ["animation"]
    assert artifact_problems(loaded) == []
    with Image.open(path.parent / "animation.gif") as im:
        assert im.n_frames == 60
    # the record's own artifact is never overwritten, even when asked
    from jacolab.errors import OutputError

    with pytest.raises(OutputError, match="artifact of the record"):
        animate_record(path, overwrite=True)


def test_an_mp4_is_written_with_the_bundled_ffmpeg(saved: Path, tmp_path: Path) -> None:
    pytest.importorskip("imageio_ffmpeg")
    info = animate_record(saved, tmp_path / "sweep.mp4", frames=4, dpi=DPI)
    head = info.path.read_bytes()[:12]
    assert head[4:8] == b"ftyp", "not an MP4 (ISO base media) file"
    assert info.frames == 4


def test_the_docs_animation_is_small_and_shown_on_the_front_pages() -> None:
    root = Path(__file__).resolve().parents[2]
    gif = root / "docs" / "lab-ur5-collapse.gif"
    assert gif.stat().st_size < 1_500_000
    with Image.open(gif) as im:
        assert im.format == "GIF" and im.n_frames >= 2
    assert "](docs/lab-ur5-collapse.gif)" in (root / "README.md").read_text(encoding="utf-8")
    assert "](lab-ur5-collapse.gif)" in (root / "docs" / "index.md").read_text(encoding="utf-8")


def test_a_custom_urdf_is_found_again_in_the_record_copy(tmp_path: Path) -> None:
    """As `jacolab reproduce` finds it: the source file gone, the record's gzip copy is used."""
    import shutil

    source = tmp_path / "arm" / "iiwa.urdf"
    source.parent.mkdir()
    shutil.copyfile(resolve_urdf("pybullet_data:kuka_iiwa/model.urdf"), source)
    record = run_lab(None, urdf=str(source), tool_link="lbr_iiwa_link_7",
                     elbow_joint="lbr_iiwa_joint_4", out=tmp_path / "records", plots=False,
                     rate_hz=100.0)
    folder = tmp_path / "records" / record.lab / record.record_id
    source.unlink()
    info = animate_record(folder, tmp_path / "custom.gif", frames=3, dpi=20)
    assert "record's copy" in info.note
    with Image.open(info.path) as im:
        assert im.n_frames == 3


def test_a_motion_whose_elbow_goes_back_and_forth_is_drawn_against_time(tmp_path: Path) -> None:
    """The elbow angle is no sweep axis when it turns back: the cursor then runs in time, as in
    the sweep figures (jacolab.report.sweep_axes.sweep_axis)."""
    from jacolab.api import run_motion

    t = np.linspace(0.0, 1.0, 41)
    names = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
             "wrist_2_joint", "wrist_3_joint"]
    q = np.zeros((t.size, 6))
    q[:, 1], q[:, 3], q[:, 4] = -1.0, -0.5, 1.2
    q[:, 2] = 1.5 * np.cos(2 * np.pi * t)  # out and back: not monotone
    motion = tmp_path / "there_and_back.csv"
    rows = [",".join(["t", *names])] + [",".join(str(v) for v in [ti, *qi])
                                        for ti, qi in zip(t, q, strict=True)]
    motion.write_text("\n".join(rows) + "\n")
    record = run_motion(motion, robot="ur5", out=tmp_path / "records", plots=False)
    saved = tmp_path / "records" / record.lab / record.record_id / RECORD_FILE
    info = animate_record(saved, tmp_path / "m.gif", frames=5, dpi=DPI)
    assert info.cursor_x == pytest.approx([record.traces.t_s[k] for k in info.ticks], abs=1e-12)
