"""Closed-loop figures from a record's ``servo`` section alone (matplotlib Figure API); overlays.

Per record: commanded vs achieved tool speed; joint speeds against their limits with saturated
ticks shaded; sigma_min with the margin and the fallback / stop ticks; distance from the line;
velocity ellipse beside force ellipse at a healthy and a near-singular tick. Across records (one
per controller): :func:`plot_overlay`, one panel per quantity. Nothing is recomputed from the
simulator: tool speeds are norms of the recorded twists.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.patches import Ellipse

from jacolab.record.models import Artifact, EvidenceRecord
from jacolab.record.servo import ServoSection
from jacolab.report.plots import _save, _title, new_figure

CONTROLLER_COLOR = {"pinv": "tab:red", "dls": "tab:blue", "dls-adaptive": "tab:green",
                    "scale": "tab:purple"}


def _servo(record: EvidenceRecord) -> ServoSection:
    if record.servo is None:
        raise ValueError(f"record {record.record_id} has no servo section")
    return record.servo


def _speed(twists: list[list[float]]) -> np.ndarray:
    return np.linalg.norm(np.array(twists)[:, :3], axis=1)


def _mark_stops(ax: Axes, record: EvidenceRecord) -> None:
    s = _servo(record)
    o = s.outcome
    t = record.traces.t_s
    for tick, label, color in ((o.fault_tick, "safety stop", "k"),
                               (o.fallback_tick, "DLS fallback", "tab:green"),
                               (o.halt_tick, "halt (scale)", "tab:purple")):
        if tick is not None:
            ax.axvline(t[tick], color=color, linestyle=":", linewidth=1.0, label=label)


def plot_speed(record: EvidenceRecord, folder: Path) -> Artifact:
    """Commanded, achieved (J q_dot) and FK-differenced tool speed against time."""
    s = _servo(record)
    t = np.array(record.traces.t_s)
    fig = new_figure(8, 4)
    ax = fig.subplots()
    ax.axhline(s.speed_mps, color="0.6", linestyle="--", linewidth=0.8, label="nominal task speed")
    ax.plot(t, _speed(s.trace.twist_cmd), color="k", label="commanded (after scaling/halt)")
    ax.plot(t, _speed(s.trace.twist_achieved), color="tab:blue", label="achieved, J(q) q_dot")
    ax.plot(t, _speed(s.trace.twist_fk), color="tab:orange", alpha=0.6, linewidth=0.8,
            label="achieved, differenced FK")
    _mark_stops(ax, record)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("tool speed |v| [m/s]")
    ax.set_title(f"{_title(record)}: {s.controller}, commanded vs achieved tool speed")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, folder, "servo_speed.png", "commanded vs achieved tool speed")


def plot_joint_speeds(record: EvidenceRecord, folder: Path) -> Artifact:
    """|q_dot| / limit per joint (measured), the limit at 1, saturated ticks shaded."""
    s = _servo(record)
    t = np.array(record.traces.t_s)
    qd = np.abs(np.array(s.trace.qd_measured_rad_s)) / np.array(s.velocity_limit_rad_s)
    cmd = np.abs(np.array(s.trace.qd_cmd_rad_s)) / np.array(s.velocity_limit_rad_s)
    sat = np.array(s.trace.saturated).any(axis=1)
    fig = new_figure(8, 4.5)
    ax = fig.subplots()
    for i, name in enumerate(record.robot.joint_names):
        ax.plot(t, qd[:, i], linewidth=1.0, label=name)
    ax.plot(t, cmd.max(axis=1), color="k", linestyle="--", linewidth=0.7,
            label="max commanded (before clamp)")
    ax.axhline(1.0, color="k", linewidth=1.6, label="velocity limit")
    if sat.any():
        ax.fill_between(t, 0, 1, where=sat, transform=ax.get_xaxis_transform(),
                        color="tab:red", alpha=0.15, label="saturated (commanded > limit)")
    _mark_stops(ax, record)
    top = max(1.2, float(min(cmd.max(), 5.0)) * 1.05)
    ax.set_ylim(0, top)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("|q_dot| / limit (measured)")
    ax.set_title(f"{_title(record)}: {s.controller}, joint speeds vs limits (clipped at {top:.2g})")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    return _save(fig, folder, "servo_joint_speeds.png", "joint speeds against their limits")


def plot_sigma(record: EvidenceRecord, folder: Path) -> Artifact:
    """Controller sigma_min against time with the adaptive margin and the event ticks."""
    s = _servo(record)
    cfg = record.config.servo
    t = np.array(record.traces.t_s)
    fig = new_figure(8, 4)
    ax = fig.subplots()
    ax.semilogy(t, np.maximum(s.trace.control_sigma_min, 1e-6), color="k",
                label=f"sigma_min ({s.control_kind}, as the controller saw it)")
    if cfg is not None:
        ax.axhline(cfg.margin, color="tab:green", linestyle="--", linewidth=0.8,
                   label=f"margin {cfg.margin:g}")
    _mark_stops(ax, record)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("sigma_min [task unit/s per rad/s]")
    ax.set_title(f"{_title(record)}: {s.controller}, sigma_min (floored at 1e-6)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    return _save(fig, folder, "servo_sigma.png", "sigma_min with margin and fallback tick")


def plot_deviation(record: EvidenceRecord, folder: Path) -> Artifact:
    """Distance from the commanded line, and distance along it, against time."""
    s = _servo(record)
    t = np.array(record.traces.t_s)
    fig = new_figure(8, 5.5, hspace=0.1)
    ax_d, ax_a = fig.subplots(2, 1, sharex=True)
    ax_d.plot(t, np.array(s.trace.line_deviation_m) * 1e3, color="tab:red")
    ax_d.set_ylabel("distance from line [mm]")
    _mark_stops(ax_d, record)
    if ax_d.get_legend_handles_labels()[0]:
        ax_d.legend(fontsize=8)
    ax_d.grid(alpha=0.3)
    ax_a.plot(t, np.array(s.trace.line_along_m) * 1e3, color="tab:blue")
    ax_a.plot(t, t * s.speed_mps * 1e3, color="0.6", linestyle="--", label="nominal")
    ax_a.set_ylabel("distance along line [mm]")
    ax_a.set_xlabel("time [s]")
    ax_a.legend(fontsize=8)
    ax_a.grid(alpha=0.3)
    ax_d.set_title(f"{_title(record)}: {s.controller}, path deviation")
    return _save(fig, folder, "servo_path.png", "distance from and along the commanded line")


def plot_dual_ellipses(record: EvidenceRecord, folder: Path) -> Artifact:
    """Velocity ellipse (left) and force ellipse (right), largest and smallest axes, per tick."""
    s = _servo(record)
    n = len(s.ellipses)
    fig = new_figure(9.5, 4.8 * n, left_in=0.8, top_in=0.85, bottom_in=0.55, wspace=0.35,
                     hspace=0.45)
    axes = fig.subplots(n, 2, squeeze=False)
    for row, e in zip(axes, s.ellipses, strict=True):
        for ax, axes_len, unit, color in (
            (row[0], e.velocity_semi_axes_mps, "m/s per rad/s", "tab:blue"),
            (row[1], e.force_semi_axes_n, "N per N m", "tab:orange"),
        ):
            a, b = axes_len[0], axes_len[-1]
            reach = max(a, b) * 1.15
            ax.add_patch(Ellipse((0, 0), 2 * a, 2 * b, facecolor=color, alpha=0.25,
                                 edgecolor=color))
            ax.set_xlim(-reach, reach)
            ax.set_ylim(-reach, reach)
            ax.set_aspect("equal")
            ax.grid(alpha=0.3)
            ax.set_xlabel(f"along u_1 [{unit}]")
            ax.set_ylabel(f"along u_min [{unit}]")
            what = "velocity" if color == "tab:blue" else "force"
            ax.set_title(f"{what}: {e.label}\ntick {e.tick}, elbow {e.elbow_deg:.3g} deg; "
                         f"axes {a:.3g}, {b:.3g}", fontsize=8)
    fig.suptitle(f"{_title(record)}: velocity vs force ellipse (linear block, unit joint norm)")
    return _save(fig, folder, "servo_dual_ellipses.png",
                 "velocity ellipse beside force ellipse at a healthy and a near-singular tick")


def write_servo_plots(record: EvidenceRecord, folder: Path) -> list[Artifact]:
    """Every closed-loop figure for one record."""
    return [plot_speed(record, folder), plot_joint_speeds(record, folder),
            plot_sigma(record, folder), plot_deviation(record, folder),
            plot_dual_ellipses(record, folder)]


def plot_overlay(
    records: Sequence[EvidenceRecord], path: Path, labels: Sequence[str] | None = None
) -> Path:
    """One figure, one panel per quantity, one line per record (labelled by controller, or by
    ``labels``; coloured by controller unless labels are given)."""
    fig = new_figure(8.5, 11, hspace=0.12)
    axes = fig.subplots(4, 1, sharex=True)
    for i, record in enumerate(records):
        s = _servo(record)
        t = np.array(record.traces.t_s)
        color = CONTROLLER_COLOR.get(s.controller) if labels is None else f"C{i % 10}"
        ratio = np.abs(np.array(s.trace.qd_measured_rad_s)) / np.array(s.velocity_limit_rad_s)
        name = s.controller if labels is None else labels[i]
        label = name + (" (safety stop)" if s.outcome.faulted else "")
        axes[0].plot(t, _speed(s.trace.twist_achieved), color=color, label=label)
        axes[1].plot(t, ratio.max(axis=1), color=color, label=label)
        axes[2].semilogy(t, np.maximum(s.trace.control_sigma_min, 1e-6), color=color, label=label)
        axes[3].plot(t, np.array(s.trace.line_deviation_m) * 1e3, color=color, label=label)
        if s.outcome.fault_tick is not None:
            for ax in axes:
                ax.axvline(t[s.outcome.fault_tick], color=color, linestyle=":", linewidth=0.8)
    first = records[0]
    axes[0].axhline(_servo(first).speed_mps, color="0.6", linestyle="--", linewidth=0.8)
    axes[0].set_ylabel("achieved tool speed [m/s]")
    axes[1].axhline(1.0, color="k", linewidth=0.8)
    axes[1].set_ylabel("max_i |q_dot_i| / limit")
    axes[2].set_ylabel("sigma_min (full)")
    axes[3].set_ylabel("distance from line [mm]")
    axes[3].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(alpha=0.3, which="both")
    axes[0].legend(fontsize=8)
    axes[0].set_title(f"{_title(first)}: controllers compared (dotted: safety stop)")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    return path
