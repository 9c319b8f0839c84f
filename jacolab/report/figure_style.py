"""The shared look of jacolab's figures: styles, fixed-margin figures, titles, units, log axes.

Figures are built with :class:`matplotlib.figure.Figure` directly (importing ``pyplot`` costs
about a tenth of a run and keeps a global figure registry) and laid out with fixed margins given
in inches (:func:`new_figure`) instead of ``bbox_inches="tight"``, which draws every figure twice;
legends sit at fixed places (``loc="best"`` scans every point). :func:`save_figure` writes one
and returns its :class:`~jacolab.record.models.Artifact` entry (relative path and SHA-256).

sigma_min, w and kappa are drawn on log scales (:func:`log_y`) whose floor (ceiling for kappa) is
clipped a fixed number of decades (:data:`SIGMA_DECADES`, :data:`SPAN_DECADES`) from the
thresholds, so the threshold band stays readable.
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib import rc_context
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import FixedFormatter, FixedLocator, FuncFormatter, LogLocator, NullLocator
from numpy.typing import NDArray

from jacolab.files import file_sha256
from jacolab.record.models import Artifact, EvidenceRecord, Kind
from jacolab.record.units import row_is_linear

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

PNG_COMPRESS_LEVEL = 3
"""zlib level of the figures' PNG files. Measured on lab-ur5's figures: level 3 encodes in about
half the time of Pillow's default 6 (25 vs 43 ms for velocity_ellipse.png), the files stay
within 5% of their size at level 6 (velocity_ellipse 140 vs 146 KB, kappa 53 vs 51 KB), and the
decoded pixels are identical."""

TEXT_HINTING = "no_hinting"
"""FreeType hinting of the figures' text (matplotlib's ``text.hinting``) while they are drawn.
matplotlib 3.11 draws text glyph by glyph and sets the font size before each glyph; with the
default (the font's own TrueType hinting, ``"default"``) every size change re-runs DejaVu Sans's
hinting program, and laying text out runs each glyph's. Unhinted, measured on lab-ur5's four
figures (six interleaved fresh processes each, CPU time): 1.13 -> 0.94 s, a sixth of their
drawing cost; text is laid out and rasterised at about half the cost per character. The text,
its place and its size are the same; glyph edges are anti-aliased at their exact outline
instead of snapped to the pixel grid (a difference seen only when zoomed in; PNG files about 12%
larger)."""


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


PIN_RTOL = 1e-6
"""Relative tolerance (of the axis span) within which :func:`pin_drawn_ticks` keeps a tick
beyond the view limits. matplotlib draws the ticks within 1e-10 of the span; the wider margin
keeps every one it draws (one more kept is filtered out again by matplotlib)."""


def pin_drawn_ticks(fig: Figure) -> None:
    """Give each axis of ``fig`` only the major ticks matplotlib will draw, with the labels it
    would give them, just before the figure is saved (limits final).

    A locator returns ticks beyond the view limits too (``LogLocator`` a decade each side,
    ``MaxNLocator(symmetric=True)`` a step each side: 28 of the 174 ticks of lab-ur5's four
    figures), and matplotlib builds a :class:`~matplotlib.axis.Tick` (three lines, two texts)
    for each before dropping it: about 1 ms of CPU apiece (callgrind, lab-ur5's four figures
    in one fresh process: 5.672 -> 5.572 G instructions, -1.75%). Here the locator's ticks
    inside the view (within :data:`PIN_RTOL` of the span, in the axis's scale) become a
    :class:`~matplotlib.ticker.FixedLocator`, and their labels, formatted by the axis's own
    formatter over *all* the locator's ticks as matplotlib does (a formatter may look at its
    neighbours), a :class:`~matplotlib.ticker.FixedFormatter`: the same ticks and labels drawn
    at the same places. An axis is left as it is when nothing lies outside, when its formatter
    writes an offset or a scale (``1e-5`` in the corner: a fixed formatter writes none), on
    axes other than matplotlib's plain ones (polar, 3d) and on an aspect that moves the
    limits at draw time (``adjustable="datalim"``)."""
    for ax in fig.axes:
        if ax.name != "rectilinear" or (ax.get_aspect() != "auto"
                                        and ax.get_adjustable() == "datalim"):
            continue
        for axis in (ax.xaxis, ax.yaxis):
            _pin_axis_ticks(axis)


def _pin_axis_ticks(axis: Any) -> None:
    locator = axis.get_major_locator()
    if isinstance(locator, (NullLocator, FixedLocator)):
        return
    locs = np.asarray(axis.get_majorticklocs(), dtype=np.float64)
    low, high = sorted(axis.get_view_interval())
    scale = axis.get_transform()
    with np.errstate(all="ignore"):
        ends = scale.transform(np.array([low, high]))
        at = scale.transform(locs)
    margin = abs(ends[1] - ends[0]) * PIN_RTOL
    inside = (at >= min(ends) - margin) & (at <= max(ends) + margin)
    if inside.all() or not np.isfinite(ends).all():
        return
    formatter = axis.get_major_formatter()
    labels = formatter.format_ticks(locs)
    if formatter.get_offset():
        return
    axis.set_major_locator(FixedLocator(locs[inside]))
    axis.set_major_formatter(FixedFormatter([lab for lab, i in zip(labels, inside, strict=True)
                                             if i]))


def save_figure(fig: Figure, folder: Path, name: str, description: str,
                dpi: int = 110) -> Artifact:
    """Write ``fig`` as ``folder/name`` and return its artifact entry (PNG at zlib level
    :data:`PNG_COMPRESS_LEVEL`: the same pixels as matplotlib's default level 6), its text
    unhinted (:data:`TEXT_HINTING`), only the ticks it draws built (:func:`pin_drawn_ticks`)."""
    path = folder / name
    pin_drawn_ticks(fig)
    with rc_context({"text.hinting": TEXT_HINTING}):
        fig.savefig(path, dpi=dpi, pil_kwargs={"compress_level": PNG_COMPRESS_LEVEL})
    return Artifact(name=name.removesuffix(".png"), path=name, sha256=file_sha256(path),
                    description=description)

def figure_title(record: EvidenceRecord) -> str:
    """``lab (robot, tool link)``: how every figure's title names its record."""
    return f"{record.lab} ({record.robot.name}, tool {record.robot.tool_link})"

# --- units ----------------------------------------------------------------------------------------

def kind_label(record: EvidenceRecord, kind: Kind) -> str:
    """``full 6xN``, ``position 3xN``, or the monitored rows (``--rows``) of the kind."""
    rows = record.traces.kinds[kind].rows
    names = record.metrics.row_order.get(kind, [])
    if kind == "full" and rows != 6:
        return f"full rows {','.join(names)} ({rows}xN)"
    return f"{kind} {rows}xN"


def units_footnote(record: EvidenceRecord) -> str | None:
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

# --- small print and log axes --------------------------------------------------------------------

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
