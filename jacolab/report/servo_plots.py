"""Closed-loop figures from a record's ``servo`` section alone (matplotlib Figure API); overlays.

Per record: commanded vs achieved tool speed; joint speeds against their limits with saturated
ticks hatched; sigma_min with the margin and the event ticks; distance from the line with the
deviation at the safety stop and at rest marked; velocity ellipse beside force ellipse at a
healthy and a near-singular tick, on one scale per column. Across records (one per controller):
:func:`plot_servo_overlay`, one panel per quantity. Nothing is recomputed from the simulator:
tool speeds are norms of the recorded twists, marker positions are the record's own values.

Every ``draw_*`` function returns the :class:`~matplotlib.figure.Figure` (tests read its axes);
``plot_*`` saves it. The figures must read in grayscale and at 100 dpi: lines differ by line style
and marker as well as colour, and each event tick has its own line style.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Ellipse
from matplotlib.ticker import MaxNLocator

from jacolab.formatting import number
from jacolab.record.models import Artifact, EvidenceRecord, ServoRecord
from jacolab.record.servo import ServoSection
from jacolab.report.figure_style import figure_title, new_figure, save_figure

DPI = 100
"""Servo figures are written at 100 dpi, the resolution they are checked at."""
SPEED_FLOOR_MPS = 1e-4
"""Tool speeds below this are drawn at it on the log axis (a stopped arm is 0 m/s)."""
SIGMA_FLOOR = 1e-6

CONTROLLER_STYLE: dict[str, dict[str, Any]] = {
    "pinv": {"color": "#c0392b", "linestyle": "-", "marker": "o"},
    "dls": {"color": "#1f5fa8", "linestyle": "--", "marker": "s"},
    "dls-adaptive": {"color": "#2e8b3a", "linestyle": "-.", "marker": "^"},
    "scale": {"color": "#7b3fa0", "linestyle": (0, (1, 1.5)), "marker": "D"},
}
"""Per controller: colour, line style and marker (each differs, so grayscale prints stay apart)."""
CONTROLLER_COLOR = {name: style["color"] for name, style in CONTROLLER_STYLE.items()}
JOINT_LINESTYLES: tuple[Any, ...] = ("-", "--", "-.", (0, (1, 1.5)), (0, (5, 1.5, 1, 1.5, 1, 1.5)),
                                     (0, (8, 2)))
JOINT_MARKERS = ("o", "s", "^", "D", "v", "P", "X")
EVENT_STYLE: dict[str, dict[str, Any]] = {
    "safety stop": {"color": "k", "linestyle": "--", "linewidth": 1.3},
    "at rest": {"color": "k", "linestyle": ":", "linewidth": 1.3},
    "DLS fallback": {"color": "#2e8b3a", "linestyle": "-.", "linewidth": 1.1},
    "halt (scale)": {"color": "#7b3fa0", "linestyle": (0, (4, 1, 1, 1)), "linewidth": 1.1},
}
STOP_MARKER: dict[str, Any] = {"marker": "X", "markersize": 9, "markerfacecolor": "w",
                               "markeredgecolor": "k", "markeredgewidth": 1.5,
                               "linestyle": "none", "zorder": 5}
REST_MARKER: dict[str, Any] = {"marker": "s", "markersize": 7, "markerfacecolor": "k",
                               "markeredgecolor": "k", "linestyle": "none", "zorder": 5}


def _servo(record: EvidenceRecord) -> ServoSection:
    if not isinstance(record, ServoRecord):
        raise ValueError(f"record {record.record_id} has no servo section")
    return record.servo


def _speed(twists: list[list[float]]) -> np.ndarray:
    return np.linalg.norm(np.array(twists)[:, :3], axis=1)


def _every(n_ticks: int, count: int = 14, offset: int = 0) -> tuple[int, int]:
    """matplotlib ``markevery`` for about ``count`` markers along ``n_ticks`` points."""
    step = max(1, n_ticks // count)
    return (offset * step // 4 % step, step)


def event_ticks(record: EvidenceRecord) -> dict[str, int]:
    """The marked ticks: safety stop, at rest (after it), DLS fallback, scale halt (if any)."""
    o = _servo(record).outcome
    stop = o.safety_stop
    ticks = {"safety stop": o.fault_tick,
             "at rest": stop.rest_tick if stop is not None else None,
             "DLS fallback": o.fallback_tick, "halt (scale)": o.halt_tick}
    return {name: tick for name, tick in ticks.items() if tick is not None}


def _mark_events(ax: Axes, record: EvidenceRecord, legend: bool = True) -> None:
    t = record.traces.t_s
    stop = _servo(record).outcome.safety_stop
    for name, tick in event_ticks(record).items():
        label = f"{name}, t = {t[tick]:.3f} s"
        if name == "safety stop" and stop is not None:
            label = f"safety stop ({stop.mode}),\nt = {t[tick]:.3f} s"
        ax.axvline(t[tick], label=label if legend else None, gid=f"event:{name}",
                   **EVENT_STYLE[name])


def _mm(metres: float, plus: bool = False) -> str:
    """A length in mm to 3 significant digits (0.24 mm and 141 mm alike)."""
    return number(metres * 1e3, 3, plus=plus)


def _legend(ax: Axes, **kw: Any) -> None:
    ax.legend(fontsize=8, framealpha=0.9, **kw)


def draw_speed(record: EvidenceRecord) -> Figure:
    """Commanded, achieved (J q_dot) and FK-differenced tool speed against time, log scale."""
    s = _servo(record)
    t = np.array(record.traces.t_s)
    fig = new_figure(8, 4.4, right_in=0.2)
    ax = fig.subplots()
    floor = SPEED_FLOOR_MPS
    ax.axhline(s.speed_mps, color="0.45", linestyle=(0, (1, 2)), linewidth=1.2,
               label=f"nominal task speed {s.speed_mps:g} m/s")
    ax.semilogy(t, np.maximum(_speed(s.trace.twist_cmd), floor), color="0.65", linewidth=3.5,
                solid_capstyle="butt", label="commanded (after scaling; 0 once stopped)",
                gid="commanded")
    ax.semilogy(t[1:], np.maximum(_speed(s.trace.twist_achieved)[1:], floor), color="k",
                linewidth=1.1, label="achieved, J(q) q_dot (measured)", gid="achieved")
    ax.semilogy(t[1:], np.maximum(_speed(s.trace.twist_fk)[1:], floor), linestyle="none",
                marker="o", markersize=4.5, markerfacecolor="none", markeredgecolor="#d35400",
                markevery=_every(len(t) - 1, 30), label="achieved, differenced FK (markers)",
                gid="fk")
    _mark_events(ax, record)
    ax.set_ylim(floor * 0.8, None)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(f"tool speed |v| [m/s] (log, floor {floor:g})")
    ax.set_title(f"{figure_title(record)}: {s.controller}, tool speed "
                 "(from tick 1; tick 0 at rest)", fontsize=10)
    ax.grid(alpha=0.3, which="both")
    _legend(ax, loc="lower left")
    return fig


def _joint_style(i: int, n_ticks: int) -> dict[str, Any]:
    return {"color": f"C{i % 10}", "linewidth": 1.2,
            "linestyle": JOINT_LINESTYLES[i % len(JOINT_LINESTYLES)],
            "marker": JOINT_MARKERS[i % len(JOINT_MARKERS)], "markersize": 4.5,
            "markevery": _every(n_ticks, 12, i)}


def stop_window(record: EvidenceRecord) -> tuple[int, int] | None:
    """Ticks of the zoom on the safety stop: 40 ms before it to 30 ms after rest (or the end)."""
    stop = _servo(record).outcome.safety_stop
    if stop is None:
        return None
    n = len(record.traces.t_s)
    dt = _servo(record).dt_s
    end = stop.rest_tick if stop.rest_tick is not None else n - 1
    return max(0, stop.tick - round(0.04 / dt)), min(n - 1, end + round(0.03 / dt))


def draw_joint_speeds(record: EvidenceRecord) -> Figure:
    """Top: largest commanded |q_dot_i| / limit before the clamp (log). Middle: every joint's
    measured |q_dot_i| / limit; saturated ticks hatched. Bottom (runs with a safety stop): the
    signed measured q_dot_i / limit around the stop, where the stop mode shows."""
    s = _servo(record)
    t = np.array(record.traces.t_s)
    limits = np.array(s.velocity_limit_rad_s)
    signed = np.array(s.trace.qd_measured_rad_s) / limits
    qd = np.abs(signed)
    cmd = (np.abs(np.array(s.trace.qd_cmd_rad_s)) / limits).max(axis=1)
    sat = np.array(s.trace.saturated).any(axis=1)
    window = stop_window(record)
    heights = [1, 1.8] + ([1.8] if window else [])
    fig = new_figure(9.6, 1.6 + 1.9 * sum(heights), right_in=2.0, top_in=0.45, hspace=0.25)
    axes = fig.subplots(len(heights), 1, gridspec_kw={"height_ratios": heights})
    ax_c, ax_m = axes[0], axes[1]
    ax_m.sharex(ax_c)
    ax_c.semilogy(t, np.maximum(cmd, 1e-3), color="k", linewidth=1.2,
                  label="max_i commanded\n|q_dot_i| / limit\n(before the clamp)", gid="commanded")
    for ax in (ax_c, ax_m):
        ax.axhline(1.0, color="k", linewidth=2.0, label="velocity limit" if ax is ax_m else None,
                   gid="limit")
        if sat.any():
            ax.fill_between(t, 0, 1, where=sat, transform=ax.get_xaxis_transform(),
                            facecolor="none", edgecolor="0.55", hatch="///", linewidth=0.0,
                            label="saturated\n(commanded > limit)" if ax is ax_m else None)
        _mark_events(ax, record, legend=ax is ax_m)
        ax.grid(alpha=0.3, which="both")
    ax_c.tick_params(labelbottom=False)
    ax_c.set_ylabel("commanded\n/ limit (log)")
    ax_c.set_ylim(1e-2, max(2.0, float(cmd.max()) * 2.0))
    for i, name in enumerate(record.robot.joint_names):
        ax_m.plot(t, qd[:, i], label=name, gid=f"joint:{name}", **_joint_style(i, len(t)))
    ax_m.set_ylim(0, 1.12)
    ax_m.set_xlabel("time [s]")
    ax_m.set_ylabel("measured |q_dot_i| / limit")
    ax_c.set_title(f"{figure_title(record)}: {s.controller}, joint speeds vs limits", fontsize=10)
    ax_c.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
    ax_m.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
    if window:
        ax_z = axes[2]
        lo, hi = window
        span = slice(lo, hi + 1)
        for i, name in enumerate(record.robot.joint_names):
            ax_z.plot(t[span], signed[span, i], gid=f"zoom:{name}",
                      **_joint_style(i, hi - lo + 1))
        ax_z.axhline(0.0, color="0.5", linewidth=0.8)
        _mark_events(ax_z, record, legend=False)
        ax_z.set_xlim(t[lo], t[hi])
        ax_z.set_ylim(-1.12, 1.12)
        ax_z.grid(alpha=0.3)
        stop = s.outcome.safety_stop
        mode = stop.mode if stop is not None else ""
        ax_z.set_title(f"around the safety stop ({mode} stop): signed q_dot_i / limit",
                       fontsize=9)
        ax_z.set_ylabel("measured q_dot_i / limit")
        ax_z.set_xlabel("time [s]")
    return fig


def draw_sigma(record: EvidenceRecord) -> Figure:
    """Controller sigma_min against time (log) with the adaptive margin, the event ticks and the
    near-singular tick the ellipse figure uses."""
    s = _servo(record)
    cfg = record.config.servo
    t = np.array(record.traces.t_s)
    sigma = np.maximum(s.trace.control_sigma_min, SIGMA_FLOOR)
    fig = new_figure(8, 4.2, right_in=0.2)
    ax = fig.subplots()
    ax.semilogy(t, sigma, color="k", linewidth=1.2,
                label=f"sigma_min ({s.control_kind}, as the controller saw it)", gid="sigma")
    if cfg is not None and s.controller == "dls-adaptive":
        ax.axhline(cfg.margin, color="#2e8b3a", linestyle="--", linewidth=1.0,
                   label=f"adaptive margin {cfg.margin:g}")
    near = s.ellipses[-1] if s.ellipses else None
    if near is not None:
        ax.plot(t[near.tick], sigma[near.tick], marker="D", markersize=7, markerfacecolor="w",
                markeredgecolor="k", linestyle="none", gid="near-singular", zorder=5,
                label=f"near-singular tick of the ellipse figure ({near.tick})")
    _mark_events(ax, record)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("sigma_min [task unit/s per rad/s]")
    ax.set_title(f"{figure_title(record)}: {s.controller}, sigma_min (floor {SIGMA_FLOOR:g})",
                 fontsize=10)
    ax.grid(alpha=0.3, which="both")
    _legend(ax, loc="lower left")
    return fig


def draw_deviation(record: EvidenceRecord) -> Figure:
    """Distance from the commanded line (deviation at the safety stop and at rest marked) and
    distance along it, against time."""
    s = _servo(record)
    t = np.array(record.traces.t_s)
    dev_mm = np.array(s.trace.line_deviation_m) * 1e3
    fig = new_figure(8, 5.8, right_in=0.2, hspace=0.1)
    ax_d, ax_a = fig.subplots(2, 1, sharex=True)
    ax_d.plot(t, dev_mm, color="#c0392b", linewidth=1.4,
              label="distance from the line (measured)", gid="deviation")
    stop = s.outcome.safety_stop
    if stop is not None:
        rest_tick = stop.rest_tick if stop.rest_tick is not None else len(t) - 1
        ax_d.plot(t[stop.tick], stop.deviation_at_stop_m * 1e3, gid="dev-at-stop",
                  label=f"at the stop: {_mm(stop.deviation_at_stop_m)} mm", **STOP_MARKER)
        rest_word = "at rest" if stop.at_rest else "at the end (not at rest)"
        ax_d.plot(t[rest_tick], stop.deviation_at_rest_m * 1e3, gid="dev-at-rest",
                  label=f"{rest_word}: {_mm(stop.deviation_at_rest_m)} mm "
                  f"({_mm(stop.deviation_after_stop_m, plus=True)} mm after the stop, "
                  f"{stop.mode})",
                  **REST_MARKER)
    _mark_events(ax_d, record, legend=False)
    ax_d.set_ylabel("distance from line [mm]")
    ax_d.grid(alpha=0.3)
    _legend(ax_d, loc="upper left")
    ax_a.plot(t, np.array(s.trace.line_along_m) * 1e3, color="#1f5fa8", linewidth=1.4,
              label="distance along the line (measured)", gid="along")
    ax_a.plot(t, t * s.speed_mps * 1e3, color="0.45", linestyle="--", linewidth=1.1,
              label=f"nominal: {s.speed_mps:g} m/s x t")
    _mark_events(ax_a, record)
    ax_a.set_ylabel("distance along line [mm]")
    ax_a.set_xlabel("time [s]")
    ax_a.grid(alpha=0.3)
    _legend(ax_a, loc="upper left")
    ax_d.set_title(f"{figure_title(record)}: {s.controller}, path deviation", fontsize=10)
    return fig


def ellipse_reach(record: EvidenceRecord) -> tuple[float, float]:
    """Half-widths of the velocity and force columns of the ellipse figure: 1.15 x the largest
    semi-axis over every ellipse of the record (one scale per column)."""
    ellipses = _servo(record).ellipses
    vel = max(max(e.velocity_semi_axes_mps) for e in ellipses)
    force = max(max(e.force_semi_axes_n) for e in ellipses)
    return 1.15 * vel, 1.15 * force


def draw_dual_ellipses(record: EvidenceRecord) -> Figure:
    """Velocity ellipse (left column) and force ellipse (right column), largest and smallest
    axes, at each stored tick (rows); each column on one scale, so rows compare by eye."""
    s = _servo(record)
    n = len(s.ellipses)
    fig = new_figure(9.0, 1.5 + 4.1 * n, left_in=0.85, top_in=1.3, bottom_in=0.55,
                     wspace=0.3, hspace=0.55)
    axes = fig.subplots(n, 2, squeeze=False)
    reach = ellipse_reach(record)
    for r, (row, e) in enumerate(zip(axes, s.ellipses, strict=True)):
        for c, (ax, semi, unit, what, color) in enumerate((
            (row[0], e.velocity_semi_axes_mps, "m/s per rad/s", "velocity", "#1f5fa8"),
            (row[1], e.force_semi_axes_n, "N per N m", "force", "#d35400"),
        )):
            a, b = semi[0], semi[-1]
            lim = reach[c]
            ax.add_patch(Ellipse((0, 0), 2 * a, 2 * b, facecolor=color, alpha=0.35,
                                 edgecolor="k", linewidth=1.2, hatch="//" if c else "..",
                                 gid=f"ellipse:{what}:{r}"))
            ax.plot([0, a], [0, 0], color="k", linewidth=1.4)
            ax.plot([0, 0], [0, b], color="k", linewidth=1.4, linestyle="--")
            ax.text(0.03, 0.97, f"along u_1: {a:.3g}\nalong u_min: {b:.3g}",
                    transform=ax.transAxes, va="top", fontsize=8,
                    bbox={"facecolor": "w", "edgecolor": "0.7", "alpha": 0.9})
            ax.set_xlim(-lim, lim)
            ax.set_ylim(-lim, lim)
            ax.set_aspect("equal")
            ax.xaxis.set_major_locator(MaxNLocator(5, symmetric=True))
            ax.yaxis.set_major_locator(MaxNLocator(5, symmetric=True))
            ax.tick_params(labelsize=8)
            ax.grid(alpha=0.3)
            ax.set_xlabel(f"along u_1 [{unit}]", fontsize=9)
            ax.set_ylabel(f"along u_min [{unit}]", fontsize=9)
            ax.set_title(f"{what}, tick {e.tick} (elbow {e.elbow_deg:.3g} deg)", fontsize=9)
        row[0].annotate(e.label, (0.5, 1.13), xycoords=(fig.transFigure, row[0].transAxes),
                        ha="center", va="bottom", fontsize=9, fontweight="bold")
    fig.suptitle(f"{figure_title(record)}: {s.controller}, velocity vs force ellipse of the linear "
                 "block,\n|q_dot| <= 1 rad/s and |tau| <= 1 N m; one scale per column", fontsize=10,
                 y=1 - 0.12 / fig.get_figheight(), va="top")
    return fig


def plot_speed(record: EvidenceRecord, folder: Path) -> Artifact:
    """Save :func:`draw_speed` as ``servo_speed.png``."""
    return save_figure(draw_speed(record), folder, "servo_speed.png",
                 "commanded vs achieved tool speed", dpi=DPI)


def plot_joint_speeds(record: EvidenceRecord, folder: Path) -> Artifact:
    """Save :func:`draw_joint_speeds` as ``servo_joint_speeds.png``."""
    return save_figure(draw_joint_speeds(record), folder, "servo_joint_speeds.png",
                 "joint speeds against their limits", dpi=DPI)


def plot_sigma(record: EvidenceRecord, folder: Path) -> Artifact:
    """Save :func:`draw_sigma` as ``servo_sigma.png``."""
    return save_figure(draw_sigma(record), folder, "servo_sigma.png",
                 "sigma_min with margin and event ticks", dpi=DPI)


def plot_deviation(record: EvidenceRecord, folder: Path) -> Artifact:
    """Save :func:`draw_deviation` as ``servo_path.png``."""
    return save_figure(draw_deviation(record), folder, "servo_path.png",
                 "distance from and along the commanded line; deviation at stop and at rest",
                 dpi=DPI)


def plot_dual_ellipses(record: EvidenceRecord, folder: Path) -> Artifact:
    """Save :func:`draw_dual_ellipses` as ``servo_dual_ellipses.png``."""
    return save_figure(draw_dual_ellipses(record), folder, "servo_dual_ellipses.png",
                 "velocity ellipse beside force ellipse at a healthy and a near-singular tick",
                 dpi=DPI)


def write_servo_plots(record: EvidenceRecord, folder: Path) -> list[Artifact]:
    """Every closed-loop figure for one record."""
    return [plot_speed(record, folder), plot_joint_speeds(record, folder),
            plot_sigma(record, folder), plot_deviation(record, folder),
            plot_dual_ellipses(record, folder)]


def _overlay_style(record: EvidenceRecord, i: int, labelled: bool) -> dict[str, Any]:
    s = _servo(record)
    if not labelled and s.controller in CONTROLLER_STYLE:
        return dict(CONTROLLER_STYLE[s.controller])
    return {"color": f"C{i % 10}", "linestyle": JOINT_LINESTYLES[i % len(JOINT_LINESTYLES)],
            "marker": JOINT_MARKERS[i % len(JOINT_MARKERS)]}


def draw_servo_overlay(
    records: Sequence[EvidenceRecord], labels: Sequence[str] | None = None
) -> Figure:
    """One figure, one panel per quantity (tool speed, largest joint speed / limit, sigma_min,
    distance from the line), one line per record; a safety stop is an X on the record's line,
    the tick it came to rest a filled square."""
    fig = new_figure(8.5, 11, top_in=0.55, hspace=0.12)
    axes = fig.subplots(4, 1, sharex=True)
    for i, record in enumerate(records):
        s = _servo(record)
        t = np.array(record.traces.t_s)
        style = _overlay_style(record, i, labels is not None)
        ratio = np.abs(np.array(s.trace.qd_measured_rad_s)) / np.array(s.velocity_limit_rad_s)
        name = s.controller if labels is None else labels[i]
        stop = s.outcome.safety_stop
        label = name + ("" if stop is None else f" (safety stop, {stop.mode})")
        series = (np.maximum(_speed(s.trace.twist_achieved), SPEED_FLOOR_MPS),
                  ratio.max(axis=1), np.maximum(s.trace.control_sigma_min, SIGMA_FLOOR),
                  np.array(s.trace.line_deviation_m) * 1e3)
        for p, (ax, y) in enumerate(zip(axes, series, strict=True)):
            first_tick = 1 if p == 0 else 0  # tick 0: the arm at rest, 0 m/s
            ax.plot(t[first_tick:], y[first_tick:], linewidth=1.4, markersize=5,
                    markevery=_every(len(t), 10, i), markerfacecolor="w",
                    label=label if p == 0 else None,
                    gid=f"record:{i}:{p}", **style)
            if stop is not None:
                ax.plot(t[stop.tick], y[stop.tick], gid=f"stop:{i}:{p}", **STOP_MARKER)
                if stop.rest_tick is not None:
                    ax.plot(t[stop.rest_tick], y[stop.rest_tick], gid=f"rest:{i}:{p}",
                            **REST_MARKER)
    first = _servo(records[0])
    axes[0].set_yscale("log")
    axes[0].axhline(first.speed_mps, color="0.45", linestyle=(0, (1, 2)), linewidth=1.2)
    axes[0].set_ylabel(f"achieved tool speed [m/s]\n(log, floor {SPEED_FLOOR_MPS:g})")
    axes[1].axhline(1.0, color="k", linewidth=1.6)
    axes[1].set_ylabel("max_i |q_dot_i| / limit\n(measured)")
    axes[2].set_yscale("log")
    axes[2].set_ylabel(f"sigma_min ({first.control_kind})\n(log, floor {SIGMA_FLOOR:g})")
    axes[3].set_ylabel("distance from line [mm]")
    axes[3].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(alpha=0.3, which="both")
        ax.tick_params(labelsize=9)
    handles, names = axes[0].get_legend_handles_labels()
    handles += [Line2D([], [], color="0.45", linestyle=(0, (1, 2))),
                Line2D([], [], color="k", linewidth=1.6), Line2D([], [], **STOP_MARKER),
                Line2D([], [], **REST_MARKER)]
    names += [f"nominal {first.speed_mps:g} m/s (top)", "velocity limit (2nd panel)",
              "safety stop tick", "at rest after the stop"]
    axes[0].legend(handles, names, fontsize=8, loc="lower left", ncol=2, framealpha=0.9)
    axes[0].set_title(f"{figure_title(records[0])}: controllers compared (tool speed from tick 1)",
                      fontsize=10)
    return fig


def draw_stop_comparison(records: Sequence[EvidenceRecord]) -> Figure:
    """The same run stopped in different modes, side by side (one column per record, each with a
    safety stop): signed measured ``q_dot_i / limit`` around the stop (top) and the distance from
    the line with its value at the stop and at rest (bottom); each row on one scale."""
    stops = [_servo(r).outcome.safety_stop for r in records]
    if not records or any(st is None for st in stops):
        raise ValueError("draw_stop_comparison needs records that each have a safety stop")
    n = len(records)
    fig = new_figure(4.6 * n + 1.9, 7.0, right_in=1.95, top_in=0.7, hspace=0.3, wspace=0.12)
    axes = fig.subplots(2, n, squeeze=False, sharey="row")
    windows = [stop_window(r) for r in records]
    lo = min(w[0] for w in windows if w is not None)
    hi = max(w[1] for w in windows if w is not None)
    for c, (record, stop) in enumerate(zip(records, stops, strict=True)):
        assert stop is not None
        s = _servo(record)
        t = np.array(record.traces.t_s)
        span = slice(lo, hi + 1)
        signed = np.array(s.trace.qd_measured_rad_s) / np.array(s.velocity_limit_rad_s)
        ax_q, ax_d = axes[0][c], axes[1][c]
        for i, name in enumerate(record.robot.joint_names):
            ax_q.plot(t[span], signed[span, i], label=name, gid=f"joint:{c}:{name}",
                      **_joint_style(i, hi - lo + 1))
        ax_q.axhline(0.0, color="0.5", linewidth=0.8)
        dev_mm = np.array(s.trace.line_deviation_m) * 1e3
        ax_d.plot(t[span], dev_mm[span], color="#c0392b", linewidth=1.4,
                  label="distance from the line", gid=f"deviation:{c}")
        rest = stop.rest_tick if stop.rest_tick is not None else len(t) - 1
        ax_d.plot(t[stop.tick], stop.deviation_at_stop_m * 1e3, gid=f"dev-at-stop:{c}",
                  label="at the stop", **STOP_MARKER)
        ax_d.plot(t[rest], stop.deviation_at_rest_m * 1e3, gid=f"dev-at-rest:{c}",
                  label="at rest", **REST_MARKER)
        ax_d.text(0.98, 0.04, f"at stop {_mm(stop.deviation_at_stop_m)} mm\n"
                  f"at rest {_mm(stop.deviation_at_rest_m)} mm\n"
                  f"added {_mm(stop.deviation_after_stop_m, plus=True)} mm in "
                  f"{number(stop.stopping_time_s, 3, 'f')} s",
                  transform=ax_d.transAxes, ha="right", va="bottom", fontsize=8,
                  bbox={"facecolor": "w", "edgecolor": "0.7", "alpha": 0.9})
        for ax in (ax_q, ax_d):
            _mark_events(ax, record, legend=ax is ax_d and c == n - 1)
            ax.set_xlim(t[lo], t[hi])
            ax.grid(alpha=0.3)
            ax.tick_params(labelsize=8)
            ax.xaxis.set_major_locator(MaxNLocator(5))
        cos = number(stop.min_direction_cos, 4, "f")
        ax_q.set_title(f"{stop.mode} stop: min cos(q_dot, q_dot at stop) {cos}", fontsize=9)
        ax_d.set_xlabel("time [s]")
    axes[0][0].set_ylabel("measured q_dot_i / limit")
    axes[1][0].set_ylabel("distance from line [mm]")
    axes[0][-1].legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0)
    axes[1][-1].legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0)
    s0 = _servo(records[0])
    fig.suptitle(f"{figure_title(records[0])}: {s0.controller}, the same run stopped "
                 + " vs ".join(st.mode for st in stops if st is not None), fontsize=10)
    return fig


def plot_stop_comparison(records: Sequence[EvidenceRecord], path: Path) -> Path:
    """Save :func:`draw_stop_comparison` to ``path`` at 100 dpi."""
    fig = draw_stop_comparison(records)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI)
    return path


def plot_servo_overlay(
    records: Sequence[EvidenceRecord], path: Path, labels: Sequence[str] | None = None
) -> Path:
    """Save :func:`draw_servo_overlay` to ``path`` at 100 dpi (lines labelled by controller, or by
    ``labels``; styled by controller unless labels are given)."""
    fig = draw_servo_overlay(records, labels)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI)
    return path

