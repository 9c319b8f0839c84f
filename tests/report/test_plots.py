"""The sweep figures are drawn from the record: their axes, markers and ellipses carry its values.

Each test inspects the Figure a ``draw_*`` function returns (artists found by ``gid``), never
pixels; the numbers compared come from the record the figure was drawn from.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from jacolab.kinematics.noise_floor import (
    SIGMA_NOISE_FLOOR_RTOL,
    at_noise_floor,
    inverse_semi_axis,
)
from jacolab.record.io import LoadedRecord
from jacolab.record.models import EvidenceRecord
from jacolab.report.compare_plot import draw_compare_overlay
from jacolab.report.ellipse_plot import draw_ellipses
from jacolab.report.kappa_plot import draw_kappa
from jacolab.report.kinds_overlay_plot import draw_kinds_overlay
from jacolab.report.sigma_w_plot import draw_sigma_w
from jacolab.report.sweep_axes import crossing_elbow_deg, rank_loss_runs, sweep_axis


@pytest.fixture(scope="module")
def planar_up() -> EvidenceRecord:
    """The planar arm swept the other way, 0 -> 90 deg (rank lost at the first tick, upward
    crossings), at 200 Hz to keep it cheap."""
    from jacolab.api import run_lab

    return run_lab("lab-planar", out=None, elbow_from_deg=0.0, elbow_to_deg=90.0, rate_hz=200.0)


def _by_gid(fig: Figure, gid: str) -> list:
    return [a for a in fig.findobj() if a.get_gid() == gid]


def _x(artist: Line2D) -> float:
    return float(np.asarray(artist.get_xdata())[0])


def _rank_loss_ticks(record: EvidenceRecord) -> list[int]:
    return sorted({k for t in record.traces.kinds.values() for run in rank_loss_runs(t)
                   for k in run})


def test_sigma_w_is_against_the_elbow_in_sweep_order_on_log_axes(
    ur5_record: EvidenceRecord, planar_up: EvidenceRecord
) -> None:
    for record in (ur5_record, planar_up):
        fig = draw_sigma_w(record)
        elbow = record.traces.elbow_deg
        for ax in fig.axes:
            assert ax.get_xlim() == pytest.approx((elbow[0], elbow[-1]))  # first tick on the left
            assert ax.get_yscale() == "log"
        full = fig.axes[0].get_lines()[0]
        kind = next(iter(record.traces.kinds))
        assert list(full.get_ydata()) == record.traces.kinds[kind].sigma_min


def test_thresholds_are_distinct_labelled_lines(ur5_record: EvidenceRecord) -> None:
    fig = draw_sigma_w(ur5_record)
    lines = _by_gid(fig, "threshold")
    assert [line.get_ydata()[0] for line in lines] == ur5_record.config.thresholds
    assert [line.get_label() for line in lines] == [f"threshold {c:g}"
                                                    for c in ur5_record.config.thresholds]
    styles = {(line.get_color(), repr(line.get_linestyle()), repr(line._unscaled_dash_pattern))
              for line in lines}
    assert len({line.get_color() for line in lines}) == len(lines)
    assert len(styles) == len(lines)
    low, high = fig.axes[0].get_ylim()
    assert all(low < c < high for c in ur5_record.config.thresholds)


def test_each_crossing_is_marked_at_its_angle_and_labelled_without_overlap(
    ur5_record: EvidenceRecord, planar_up: EvidenceRecord
) -> None:
    for record, draw in ((ur5_record, draw_sigma_w), (ur5_record, draw_kinds_overlay),
                         (planar_up, draw_sigma_w)):
        fig = draw(record)
        markers = _by_gid(fig, "crossing")
        events = sorted(record.events, key=crossing_elbow_deg)
        for e in events:  # the angle drawn is the record's sub-tick angle
            assert e.elbow_deg_interpolated is not None
            assert crossing_elbow_deg(e) == e.elbow_deg_interpolated
        assert sorted(_x(m) for m in markers) == pytest.approx(
            sorted(crossing_elbow_deg(e) for e in events))
        assert sorted(float(m.get_ydata()[0]) for m in markers) == sorted(
            e.threshold for e in events)
        labels = _by_gid(fig, "crossing-label")
        assert sorted(t.get_text() for t in labels) == sorted(
            f"{crossing_elbow_deg(e):.1f}\N{DEGREE SIGN}" for e in events)
        renderer = FigureCanvasAgg(fig).get_renderer()
        boxes = [t.get_window_extent(renderer) for t in labels]
        for i, a in enumerate(boxes):
            assert not any(a.overlaps(b) for b in boxes[i + 1:]), labels[i].get_text()
    assert {e.direction for e in planar_up.events} == {"up"}
    markers = _by_gid(draw_sigma_w(planar_up), "crossing")
    assert {m.get_marker() for m in markers} == {"^"}


def test_rank_loss_is_marked_at_its_tick(
    ur5_record: EvidenceRecord, planar_up: EvidenceRecord
) -> None:
    for record in (ur5_record, planar_up):
        ticks = _rank_loss_ticks(record)
        assert ticks, "the sweep reaches the straight elbow: rank is lost there"
        elbow = record.traces.elbow_deg
        for draw in (draw_sigma_w, draw_kappa):
            fig = draw(record)
            marks = _by_gid(fig, "rank-loss")
            assert sorted({_x(m) for m in marks}) == sorted({elbow[k] for k in ticks})
        texts = [t.get_text() for t in draw_sigma_w(record).texts
                 + draw_sigma_w(record).axes[0].texts]
        assert any(t.startswith("rank ") for t in texts)


def test_kappa_is_log_against_the_elbow_with_unbounded_ticks_on_the_top_edge(
    ur5_record: EvidenceRecord,
) -> None:
    fig = draw_kappa(ur5_record)
    ax = fig.axes[0]
    elbow = ur5_record.traces.elbow_deg
    assert ax.get_xlim() == pytest.approx((elbow[0], elbow[-1]))
    assert ax.get_yscale() == "log"
    (mark,) = _by_gid(fig, "rank-loss")
    assert float(mark.get_ydata()[0]) == 1.0  # axes fraction: the top edge
    k = _rank_loss_ticks(ur5_record)[0]
    assert ur5_record.traces.kinds["full"].kappa[k] is None
    texts = [t.get_text() for t in ax.texts]
    assert any(f"at {elbow[k]:.1f}" in t and "unbounded" in t for t in texts)


def test_ellipses_are_the_monitored_jacobians_at_the_ellipse_ticks_on_one_scale(
    ur5_record: EvidenceRecord, planar_up: EvidenceRecord
) -> None:
    for record in (ur5_record, planar_up):
        fig = draw_ellipses(record)
        kind = record.config.kinds[0]
        trace = record.traces.kinds[kind]
        velocity = _by_gid(fig, "velocity-ellipse")
        force = _by_gid(fig, "force-ellipse")
        assert len(velocity) == len(force) == len(record.ellipses)
        for e, v, f in zip(record.ellipses, velocity, force, strict=True):
            sigma = trace.sigma[e.tick]
            lost = at_noise_floor(sigma[-1], sigma[0])  # the figure's rule for a rank loss
            assert v.width / 2 == pytest.approx(sigma[0])
            assert v.height / 2 == (0.0 if lost else pytest.approx(sigma[-1]))
            assert f.width / 2 == pytest.approx(1 / sigma[0])
            reach = f.axes.get_ylim()[1]
            assert f.height / 2 == pytest.approx(min(inverse_semi_axis(sigma[-1], sigma[0]),
                                                     40 * reach))
        for group in (velocity, force):  # healthy and near-singular on one scale
            assert len({(p.axes.get_xlim(), p.axes.get_ylim()) for p in group}) == 1
        bars = _by_gid(fig, "u-min")
        n = len(trace.u_min[0])
        for i, e in enumerate(record.ellipses):
            assert [b.get_height() for b in bars[i * n:(i + 1) * n]] == trace.u_min[e.tick]
    near = ur5_record.ellipses[-1]  # the near-singular tick: the minimum full sigma_min
    assert near.tick == int(np.argmin(ur5_record.traces.kinds["full"].sigma_min))


def _drawing(fig: Figure) -> list[tuple[str, object]]:
    """What the ellipse figure shows: every patch's size and every text, in drawing order."""
    from matplotlib.patches import Ellipse
    from matplotlib.text import Text

    return [("ellipse", (a.width, a.height)) if isinstance(a, Ellipse) else ("text", a.get_text())
            for a in fig.findobj(lambda a: isinstance(a, Ellipse | Text))]


