"""Figures drawn from an EvidenceRecord alone (matplotlib's object API, no pyplot).

Each ``draw_*`` function takes a record and returns a :class:`~matplotlib.figure.Figure` (tests
inspect its artists); each ``plot_*`` writer saves one to a folder and returns its
:class:`~jacolab.record.models.Artifact` entry (relative path and SHA-256). Nothing is recomputed
from the simulator: a plot shows exactly what the record holds.

The story of a sweep is "as the elbow straightens", so the x axis is the elbow angle, running in
the sweep's own direction from left to right (:func:`sweep_axis`; time only when the elbow does
not move one way). sigma_min, w and kappa are on log scales, with the floor (ceiling for kappa)
clipped a fixed number of decades from the thresholds so the threshold band stays readable; a
value beyond it (a rank loss, sigma_min ~ 1e-17) is marked on the edge and its value written.
Each threshold is its own labelled line, each crossing a marker with its elbow angle, each
rank-loss tick a labelled cross.

Artists the tests look for carry a ``gid``: ``threshold``, ``crossing``, ``crossing-label``,
``rank-loss``, ``velocity-ellipse``, ``force-ellipse``, ``u-min``.

Figures are built with :class:`matplotlib.figure.Figure` directly (importing ``pyplot`` costs
about a tenth of a run and keeps a global figure registry) and laid out with fixed margins given
in inches (:func:`new_figure`) instead of ``bbox_inches="tight"``, which draws every figure twice;
legends sit at fixed places (``loc="best"`` scans every point).
"""

from __future__ import annotations

import textwrap
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Ellipse
from matplotlib.ticker import FuncFormatter, LogLocator, MaxNLocator, NullLocator
from matplotlib.transforms import blended_transform_factory
from numpy.typing import NDArray

from jacolab.files import file_sha256
from jacolab.formatting import number
from jacolab.record.columns import NOISE_FLOOR_REL
from jacolab.record.models import Artifact, CrossingEvent, EvidenceRecord, Kind, KindTrace
from jacolab.record.units import row_is_linear, sigma_unit, w_unit

FloatArray = NDArray[np.float64]

KIND_STYLE = {
    "full": {"color": "tab:red", "label": "full 6xN"},
    "position": {"color": "tab:blue", "label": "position 3xN"},
}
#: One style per threshold (in the record's order): colour and dash both differ, so the lines can
#: be told apart in grayscale too.
THRESHOLD_STYLES: tuple[dict[str, Any], ...] = (
    {"color": "tab:green", "linestyle": (0, (6, 3))},
    {"color": "tab:purple", "linestyle": (0, (6, 2, 1, 2))},
    {"color": "tab:orange", "linestyle": (0, (1.5, 1.5))},
    {"color": "tab:brown", "linestyle": (0, (10, 2, 1, 2, 1, 2))},
    {"color": "tab:olive", "linestyle": (0, (3, 3))},
    {"color": "tab:cyan", "linestyle": (0, (8, 2, 2, 2))},
)
RANK_STYLE: dict[str, Any] = {"marker": "X", "color": "k", "markersize": 10,
                              "markeredgecolor": "w", "markeredgewidth": 0.8, "linestyle": "none"}
#: Decades kept below the smallest threshold on a sigma_min axis (below: clipped, marked).
SIGMA_DECADES = 2.0
#: Decades kept below the largest value on a w axis, and above the smallest on a kappa axis.
SPAN_DECADES = 4.0


def crossing_elbow_deg(ev: CrossingEvent) -> float:
    """The elbow angle (deg) at which a threshold crossing is drawn and labelled.

    The sub-tick angle (sigma_min linear between the two ticks around the crossing) where the
    record holds one; in older records, the first tick past the threshold.
    """
    return ev.elbow_deg if ev.elbow_deg_interpolated is None else ev.elbow_deg_interpolated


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


def save_figure(fig: Figure, folder: Path, name: str, description: str,
                dpi: int = 110) -> Artifact:
    """Write ``fig`` as ``folder/name`` and return its artifact entry."""
    path = folder / name
    fig.savefig(path, dpi=dpi)
    return Artifact(name=name.removesuffix(".png"), path=name, sha256=file_sha256(path),
                    description=description)


