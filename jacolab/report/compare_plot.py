"""``jacolab compare --plot``: sigma_min and w against the elbow angle for every record compared.

Two panels (sigma_min on top, w below, log scales), one line per record and Jacobian kind, the
elbow axis in the first record's sweep direction (as in the run figures); each threshold value
is one labelled line (which records use it), each crossing a marker labelled with its angle.
The legend, below the panels, names each record by id and by the config fields in which it
differs from the others (robot, thresholds, elbow range, kind ...). Reads records only
(matplotlib Figure API, fixed margins).
"""

from __future__ import annotations

import os
import textwrap
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from jacolab.errors import OutputError
from jacolab.record.io import LoadedRecord
from jacolab.record.units import sigma_unit, w_unit
from jacolab.report.figure_style import (
    SIGMA_DECADES,
    SPAN_DECADES,
    kind_label,
    log_limits,
    log_y,
    new_figure,
)
from jacolab.report.sweep_axes import (
    LabelPlacer,
    RankLabel,
    SweepAxis,
    mark_crossings,
    mark_rank_loss,
    place_rank_label,
    threshold_lines,
)

LINESTYLE = {"full": "-", "position": ":"}
#: One colour per record (none of the threshold colours, so lines and thresholds stay apart).
RECORD_COLORS = ("tab:blue", "tab:red", "k", "tab:pink", "tab:gray", "navy")
SHOWN_FIELDS = ("lab", "robot", "jacobian", "thresholds", "elbow_from_deg", "elbow_to_deg",
                "profile", "rate_hz", "duration_s", "seed", "task_speed_mps", "tool_link",
                "elbow_joint", "posture_rad", "controller", "damping", "margin", "damping_max",
                "control_jacobian", "safety_window_s", "encoder_noise_rad", "latency_ticks",
                "velocity_limit_scale")


def _shown_config(record: LoadedRecord) -> dict[str, Any]:
    """The record's config, with the closed-loop settings (and perturbations) lifted to the top."""
    config = {"lab": record.record.lab, **record.record.config.model_dump(mode="json")}
    servo = config.pop("servo", None) or {}
    return {**config, **servo.pop("perturb", {}), **servo}


def what_differs(records: Sequence[LoadedRecord]) -> list[str]:
    """Per record, ``field=value`` for the config fields that are not the same in all records."""
    configs = [_shown_config(r) for r in records]
    varying = [k for k in SHOWN_FIELDS if len({repr(c.get(k)) for c in configs}) > 1]
    out = []
    for c in configs:
        parts = []
        for k in varying:
            v = c.get(k)
            if k == "thresholds" and isinstance(v, list):
                shown = ",".join(f"{x:g}" for x in v)
            elif isinstance(v, dict):
                shown = "custom"
            else:
                shown = f"{v:g}" if isinstance(v, float) else str(v)
            parts.append(f"{k}={shown}")
        out.append(", ".join(parts) if parts else "same config")
    return out


def plot_overlays(records: Sequence[LoadedRecord], path: Path) -> list[Path]:
    """Write the sigma_min / w overlay to ``path``; when every record is closed-loop, also one
    panel per servo quantity (tool speed, joint speed / limit, sigma_min, path deviation) to
    ``<stem>-servo<suffix>``. Return the paths written."""
    from jacolab.record.models import ServoRecord

    written = [plot_compare_overlay(records, path)]
    if records and all(isinstance(r.record, ServoRecord) for r in records):
        from jacolab.report.servo_plots import plot_servo_overlay

        servo_path = Path(path).with_name(f"{Path(path).stem}-servo{Path(path).suffix}")
        labels = [f"{r.record_id} ({d})" for r, d in zip(records, what_differs(records),
                                                          strict=True)]
        try:
            written.append(plot_servo_overlay([r.record for r in records], servo_path, labels))
        except OSError as exc:
            raise OutputError(f"Cannot write the plot {servo_path}: {exc.strerror}.") from None
    return written


