"""Figures drawn from an EvidenceRecord alone (matplotlib's object API, no pyplot).

Each writer takes a record and a folder, writes PNG files, and returns their
:class:`~jacolab.record.models.Artifact` entries (relative path and SHA-256). Nothing is
recomputed from the simulator: a plot shows exactly what the record holds.

Figures are built with :class:`matplotlib.figure.Figure` directly (importing ``pyplot`` costs
about a tenth of a run and keeps a global figure registry) and laid out with fixed margins given
in inches (:func:`new_figure`) instead of ``bbox_inches="tight"``, which draws every figure twice.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Ellipse

from jacolab.files import file_sha256
from jacolab.record.models import Artifact, EvidenceRecord

KIND_STYLE = {
    "full": {"color": "tab:red", "label": "full 6xN"},
    "position": {"color": "tab:blue", "label": "position 3xN"},
}
THRESHOLD_STYLE: dict[str, Any] = {"color": "0.35", "linestyle": "--", "linewidth": 0.8}


def new_figure(
    width_in: float,
    height_in: float,
    *,
    left_in: float = 0.9,
    right_in: float = 0.25,
    top_in: float = 0.5,
    bottom_in: float = 0.6,
    hspace: float | None = None,
    wspace: float | None = None,
) -> Figure:
    """A figure of ``width_in`` x ``height_in`` inches whose subplots keep fixed margins (inches).

    The margins are turned into figure fractions here, so they stay the same absolute size
    whatever the figure size; ``hspace`` / ``wspace`` are matplotlib's gaps between subplot rows
    / columns (fractions of the mean axes height / width). Call :meth:`Figure.subplots` on the
    result; the margins apply to it.
    """
    fig = Figure(figsize=(width_in, height_in))
    fig.subplots_adjust(left=left_in / width_in, right=1 - right_in / width_in,
                        top=1 - top_in / height_in, bottom=bottom_in / height_in,
                        hspace=hspace, wspace=wspace)
    return fig


def _save(fig: Figure, folder: Path, name: str, description: str, dpi: int = 110) -> Artifact:
    path = folder / name
    fig.savefig(path, dpi=dpi)
    return Artifact(name=name.removesuffix(".png"), path=name, sha256=file_sha256(path),
                    description=description)


def _thresholds(ax: Axes, thresholds: list[float]) -> None:
    """Dashed lines at the sigma_min thresholds, named once in the legend."""
    for i, c in enumerate(thresholds):
        label = "thresholds " + ", ".join(f"{x:g}" for x in thresholds) if i == 0 else None
        ax.axhline(c, label=label, **THRESHOLD_STYLE)


def _title(record: EvidenceRecord) -> str:
    return f"{record.lab} ({record.robot.name}, tool {record.robot.tool_link})"


def plot_sigma_w(record: EvidenceRecord, folder: Path) -> Artifact:
    """sigma_min and w against time, thresholds as lines, crossings marked; elbow angle below."""
    t = np.array(record.traces.t_s)
    fig = new_figure(8, 8.5, top_in=0.45, hspace=0.12)
    ax_s, ax_w, ax_e = fig.subplots(3, 1, sharex=True,
                                    gridspec_kw={"height_ratios": [3, 2, 1.3]})
    for kind, trace in record.traces.kinds.items():
        style = KIND_STYLE[kind]
        ax_s.plot(t, trace.sigma_min, color=style["color"], label=f"sigma_min, {style['label']}")
        ax_w.plot(t, trace.w, color=style["color"], label=f"w, {style['label']}")
    _thresholds(ax_s, record.config.thresholds)
    for ev in record.events:
        marker = "v" if ev.direction == "down" else "^"
        ax_s.plot(ev.t_s, ev.sigma_min, marker, color=KIND_STYLE[ev.kind]["color"],
                  markersize=6, markeredgecolor="k", markeredgewidth=0.5)
    ax_s.set_ylabel("sigma_min [task unit/s per rad/s]")
    ax_s.set_title(f"{_title(record)}: sigma_min, w; v/^ mark down/up threshold crossings")
    ax_s.legend(loc="upper right", fontsize=8)
    ax_s.grid(alpha=0.3)
    ax_w.set_ylabel("w = prod(sigma)")
    ax_w.legend(loc="upper right", fontsize=8)
    ax_w.grid(alpha=0.3)
    ax_e.plot(t, record.traces.elbow_deg, color="k")
    ax_e.set_ylabel(f"{record.robot.elbow_joint} [deg]")
    ax_e.set_xlabel("time [s]")
    ax_e.grid(alpha=0.3)
    return _save(fig, folder, "sigma_w.png",
                 "sigma_min and w against time with thresholds and crossings; elbow angle")


def plot_kappa(record: EvidenceRecord, folder: Path) -> Artifact:
    """Condition number against time on a log scale; rank-loss ticks (kappa null) marked."""
    t = np.array(record.traces.t_s)
    fig = new_figure(8, 4)
    ax = fig.subplots()
    for kind, trace in record.traces.kinds.items():
        kappa = np.array([np.nan if k is None else k for k in trace.kappa])
        style = KIND_STYLE[kind]
        ax.semilogy(t, kappa, color=style["color"], label=f"kappa, {style['label']}")
        lost = np.isnan(kappa)
        if lost.any():
            ax.axvspan(t[lost][0], t[lost][-1] + 0.5 / record.config.rate_hz, color=style["color"],
                       alpha=0.25, label=f"rank lost ({style['label']}): kappa unbounded")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("kappa = sigma_max / sigma_min")
    ax.set_title(f"{_title(record)}: condition number")
    ax.grid(alpha=0.3, which="both")
    ax.legend(loc="upper left", fontsize=8)  # a fixed place: "best" scans every point
    return _save(fig, folder, "kappa.png", "condition number against time, log scale")


def plot_kinds_overlay(record: EvidenceRecord, folder: Path) -> Artifact:
    """Full vs position-only sigma_min against the elbow angle: which task directions degenerate."""
    elbow = np.array(record.traces.elbow_deg)
    fig = new_figure(8, 4.5)
    ax = fig.subplots()
    for kind, trace in record.traces.kinds.items():
        style = KIND_STYLE[kind]
        ax.plot(elbow, trace.sigma_min, color=style["color"], label=f"sigma_min, {style['label']}")
    _thresholds(ax, record.config.thresholds)
    if elbow[0] > elbow[-1]:
        ax.invert_xaxis()
    ax.set_xlabel(f"{record.robot.elbow_joint} [deg] (sweep runs left to right)")
    ax.set_ylabel("sigma_min [task unit/s per rad/s]")
    ax.set_title(f"{_title(record)}: full vs position-only Jacobian")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, folder, "full_vs_position.png",
                 "sigma_min of the full and position-only Jacobians against the elbow angle")


def plot_ellipses(record: EvidenceRecord, folder: Path) -> Artifact:
    """Linear velocity ellipse (largest and smallest axes, to scale) at a healthy and a
    near-singular tick, on common axes."""
    fig = new_figure(5 * len(record.ellipses), 5, top_in=0.95, left_in=0.8, wspace=0.3)
    axes = np.atleast_1d(fig.subplots(1, len(record.ellipses)))
    reach = max(max(e.semi_axes_mps) for e in record.ellipses) * 1.15
    for ax, e in zip(axes, record.ellipses, strict=True):
        a, b = e.semi_axes_mps[0], e.semi_axes_mps[-1]
        ax.add_patch(Ellipse((0, 0), 2 * a, 2 * b, facecolor="tab:blue", alpha=0.25,
                             edgecolor="tab:blue"))
        ax.annotate("", (a, 0), (0, 0), arrowprops={"arrowstyle": "->", "color": "k"})
        ax.annotate("", (0, b), (0, 0), arrowprops={"arrowstyle": "->", "color": "tab:red"})
        ax.text(a / 2, -0.06 * reach, f"sigma_1 = {a:.3g} m/s", ha="center", fontsize=8)
        ax.text(0.02 * reach, b + 0.03 * reach, f"sigma_min = {b:.3g} m/s", fontsize=8,
                color="tab:red")
        ax.set_xlim(-reach, reach)
        ax.set_ylim(-reach, reach)
        ax.set_aspect("equal")
        ax.grid(alpha=0.3)
        ax.set_xlabel("along u_1 [m/s per rad/s]")
        ax.set_ylabel("along u_min [m/s per rad/s]")
        ax.set_title(f"{e.label}\ntick {e.tick}, elbow {e.elbow_deg:.3g} deg", fontsize=9)
    fig.suptitle(f"{_title(record)}: linear velocity ellipse |q_dot| <= 1 rad/s, to scale")
    return _save(fig, folder, "velocity_ellipse.png",
                 "linear velocity ellipse at a healthy and a near-singular tick")


def write_plots(record: EvidenceRecord, folder: Path) -> list[Artifact]:
    """Write every figure the record supports into ``folder``; return their artifact entries."""
    artifacts = [plot_sigma_w(record, folder), plot_kappa(record, folder)]
    if len(record.traces.kinds) > 1:
        artifacts.append(plot_kinds_overlay(record, folder))
    if record.ellipses:
        artifacts.append(plot_ellipses(record, folder))
    if record.servo is not None:
        from jacolab.report.servo_plots import write_servo_plots

        artifacts += write_servo_plots(record, folder)
    return artifacts
