"""The x axis of the sweep figures and what is marked along it: thresholds, crossings, rank loss.

The story of a sweep is "as the elbow straightens", so the x axis is the elbow angle, running in
the sweep's own direction from left to right (:func:`sweep_axis`; time only when the elbow does
not move one way). A value beyond a log axis's clipped floor (a rank loss, sigma_min ~ 1e-17) is
marked on the edge and its value written. Each threshold is its own labelled line, each crossing
a marker with its elbow angle, each rank-loss tick a labelled cross; :func:`sigma_panel` is the
sigma_min panel the sigma/w and full-vs-position figures share.

Artists the tests look for carry a ``gid``: ``threshold``, ``crossing``, ``crossing-label``,
``rank-loss``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.transforms import blended_transform_factory
from numpy.typing import NDArray

from jacolab.formatting import number
from jacolab.record.models import CrossingEvent, EvidenceRecord, Kind, KindTrace
from jacolab.record.units import sigma_unit
from jacolab.report.figure_style import (
    KIND_STYLE,
    RANK_STYLE,
    SIGMA_DECADES,
    THRESHOLD_STYLES,
    kind_label,
    log_limits,
    log_y,
)

FloatArray = NDArray[np.float64]

def crossing_elbow_deg(ev: CrossingEvent) -> float:
    """The elbow angle (deg) at which a threshold crossing is drawn and labelled.

    The sub-tick angle (sigma_min linear between the two ticks around the crossing) where the
    record holds one; in older records, the first tick past the threshold.
    """
    return ev.elbow_deg if ev.elbow_deg_interpolated is None else ev.elbow_deg_interpolated

# --- the x axis: elbow angle in the sweep's direction -------------------------------------------

@dataclass(frozen=True)
class SweepAxis:
    """The x axis of a sweep figure: one value per tick, its label, and its (left, right) limits.

    ``elbow`` is true when x is the elbow angle (deg), false when it is time (s).
    """

    values: FloatArray
    label: str
    lim: tuple[float, float]
    elbow: bool

    def at_event(self, ev: CrossingEvent) -> float:
        """x of a threshold crossing."""
        return crossing_elbow_deg(ev) if self.elbow else ev.t_s

    def unit(self) -> str:
        return "\N{DEGREE SIGN}" if self.elbow else " s"


def sweep_axis(record: EvidenceRecord) -> SweepAxis:
    """The elbow angle when it moves one way over the run (a sweep), first tick on the left;
    otherwise time."""
    elbow = np.asarray(record.traces.elbow_deg, dtype=np.float64)
    steps = np.diff(elbow)
    if elbow.size > 1 and elbow[0] != elbow[-1] and (np.all(steps <= 0) or np.all(steps >= 0)):
        return SweepAxis(elbow, f"{record.robot.elbow_joint} angle [deg]: the sweep runs left to "
                         f"right, {elbow[0]:.4g} -> {elbow[-1]:.4g} deg",
                         (float(elbow[0]), float(elbow[-1])), True)
    t = np.asarray(record.traces.t_s, dtype=np.float64)
    return SweepAxis(t, "time [s] (the elbow angle does not move one way in this run)",
                     (float(t[0]), float(t[-1])), False)

# --- thresholds, crossings, rank loss -----------------------------------------------------------

def threshold_lines(ax: Axes, thresholds: Sequence[float],
                    labels: Sequence[str] | None = None) -> None:
    """One line per threshold, each its own colour and dash; legend label ``threshold <value>``
    unless ``labels`` are given."""
    for i, c in enumerate(thresholds):
        style = THRESHOLD_STYLES[i % len(THRESHOLD_STYLES)]
        label = labels[i] if labels is not None else f"threshold {c:g}"
        line = ax.axhline(c, linewidth=1.1, label=label, **style)
        line.set_gid("threshold")


@dataclass
class LabelPlacer:
    """Greedy placement of short labels beside points, in points relative to the axes: each
    label takes the first candidate offset whose box overlaps no box placed so far."""

    ax: Axes
    fontsize: float = 8.0
    boxes: list[tuple[float, float, float, float]] | None = None

    def _to_pt(self, x: float, y: float) -> tuple[float, float]:
        fig = self.ax.get_figure()
        assert fig is not None
        px, py = self.ax.transData.transform((x, y))
        return px * 72.0 / fig.dpi, py * 72.0 / fig.dpi

    def reserve(self, x: float, y: float, half_pt: float = 4.0) -> None:
        """Keep labels off a marker at data (x, y)."""
        px, py = self._to_pt(x, y)
        self._boxes().append((px - half_pt, py - half_pt, px + half_pt, py + half_pt))

    def _boxes(self) -> list[tuple[float, float, float, float]]:
        if self.boxes is None:
            self.boxes = []
        return self.boxes

    def place(self, x: float, y: float, text: str, candidates: Sequence[tuple[float, float]],
              **kw: Any) -> Any:
        """Annotate ``text`` near data (x, y) at the first free offset (points) of
        ``candidates``; the offset's signs choose the alignment (left of / below the point for
        negative dx / dy)."""
        px, py = self._to_pt(x, y)
        lines = text.split("\n")
        w = max(len(s) for s in lines) * self.fontsize * 0.56
        h = len(lines) * self.fontsize * 1.2
        fig = self.ax.get_figure()
        assert isinstance(fig, Figure)
        frame = self.ax.get_position()
        fw, fh = fig.get_figwidth() * 72.0, fig.get_figheight() * 72.0
        inside = (frame.x0 * fw, frame.y0 * fh, frame.x1 * fw, frame.y1 * fh)
        chosen, fits = candidates[0], None
        for dx, dy in candidates:
            x0 = px + dx - (w if dx < 0 else 0)
            y0 = py + dy - (h if dy < 0 else 0)
            box = (x0, y0, x0 + w, y0 + h)
            if box[0] < inside[0] or box[2] > inside[2] or box[1] < inside[1] - 2 \
                    or box[3] > inside[3] + 2:
                continue
            fits = fits or ((dx, dy), box)
            if not any(box[0] < b[2] and b[0] < box[2] and box[1] < b[3] and b[1] < box[3]
                       for b in self._boxes()):
                chosen, fits = (dx, dy), None
                self._boxes().append(box)
                break
        if fits is not None:  # every slot inside the axes overlaps a label: take the first
            chosen = fits[0]  # inside rather than one cut off at the edge
            self._boxes().append(fits[1])
        dx, dy = chosen
        return self.ax.annotate(
            text, (x, y), xytext=(dx, dy), textcoords="offset points", fontsize=self.fontsize,
            ha="right" if dx < 0 else "left", va="top" if dy < 0 else "bottom",
            annotation_clip=False, **kw)


#: Label offsets (points) tried in turn: first the side the curve has left empty.
_DOWN_SLOTS = ((-4, -3), (4, 3), (-4, -15), (4, 15), (4, -3), (-4, 3), (-4, -27), (4, 27))
_UP_SLOTS = ((4, -3), (-4, 3), (4, -15), (-4, 15), (-4, -3), (4, 3), (4, -27), (-4, 27))


def mark_crossings(ax: Axes, record: EvidenceRecord, axis: SweepAxis, placer: LabelPlacer,
                   *, color_of: dict[str, str] | None = None, prefix: str = "") -> None:
    """A marker (v down, ^ up) on the threshold line at each crossing's x, labelled with its
    elbow angle (or time)."""
    events = sorted(record.events, key=axis.at_event)
    ends = axis.values[-1] - axis.values[0], axis.lim[1] - axis.lim[0]
    flipped = ends[0] * ends[1] < 0  # drawn against its sweep (in an overlay): sides swap
    for ev in events:
        placer.reserve(axis.at_event(ev), ev.threshold)
    for ev in events:
        x = axis.at_event(ev)
        color = (color_of or {}).get(ev.kind, KIND_STYLE[ev.kind]["color"])
        (marker,) = ax.plot([x], [ev.threshold], "v" if ev.direction == "down" else "^",
                            color=color, markersize=7, markeredgecolor="k",
                            markeredgewidth=0.6, zorder=5)
        marker.set_gid("crossing")
        value = f"{number(x, 1, 'f')}{axis.unit()}" if axis.elbow else f"{x:.3g}{axis.unit()}"
        label = placer.place(x, ev.threshold, prefix + value,
                             _DOWN_SLOTS if (ev.direction == "down") != flipped else _UP_SLOTS,
                             color=color, fontweight="bold")
        label.set_gid("crossing-label")


def rank_loss_runs(trace: KindTrace) -> list[tuple[int, int]]:
    """(first, last) tick of each run of ticks whose rank is below min(m, n) (kappa unbounded).

    The ticks' flags (rank below the tick's count of singular values) and their runs' edges are
    found with numpy: a figure asks this up to three times per kind over every tick (3001 on
    lab-ur5), which as a Python loop over the ticks cost about 1.3 ms a call."""
    counts = np.fromiter(map(len, trace.sigma), dtype=np.int64, count=len(trace.sigma))
    lost = np.asarray(trace.rank, dtype=np.int64) < counts
    edges = np.flatnonzero(np.diff(np.concatenate(([False], lost, [False])).astype(np.int8)))
    return [(int(first), int(end) - 1) for first, end in zip(edges[::2], edges[1::2],
                                                             strict=True)]

# --- the sigma_min panel and its legend ---------------------------------------------------------

def sigma_panel(ax: Axes, record: EvidenceRecord, axis: SweepAxis, *, lw: float = 1.6) -> None:
    """sigma_min of every kind against ``axis``, log y, thresholds, crossings, rank loss."""
    kinds = list(record.traces.kinds)
    sig = {k: np.asarray(t.sigma_min, dtype=np.float64) for k, t in record.traces.kinds.items()}
    for kind in kinds:
        ax.plot(axis.values, sig[kind], color=KIND_STYLE[kind]["color"], lw=lw,
                label=f"sigma_min, {kind_label(record, kind)}")
    thresholds = record.config.thresholds
    ref = min(thresholds) if thresholds else max(float(s.max()) for s in sig.values()) * 1e-2
    ax.set_xlim(*axis.lim)
    low, high = log_limits(list(sig.values()), ref * 10 ** -SIGMA_DECADES)
    if thresholds:  # every threshold line inside the axes
        low, high = min(low, min(thresholds) / 1.6), max(high, max(thresholds) * 1.6)
    log_y(ax, low, high)
    threshold_lines(ax, thresholds)
    placer = LabelPlacer(ax)
    mark_crossings(ax, record, axis, placer)
    for kind in kinds:
        values = sig[kind].tolist()
        mark_rank_loss(ax, record, axis, kind, values, placer,
                       what=lambda k, v: f"sigma_min = {v:.2g}")
    ax.set_ylabel(f"sigma_min [{sigma_unit(record, kinds)}]", fontsize=9)
    ax.grid(alpha=0.3, which="major")


@dataclass(frozen=True)
class RankLabel:
    """The label of one rank-loss run: where (data x, y; ``top``: on the top edge) and what."""

    x: float
    y: float
    text: str
    top: bool


def mark_rank_loss(ax: Axes, record: EvidenceRecord, axis: SweepAxis, kind: Kind,
                   values: list[float] | None, placer: LabelPlacer | None, *,
                   what: Any = None) -> list[RankLabel]:
    """A black cross at each rank-loss run's first (and last) tick of ``kind``: on the curve of
    ``values``, or on the axes' edge when the value lies beyond it (``values`` None: on the top
    edge, for kappa, unbounded there). Returns one label per run naming rank, angle and
    ``what(tick, value)``; ``placer`` places them."""
    trace = record.traces.kinds[kind]
    low, high = ax.get_ylim()
    full_rank = len(trace.sigma[0])
    edge = blended_transform_factory(ax.transData, ax.transAxes)
    labels = []
    for first, last in rank_loss_runs(trace):
        ticks = [first] if first == last else [first, last]
        if last > first:
            ax.axvspan(axis.values[first], axis.values[last], color="k", alpha=0.12, lw=0)
        for k in ticks:
            x = float(axis.values[k])
            if values is None:
                (m,) = ax.plot([x], [1.0], transform=edge, clip_on=False, zorder=6, **RANK_STYLE)
            else:
                y = min(max(values[k], low), high)
                (m,) = ax.plot([x], [y], clip_on=False, zorder=6, **RANK_STYLE)
            m.set_gid("rank-loss")
        k = ticks[0]
        x = float(axis.values[k])
        at = f"{number(x, 1, 'f')}{axis.unit()}" if axis.elbow else f"t = {x:.3g} s"
        text = (f"rank {trace.rank[k]} of {full_rank}, {kind_label(record, kind)},\n"
                f"at {at}" + (f": {what(k, None if values is None else values[k])}"
                              if what is not None else ""))
        y = high if values is None else min(max(values[k], low), high)
        labels.append(RankLabel(x, y, text, values is None))
    if placer is not None:
        for label in labels:
            place_rank_label(placer, label)
    return labels


def place_rank_label(placer: LabelPlacer, label: RankLabel) -> None:
    """Write a rank-loss label beside its cross (below it on the top edge, above it otherwise)."""
    slots = ((-9, -7), (9, -7), (-9, -40)) if label.top else ((-9, 7), (9, 7), (-9, 40))
    placer.place(label.x, label.y, label.text, slots, color="k",
                 bbox={"boxstyle": "round,pad=0.25", "fc": "w", "ec": "0.5", "alpha": 0.9})


def marker_legend_handles(record: EvidenceRecord, axis: SweepAxis) -> list[Line2D]:
    """Legend entries for the crossing and rank-loss markers."""
    out = []
    directions = {ev.direction for ev in record.events}
    written = "elbow angle written" if axis.elbow else "time written"
    if "down" in directions:
        out.append(Line2D([], [], marker="v", color="0.5", markeredgecolor="k", linestyle="none",
                          label=f"crossing downward ({written})"))
    if "up" in directions:
        out.append(Line2D([], [], marker="^", color="0.5", markeredgecolor="k", linestyle="none",
                          label=f"crossing upward ({written})"))
    if any(rank_loss_runs(t) for t in record.traces.kinds.values()):
        out.append(Line2D([], [], label="rank lost (beyond the axis: on its edge)", **RANK_STYLE))
    return out


def low_corner(values: Sequence[float]) -> Literal["lower left", "lower right"]:
    """The lower corner on the side where ``values`` are higher (the curve leaves it empty)."""
    n = max(len(values) // 4, 1)
    return "lower left" if min(values[:n]) >= min(values[-n:]) else "lower right"


def sweep_legend(ax: Axes, record: EvidenceRecord, axis: SweepAxis) -> None:
    handles, _ = ax.get_legend_handles_labels()
    loc = low_corner(next(iter(record.traces.kinds.values())).sigma_min)
    ax.legend(handles=[*handles, *marker_legend_handles(record, axis)], loc=loc, fontsize=7.5,
              framealpha=0.9)


def sweep_story(axis: SweepAxis) -> str:
    """What the x axis tells: the sweep's story, or plain time for a motion that turns back."""
    return "as the elbow straightens" if axis.elbow else "over the run"
