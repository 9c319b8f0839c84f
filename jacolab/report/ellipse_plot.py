"""The ellipse figure, ``velocity_ellipse.png``: the velocity ellipse (semi-axes sigma_1,
sigma_min) beside its dual, the force ellipse (1/sigma_1, 1/sigma_min), in the (u_1, u_min)
plane of the monitored Jacobian at each of the record's ellipse ticks, and the components of
u_min.

A sigma_min at the noise floor (:mod:`jacolab.kinematics.noise_floor`: rounding at a rank loss,
0.0 or 1e-17 depending on the BLAS kernel) is drawn as rank lost, the same on every machine: a
flat velocity ellipse written "~ 0 (noise floor)" and an unbounded force semi-axis drawn to the
edge, written "unbounded (off scale)".

Artists the tests look for carry a ``gid``: ``velocity-ellipse``, ``force-ellipse``, ``u-min``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure
from matplotlib.patches import Ellipse
from matplotlib.ticker import MaxNLocator

from jacolab.kinematics.noise_floor import at_noise_floor, inverse_semi_axis
from jacolab.record.models import Artifact, EvidenceRecord, Kind
from jacolab.record.units import row_is_linear
from jacolab.report.figure_style import (
    figure_title,
    footnote,
    kind_label,
    new_figure,
    save_figure,
)


@dataclass(frozen=True)
class EllipseView:
    """What the ellipse figure draws at one of the record's ellipse ticks, all from the record:
    the monitored kind's singular values there (``sigma``, descending) and its least-responsive
    task direction ``u_min`` (row order ``rows``)."""

    label: str
    tick: int
    elbow_deg: float
    kind: Kind
    sigma: list[float]
    u_min: list[float]
    rows: list[str]
    rank: int


def ellipse_views(record: EvidenceRecord) -> list[EllipseView]:
    """One view per record ellipse tick, of the kind whose sigma_min minimum chose the
    near-singular tick (the record's first kind: full when monitored)."""
    kind = next(k for k in record.traces.kinds if k == record.config.kinds[0])
    trace = record.traces.kinds[kind]
    rows = list(record.metrics.row_order.get(kind, []))
    return [EllipseView(e.label, e.tick, e.elbow_deg, kind, list(trace.sigma[e.tick]),
                        list(trace.u_min[e.tick]), rows, trace.rank[e.tick])
            for e in record.ellipses]


def _axis_arrow(ax: Axes, length: float, reach: float, *, vertical: bool, color: str) -> None:
    """An arrow along a semi-axis, cut at the edge; none when shorter than its own head."""
    if length < 0.06 * reach:
        return
    end = min(length, reach * 0.98)
    tip = (0, end) if vertical else (end, 0)
    ax.annotate("", tip, (0, 0), arrowprops={"arrowstyle": "-|>", "color": color, "lw": 1.4,
                                             "shrinkA": 0, "shrinkB": 0})


def _ellipse_panel(ax: Axes, a: float, b: float, reach: float, *, gid: str, color: str,
                   names: tuple[str, str], b_text: str | None = None) -> None:
    """The ellipse with semi-axes ``a`` (x, along u_1) and ``b`` (y, along u_min) on +-reach;
    a semi-axis beyond ``reach`` (``inf`` included) is drawn to the edge and written "off
    scale". ``b_text`` replaces the written value of ``b`` (a rank loss: no number to write)."""
    big = reach * 40
    patch = Ellipse((0, 0), 2 * min(a, big), 2 * min(b, big), facecolor=to_rgba(color, 0.3),
                    edgecolor=color, lw=1.6)
    patch.set_gid(gid)
    ax.add_patch(patch)
    _axis_arrow(ax, a, reach, vertical=False, color="k")
    _axis_arrow(ax, b, reach, vertical=True, color="tab:red")
    box = {"boxstyle": "round,pad=0.2", "fc": "w", "ec": "none", "alpha": 0.85}
    ax.text(0.97, 0.03, f"{names[0]} = {a:.3g}" + (" (off scale)" if a > reach else ""),
            transform=ax.transAxes, ha="right", va="bottom", fontsize=9, bbox=box)
    written = f"{names[1]} = {b:.3g}" if b_text is None else f"{names[1]} {b_text}"
    ax.text(0.03, 0.97, written + ("\n(off scale)" if b > reach else ""),
            transform=ax.transAxes, ha="left", va="top", fontsize=9, color="tab:red", bbox=box)
    ax.set_xlim(-reach, reach)
    ax.set_ylim(-reach, reach)
    ax.set_aspect("equal")
    ax.xaxis.set_major_locator(MaxNLocator(5, symmetric=True))
    ax.yaxis.set_major_locator(MaxNLocator(5, symmetric=True))
    ax.grid(alpha=0.3)
    ax.tick_params(labelsize=8.5)
    ax.set_xlabel("along u_1", fontsize=9, labelpad=1)
    ax.set_ylabel("along u_min", fontsize=9, labelpad=1)


def draw_ellipses(record: EvidenceRecord) -> Figure:
    """The velocity ellipse (semi-axes sigma_1, sigma_min) beside its dual, the force ellipse
    (1/sigma_1, 1/sigma_min), in the plane of u_1 and u_min of the monitored Jacobian (the full
    6xN when monitored: the plane that loses rank), one row per ellipse tick (healthy,
    near-singular), each column on one scale; right: the components of u_min, the direction
    that degenerates. sigma and u_min are the record's trace values at the ellipse ticks."""
    views = ellipse_views(record)
    n = len(views)
    fig = new_figure(9.5, 0.55 + 3.15 * n, top_in=0.85, left_in=0.6, right_in=0.15,
                     bottom_in=0.75, hspace=0.62, wspace=0.35)
    axes = np.asarray(fig.subplots(n, 3, squeeze=False, gridspec_kw={"width_ratios": [1, 1, 1.1]}))
    mixed = not all(row_is_linear(r) for r in views[0].rows)
    v_reach = 1.15 * max(v.sigma[0] for v in views)
    force_minor = [inverse_semi_axis(v.sigma[-1], v.sigma[0]) for v in views]  # inf: rank lost
    f_reach = 1.2 * max(max(1 / v.sigma[0] for v in views),
                        min((f for f in force_minor if math.isfinite(f)), default=0.0))
    for row, v in zip(axes, views, strict=True):
        s1, smin = v.sigma[0], v.sigma[-1]
        lost = at_noise_floor(smin, s1)  # rank lost: 0.0 and 1e-17 are the same rounding
        ax_v, ax_f, ax_u = row
        _ellipse_panel(ax_v, s1, 0.0 if lost else smin, v_reach, gid="velocity-ellipse",
                       color="tab:blue", names=("sigma_1", "sigma_min"),
                       b_text="~ 0 (noise floor)" if lost else None)
        _ellipse_panel(ax_f, 1 / s1, inverse_semi_axis(smin, s1), f_reach, gid="force-ellipse",
                       color="tab:orange", names=("1/sigma_1", "1/sigma_min"),
                       b_text="unbounded" if lost else None)
        _u_min_panel(ax_u, record, v)
        ax_v.set_title("velocity ellipse, |q_dot| <= 1 rad/s", fontsize=9.5, y=1.0, pad=5)
        ax_f.set_title("force ellipse, |tau| <= 1 N m", fontsize=9.5, y=1.0, pad=5)
        ax_u.set_title("u_min: the direction that degenerates", fontsize=9.5, y=1.0, pad=5)
        rank = f"rank {v.rank} of {len(v.sigma)}"
        if v.rank < len(v.sigma):
            rank += " (sigma_min ~ 0)"
        tick = "" if "tick" in v.label else f"tick {v.tick}, "
        head = f"{v.label}: {tick}{record.robot.elbow_joint} {v.elbow_deg:.4g} deg, {rank}"
        fig.text(0.5, ax_v.get_position().y1 + 0.3 / fig.get_figheight(), head, ha="center",
                 va="bottom", fontsize=10, fontweight="bold")
    kind = kind_label(record, views[0].kind)
    fig.suptitle(f"{figure_title(record)}: velocity and force ellipses of the {kind} Jacobian "
                 "in its (u_1, u_min) plane", fontsize=10.5, y=1 - 0.1 / fig.get_figheight(),
                 va="top")
    units = ("m/s or rad/s per rad/s of joint speed (u_1 and u_min mix v and omega rows)"
             if mixed else "m/s per rad/s of joint speed")
    f_units = "N or N m per N m of joint torque" if mixed else "N per N m of joint torque"
    rows = "v rows blue, \N{GREEK SMALL LETTER OMEGA} rows orange" if mixed else "v rows"
    footnote(fig, f"Each column on one scale. Velocity axes: {units}. Force axes: {f_units}. "
             f"u_min: unit vector ({rows}), sign convention: largest-magnitude entry positive.",
             fontsize=8)
    return fig


def _u_min_panel(ax: Axes, record: EvidenceRecord, v: EllipseView) -> None:
    """Bars of u_min's components (linear rows blue, angular rows orange) with the norms of the
    two parts, and the position-only sigma_min at the same tick when both kinds are monitored."""
    x = np.arange(len(v.u_min))
    colors = ["tab:blue" if row_is_linear(r) else "tab:orange" for r in v.rows]
    bars = ax.bar(x, v.u_min, color=colors, edgecolor="k", lw=0.5)
    for b in bars:
        b.set_gid("u-min")
    ax.axhline(0, color="k", lw=0.6)
    names = [r.replace("omega_", "\N{GREEK SMALL LETTER OMEGA}").replace("v_", "v") for r in v.rows]
    ax.set_xticks(x, names, fontsize=9)
    ax.set_ylim(-1.05, 1.05)
    ax.tick_params(axis="y", labelsize=8)
    ax.grid(alpha=0.3, axis="y")
    u = np.asarray(v.u_min)
    lin = np.array([row_is_linear(r) for r in v.rows])
    text = f"|v part| = {np.linalg.norm(u[lin]):.3f}"
    if (~lin).any():
        text += f"\n|\N{GREEK SMALL LETTER OMEGA} part| = {np.linalg.norm(u[~lin]):.3f}"
    if v.kind == "full" and "position" in record.traces.kinds:
        pos = record.traces.kinds["position"].sigma_min[v.tick]
        text += f"\nposition 3xN here:\nsigma_min = {pos:.3g} m/s"
    ax.text(0.97, 0.03, text, transform=ax.transAxes, fontsize=8.5, va="bottom", ha="right",
            bbox={"boxstyle": "round,pad=0.25", "fc": "w", "ec": "0.6", "alpha": 0.9})


def plot_ellipses(record: EvidenceRecord, folder: Path) -> Artifact:
    """Write ``velocity_ellipse.png`` (:func:`draw_ellipses`)."""
    return save_figure(draw_ellipses(record), folder, "velocity_ellipse.png",
                       "velocity and force ellipses in the (u_1, u_min) plane at a healthy and a "
                       "near-singular tick, on one scale, and the components of u_min")
