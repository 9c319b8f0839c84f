"""The summary figure of a ``jacolab sweep``: outcomes against the swept parameters.

One panel per Jacobian kind with each threshold's first downward crossing (elbow angle, deg:
the sub-tick, interpolated angle where the summary holds it), and a bottom panel with each kind's
minimum sigma_min over the run on a log scale (the refined minimum between ticks where the
summary holds it), the thresholds drawn across it in the run figures' styles
(:data:`~jacolab.report.figure_style.THRESHOLD_STYLES`). A minimum more than
:data:`~jacolab.report.figure_style.SIGMA_DECADES` decades below the smallest threshold (a
rank loss, sigma_min ~ 1e-17) is drawn on the bottom edge and its values and rank written.

The x axis is the first swept key with several numeric values (else the first key, its values as
categories), ticked at the grid's values; the second key with several values is drawn as one
marker and line style per value, each with a legend entry, so runs that coincide still show
(a large hollow marker around a small filled one). Runs that differ only in other keys (seeds,
say) are points at the same x, their median joined by the line. Crossing lines carry their
value written beside them, and the spread over every run. Reads the summary only.

:func:`draw_sweep` returns the :class:`~matplotlib.figure.Figure` (tests read its artists by
``gid``: ``crossing``, ``minimum``, ``threshold``); :func:`plot_sweep` saves it.
"""

from __future__ import annotations

import statistics
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib import rc_context
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from jacolab.record.sweep import GridValue, SweepRun, SweepSummary
from jacolab.report.figure_style import (
    KIND_STYLE,
    PNG_COMPRESS_LEVEL,
    RANK_STYLE,
    SIGMA_DECADES,
    TEXT_HINTING,
    THRESHOLD_STYLES,
    footnote,
    log_y,
    new_figure,
)
from jacolab.report.sweep_axes import LabelPlacer

#: One style per value of the second swept key: marker, size and dash all differ, large hollow
#: markers first so a smaller one drawn on top of it (the same value) still shows.
VALUE_STYLES: tuple[dict[str, Any], ...] = (
    {"marker": "o", "markersize": 11, "markerfacecolor": "none", "markeredgewidth": 1.5,
     "linestyle": "-", "linewidth": 2.6},
    {"marker": "s", "markersize": 5, "linestyle": (0, (5, 2)), "linewidth": 1.3},
    {"marker": "D", "markersize": 8, "markerfacecolor": "none", "markeredgewidth": 1.2,
     "linestyle": (0, (1.5, 1.5)), "linewidth": 1.4},
    {"marker": "^", "markersize": 4, "linestyle": (0, (6, 2, 1, 2)), "linewidth": 1.1},
    {"marker": "v", "markersize": 9, "markerfacecolor": "none", "linestyle": (0, (3, 3)),
     "linewidth": 1.2},
    {"marker": "x", "markersize": 6, "linestyle": (0, (8, 2, 2, 2)), "linewidth": 1.0},
)

#: Units of swept keys, by the name's suffix (the spec's naming convention).
KEY_UNITS = (("_deg_s", "deg/s"), ("_mps", "m/s"), ("_hz", "Hz"), ("_deg", "deg"),
             ("_rad", "rad"), ("_s", "s"), ("_m", "m"))


def key_label(key: str) -> str:
    """``task_speed_mps [m/s]``; a key without a unit suffix as it is."""
    for suffix, unit in KEY_UNITS:
        if key.endswith(suffix):
            return f"{key} [{unit}]"
    return key


def x_key(summary: SweepSummary) -> str:
    """The first swept key with several numeric values (else the first key)."""
    for key, values in summary.grid.items():
        if len(values) > 1 and all(isinstance(v, int | float) for v in values):
            return key
    return next(iter(summary.grid))


def style_key(summary: SweepSummary, x: str) -> str | None:
    """The first other key with several values (one style per value), if any."""
    return next((k for k, v in summary.grid.items() if k != x and len(v) > 1), None)


def crossing_deg(run: SweepRun, kind: str, threshold: float) -> float | None:
    """The first downward crossing's elbow angle: interpolated where recorded, else the tick."""
    for c in run.crossings:
        if c.kind == kind and c.threshold == threshold:
            if c.first_down_elbow_deg_interpolated is not None:
                return c.first_down_elbow_deg_interpolated
            return c.first_down_elbow_deg
    return None


def run_minimum(run: SweepRun, kind: str) -> tuple[float, int | None, int | None]:
    """(minimum sigma_min, rank there, full rank): the refined minimum where recorded, else the
    sampled one."""
    m = run.minima.get(kind)
    if m is None:
        return run.min_sigma_min[kind], None, None
    if m.refined_sigma_min is not None:
        return m.refined_sigma_min, m.refined_rank, m.full_rank
    return m.sigma_min, m.rank, m.full_rank


