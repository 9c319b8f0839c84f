"""The atlas figure: sigma_min and w of the full and position Jacobians over a joint slice.

Four heatmaps (rows: full 6xN, position 3xN; columns: sigma_min, w) on a log colour scale, axes
in degrees. Drawn on each: the zero set found in the data (where the full Jacobian's determinant
changes sign, square arms only) and, where the arm has a closed form (UR5), each factor's zero
set in its own colour, labelled by kind (elbow ``sin q3 = 0``, wrist ``sin q5 = 0``, shoulder).
Reads the atlas record and arrays only.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import LogNorm
from matplotlib.lines import Line2D
from numpy.typing import NDArray

from jacolab.record.atlas import AtlasRecord
from jacolab.report.plots import new_figure

FACTOR_STYLE = {
    "elbow": {"color": "tab:red", "label": "elbow: sin q3 = 0"},
    "wrist": {"color": "tab:cyan", "label": "wrist: sin q5 = 0"},
    "shoulder": {"color": "tab:orange", "label": "shoulder: a2 c2 + a3 c23 + d5 s234 = 0"},
}
DYNAMIC_RANGE = 1e-6
"""Colours span [max * 1e-6, max]; smaller values (the singular sets) saturate dark."""


def _label(ax: Axes, segments: list[NDArray[np.float64]], name: str) -> None:
    """Name a zero set at a point of each of its curves (staggered so labels do not overlap)."""
    offset = {"elbow": 0.3, "wrist": 0.15, "shoulder": 0.7}[name]
    for seg in segments:
        if len(seg) < 2:
            continue
        x, y = seg[int(offset * (len(seg) - 1))]
        lo, hi = ax.get_xlim()
        where = (x - lo) / (hi - lo)
        ha = "right" if where > 0.85 else "left" if where < 0.15 else "center"
        ax.text(x, y, name, fontsize=8, ha=ha, va="center", color="k",
                bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": FACTOR_STYLE[name]["color"],
                      "alpha": 0.9})


def plot_atlas(record: AtlasRecord, arrays: Mapping[str, NDArray[np.float32]],
               factors: Mapping[str, NDArray[np.float64]], path: Path) -> Path:
    """Write the atlas PNG to ``path``; ``factors`` are the closed-form factor grids (or {})."""
    a, b = record.axis_a, record.axis_b
    extent = (float(np.degrees(a.start_rad)), float(np.degrees(a.stop_rad)),
              float(np.degrees(b.start_rad)), float(np.degrees(b.stop_rad)))
    xa, xb = np.degrees(a.values()), np.degrees(b.values())
    det = arrays.get("full.det")
    legend = det is not None or any(z.drawn for z in record.zero_sets)
    fig = new_figure(11, 10 if legend else 9.4, left_in=0.8, right_in=0.8, top_in=0.7,
                     bottom_in=1.3 if legend else 0.7, hspace=0.3, wspace=0.45)
    axes = fig.subplots(2, 2, sharex=True, sharey=True)
    for row, kind in enumerate(("full", "position")):
        for col, metric in enumerate(("sigma_min", "w")):
            ax = axes[row][col]
            values = np.asarray(arrays[f"{kind}.{metric}"], dtype=np.float64)
            top = float(values.max())
            image = ax.imshow(np.maximum(values, top * DYNAMIC_RANGE), origin="lower",
                              extent=extent, aspect="auto", cmap="viridis",
                              norm=LogNorm(vmin=top * DYNAMIC_RANGE, vmax=top),
                              interpolation="nearest")
            fig.colorbar(image, ax=ax, fraction=0.046, pad=0.02)
            for name, field in factors.items():
                lines = ax.contour(xa, xb, field, levels=[0.0],
                                   colors=FACTOR_STYLE[name]["color"], linewidths=2.4)
                if row == 0 and col == 0:
                    _label(ax, lines.allsegs[0], name)
            if det is not None:
                ax.contour(xa, xb, det, levels=[0.0], colors="white", linewidths=0.8,
                           linestyles="--")
            ax.set_title(f"{metric}, {kind} {'6' if kind == 'full' else '3'}xN "
                         f"(log colour, floor max x {DYNAMIC_RANGE:g})", fontsize=9)
            if row == 1:
                ax.set_xlabel(f"{a.joint} [deg]")
            if col == 0:
                ax.set_ylabel(f"{b.joint} [deg]")
    handles = [Line2D([], [], color=FACTOR_STYLE[z.kind]["color"], lw=1.6,
                      label=FACTOR_STYLE[z.kind]["label"]) for z in record.zero_sets if z.drawn]
    if det is not None:
        handles.append(Line2D([], [], color="0.3", lw=0.8, ls="--",
                              label="det J (6x6) changes sign in the data (white dashed)"))
    if handles:
        handles.insert(0, Line2D([], [], color="none",
                                 label="lines on every panel: singular sets of the full 6xN"))
    if handles:
        fig.legend(handles=handles, loc="lower center", ncol=2, fontsize=8, frameon=False,
                   bbox_to_anchor=(0.5, 0.005))
    others = ", ".join(f"{n} {np.degrees(v):.3g}" for n, v in
                       zip(record.joint_names, record.posture_rad, strict=True)
                       if n not in (a.joint, b.joint))
    fig.suptitle(f"{record.robot} singularity atlas, {a.n} x {b.n} grid; others held (deg): "
                 f"{others}", fontsize=10)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    return path
