"""``jacolab compare --plot``: sigma_min and w against the elbow angle for every record compared.

Two panels (sigma_min on top, w below), one line per record and Jacobian kind, each record's
thresholds drawn as dashed lines in its colour. The legend names each record by id and by the
config fields in which it differs from the others (robot, thresholds, elbow range, kind ...).
Reads records only (matplotlib Figure API, fixed margins).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

from jacolab.errors import OutputError
from jacolab.record.io import LoadedRecord
from jacolab.report.plots import new_figure

LINESTYLE = {"full": "-", "position": ":"}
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
    written = [plot_overlay(records, path)]
    if records and all(r.record.servo is not None for r in records):
        from jacolab.report.servo_plots import plot_overlay as plot_servo_overlay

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


def plot_overlay(records: Sequence[LoadedRecord], path: Path) -> Path:
    """Write the sigma_min / w overlay PNG to ``path`` and return it."""
    if not records:
        raise OutputError("--plot needs at least one valid record to draw.")
    path = check_plot_target(path)
    labels = what_differs(records)
    fig = new_figure(9, 8, hspace=0.1)
    ax_s, ax_w = fig.subplots(2, 1, sharex=True)
    colors = matplotlib.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, (r, label) in enumerate(zip(records, labels, strict=True)):
        color = colors[i % len(colors)]
        elbow = r.record.traces.elbow_deg
        for kind, trace in r.record.traces.kinds.items():
            name = f"{r.record_id} {kind} ({label})"
            ax_s.plot(elbow, trace.sigma_min, LINESTYLE.get(kind, "-"), color=color, label=name)
            ax_w.plot(elbow, trace.w, LINESTYLE.get(kind, "-"), color=color, label=name)
        for c in r.record.config.thresholds:
            ax_s.axhline(c, color=color, linestyle="--", linewidth=0.7, alpha=0.7)
    ax_s.set_ylabel("sigma_min [task unit/s per rad/s]")
    ax_s.set_title("sigma_min vs elbow angle (dashed: thresholds; solid full 6xN, dotted 3xN)")
    ax_s.grid(alpha=0.3)
    ax_s.legend(fontsize=7, loc="best")
    ax_w.set_ylabel("w = prod(sigma)")
    ax_w.set_xlabel("elbow angle [deg]")
    ax_w.grid(alpha=0.3)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=110)
    except OSError as exc:
        raise OutputError(f"Cannot write the plot {path}: {exc.strerror}.") from None
    return path