def test_a_rank_loss_draws_the_same_whether_the_svd_gave_zero_or_rounding(
    ur5_record: EvidenceRecord,
) -> None:
    """sigma_min at an exact rank loss is 0.0 with one BLAS kernel and 1e-17 with another:
    both are below the noise floor, so the ellipse figure is the same for either."""
    kind = ur5_record.config.kinds[0]
    tick = ur5_record.ellipses[-1].tick  # the near-singular tick
    drawings = []
    trace = ur5_record.traces.kinds[kind]
    for rounding in (0.0, 1e-17, 0.5 * SIGMA_NOISE_FLOOR_RTOL):
        # the record with that one value changed: new lists along the changed path, the rest
        # shared (a deep copy of the whole record cost ~0.1 s each)
        sigma = list(trace.sigma)
        sigma[tick] = [*sigma[tick][:-1], rounding]
        kinds = {**ur5_record.traces.kinds, kind: trace.model_copy(update={"sigma": sigma})}
        record = ur5_record.model_copy(
            update={"traces": ur5_record.traces.model_copy(update={"kinds": kinds})})
        assert record.traces.kinds[kind].sigma[tick][-1] == rounding
        drawings.append(_drawing(draw_ellipses(record)))
    assert drawings[0] == drawings[1] == drawings[2]
    texts = [t for what, t in drawings[0] if what == "text"]
    assert "1/sigma_min unbounded\n(off scale)" in texts
    assert "sigma_min ~ 0 (noise floor)" in texts
    assert inverse_semi_axis(0.0, 2.0) == inverse_semi_axis(1e-17, 2.0) == math.inf
    assert inverse_semi_axis(1e-3, 2.0) == 1e3  # above the floor: the plain inverse