PLOT_FORMATS = ("png", "svg", "pdf")


def check_plot_target(path: Path) -> Path:
    """``path`` if a figure can be written there: a ``.png``/``.svg``/``.pdf`` name that is not a
    folder, device or FIFO (``/dev/full`` would swallow the figure), in a folder that is or can
    be made. Raises :class:`~jacolab.errors.OutputError` otherwise, before anything is drawn."""
    path = Path(path)
    fmt = path.suffix.lower().lstrip(".")
    if path.is_dir() or fmt not in PLOT_FORMATS:
        raise OutputError(
            f"--plot {path}: give a file name ending in {', '.join('.' + f for f in PLOT_FORMATS)}"
            + (" (it is a folder)." if path.is_dir() else f" (got {path.suffix or 'no suffix'}).")
        )
    if path.exists() and not path.is_file():
        raise OutputError(f"--plot {path} exists and is not a regular file (a device or FIFO); "
                          "give a file name.")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"Cannot write the plot {path}: {exc.strerror} ({exc.filename}).") \
            from None
    if not os.access(path.parent, os.W_OK):
        raise OutputError(f"Cannot write the plot {path}: its folder is not writable.")
    return path


def overlay_axis(records: Sequence[LoadedRecord]) -> tuple[tuple[float, float], str]:
    """(left, right) x limits spanning every record's elbow range, in the direction the first
    record whose elbow moves one way sweeps (its first tick's side on the left), and the axis
    label saying so; increasing, and said so, when every elbow turns back (recorded motions)."""
    lo = min(min(r.record.traces.elbow_deg) for r in records)
    hi = max(max(r.record.traces.elbow_deg) for r in records)
    one_way = next((r for r in records if _one_way(r.record.traces.elbow_deg)), None)
    if one_way is None:
        return (lo, hi), "elbow angle [deg] (every elbow here turns back: no sweep direction)"
    first = one_way.record.traces.elbow_deg
    lim = (hi, lo) if first[0] > first[-1] else (lo, hi)
    return lim, (f"elbow angle [deg]: left to right as {one_way.record_id} sweeps "
                 f"({first[0]:.4g} -> {first[-1]:.4g} deg)")


def _one_way(elbow: Sequence[float]) -> bool:
    """The elbow moves one way only (never back), and moves."""
    d = np.diff(np.asarray(elbow, dtype=np.float64))
    return bool(d.size) and (bool(np.all(d >= 0)) or bool(np.all(d <= 0))) and bool(np.any(d))