_save = save_figure  # the name the servo figures import


def _title(record: EvidenceRecord) -> str:
    return f"{record.lab} ({record.robot.name}, tool {record.robot.tool_link})"


# --- the x axis: elbow angle in the sweep's direction ------------------------------------------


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


# --- units --------------------------------------------------------------------------------------


def kind_label(record: EvidenceRecord, kind: Kind) -> str:
    """``full 6xN``, ``position 3xN``, or the monitored rows (``--rows``) of the kind."""
    rows = record.traces.kinds[kind].rows
    names = record.metrics.row_order.get(kind, [])
    if kind == "full" and rows != 6:
        return f"full rows {','.join(names)} ({rows}xN)"
    return f"{kind} {rows}xN"


def _units_footnote(record: EvidenceRecord) -> str | None:
    if "full" not in record.traces.kinds:
        return None
    names = record.metrics.row_order.get("full", [])
    if all(row_is_linear(n) for n in names):
        return (f"full rows: {', '.join(names)}, all m/s per rad/s "
                f"(angular rows times L = {record.config.characteristic_length_m:g} m)."
                if record.config.characteristic_length_m else None)
    position = ("; the position rows are m/s per rad/s" if "position" in record.traces.kinds
                else "")
    return ("Units: the full Jacobian's rows mix v (m/s) and omega (rad/s) per rad/s of joint "
            f"speed, so its sigma, w and kappa depend on the length unit (metres){position} "
            "(record: metrics.units_note).")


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
    """(first, last) tick of each run of ticks whose rank is below min(m, n) (kappa unbounded)."""
    lost = np.array([r < len(s) for r, s in zip(trace.rank, trace.sigma, strict=True)])
    runs: list[tuple[int, int]] = []
    start = None
    for k, flag in enumerate(lost):
        if flag and start is None:
            start = k
        if not flag and start is not None:
            runs.append((start, k - 1))
            start = None
    if start is not None:
        runs.append((start, len(lost) - 1))
    return runs


def footnote(fig: Figure, text: str, fontsize: float = 7.0) -> None:
    """Grey small print along the bottom edge, wrapped here to the figure's width (matplotlib's
    ``wrap=True`` re-measures the text many times per draw)."""
    chars = int(fig.get_figwidth() * 72.0 / (fontsize * 0.55))
    fig.text(0.01, 0.01, "\n".join(textwrap.wrap(text, chars)), fontsize=fontsize, color="0.3")


def log_y(ax: Axes, low: float | None = None, high: float | None = None) -> None:
    """A log y axis on [low, high], labelled in plain numbers (0.01, 1e-05) and without minor
    ticks (mathtext tick labels and minor ticks are most of a log figure's drawing time); the
    labels fall at 1-2-5 steps when the axis spans under 2.5 decades, so some always show."""
    ax.set_yscale("log")
    if low is not None and high is not None:
        ax.set_ylim(low, high)
        span = np.log10(high / low)
        subs = (1.0,) if span >= 2.5 else (1.0, 2.0, 5.0) if span >= 0.8 else tuple(range(1, 10))
        ax.yaxis.set_major_locator(LogLocator(base=10.0, subs=subs))
    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    ax.yaxis.set_minor_locator(NullLocator())


def log_limits(values: Sequence[FloatArray], floor: float) -> tuple[float, float]:
    """Log-axis limits around the positive finite ``values``, the lower one no deeper than
    ``floor`` (values below it are drawn to the edge)."""
    finite = np.concatenate([v[np.isfinite(v) & (v > 0)] for v in values])
    high = float(finite.max()) * 1.6
    return max(float(finite.min()) / 1.6, floor), high


# --- the sweep figures --------------------------------------------------------------------------


def _sigma_panel(ax: Axes, record: EvidenceRecord, axis: SweepAxis, *, lw: float = 1.6) -> None:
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


def _legend_handles_extra(record: EvidenceRecord, axis: SweepAxis) -> list[Line2D]:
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