def test_compare_overlay_runs_the_elbow_axis_in_the_first_records_direction(
    ur5_record: EvidenceRecord, planar_up: EvidenceRecord, tmp_path
) -> None:
    for first, second in ((ur5_record, planar_up), (planar_up, ur5_record)):
        loaded = [LoadedRecord(path=tmp_path / f"{i}.json", record=r)
                  for i, r in enumerate((first, second))]
        fig = draw_compare_overlay(loaded)
        e0, e1 = first.traces.elbow_deg[0], first.traces.elbow_deg[-1]
        both = first.traces.elbow_deg + second.traces.elbow_deg
        for ax in fig.axes:
            left, right = ax.get_xlim()
            assert (left > right) == (e0 > e1)
            assert {left, right} == {min(both), max(both)}
            assert ax.get_yscale() == "log"
        marks = _by_gid(fig, "crossing")
        assert sorted(_x(m) for m in marks) == pytest.approx(sorted(
            crossing_elbow_deg(e) for r in (first, second) for e in r.events))


def test_time_is_the_x_axis_when_the_elbow_does_not_move_one_way(
    ur5_record: EvidenceRecord,
) -> None:
    elbow = list(ur5_record.traces.elbow_deg)
    elbow[10] = elbow[0] + 1.0  # back and forth
    record = ur5_record.model_copy(update={"traces": ur5_record.traces.model_copy(
        update={"elbow_deg": elbow})})
    axis = sweep_axis(record)
    assert not axis.elbow
    assert axis.lim == (record.traces.t_s[0], record.traces.t_s[-1])
    fig = draw_sigma_w(record)
    assert fig.axes[0].get_xlim() == pytest.approx(axis.lim)
    assert sorted(_x(m) for m in _by_gid(fig, "crossing")) == pytest.approx(
        sorted(e.t_s for e in record.events))


def test_compare_overlay_takes_its_direction_from_a_one_way_elbow_and_keeps_labels_inside(
    ur5_record: EvidenceRecord, tmp_path
) -> None:
    """A recorded motion whose elbow turns back (here: lab-ur5's trace there and back again)
    listed first does not choose the elbow axis's direction; the sweep listed after it does.
    The one rank-loss label names each record once and lies inside the axes."""
    tr = ur5_record.traces
    there_and_back = ur5_record.model_copy(update={
        "record_id": "29991231T235959Z-aaaaaa",
        "traces": tr.model_copy(update={"elbow_deg": tr.elbow_deg + tr.elbow_deg[::-1]})})
    kinds = {k: t.model_copy(update={f: getattr(t, f) + getattr(t, f)[::-1]
                                     for f in ("sigma", "sigma_min", "w", "kappa", "rank",
                                               "u_min", "demand_rad_s", "saturated")})
             for k, t in tr.kinds.items()}
    there_and_back = there_and_back.model_copy(update={
        "traces": there_and_back.traces.model_copy(update={
            "kinds": kinds, "t_s": tr.t_s + [tr.t_s[-1] + t for t in tr.t_s],
            "q_rad": tr.q_rad + tr.q_rad[::-1]})})
    loaded = [LoadedRecord(path=tmp_path / "a.json", record=there_and_back),
              LoadedRecord(path=tmp_path / "b.json", record=ur5_record)]
    fig = draw_compare_overlay(loaded)
    FigureCanvasAgg(fig).draw()
    ax = fig.axes[0]
    left, right = ax.get_xlim()
    assert (left > right) == (tr.elbow_deg[0] > tr.elbow_deg[-1])  # the sweep's direction
    assert ur5_record.record_id in fig.axes[1].get_xlabel()  # the lower panel holds the label
    [label] = [t for t in ax.texts if t.get_text().startswith("rank ")]
    text = label.get_text()
    assert text.count(there_and_back.record_id) == 1 and ur5_record.record_id in text
    box = label.get_window_extent()
    frame = ax.get_window_extent()
    assert frame.x0 <= box.x0 and box.x1 <= frame.x1


@pytest.mark.parametrize(("ranks", "runs"), [
    ([6, 6, 6], []),
    ([5, 6, 6], [(0, 0)]),
    ([6, 5, 5, 6, 5], [(1, 2), (4, 4)]),
    ([5, 5, 5], [(0, 2)]),
    ([6, 4, 6, 5, 5], [(1, 1), (3, 4)]),
])
def test_rank_loss_runs_are_the_runs_of_ticks_below_full_rank(
    ranks: list[int], runs: list[tuple[int, int]]
) -> None:
    from types import SimpleNamespace

    trace = SimpleNamespace(rank=ranks, sigma=[[1.0] * 6 for _ in ranks])
    assert rank_loss_runs(trace) == runs  # type: ignore[arg-type]
    short = SimpleNamespace(rank=ranks, sigma=[[1.0] * r for r in ranks])  # rank = count: none
    assert rank_loss_runs(short) == []  # type: ignore[arg-type]
