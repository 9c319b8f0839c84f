"""Each servo figure is drawn from its record: line data, marker positions, limits and scales
are read back from the Figure and compared with the record's own values."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from matplotlib.artist import Artist
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Ellipse

from jacolab.api import run_lab
from jacolab.record.models import EvidenceRecord
from jacolab.record.servo import SafetyStop, ServoSection
from jacolab.report import servo_plots as sp

UR5 = "lab-ur5-servo"


@pytest.fixture(scope="module")
def pinv(ur5_pinv: EvidenceRecord) -> EvidenceRecord:
    """A short pinv run: it trips the safety monitor and comes to rest before the end (the
    session's run, tests/servo/conftest.py)."""
    return ur5_pinv


@pytest.fixture(scope="module")
def adaptive() -> EvidenceRecord:
    return run_lab(UR5, out=None, duration_s=0.4, servo={"controller": "dls-adaptive"})


def _servo(record: EvidenceRecord) -> tuple[ServoSection, SafetyStop]:
    s = record.servo
    assert s is not None and s.outcome.safety_stop is not None
    return s, s.outcome.safety_stop


def _one(fig: Figure, gid: str) -> Artist:
    found = fig.findobj(lambda a: a.get_gid() == gid)
    assert len(found) == 1, (gid, found)
    return found[0]


def _line(fig: Figure, gid: str) -> Line2D:
    line = _one(fig, gid)
    assert isinstance(line, Line2D)
    return line


def _point(fig: Figure, gid: str) -> tuple[float, float]:
    line = _line(fig, gid)
    return float(np.ravel(line.get_xdata())[0]), float(np.ravel(line.get_ydata())[0])


def test_speed_figure(pinv: EvidenceRecord) -> None:
    s, stop = _servo(pinv)
    fig = sp.draw_speed(pinv)
    t = np.array(pinv.traces.t_s)
    achieved = np.linalg.norm(np.array(s.trace.twist_achieved)[:, :3], axis=1)
    line = _line(fig, "achieved")
    assert np.array_equal(line.get_xdata(), t[1:])                   # tick 0 (at rest) left out
    assert np.array_equal(line.get_ydata(), np.maximum(achieved[1:], sp.SPEED_FLOOR_MPS))
    assert _line(fig, "fk").get_linestyle() == "None"                # markers: visible on top
    assert _line(fig, "event:safety stop").get_xdata()[0] == t[stop.tick]
    assert _line(fig, "event:at rest").get_xdata()[0] == t[stop.rest_tick]
    assert fig.axes[0].get_yscale() == "log"


def test_joint_speed_figure(pinv: EvidenceRecord) -> None:
    s, stop = _servo(pinv)
    fig = sp.draw_joint_speeds(pinv)
    t = np.array(pinv.traces.t_s)
    ratio = np.array(s.trace.qd_measured_rad_s) / np.array(s.velocity_limit_rad_s)
    for i, name in enumerate(pinv.robot.joint_names):
        assert np.array_equal(_line(fig, f"joint:{name}").get_ydata(), np.abs(ratio[:, i]))
    cmd = (np.abs(np.array(s.trace.qd_cmd_rad_s)) / np.array(s.velocity_limit_rad_s)).max(axis=1)
    assert np.array_equal(_line(fig, "commanded").get_ydata(), np.maximum(cmd, 1e-3))
    # the zoom on the stop: 40 ms before it to 30 ms after rest, signed speeds
    zoom = fig.axes[2]
    lo, hi = sp.stop_window(pinv) or (0, 0)
    assert lo == stop.tick - 40 and hi == stop.rest_tick + 30
    assert zoom.get_xlim() == (t[lo], t[hi])
    elbow = pinv.robot.joint_names.index("elbow_joint")
    assert np.array_equal(_line(fig, "zoom:elbow_joint").get_ydata(), ratio[lo:hi + 1, elbow])


def test_sigma_figure_marks_the_near_singular_tick_before_the_stop(pinv: EvidenceRecord) -> None:
    s, stop = _servo(pinv)
    fig = sp.draw_sigma(pinv)
    full = np.array(pinv.traces.kinds["full"].sigma_min)
    k = int(np.argmin(full[:stop.tick + 1]))                         # before the stop, computed
    assert s.ellipses[-1].tick == k and "safety stop" in s.ellipses[-1].label
    t = np.array(pinv.traces.t_s)
    sigma = np.maximum(s.trace.control_sigma_min, sp.SIGMA_FLOOR)
    assert _point(fig, "near-singular") == (t[k], sigma[k])


def test_path_figure_marks_deviation_at_stop_and_at_rest(pinv: EvidenceRecord) -> None:
    s, stop = _servo(pinv)
    fig = sp.draw_deviation(pinv)
    t = np.array(pinv.traces.t_s)
    dev = np.array(s.trace.line_deviation_m) * 1e3
    assert stop.rest_tick is not None
    assert _point(fig, "dev-at-stop") == pytest.approx((t[stop.tick], dev[stop.tick]))
    assert _point(fig, "dev-at-rest") == pytest.approx((t[stop.rest_tick], dev[stop.rest_tick]))
    assert np.array_equal(_line(fig, "deviation").get_ydata(), dev)
    for ax in fig.axes:      # every data line is in its panel's legend (event lines: once)
        data = [ln.get_label() for ln in ax.get_lines()
                if not str(ln.get_gid()).startswith("event:")]
        legend = ax.get_legend()
        assert legend is not None
        shown = {txt.get_text() for txt in legend.get_texts()}
        assert data and set(data) <= shown
    events = {txt.get_text().split(",")[0] for txt in fig.axes[1].get_legend().get_texts()}
    assert {"safety stop (coordinated)", "at rest"} <= events


def test_dual_ellipses_share_one_scale_per_column(pinv: EvidenceRecord) -> None:
    s, _ = _servo(pinv)
    fig = sp.draw_dual_ellipses(pinv)
    reach_v = 1.15 * max(max(e.velocity_semi_axes_mps) for e in s.ellipses)
    reach_f = 1.15 * max(max(e.force_semi_axes_n) for e in s.ellipses)
    assert sp.ellipse_reach(pinv) == pytest.approx((reach_v, reach_f))
    axes = np.array(fig.axes).reshape(len(s.ellipses), 2)
    for row in axes:
        assert row[0].get_xlim() == pytest.approx((-reach_v, reach_v))
        assert row[0].get_ylim() == pytest.approx((-reach_v, reach_v))
        assert row[1].get_xlim() == pytest.approx((-reach_f, reach_f))
    for r, e in enumerate(s.ellipses):
        vel, force = _one(fig, f"ellipse:velocity:{r}"), _one(fig, f"ellipse:force:{r}")
        assert isinstance(vel, Ellipse) and isinstance(force, Ellipse)
        assert (vel.width, vel.height) == pytest.approx(
            (2 * e.velocity_semi_axes_mps[0], 2 * e.velocity_semi_axes_mps[-1]))
        assert (force.width, force.height) == pytest.approx(
            (2 * e.force_semi_axes_n[0], 2 * e.force_semi_axes_n[-1]))


def test_overlay_marks_each_stop_on_its_line(pinv: EvidenceRecord,
                                              adaptive: EvidenceRecord) -> None:
    s, stop = _servo(pinv)
    fig = sp.draw_servo_overlay([pinv, adaptive])
    t = np.array(pinv.traces.t_s)
    dev = np.array(s.trace.line_deviation_m) * 1e3
    assert _point(fig, "stop:0:3") == pytest.approx((t[stop.tick], dev[stop.tick]))
    assert _point(fig, "rest:0:3") == pytest.approx((t[stop.rest_tick], dev[stop.rest_tick]))
    assert not fig.findobj(lambda a: a.get_gid() == "stop:1:3")      # dls-adaptive: no stop
    a, b = _line(fig, "record:0:3"), _line(fig, "record:1:3")        # grayscale: styles differ
    assert (a.get_linestyle(), a.get_marker()) != (b.get_linestyle(), b.get_marker())


def test_stop_comparison_figure(pinv: EvidenceRecord, ur5_pinv_per_joint: EvidenceRecord) -> None:
    per = ur5_pinv_per_joint  # pinv 1.3 s with stop = "per-joint" (tests/servo/conftest.py)
    fig = sp.draw_stop_comparison([per, pinv])
    for c, record in enumerate((per, pinv)):
        _, stop = _servo(record)
        t = np.array(record.traces.t_s)
        assert _point(fig, f"dev-at-stop:{c}") == pytest.approx(
            (t[stop.tick], stop.deviation_at_stop_m * 1e3))
        assert _point(fig, f"dev-at-rest:{c}") == pytest.approx(
            (t[stop.rest_tick], stop.deviation_at_rest_m * 1e3))
    axes = np.array(fig.axes[:4]).reshape(2, 2)
    assert axes[1][0].get_ylim() == axes[1][1].get_ylim()            # one scale per row
    with pytest.raises(ValueError, match="safety stop"):
        sp.draw_stop_comparison([run_lab(UR5, out=None, duration_s=0.05)])


def test_servo_figures_are_written_with_their_hashes(pinv: EvidenceRecord,
                                                     tmp_path: Path) -> None:
    from jacolab.files import file_sha256

    artifacts = sp.write_servo_plots(pinv, tmp_path)
    assert {a.path for a in artifacts} == {"servo_speed.png", "servo_joint_speeds.png",
                                           "servo_sigma.png", "servo_path.png",
                                           "servo_dual_ellipses.png"}
    for a in artifacts:
        assert file_sha256(tmp_path / a.path) == a.sha256
