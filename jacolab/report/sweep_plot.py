"""The summary figure of a ``jacolab sweep``: outcomes against the swept parameter.

Top: each (kind, threshold)'s first downward crossing angle (elbow, deg) against the swept
parameter; bottom: each kind's minimum sigma_min. The x axis is the first swept key with numeric
values (else the first key, its values as categories); runs that differ only in other keys
(seeds, say) are drawn as points at the same x, their median joined by a line. Reads the summary
only.
"""

from __future__ import annotations

import statistics
from collections import defaultdict
from pathlib import Path

from jacolab.record.sweep import SweepSummary
from jacolab.report.plots import KIND_STYLE, new_figure

DASHES = ("-", "--", ":", "-.")
MARKERS = {"full": {"marker": "o"}, "position": {"marker": "s", "markerfacecolor": "none"}}


def _x_key(summary: SweepSummary) -> str:
    for key, values in summary.grid.items():
        if len(values) > 1 and all(isinstance(v, int | float) for v in values):
            return key
    return next(iter(summary.grid))


def plot_sweep(summary: SweepSummary, path: Path) -> Path:
    """Write the sweep's summary PNG to ``path`` and return it."""
    key = _x_key(summary)
    values = summary.grid[key]
    numeric = all(isinstance(v, int | float) for v in values)
    position = {v: (float(v) if numeric else float(i)) for i, v in enumerate(values)}
    fig = new_figure(8.5, 7.5, hspace=0.12, right_in=2.4)
    ax_c, ax_s = fig.subplots(2, 1, sharex=True)
    crossing: dict[tuple[str, float], dict[float, list[float]]] = defaultdict(
        lambda: defaultdict(list))
    minimum: dict[str, dict[float, list[float]]] = defaultdict(lambda: defaultdict(list))
    for run in summary.runs:
        if run.status == "failed":
            continue
        x = position[run.params[key]]
        for c in run.crossings:
            if c.first_down_elbow_deg is not None:
                crossing[(c.kind, c.threshold)][x].append(c.first_down_elbow_deg)
        for kind, s in run.min_sigma_min.items():
            minimum[kind][x].append(s)
    thresholds = sorted({t for _, t in crossing}, reverse=True)
    for (kind, threshold), by_x in sorted(crossing.items()):
        xs = sorted(by_x)
        style = KIND_STYLE[kind]
        dash = DASHES[thresholds.index(threshold) % len(DASHES)]
        for x in xs:
            ax_c.plot([x] * len(by_x[x]), by_x[x], "o", color=style["color"], alpha=0.35, ms=3)
        ax_c.plot(xs, [statistics.median(by_x[x]) for x in xs], dash, color=style["color"],
                  ms=5, label=f"{style['label']}, sigma_min < {threshold:g}", **MARKERS[kind])
    for kind, by_x in sorted(minimum.items()):
        xs = sorted(by_x)
        style = KIND_STYLE[kind]
        ax_s.plot(xs, [statistics.median(by_x[x]) for x in xs], "-", color=style["color"],
                  ms=5, label=style["label"], **MARKERS[kind])
    ax_c.set_ylabel("first crossing, elbow [deg]")
    counts = summary.counts
    ax_c.set_title(f"{summary.lab}: sweep of {', '.join(summary.grid)} "
                   f"({counts['ran']} ran, {counts['skipped']} resumed, {counts['failed']} failed)",
                   fontsize=10)
    ax_s.set_ylabel("min sigma_min over the run")
    ax_s.set_xlabel(key + ("" if numeric else " (categories)"))
    if not numeric:
        ax_s.set_xticks(list(position.values()), [str(v) for v in values])
    for ax in (ax_c, ax_s):
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    return path