def _kinds(runs: Sequence[SweepRun]) -> list[str]:
    seen = {k for r in runs for k in r.min_sigma_min} | {c.kind for r in runs for c in r.crossings}
    return [k for k in KIND_STYLE if k in seen]


def _span(values: Sequence[float]) -> str:
    """``1e-17 .. 4.9e-17``, or one value when they print the same."""
    lo, hi = f"{min(values):.2g}", f"{max(values):.2g}"
    return lo if lo == hi else f"{lo} .. {hi}"


def _fmt(v: GridValue) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


def draw_sweep(summary: SweepSummary) -> Figure:
    """The sweep summary figure (see the module docstring)."""
    key = x_key(summary)
    values = summary.grid[key]
    numeric = all(isinstance(v, int | float) for v in values)
    position = {v: (float(v) if numeric else float(i)) for i, v in enumerate(values)}
    skey = style_key(summary, key)
    svalues: list[GridValue | None] = list(summary.grid[skey]) if skey else [None]
    runs = [r for r in summary.runs if r.status != "failed"]
    kinds = _kinds(runs)
    thresholds = sorted({c.threshold for r in runs for c in r.crossings}, reverse=True)
    tstyle = {t: THRESHOLD_STYLES[i % len(THRESHOLD_STYLES)] for i, t in enumerate(thresholds)}
    vstyle = {v: VALUE_STYLES[i % len(VALUE_STYLES)] for i, v in enumerate(svalues)}

    n = len(kinds)
    if not n:  # every run failed: say so instead of drawing empty axes
        fig = new_figure(8, 2.5)
        fig.text(0.5, 0.5, f"{summary.lab}: no run of the sweep finished ({len(summary.runs)} "
                 "failed); see sweep.json for their errors", ha="center", va="center")
        return fig
    fig = new_figure(9.5, 2.2 * n + 4.2, left_in=1.0, right_in=2.6, top_in=0.5, bottom_in=1.0,
                     hspace=0.16)
    axes = fig.subplots(n + 1, 1, sharex=True,
                        gridspec_kw={"height_ratios": [2.0] * n + [3.0]})
    cross_axes, ax_s = list(axes[:n]), axes[n]
    for ax in cross_axes[1:]:
        ax.sharey(cross_axes[0])

    def groups(get: Any) -> dict[GridValue | None, dict[float, list[float]]]:
        out: dict[GridValue | None, dict[float, list[float]]] = defaultdict(
            lambda: defaultdict(list))
        for run in runs:
            y = get(run)
            if y is not None:
                out[run.params[skey] if skey else None][position[run.params[key]]].append(y)
        return out

    interpolated = all(c.first_down_elbow_deg_interpolated is not None
                       for r in runs for c in r.crossings if c.first_down_elbow_deg is not None)
    for ax, kind in zip(cross_axes, kinds, strict=True):
        placer = LabelPlacer(ax, fontsize=8)
        never = []
        for t in thresholds:
            by_value = groups(lambda r, t=t, kind=kind: crossing_deg(r, kind, t))
            if not by_value:
                never.append(t)
                continue
            ys_all = [y for by_x in by_value.values() for ys in by_x.values() for y in ys]
            for v in svalues:
                by_x = by_value.get(v)
                if not by_x:
                    continue
                _series(ax, by_x, tstyle[t]["color"], vstyle[v], gid="crossing")
            spread = max(ys_all) - min(ys_all)
            x0 = min(x for by_x in by_value.values() for x in by_x)
            y0 = statistics.median(ys_all)
            text = f"sigma_min < {t:g}: {y0:.2f}\N{DEGREE SIGN}"
            text += (f" (all {len(ys_all)} runs the same)" if spread == 0 else
                     f" (all {len(ys_all)} runs within {spread:.1g}\N{DEGREE SIGN})"
                     if spread < 0.05 else f" (runs span {spread:.2f}\N{DEGREE SIGN})")
            placer.place(x0, y0, text, ((6, 5), (6, -6), (6, 14), (6, -16)),
                         color=tstyle[t]["color"], fontweight="bold")
        ax.set_ylabel(f"{KIND_STYLE[kind]['label']}:\nfirst crossing,\nelbow [deg]", fontsize=9)
        ax.grid(alpha=0.3)
        if never:
            minimum = min(run_minimum(r, kind)[0] for r in runs if kind in r.min_sigma_min)
            ax.text(0.99, 0.04, f"never below {', '.join(f'{t:g}' for t in never)} in any run "
                    f"(smallest minimum {minimum:.3g})", transform=ax.transAxes, ha="right",
                    va="bottom", fontsize=8, color="0.25")
    if cross_axes:
        low, high = cross_axes[0].get_ylim()
        pad = max(0.12 * (high - low), 1.0)
        cross_axes[0].set_ylim(low - pad, high + pad)

    _minimum_panel(ax_s, runs, kinds, thresholds, tstyle, vstyle, svalues, groups)
    refined = any(r.minima.get(k) and r.minima[k].refined_sigma_min is not None
                  for r in runs for k in kinds)
    what = "refined between ticks" if refined else "sampled at the ticks"
    ax_s.set_ylabel(f"min sigma_min over the run\n({what}) [per rad/s]", fontsize=9)
    ax_s.set_xlabel(key_label(key) + ("" if numeric else " (categories)"))
    ax_s.set_xticks(list(position.values()), [_fmt(v) for v in values])
    counts = summary.counts
    swept = " x ".join(f"{k} ({len(v)})" for k, v in summary.grid.items() if len(v) > 1)
    held = ", ".join(f"{k} = {_fmt(v[0])}" for k, v in summary.grid.items() if len(v) == 1)
    fig.suptitle(f"{summary.lab}: where sigma_min first crosses each threshold, and how low it "
                 f"gets\nsweep of {swept or key}{f' ({held})' if held else ''}: "
                 f"{len(summary.runs)} runs, {counts['ran']} ran, {counts['skipped']} resumed, "
                 f"{counts['failed']} failed", fontsize=10,
                 y=1 - 0.06 / fig.get_figheight(), va="top")
    _legends(fig, cross_axes[0] if cross_axes else ax_s, ax_s, kinds, runs, thresholds, tstyle,
             skey, svalues, vstyle)
    note = ("Crossing angles: sub-tick (sigma_min linear between the two ticks around the "
            "crossing; record outcomes[].first_down_elbow_deg_interpolated)" if interpolated else
            "Crossing angles: the first tick past the threshold (tick-quantised; this summary "
            "holds no interpolated angles)")
    note += (". Minimum: the record's summary[].refined, a search on the arm model between the "
             "ticks around the sampled minimum (never above it)" if refined else
             ". Minimum: sampled at the ticks (no refined minimum in this summary)")
    if skey is None:
        note += "."
    else:
        note += f"; one marker and line style per {skey} value (lines that coincide overlap)."
    footnote(fig, note, fontsize=7.5)
    return fig


