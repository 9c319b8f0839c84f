"""Outcome tables of closed-loop records (terminal and Markdown); reads records, computes nothing.

Every cell is a field of ``record.servo.outcome`` (or the record's config), formatted.
"""

from __future__ import annotations

from collections.abc import Sequence

from rich.markup import escape
from rich.table import Table

from jacolab.formatting import markdown_table, number
from jacolab.record.models import EvidenceRecord

COLUMNS: tuple[str, ...] = (
    "controller", "perturbation", "safety stop (tick, elbow deg)", "fallback / halt tick",
    "time to stop [s]", "peak qd/limit measured", "peak qd/limit commanded", "max path dev [mm]",
    "along line [mm]", "final speed [m/s]", "final elbow [deg]", "min sigma_min",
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
    if record.servo is None:
        raise ValueError(f"record {record.record_id} has no servo section")
    o = record.servo.outcome
    fault = "no" if o.fault_tick is None else f"yes: {o.fault_tick}, {o.fault_elbow_deg:.2f}"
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
        f"{o.final_speed_mps:.4f}", f"{o.final_elbow_deg:.2f}", f"{o.min_sigma_min:.2e}",
    ]


def servo_outcome_table(records: Sequence[EvidenceRecord]) -> Table:
    """A rich table, one column per record, one row per quantity (fits a terminal)."""
    lab = records[0].lab if records else "servo"
    table = Table(title=f"{lab}: closed-loop outcome (measured)")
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
