"""The atlas figure: sigma_min and w of the full and position Jacobians over a joint slice.

Four heatmaps (rows: full 6xN, position 3xN; columns: sigma_min, w) on a log colour scale, axes
in degrees. On the sigma_min maps, each of the record's thresholds is a black contour line in its
run-figure dash (:data:`~jacolab.report.figure_style.THRESHOLD_STYLES`), labelled with its value and
marked on the colour bar. Drawn on each map: the zero set found in the data (where the full
Jacobian's determinant changes sign, square arms only) and, where the arm has a closed form
(UR5), each factor's zero set in its own colour, labelled by kind (elbow ``sin q3 = 0``, wrist
``sin q5 = 0``, shoulder) on both sigma_min maps; and the lab's elbow sweep as an arrow when it
lies in the slice (``sweep_path``). Reads the atlas record and arrays only.

:func:`draw_atlas` returns the :class:`~matplotlib.figure.Figure` (tests read its artists by
``gid``: ``threshold-contour`` (a contour set whose ``levels`` are the thresholds),
``sweep-path``); :func:`plot_atlas` saves it.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
from matplotlib import colormaps
from matplotlib.axes import Axes
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patheffects import withStroke
from matplotlib.ticker import NullLocator
from numpy.typing import NDArray

from jacolab.record.atlas import AtlasRecord
from jacolab.report.figure_style import THRESHOLD_STYLES, new_figure

FACTOR_STYLE = {
    "elbow": {"color": "tab:red", "label": "elbow: sin q3 = 0"},
    "wrist": {"color": "tab:cyan", "label": "wrist: sin q5 = 0"},
    "shoulder": {"color": "magenta", "label": "shoulder: a2 c2 + a3 c23 + d5 s234 = 0"},
}
DYNAMIC_RANGE = 1e-6
"""Colours span [max * 1e-6, max]; smaller values (the singular sets) saturate dark."""
CMAP = colormaps["viridis"].resampled(24)
"""viridis in 24 steps: a quarter decade each over the 6 decades, so a band reads as a value
range (and the PNG stays small); its lightness rises monotonically, so it reads in grayscale."""
SIGMA_UNITS = {"full": "m/s or rad/s per rad/s", "position": "m/s per rad/s"}
"""sigma units: the full 6xN rows mix v (m/s) and omega (rad/s) per rad/s of joint speed."""


def w_unit(kind: str, dof: int) -> str:
    """Unit of w = prod(sigma) over min(m, n) singular values, rad counted as 1 (the run
    figures' rule): position m^min(3, n); full m^3 when n >= 6 (the 3 angular rows add no
    length), else mixed."""
    if kind == "position":
        return f"m^{min(3, dof)}"
    return "m^3" if dof >= 6 else "mixed units"


def _label(ax: Axes, segments: list[NDArray[np.float64]], name: str
           ) -> list[tuple[float, float]]:
    """Name a zero set at a point of each of its curves (staggered so labels do not overlap);
    return where (axes fractions)."""
    offset = {"elbow": 0.3, "wrist": 0.15, "shoulder": 0.7}[name]
    out = []
    lo, hi = ax.get_xlim()
    bottom, top = ax.get_ylim()
    for seg in segments:
        if len(seg) < 2:
            continue
        x, y = seg[int(offset * (len(seg) - 1))]
        where = (x - lo) / (hi - lo)
        ha = "right" if where > 0.85 else "left" if where < 0.15 else "center"
        ax.text(x, y, name, fontsize=8, ha=ha, va="center", color="k", zorder=6,
                bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": FACTOR_STYLE[name]["color"],
                      "lw": 1.5, "alpha": 0.9})
        out += [(where + d, (y - bottom) / (top - bottom)) for d in (-0.04, 0.0, 0.04)]
    return out


def _arrow_fractions(ax: Axes, record: AtlasRecord) -> list[tuple[float, float]]:
    """Points along the sweep arrow (and its label above the start), in axes fractions."""
    path = record.sweep_path
    if path is None:
        return []
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    a_is_elbow = record.axis_a.joint == path.elbow_joint
    out = []
    for f in np.linspace(0, 1, 8):
        e = path.from_deg + f * (path.to_deg - path.from_deg)
        x, y = (e, path.other_deg) if a_is_elbow else (path.other_deg, e)
        out.append(((x - x0) / (x1 - x0), (y - y0) / (y1 - y0)))
    sx, sy = out[0]
    out += [(sx, sy + 0.06), (sx - 0.06, sy + 0.06), (sx + 0.06, sy + 0.06)]
    return out


def _threshold_label(ax: Axes, segments: list[NDArray[np.float64]], value: float,
                     taken: list[tuple[float, float]]) -> None:
    """Write a threshold's value, upright on a white box, at the vertex of its contour farthest
    (in axes fractions) from everything in ``taken`` (other labels, the singular sets, the sweep
    arrow), away from the edges where it can; the chosen point joins ``taken``."""
    pts = np.concatenate([seg for seg in segments if len(seg)]) if segments else np.empty((0, 2))
    if not len(pts):
        return
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    frac = np.column_stack([(pts[:, 0] - x0) / (x1 - x0), (pts[:, 1] - y0) / (y1 - y0)])
    ok = np.all((frac > 0.06) & (frac < 0.94), axis=1)
    if not ok.any():  # a contour only along the edges: label it there
        ok = np.all((frac >= 0.0) & (frac <= 1.0), axis=1)
    if not ok.any():
        return
    frac, pts = frac[ok], pts[ok]
    score = np.full(len(frac), 1.0)
    if taken:
        t = np.asarray(taken)
        score = np.min(np.hypot(frac[:, None, 0] - t[None, :, 0], frac[:, None, 1] - t[None, :, 1]),
                       axis=1)
    k = int(np.argmax(score))
    taken.append((float(frac[k, 0]), float(frac[k, 1])))
    text = ax.text(pts[k, 0], pts[k, 1], f"{value:g}", fontsize=7.5, ha="center", va="center",
                   zorder=6, bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "k",
                                   "lw": 0.6, "alpha": 0.9})
    text.set_gid("threshold-label")


def _fractions(ax: Axes, segments: list[NDArray[np.float64]], step: int = 4
               ) -> list[tuple[float, float]]:
    """Every ``step``-th vertex of ``segments`` in axes fractions."""
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    return [((x - x0) / (x1 - x0), (y - y0) / (y1 - y0))
            for seg in segments for x, y in seg[::step]]


def _sweep_arrow(ax: Axes, record: AtlasRecord, *, label: bool) -> None:
    """The lab's elbow sweep, an arrow from its start to its end, on the slice's axes."""
    path = record.sweep_path
    if path is None:
        return
    a_is_elbow = record.axis_a.joint == path.elbow_joint
    start = (path.from_deg, path.other_deg) if a_is_elbow else (path.other_deg, path.from_deg)
    end = (path.to_deg, path.other_deg) if a_is_elbow else (path.other_deg, path.to_deg)
    arrow = ax.annotate("", end, start, zorder=7, arrowprops={
        "arrowstyle": "-|>", "color": "k", "lw": 2.0, "shrinkA": 0, "shrinkB": 0,
        "mutation_scale": 16, "path_effects": [withStroke(linewidth=4.5, foreground="w")]})
    arrow.set_gid("sweep-path")
    if label:
        ax.annotate(f"{path.lab} sweep\n{path.from_deg:g} -> {path.to_deg:g} deg", start,
                    xytext=(0, 8), textcoords="offset points", fontsize=8, ha="center",
                    va="bottom", zorder=7,
                    bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "k", "alpha": 0.9})


def draw_atlas(record: AtlasRecord, arrays: Mapping[str, NDArray[np.float32]],
               factors: Mapping[str, NDArray[np.float64]]) -> Figure:
    """The atlas figure; ``factors`` are the closed-form factor grids (or {})."""
    a, b = record.axis_a, record.axis_b
    extent = (float(np.degrees(a.start_rad)), float(np.degrees(a.stop_rad)),
              float(np.degrees(b.start_rad)), float(np.degrees(b.stop_rad)))
    xa, xb = np.degrees(a.values()), np.degrees(b.values())
    det = arrays.get("full.det")
    legend = det is not None or any(z.drawn for z in record.zero_sets) or bool(record.thresholds)
    fig = new_figure(11, 10.2 if legend else 9.4, left_in=0.8, right_in=0.5, top_in=0.75,
                     bottom_in=1.6 if legend else 0.7, hspace=0.28, wspace=0.32)
    axes = fig.subplots(2, 2, sharex=True, sharey=True)
    levels = sorted(record.thresholds)
    for row, kind in enumerate(("full", "position")):
        for col, metric in enumerate(("sigma_min", "w")):
            ax = axes[row][col]
            values = np.asarray(arrays[f"{kind}.{metric}"], dtype=np.float64)
            top = float(np.nanmax(values)) if np.isfinite(values).any() else 0.0
            zero = not top > 0  # zero everywhere (rank-deficient slice): one colour, said so
            if zero:
                top = 1.0
                ax.text(0.5, 0.5, f"{metric} = 0 over the whole slice\n(rank-deficient "
                        "everywhere)", transform=ax.transAxes, ha="center", va="center",
                        fontsize=9, zorder=8, bbox={"boxstyle": "round,pad=0.3", "fc": "white",
                                                    "ec": "k", "alpha": 0.9})
            image = ax.imshow(np.maximum(values, top * DYNAMIC_RANGE), origin="lower",
                              extent=extent, aspect="auto", cmap=CMAP,
                              norm=LogNorm(vmin=top * DYNAMIC_RANGE, vmax=top),
                              interpolation="nearest")
            bar = fig.colorbar(image, ax=ax, fraction=0.046, pad=0.02)
            unit = SIGMA_UNITS[kind] if metric == "sigma_min" else \
                w_unit(kind, len(record.joint_names))
            bar.set_label(f"{metric} [{unit}]", fontsize=8, labelpad=2)
            bar.ax.tick_params(labelsize=8)
            bar.ax.yaxis.set_minor_locator(NullLocator())  # minor ticks: most of the draw time
            taken: list[tuple[float, float]] = []
            for name, field in factors.items():
                lines = ax.contour(xa, xb, field, levels=[0.0],
                                   colors=FACTOR_STYLE[name]["color"], linewidths=2.0)
                taken += _fractions(ax, lines.allsegs[0])
                if col == 0:
                    taken += _label(ax, lines.allsegs[0], name)
            if det is not None:
                ax.contour(xa, xb, det, levels=[0.0], colors="white", linewidths=0.8,
                           linestyles="--")
            inside = [c for c in levels if values.min() < c < values.max()]
            if metric == "sigma_min" and inside:
                styles = [THRESHOLD_STYLES[record.thresholds.index(c) % len(THRESHOLD_STYLES)]
                          for c in inside]
                cs = ax.contour(xa, xb, values, levels=inside, colors="k", linewidths=1.3,
                                linestyles=[s["linestyle"] for s in styles])
                cs.set_gid("threshold-contour")
                taken += _arrow_fractions(ax, record)
                for i, c in enumerate(inside):
                    _threshold_label(ax, cs.allsegs[i], c, taken)
                for c, s in zip(inside, styles, strict=True):
                    bar.ax.axhline(c, color="k", lw=1.4, linestyle=s["linestyle"])
                    bar.ax.axhline(c, color="w", lw=0.5)
            _sweep_arrow(ax, record, label=row == 0 and col == 0)
            what = f"{kind} {'6' if kind == 'full' else '3'}xN"
            ax.set_title(f"{metric}, {what}" + (", thresholds as contours"
                                                 if metric == "sigma_min" and inside else ""),
                         fontsize=9.5, y=1.0, pad=4)
            if row == 1:
                ax.set_xlabel(f"{a.joint} [deg]")
            if col == 0:
                ax.set_ylabel(f"{b.joint} [deg]")
    handles = [Line2D([], [], color=FACTOR_STYLE[z.kind]["color"], lw=2.0,
                      label=FACTOR_STYLE[z.kind]["label"]) for z in record.zero_sets if z.drawn]
    if det is not None:
        handles.append(Line2D([], [], color="0.3", lw=0.8, ls="--",
                              label="det J (6x6) changes sign in the data (white dashed)"))
    if handles:
        handles.insert(0, Line2D([], [], color="none",
                                 label="singular sets of the full 6xN (on every map):"))
    if levels:
        handles.append(Line2D([], [], color="none", label=f"sigma_min thresholds "
                              f"({record.thresholds_source or 'record'}), black contours:"))
        for c in record.thresholds:
            style = THRESHOLD_STYLES[record.thresholds.index(c) % len(THRESHOLD_STYLES)]
            handles.append(Line2D([], [], color="k", lw=1.3, linestyle=style["linestyle"],
                                  label=f"sigma_min = {c:g}"))
    if record.sweep_path is not None:
        p = record.sweep_path
        handles.append(Line2D([], [], color="k", lw=2, marker=">", markevery=[1],
                              label=f"{p.lab}: {p.elbow_joint} {p.from_deg:g} -> {p.to_deg:g} deg "
                              f"at {p.other_joint} = {p.other_deg:.4g} deg"))
    if handles:
        fig.legend(handles=handles, loc="lower center", ncol=2, fontsize=8, frameon=False,
                   bbox_to_anchor=(0.5, 0.005))
    others = ", ".join(f"{n} {np.degrees(v):.3g}" for n, v in
                       zip(record.joint_names, record.posture_rad, strict=True)
                       if n not in (a.joint, b.joint))
    fig.suptitle(f"{record.robot} singularity atlas: where sigma_min and w fall (log colour, "
                 f"floor = max x {DYNAMIC_RANGE:g}), {a.n} x {b.n} grid\nothers held (deg): "
                 f"{others}", fontsize=10, y=1 - 0.08 / fig.get_figheight(), va="top")
    return fig


def plot_atlas(record: AtlasRecord, arrays: Mapping[str, NDArray[np.float32]],
               factors: Mapping[str, NDArray[np.float64]], path: Path, dpi: int = 90) -> Path:
    """Write the atlas PNG (:func:`draw_atlas`) to ``path`` and return it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    draw_atlas(record, arrays, factors).savefig(path, dpi=dpi)
    return path