def _series(ax: Axes, by_x: dict[float, list[float]], color: str, style: dict[str, Any], *,
            gid: str, floor: float | None = None) -> Line2D:
    """The medians at each x joined by a line (every run a faint dot when several share an x);
    values below ``floor`` are drawn on it."""
    xs = sorted(by_x)
    clip = (lambda y: y) if floor is None else (lambda y: max(y, floor))
    if any(len(by_x[x]) > 1 for x in xs):
        for x in xs:
            ax.plot([x] * len(by_x[x]), [clip(y) for y in by_x[x]], ".", color=color,
                    alpha=0.4, ms=4, clip_on=False)
    (line,) = ax.plot(xs, [clip(statistics.median(by_x[x])) for x in xs], color=color,
                      markeredgecolor=color, clip_on=False, zorder=3, **style)
    line.set_gid(gid)
    return line


def _minimum_panel(ax: Axes, runs: list[SweepRun], kinds: list[str], thresholds: list[float],
                   tstyle: dict[float, dict[str, Any]], vstyle: dict[Any, dict[str, Any]],
                   svalues: list[Any], groups: Any) -> None:
    """Each kind's minimum sigma_min (log y), thresholds across, clipped values on the edge."""
    mins = {k: [run_minimum(r, k)[0] for r in runs if k in r.min_sigma_min] for k in kinds}
    every = [v for vs in mins.values() for v in vs if v > 0]
    top = max([*every, *thresholds]) * 1.8
    ref = min(thresholds) if thresholds else top / 100
    floor = ref * 10 ** -SIGMA_DECADES
    low = max(min([*every, *thresholds]) / 1.8, floor)
    log_y(ax, low, top)
    for t in thresholds:
        line = ax.axhline(t, linewidth=1.1, **tstyle[t])
        line.set_gid("threshold")
        ax.text(0.005, t, f"threshold {t:g}", transform=ax.get_yaxis_transform(), fontsize=7.5,
                color=tstyle[t]["color"], va="bottom", ha="left", zorder=4,
                bbox={"boxstyle": "square,pad=0.05", "fc": "w", "ec": "none", "alpha": 0.7})
    for kind in kinds:
        color = KIND_STYLE[kind]["color"]
        by_value = groups(lambda r, kind=kind: run_minimum(r, kind)[0]
                          if kind in r.min_sigma_min else None)
        for v in svalues:
            if by_value.get(v):
                _series(ax, by_value[v], color, vstyle[v], gid="minimum", floor=low)
        at_x: dict[float, list[float]] = defaultdict(list)
        for by_x in by_value.values():
            for x, ys in by_x.items():
                at_x[x] += ys
        points = sorted((x, statistics.median(ys)) for x, ys in at_x.items())
        if len(points) > 1 and min(points[-2][1], points[-1][1]) >= low:
            # the kind named on its line, between its last two points (grayscale)
            (xa, ya), (xb, yb) = points[-2], points[-1]
            ax.text((xa + xb) / 2, float(np.sqrt(ya * yb)), KIND_STYLE[kind]["label"],
                    fontsize=8, color=color, fontweight="bold", ha="center", va="center",
                    zorder=5, bbox={"boxstyle": "round,pad=0.2", "fc": "w", "ec": color,
                                    "lw": 0.8, "alpha": 0.95})
        below = [(r, *run_minimum(r, kind)) for r in runs if kind in r.min_sigma_min
                 and run_minimum(r, kind)[0] < low]
        if below:
            xs = sorted({x for by_x in by_value.values() for x, ys in by_x.items()
                         if min(ys) < low})
            (mark,) = ax.plot(xs, [low] * len(xs), clip_on=False, zorder=6, **RANK_STYLE)
            mark.set_gid("rank-loss")
            values = [b[1] for b in below]
            ranks = sorted({b[2] for b in below if b[2] is not None})
            full = {b[3] for b in below if b[3] is not None}
            rank = (f", rank {'/'.join(map(str, ranks))} of {'/'.join(map(str, sorted(full)))}"
                    if ranks and full else "")
            lost = " (rank lost)" if ranks and full and max(ranks) < min(full) else ""
            many = f"in {len(below)} of {len(mins[kind])} runs" if len(below) < len(mins[kind]) \
                else f"in all {len(below)} runs"
            ax.text(0.01, 0.035, f"{KIND_STYLE[kind]['label']} below the axis {many}: "
                    f"{_span(values)}{rank}{lost}",
                    transform=ax.transAxes, fontsize=8, color=color, fontweight="bold",
                    va="bottom", ha="left",
                    bbox={"boxstyle": "round,pad=0.25", "fc": "w", "ec": "0.6", "alpha": 0.9})
    ax.grid(alpha=0.3, which="major")


