"""The sigma/w figure, ``sigma_w.png``: sigma_min (top) and w (bottom) against the elbow
angle, log scales, with each threshold, its crossings' angles and the rank loss marked."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from jacolab.record.models import Artifact, EvidenceRecord
from jacolab.record.units import w_unit
from jacolab.report.figure_style import (
    KIND_STYLE,
    SPAN_DECADES,
    figure_title,
    footnote,
    kind_label,
    log_limits,
    log_y,
    new_figure,
    save_figure,
    units_footnote,
)
from jacolab.report.sweep_axes import (
    low_corner,
    mark_rank_loss,
    sigma_panel,
    sweep_axis,
    sweep_legend,
    sweep_story,
)


def draw_sigma_w(record: EvidenceRecord) -> Figure:
    """sigma_min (top) and w (bottom) against the elbow angle, log scales; thresholds as distinct
    lines, crossings labelled with their angle, rank loss marked."""
    axis = sweep_axis(record)
    fig = new_figure(8, 7.6, top_in=0.45, bottom_in=0.95, hspace=0.1)
    ax_s, ax_w = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [3, 2]})
    sigma_panel(ax_s, record, axis)
    ax_s.set_title(f"{figure_title(record)}: sigma_min and w {sweep_story(axis)}", fontsize=10,
                   y=1.0, pad=5)
    sweep_legend(ax_s, record, axis)
    w = {k: np.asarray(t.w, dtype=np.float64) for k, t in record.traces.kinds.items()}
    for kind, values in w.items():
        ax_w.plot(axis.values, values, color=KIND_STYLE[kind]["color"], lw=1.6,
                  label=f"w, {kind_label(record, kind)} [{w_unit(record, kind)}]")
    top = max(float(v.max()) for v in w.values())
    log_y(ax_w, *log_limits(list(w.values()), top * 10 ** -SPAN_DECADES))
    for kind in w:
        mark_rank_loss(ax_w, record, axis, kind, w[kind].tolist(), None)
    units = sorted({w_unit(record, k) for k in w})
    ax_w.set_ylabel(f"w = prod(sigma) [{' or '.join(units)}]", fontsize=9)
    ax_w.grid(alpha=0.3, which="major")
    ax_w.legend(loc=low_corner(next(iter(record.traces.kinds.values())).w), fontsize=7.5,
                framealpha=0.9)
    ax_w.set_xlim(*axis.lim)
    ax_w.set_xlabel(axis.label)
    note = units_footnote(record)
    if note:
        footnote(fig, note + " w: rad counted as 1.")
    return fig


def plot_sigma_w(record: EvidenceRecord, folder: Path) -> Artifact:
    """Write ``sigma_w.png`` (:func:`draw_sigma_w`)."""
    return save_figure(draw_sigma_w(record), folder, "sigma_w.png",
                       "sigma_min and w against the elbow angle (log scales) with each threshold, "
                       "its crossings' angles and the rank loss marked")
