"""Outcome tables of closed-loop records (terminal and Markdown); reads records, computes nothing.

Every cell is a field of ``record.servo.outcome`` (or the record's config), formatted.
"""

from __future__ import annotations

from collections.abc import Sequence

from rich.markup import escape
from rich.table import Table

from jacolab.formatting import markdown_table, number
from jacolab.record.models import EvidenceRecord, ServoRecord

COLUMNS: tuple[str, ...] = (
    "controller", "perturbation", "safety stop (tick, elbow deg)", "fallback / halt tick",
    "time to stop [s]", "peak qd/limit measured (this controller)",
    "peak qd/limit commanded (this controller, before the clamp)", "max path dev [mm]",
    "along line [mm]", "final speed [m/s]", "final elbow [deg]", "min sigma_min",
    "stop: dev at stop / at rest [mm]",
)


def perturbation_label(record: EvidenceRecord) -> str:
    """``encoder-noise=..., latency=..., velocity-limit-scale=...`` for the non-default ones."""
    servo = record.config.servo
    if servo is None:
        return "-"
    p = servo.perturb
    parts = []
    if p.encoder_noise_rad:
        parts.append(f"encoder-noise={p.encoder_noise_rad:g}")
    if p.latency_ticks:
        parts.append(f"latency={p.latency_ticks}")
    if p.velocity_limit_scale != 1.0:
        parts.append(f"velocity-limit-scale={p.velocity_limit_scale:g}")
    return ", ".join(parts) or "none"


def outcome_row(record: EvidenceRecord) -> list[str]:
    """The cells of :data:`COLUMNS` for one record."""
    if not isinstance(record, ServoRecord):
        raise ValueError(f"record {record.record_id} has no servo section")
    o = record.servo.outcome
    fault = ("no" if o.fault_tick is None
             else f"yes: {o.fault_tick}, {number(o.fault_elbow_deg, 2, 'f')}")
    marks = []
    if o.fallback_tick is not None:
        marks.append(f"fallback {o.fallback_tick}")
    if o.halt_tick is not None:
        marks.append(f"halt {o.halt_tick}")
    first_slow = next((e.tick for e in record.servo.events
                       if e.code == "decelerate_approaching"), None)
    if first_slow is not None:
        marks.append(f"slows {first_slow}")
    return [
        o.controller, perturbation_label(record), fault, ", ".join(marks) or "-",
        number(o.time_to_stop_s, 3, "f"),
        f"{o.peak_joint_speed_ratio:.3f} ({o.peak_joint})", f"{o.peak_command_ratio:.3g}",
        f"{o.max_path_deviation_m * 1e3:.2f}", f"{o.distance_along_line_m * 1e3:.1f}",
        f"{o.final_speed_mps:.4f}", number(o.final_elbow_deg, 2, "f"), f"{o.min_sigma_min:.2e}",
        _stop_cell(record),
    ]


def _stop_cell(record: EvidenceRecord) -> str:
    stop = record.servo.outcome.safety_stop if isinstance(record, ServoRecord) else None
    if stop is None:
        return "-"
    rest = "" if stop.at_rest else " (run ended first)"
    return (f"{stop.mode}: {stop.deviation_at_stop_m * 1e3:.2f} / "
            f"{stop.deviation_at_rest_m * 1e3:.2f}{rest}")


STOP_COLUMNS: tuple[str, ...] = (
    "lab", "controller", "perturbation", "stop mode", "stop tick (t [s])", "dev at stop [mm]",
    "dev at rest [mm]", "added after stop [mm] (share)", "stopping time [s]",
    "stopping distance [mm]", "tool speed at stop / peak after [m/s]",
    "tool heading at stop [deg]", "min cos(q_dot, ref)",
)
"""The stop comparison: one row per record; every cell from ``servo.outcome.safety_stop``."""


def stop_row(record: EvidenceRecord) -> list[str]:
    """The cells of :data:`STOP_COLUMNS` for one record (dashes if the monitor never tripped)."""
    if record.servo is None or record.config.servo is None:
        raise ValueError(f"record {record.record_id} has no servo section")
    head = [record.lab, record.servo.controller, perturbation_label(record),
            record.config.servo.stop]
    stop = record.servo.outcome.safety_stop
    if stop is None:
        return head + ["no safety stop"] + ["-"] * (len(STOP_COLUMNS) - len(head) - 1)
    share = (stop.deviation_after_stop_m / stop.deviation_at_rest_m
             if stop.deviation_at_rest_m > 0.0 else None)
    rest = stop.deviation_at_rest_m * 1e3
    return [
        *head, f"{stop.tick} ({stop.t_s:.3f})", f"{stop.deviation_at_stop_m * 1e3:.2f}",
        f"{rest:.2f}" + ("" if stop.at_rest else " (run ended first)"),
        f"{stop.deviation_after_stop_m * 1e3:.2f}"
        + ("" if share is None else f" ({share * 100:.0f}%)"),
        number(stop.stopping_time_s, 3, "f"), f"{stop.stopping_distance_m * 1e3:.1f}",
        f"{stop.tool_speed_at_stop_mps:.3f} / {stop.peak_tool_speed_after_stop_mps:.3f}",
        number(stop.tool_heading_to_line_deg, 1, "f"), number(stop.min_direction_cos, 4, "f"),
    ]


def stop_comparison_markdown(records: Sequence[EvidenceRecord]) -> str:
    """The stop comparison as GitHub Markdown, one row per record, in the order given."""
    return markdown_table(STOP_COLUMNS, [stop_row(r) for r in records])


def servo_outcome_table(records: Sequence[EvidenceRecord]) -> Table:
    """A rich table, one column per record, one row per quantity (fits a terminal)."""
    lab = records[0].lab if records else "servo"
    controllers = sorted({r.servo.controller for r in records if isinstance(r, ServoRecord)})
    whose = (f"the {controllers[0]} controller" if len(controllers) == 1
             else "each column's controller")
    table = Table(title=f"{lab}: closed-loop outcome of {whose} (measured; the crossing "
                  "table's demand is an undamped J+ command's)")
    table.add_column("quantity")
    rows = [outcome_row(r) for r in records]
    for _ in records:
        table.add_column("value", justify="right")
    for i, col in enumerate(COLUMNS):
        table.add_row(escape(col), *[escape(row[i]) for row in rows])
    return table


def servo_outcome_markdown(records: Sequence[EvidenceRecord]) -> str:
    """The same table as GitHub Markdown."""
    return markdown_table(COLUMNS, [outcome_row(r) for r in records])
