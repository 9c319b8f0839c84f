"""The full vs position figure, ``full_vs_position.png``: sigma_min of the full and the
position-only Jacobian against the elbow angle (log), which shows which task directions
degenerate; thresholds, crossings and rank loss marked."""

from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure

from jacolab.record.models import Artifact, EvidenceRecord
from jacolab.report.figure_style import (
    figure_title,
    footnote,
    new_figure,
    save_figure,
    units_footnote,
)
from jacolab.report.sweep_axes import sigma_panel, sweep_axis, sweep_legend


def draw_kinds_overlay(record: EvidenceRecord) -> Figure:
    """Full vs position-only sigma_min against the elbow angle (log): which task directions
    degenerate; thresholds, crossings and rank loss marked."""
    axis = sweep_axis(record)
    fig = new_figure(8, 4.8, top_in=0.45, bottom_in=0.95)
    ax = fig.subplots()
    sigma_panel(ax, record, axis, lw=1.8)
    ax.set_xlabel(axis.label)
    ax.set_title(f"{figure_title(record)}: full vs position-only Jacobian", fontsize=10,
                 y=1.0, pad=5)
    sweep_legend(ax, record, axis)
    note = units_footnote(record)
    if note:
        footnote(fig, note)
    return fig


def plot_kinds_overlay(record: EvidenceRecord, folder: Path) -> Artifact:
    """Write ``full_vs_position.png`` (:func:`draw_kinds_overlay`)."""
    return save_figure(draw_kinds_overlay(record), folder, "full_vs_position.png",
                       "sigma_min of the full and position-only Jacobians against the elbow "
                       "angle, log scale, crossings and rank loss marked")
