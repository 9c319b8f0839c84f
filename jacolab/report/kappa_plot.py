"""The condition-number figure, ``kappa.png``: kappa against the elbow angle, log scale, each
rank-loss tick (kappa null, unbounded) marked on the top edge and labelled."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from numpy.typing import NDArray

from jacolab.record.models import Artifact, EvidenceRecord, Kind
from jacolab.report.figure_style import (
    KIND_STYLE,
    RANK_STYLE,
    SPAN_DECADES,
    figure_title,
    kind_label,
    log_y,
    new_figure,
    save_figure,
)
from jacolab.report.sweep_axes import (
    LabelPlacer,
    low_corner,
    mark_rank_loss,
    rank_loss_runs,
    sweep_axis,
    sweep_story,
)

FloatArray = NDArray[np.float64]

def draw_kappa(record: EvidenceRecord) -> Figure:
    """Condition number against the elbow angle, log scale; each rank-loss tick (kappa null,
    unbounded) marked on the top edge and labelled."""
    axis = sweep_axis(record)
    fig = new_figure(8, 4.4, top_in=0.45, bottom_in=0.7)
    ax = fig.subplots()
    values: dict[Kind, FloatArray] = {}
    for kind, trace in record.traces.kinds.items():
        kappa = np.array([np.nan if k is None else k for k in trace.kappa], dtype=np.float64)
        values[kind] = kappa
        ax.plot(axis.values, kappa, color=KIND_STYLE[kind]["color"], lw=1.6,
                label=f"kappa, {kind_label(record, kind)}")
    ax.set_xlim(*axis.lim)
    finite = np.concatenate([v[np.isfinite(v)] for v in values.values()])
    low = float(finite.min()) / 1.3
    log_y(ax, low, min(float(finite.max()) * 1.6, low * 10 ** SPAN_DECADES))
    placer = LabelPlacer(ax)
    for kind in values:
        mark_rank_loss(ax, record, axis, kind, None, placer,
                       what=lambda k, v: "kappa unbounded (null)")
    ax.set_xlabel(axis.label)
    ax.set_ylabel("kappa = sigma_max / sigma_min [1]", fontsize=9)
    ax.set_title(f"{figure_title(record)}: condition number {sweep_story(axis)}", fontsize=10,
                 y=1.0, pad=5)
    ax.grid(alpha=0.3, which="major")
    handles, _ = ax.get_legend_handles_labels()
    if any(rank_loss_runs(t) for t in record.traces.kinds.values()):
        handles.append(Line2D([], [], label="rank lost: kappa unbounded (top edge)", **RANK_STYLE))
    first = np.nan_to_num(next(iter(values.values())), nan=np.inf)
    low_left = low_corner(list(-first)) == "lower left"  # kappa is low on that side
    ax.legend(handles=handles, loc="upper left" if low_left else "upper right", fontsize=7.5,
              framealpha=0.9)
    return fig


def plot_kappa(record: EvidenceRecord, folder: Path) -> Artifact:
    """Write ``kappa.png`` (:func:`draw_kappa`)."""
    return save_figure(draw_kappa(record), folder, "kappa.png",
                       "condition number against the elbow angle, log scale, rank loss marked")
