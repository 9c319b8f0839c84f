"""Pinning a figure's ticks before it is saved draws the same ticks, labels and pixels.

:func:`jacolab.report.figure_style.pin_drawn_ticks` keeps only the ticks matplotlib draws (so it
builds no Tick it would throw away); these tests draw each figure with and without it and
compare what is drawn, never a time.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
from matplotlib.axis import Axis
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import FixedLocator, MaxNLocator

from jacolab.record.models import EvidenceRecord
from jacolab.report.ellipse_plot import draw_ellipses
from jacolab.report.figure_style import log_y, pin_drawn_ticks
from jacolab.report.kappa_plot import draw_kappa
from jacolab.report.kinds_overlay_plot import draw_kinds_overlay
from jacolab.report.sigma_w_plot import draw_sigma_w

DRAWS: dict[str, Callable[[EvidenceRecord], Figure]] = {
    "sigma_w": draw_sigma_w, "kappa": draw_kappa, "full_vs_position": draw_kinds_overlay,
    "velocity_ellipse": draw_ellipses}


def _drawn(fig: Figure) -> tuple[np.ndarray, list[list[tuple[float, str]]], int]:
    """Render ``fig`` at 110 dpi: its pixels, each axis's drawn ticks (location, label text),
    and how many major Tick objects its axes built."""
    fig.set_dpi(110)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    axes: list[Axis] = [a for ax in fig.axes for a in (ax.xaxis, ax.yaxis)]
    ticks = [[(float(t.get_loc()), t.label1.get_text()) for t in a._update_ticks()
              if t in a.majorTicks] for a in axes]
    return np.asarray(canvas.buffer_rgba()).copy(), ticks, sum(len(a.majorTicks) for a in axes)


@pytest.mark.parametrize("name", list(DRAWS))
def test_pinned_figure_draws_the_same_ticks_labels_and_pixels(
    ur5_record: EvidenceRecord, name: str
) -> None:
    pixels, ticks, built = _drawn(DRAWS[name](ur5_record))
    pinned = DRAWS[name](ur5_record)
    pin_drawn_ticks(pinned)
    pixels_p, ticks_p, built_p = _drawn(pinned)
    assert ticks_p == ticks
    assert any(labels for labels in ticks)
    assert np.array_equal(pixels_p, pixels)
    assert built_p == sum(len(t) for t in ticks_p)  # no Tick built beyond those drawn
    assert built_p < built  # each of these figures has ticks beyond its limits


def test_log_axis_keeps_ticks_on_its_limits_and_drops_the_decades_beyond() -> None:
    fig = Figure()
    ax = fig.subplots()
    ax.plot([0, 1], [1e-4, 1.0])
    log_y(ax, 1e-4, 1.0)
    pin_drawn_ticks(fig)
    locator = ax.yaxis.get_major_locator()
    assert isinstance(locator, FixedLocator)
    assert np.allclose(locator(), [1e-4, 1e-3, 1e-2, 1e-1, 1.0])
    assert [t.get_text() for t in ax.yaxis.get_ticklabels()] == [
        "0.0001", "0.001", "0.01", "0.1", "1"]


def test_an_axis_whose_formatter_writes_an_offset_or_an_aspect_that_moves_limits_is_kept() -> None:
    fig = Figure()
    offset, datalim, plain = fig.subplots(1, 3)
    offset.plot([0, 1], [100000.1, 100000.3])  # ScalarFormatter: ticks written against +1e5
    offset.yaxis.set_major_locator(MaxNLocator(4))
    datalim.plot([0, 1], [0, 3])
    datalim.set_aspect("equal", adjustable="datalim")
    plain.plot([0, 1], [0, 1])
    plain.set_xticks([0.0, 0.5, 1.0])
    before = {id(a): a.get_major_locator() for ax in fig.axes for a in (ax.xaxis, ax.yaxis)}
    pin_drawn_ticks(fig)
    FigureCanvasAgg(fig).draw()
    assert offset.yaxis.get_major_formatter().get_offset()  # an offset was written
    assert offset.yaxis.get_major_locator() is before[id(offset.yaxis)]
    assert datalim.xaxis.get_major_locator() is before[id(datalim.xaxis)]
    assert datalim.yaxis.get_major_locator() is before[id(datalim.yaxis)]
    assert plain.xaxis.get_major_locator() is before[id(plain.xaxis)]  # fixed already