def _low_corner(values: Sequence[float]) -> Literal["lower left", "lower right"]:
    """The lower corner on the side where ``values`` are higher (the curve leaves it empty)."""
    n = max(len(values) // 4, 1)
    return "lower left" if min(values[:n]) >= min(values[-n:]) else "lower right"


def _legend(ax: Axes, record: EvidenceRecord, axis: SweepAxis) -> None:
    handles, _ = ax.get_legend_handles_labels()
    loc = _low_corner(next(iter(record.traces.kinds.values())).sigma_min)
    ax.legend(handles=[*handles, *_legend_handles_extra(record, axis)], loc=loc, fontsize=7.5,
              framealpha=0.9)


def _story(axis: SweepAxis) -> str:
    """What the x axis tells: the sweep's story, or plain time for a motion that turns back."""
    return "as the elbow straightens" if axis.elbow else "over the run"


def draw_sigma_w(record: EvidenceRecord) -> Figure:
    """sigma_min (top) and w (bottom) against the elbow angle, log scales; thresholds as distinct
    lines, crossings labelled with their angle, rank loss marked."""
    axis = sweep_axis(record)
    fig = new_figure(8, 7.6, top_in=0.45, bottom_in=0.95, hspace=0.1)
    ax_s, ax_w = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [3, 2]})
    _sigma_panel(ax_s, record, axis)
    ax_s.set_title(f"{_title(record)}: sigma_min and w {_story(axis)}", fontsize=10,
                   y=1.0, pad=5)
    _legend(ax_s, record, axis)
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
    ax_w.legend(loc=_low_corner(next(iter(record.traces.kinds.values())).w), fontsize=7.5,
                framealpha=0.9)
    ax_w.set_xlim(*axis.lim)
    ax_w.set_xlabel(axis.label)
    note = _units_footnote(record)
    if note:
        footnote(fig, note + " w: rad counted as 1.")
    return fig


def plot_sigma_w(record: EvidenceRecord, folder: Path) -> Artifact:
    """Write ``sigma_w.png`` (:func:`draw_sigma_w`)."""
    return save_figure(draw_sigma_w(record), folder, "sigma_w.png",
                       "sigma_min and w against the elbow angle (log scales) with each threshold, "
                       "its crossings' angles and the rank loss marked")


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
    ax.set_title(f"{_title(record)}: condition number {_story(axis)}", fontsize=10,
                 y=1.0, pad=5)
    ax.grid(alpha=0.3, which="major")
    handles, _ = ax.get_legend_handles_labels()
    if any(rank_loss_runs(t) for t in record.traces.kinds.values()):
        handles.append(Line2D([], [], label="rank lost: kappa unbounded (top edge)", **RANK_STYLE))
    first = np.nan_to_num(next(iter(values.values())), nan=np.inf)
    low_left = _low_corner(list(-first)) == "lower left"  # kappa is low on that side
    ax.legend(handles=handles, loc="upper left" if low_left else "upper right", fontsize=7.5,
              framealpha=0.9)
    return fig


def plot_kappa(record: EvidenceRecord, folder: Path) -> Artifact:
    """Write ``kappa.png`` (:func:`draw_kappa`)."""
    return save_figure(draw_kappa(record), folder, "kappa.png",
                       "condition number against the elbow angle, log scale, rank loss marked")


def draw_kinds_overlay(record: EvidenceRecord) -> Figure:
    """Full vs position-only sigma_min against the elbow angle (log): which task directions
    degenerate; thresholds, crossings and rank loss marked."""
    axis = sweep_axis(record)
    fig = new_figure(8, 4.8, top_in=0.45, bottom_in=0.95)
    ax = fig.subplots()
    _sigma_panel(ax, record, axis, lw=1.8)
    ax.set_xlabel(axis.label)
    ax.set_title(f"{_title(record)}: full vs position-only Jacobian", fontsize=10, y=1.0, pad=5)
    _legend(ax, record, axis)
    note = _units_footnote(record)
    if note:
        footnote(fig, note)
    return fig


def plot_kinds_overlay(record: EvidenceRecord, folder: Path) -> Artifact:
    """Write ``full_vs_position.png`` (:func:`draw_kinds_overlay`)."""
    return save_figure(draw_kinds_overlay(record), folder, "full_vs_position.png",
                       "sigma_min of the full and position-only Jacobians against the elbow "
                       "angle, log scale, crossings and rank loss marked")