def draw_compare_overlay(records: Sequence[LoadedRecord]) -> Figure:
    """sigma_min (top) and w (bottom) against the elbow angle for every record and Jacobian kind,
    log scales, the x axis in the first record's sweep direction; each threshold value its own
    labelled line; each crossing marked and labelled with its angle; rank loss marked."""
    labels = what_differs(records)
    lim, xlabel = overlay_axis(records)
    values = sorted({c for r in records for c in r.record.config.thresholds}, reverse=True)
    n_legend = len(values) + sum(len(textwrap.wrap(f"{r.record_id} {k} ({d})", 115))
                                 for r, d in zip(records, labels, strict=True)
                                 for k in r.record.traces.kinds)
    legend_in = 0.05 + 0.16 * n_legend
    fig = new_figure(9, 7.6 + legend_in, hspace=0.1, top_in=0.45, bottom_in=0.6 + legend_in)
    ax_s, ax_w = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [3, 2]})
    sigmas, ws = [], []
    for i, (r, label) in enumerate(zip(records, labels, strict=True)):
        color = RECORD_COLORS[i % len(RECORD_COLORS)]
        elbow = r.record.traces.elbow_deg
        for kind, trace in r.record.traces.kinds.items():
            name = "\n    ".join(textwrap.wrap(f"{r.record_id} {kind_label(r.record, kind)} "
                                                 f"({label})", 115))
            ax_s.plot(elbow, trace.sigma_min, LINESTYLE.get(kind, "-"), color=color, lw=1.5,
                      label=name)
            ax_w.plot(elbow, trace.w, LINESTYLE.get(kind, "-"), color=color, lw=1.5)
            sigmas.append(np.asarray(trace.sigma_min, dtype=np.float64))
            ws.append(np.asarray(trace.w, dtype=np.float64))
    for ax in (ax_s, ax_w):
        ax.set_xlim(*lim)
        ax.grid(alpha=0.3, which="major")
    ref = min(values) if values else max(float(s.max()) for s in sigmas) * 1e-2
    low, high = log_limits(sigmas, ref * 10 ** -SIGMA_DECADES)
    if values:
        low, high = min(low, min(values) / 1.6), max(high, max(values) * 1.6)
    log_y(ax_s, low, high)
    top = max(float(w.max()) for w in ws)
    log_y(ax_w, *log_limits(ws, top * 10 ** -SPAN_DECADES))
    owners = []
    for c in values:
        have = [r.record_id for r in records if c in r.record.config.thresholds]
        owners.append(f"threshold {c:g} (" + ("all records" if len(have) == len(records)
                                              else ", ".join(have)) + ")")
    threshold_lines(ax_s, values, owners)
    placer = LabelPlacer(ax_s)
    rank_labels: dict[RankLabel, list[str]] = {}
    for i, r in enumerate(records):
        color = RECORD_COLORS[i % len(RECORD_COLORS)]
        axis = SweepAxis(np.asarray(r.record.traces.elbow_deg, dtype=np.float64), xlabel, lim,
                         True)
        mark_crossings(ax_s, r.record, axis, placer,
                       color_of=dict.fromkeys(r.record.traces.kinds, color))
        for kind, trace in r.record.traces.kinds.items():
            for found in mark_rank_loss(ax_s, r.record, axis, kind, list(trace.sigma_min), None):
                rank_labels.setdefault(found, []).append(r.record_id)
            mark_rank_loss(ax_w, r.record, axis, kind, list(trace.w), None)
    for found, ids in rank_labels.items():  # one label for records that lose rank alike
        named = ",\n".join(dict.fromkeys(ids))  # a motion may lose rank there twice
        place_rank_label(placer, replace(found, text=f"{found.text}\n({named})"))
    ax_s.set_ylabel(f"sigma_min [{sigma_unit(records[0].record, ['full', 'position'])}]"
                    if all("full" in r.record.traces.kinds for r in records)
                    else "sigma_min [m/s or rad/s per rad/s of joint speed]", fontsize=9)
    ax_s.set_title("sigma_min and w vs elbow angle: solid full, dotted position-only; "
                   "v/^ crossings with their angle, X rank lost", fontsize=10, y=1.0, pad=5)
    units = sorted({w_unit(r.record, k) for r in records for k in r.record.traces.kinds})
    ax_w.set_ylabel(f"w = prod(sigma) [{' or '.join(units)}, rad counted as 1]", fontsize=9)
    ax_w.set_xlabel(xlabel)
    handles, names = ax_s.get_legend_handles_labels()
    fig.legend(handles, names, loc="lower left", fontsize=7.5, frameon=False,
               bbox_to_anchor=(0.9 / 9, 0.02 / (7.6 + legend_in)))
    return fig


def plot_compare_overlay(records: Sequence[LoadedRecord], path: Path) -> Path:
    """Write the sigma_min / w overlay (:func:`draw_compare_overlay`) to ``path`` and return it."""
    if not records:
        raise OutputError("--plot needs at least one valid record to draw.")
    path = check_plot_target(path)
    fig = draw_compare_overlay(records)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=110)
    except OSError as exc:
        raise OutputError(f"Cannot write the plot {path}: {exc.strerror}.") from None
    return path