def _legends(fig: Figure, ax_top: Axes, ax_s: Axes, kinds: list[str], runs: list[SweepRun],
             thresholds: list[float], tstyle: dict[float, dict[str, Any]], skey: str | None,
             svalues: list[Any], vstyle: dict[Any, dict[str, Any]]) -> None:
    """Legends outside the axes on the right (fixed places): styles per second-key value and
    thresholds beside the crossing panels, kinds (with their units) beside the minimum panel."""
    handles = []
    if skey is not None:
        handles.append(Line2D([], [], color="none", label=key_label(skey) + ":"))
        for v in svalues:
            handles.append(Line2D([], [], color="k", label=f"{skey} = {_fmt(v)}", **vstyle[v]))
    handles.append(Line2D([], [], color="none", label="colour: threshold"))
    for t in thresholds:
        handles.append(Line2D([], [], lw=1.6, label=f"sigma_min < {t:g}", **tstyle[t]))
    top = ax_top.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0),
                        fontsize=8, framealpha=0.9, handlelength=3.2)
    top.set_gid("style-legend")
    units = {k: sorted({r.minima[k].sigma_unit for r in runs if k in r.minima}) for k in kinds}
    kind_handles = []
    for k in kinds:
        unit = f"\n[{' or '.join(units[k])}]" if units[k] else ""
        kind_handles.append(Line2D([], [], color=KIND_STYLE[k]["color"], lw=2,
                                   label=KIND_STYLE[k]["label"] + unit))
    if any(a.get_gid() == "rank-loss" for a in ax_s.get_lines()):
        kind_handles.append(Line2D([], [], label="below the axis\n(value written)", **RANK_STYLE))
    ax_s.legend(handles=kind_handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7.5,
                framealpha=0.9)


def plot_sweep(summary: SweepSummary, path: Path, dpi: int = 100) -> Path:
    """Write the sweep's summary PNG (:func:`draw_sweep`) to ``path`` and return it.

    Saved as the run figures are (:func:`~jacolab.report.figure_style.save_figure`): text
    unhinted (:data:`~jacolab.report.figure_style.TEXT_HINTING`) and PNG at zlib level
    :data:`~jacolab.report.figure_style.PNG_COMPRESS_LEVEL`, the same text in the same places
    and sizes. Measured on the 8-run ``seed=0:8`` summary (CPU s, 3 rounds, in one process):
    ``savefig`` 0.287 to 0.290 -> 0.210 to 0.235; it is the last step of a sweep, after every
    run, so all of it is on the sweep's wall time."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with rc_context({"text.hinting": TEXT_HINTING}):
        draw_sweep(summary).savefig(path, dpi=dpi,
                                    pil_kwargs={"compress_level": PNG_COMPRESS_LEVEL})
    return path

