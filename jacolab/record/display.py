"""A record's short ``repr`` and its HTML summary for notebooks (``_repr_html_``).

A full record holds every tick (about 1 MB of JSON for a 3000-tick lab), which pydantic's default
``repr`` would print whole; these summaries name the record, its size and the sweep's main
finding (the smallest sigma_min of each kind, with the elbow angle where it occurred) instead.
"""

from __future__ import annotations

import html
from collections.abc import Iterator
from typing import TYPE_CHECKING, Any

from jacolab.formatting import number

if TYPE_CHECKING:
    from jacolab.record.models import EvidenceRecord


class _Text:
    """A value whose repr is its text (so a repr argument is not shown quoted)."""

    def __init__(self, text: str) -> None:
        self.text = text

    def __repr__(self) -> str:
        return self.text


def _minima(record: EvidenceRecord) -> list[tuple[str, float, float]]:
    """(kind, min sigma_min, elbow angle at that tick in deg) per kind."""
    elbow = record.traces.elbow_deg
    return [(s.kind, s.min_sigma_min,
             elbow[s.min_sigma_min_tick] if 0 <= s.min_sigma_min_tick < len(elbow) else
             float("nan")) for s in record.summary]


def repr_args(record: EvidenceRecord) -> Iterator[tuple[str, Any]]:
    """The few fields ``repr(record)`` shows (pydantic's ``__repr_args__`` protocol)."""
    from jacolab.record.models import ServoRecord
    yield "lab", record.lab
    yield "record_id", record.record_id
    yield "robot", record.robot.name
    yield "ticks", len(record.traces.t_s)
    yield "kinds", list(record.traces.kinds)
    minima = ", ".join(f"{kind}={number(value, 4)} at elbow {number(angle, 5)} deg"
                       for kind, value, angle in _minima(record))
    yield "min_sigma_min", _Text(f"<{minima}>")
    if isinstance(record, ServoRecord):
        yield "controller", record.servo.controller
    yield "failures", sorted({f.code for f in record.failures})


def _rows(record: EvidenceRecord) -> list[tuple[str, str]]:
    from jacolab.record.models import ServoRecord
    rec, cfg = record, record.config
    tr = rec.traces
    rows = [("lab", rec.lab), ("record id", rec.record_id),
            ("created (UTC)", rec.created_at.strftime("%Y-%m-%d %H:%M:%S")),
            ("robot", f"{rec.robot.name} (tool link {rec.robot.tool_link}, elbow joint "
                      f"{rec.robot.elbow_joint}, {len(rec.robot.joint_names)} joints)"),
            ("sweep", f"elbow {number(cfg.elbow_from_deg)} -> {number(cfg.elbow_to_deg)} deg "
                      f"({cfg.profile}), {number(cfg.duration_s)} s at {number(cfg.rate_hz)} Hz"),
            ("ticks", str(len(tr.t_s))),
            ("Jacobian kinds", ", ".join(tr.kinds)),
            ("thresholds", ", ".join(number(c) for c in cfg.thresholds))]
    for kind, value, angle in _minima(rec):
        rows.append((f"{kind}: min sigma_min", f"{number(value, 4)} at elbow "
                                               f"{number(angle, 5)} deg"))
    for o in rec.outcomes:
        where = (f" first at elbow {number(o.first_down_elbow_deg, 5)} deg"
                 if o.first_down_elbow_deg is not None else "")
        rows.append((f"{o.kind}: sigma_min < {number(o.threshold)}",
                     o.outcome.replace("_", " ") + where))
    if isinstance(rec, ServoRecord):
        out = rec.servo.outcome
        rows.append(("servo", f"{out.controller}: "
                              + ("safety stop" if out.faulted else "no safety stop")
                              + f", max path deviation {number(out.max_path_deviation_m)} m"))
    rows.append(("failure labels", ", ".join(sorted({f.code for f in rec.failures})) or "none"))
    return rows


def repr_html(record: EvidenceRecord) -> str:
    """A small HTML table summarising the record (every value escaped)."""
    cells = "".join(f"<tr><th style=\"text-align:left\">{html.escape(k)}</th>"
                    f"<td style=\"text-align:left\">{html.escape(v)}</td></tr>"
                    for k, v in _rows(record))
    return (f"<table><caption>EvidenceRecord {html.escape(record.lab)} / "
            f"{html.escape(record.record_id)}</caption>{cells}</table>")