# --- the ellipse figure -------------------------------------------------------------------------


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


def inverse_semi_axis(sigma: float, sigma_max: float) -> float:
    """``1 / sigma`` for the force ellipse, with ``sigma`` raised to the rounding floor
    ``NOISE_FLOOR_REL x sigma_max`` (:mod:`jacolab.record.columns`): below it a singular value is
    rounding (exactly 0 under one BLAS kernel, 1e-17 under another), so 1/sigma is unbounded and
    drawn as ``1 / (NOISE_FLOOR_REL sigma_max)``, off scale, the same on every machine."""
    return 1.0 / max(sigma, NOISE_FLOOR_REL * sigma_max)


def at_noise_floor(sigma: float, sigma_max: float) -> bool:
    """True when ``sigma`` is rounding: at most ``NOISE_FLOOR_REL x sigma_max``."""
    return sigma <= NOISE_FLOOR_REL * sigma_max


def _ellipse_panel(ax: Axes, a: float, b: float, reach: float, *, gid: str, color: str,
                   names: tuple[str, str], b_unbounded: bool = False) -> None:
    """The ellipse with semi-axes ``a`` (x, along u_1) and ``b`` (y, along u_min) on +-reach;
    a semi-axis beyond ``reach`` is drawn to the edge and written "off scale" (``b_unbounded``:
    written "unbounded", its singular value being rounding)."""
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
    shown = "unbounded" if b_unbounded else f"{b:.3g}"
    ax.text(0.03, 0.97, f"{names[1]} = {shown}" + ("\n(off scale)" if b > reach else ""),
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
    f_reach = 1.2 * max(max(1 / v.sigma[0] for v in views),
                        min(inverse_semi_axis(v.sigma[-1], v.sigma[0]) for v in views))
    for row, v in zip(axes, views, strict=True):
        s1, smin = v.sigma[0], v.sigma[-1]
        ax_v, ax_f, ax_u = row
        _ellipse_panel(ax_v, s1, smin, v_reach, gid="velocity-ellipse", color="tab:blue",
                       names=("sigma_1", "sigma_min"))
        _ellipse_panel(ax_f, 1 / s1, inverse_semi_axis(smin, s1), f_reach, gid="force-ellipse",
                       color="tab:orange", names=("1/sigma_1", "1/sigma_min"),
                       b_unbounded=at_noise_floor(smin, s1))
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
    fig.suptitle(f"{_title(record)}: velocity and force ellipses of the {kind} Jacobian in its "
                 "(u_1, u_min) plane", fontsize=10.5, y=1 - 0.1 / fig.get_figheight(), va="top")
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


PlotJob = Callable[[EvidenceRecord, Path], list[Artifact]]
"""Writes one or more figures of a record into a folder; returns their artifact entries."""


def _one(plot: Callable[[EvidenceRecord, Path], Artifact]) -> PlotJob:
    return lambda record, folder: [plot(record, folder)]


def plot_jobs(record: EvidenceRecord) -> list[tuple[PlotJob, float]]:
    """The figure writers :func:`write_plots` runs for ``record``, in order, each with its
    rough drawing cost (CPU time in units of about 0.1 s, measured on lab-ur5 and
    lab-ur5-wrist-servo; the five servo figures are one writer), which
    :mod:`jacolab.report.plot_worker` uses to share them between two processes."""
    jobs: list[tuple[PlotJob, float]] = [(_one(plot_sigma_w), 2.0), (_one(plot_kappa), 1.0)]
    if len(record.traces.kinds) > 1:
        jobs.append((_one(plot_kinds_overlay), 1.5))
    if record.ellipses:
        jobs.append((_one(plot_ellipses), 4.5))
    if record.servo is not None:
        from jacolab.report.servo_plots import write_servo_plots

        jobs.append((write_servo_plots, 12.0))
    return jobs


def write_plots(record: EvidenceRecord, folder: Path) -> list[Artifact]:
    """Write every figure the record supports into ``folder``; return their artifact entries."""
    return [artifact for job, _ in plot_jobs(record) for artifact in job(record, folder)]
