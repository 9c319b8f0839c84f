"""Terminal rendering of a record's outcome (rich tables): reads the record, computes nothing."""

from __future__ import annotations

from pathlib import Path

from rich import box
from rich.console import Console
from rich.table import Table

from jacolab.formatting import number
from jacolab.record.models import EvidenceRecord, Kind, ServoRecord
from jacolab.report.fit import print_fitted

SHORT_KIND = {"full": "6xN", "position": "3xN"}


def short_kind(record: EvidenceRecord, kind: Kind) -> str:
    """A kind's name in a table's J column: ``6xN``, ``3xN``, or the rows monitored with
    ``--rows`` (``vx,vy,vz``)."""
    names = record.metrics.row_order.get(kind, [])
    if kind == "full" and record.traces.kinds[kind].rows != 6 and names:
        return ",".join(names)
    return SHORT_KIND[kind]


def kinds_legend(record: EvidenceRecord) -> str:
    """The line above the tables that says what each J name means."""
    parts = []
    for kind in record.traces.kinds:
        name = short_kind(record, kind)
        if kind == "full" and name != SHORT_KIND[kind]:
            parts.append(f"{name} = rows {name} of the full Jacobian \\[v; omega] (--rows)")
        elif kind == "full":
            parts.append("6xN = full Jacobian \\[v; omega]")
        else:
            parts.append("3xN = position rows only")
    if not parts:
        parts = ["6xN = full Jacobian \\[v; omega]", "3xN = position rows only"]
    return ("J: " + ", ".join(parts) + "; units in `jacolab schema` and the record's metrics "
            "section.")


def _table(title: str) -> Table:
    return Table(title=title, box=box.SIMPLE_HEAD, pad_edge=False, title_justify="left")


def crossings_table(record: EvidenceRecord) -> Table:
    """Per kind and threshold: where sigma_min first crossed it downward, and the values there.

    The elbow angle is the interpolated crossing (between the two ticks around it); the tick,
    time and values are those of the first tick below the threshold.
    """
    servo = isinstance(record, ServoRecord)
    controller = f", not the {record.servo.controller} controller's" if isinstance(
        record, ServoRecord) else ""
    table = _table(f"{record.lab}: first downward crossing of each sigma_min threshold "
                   f"(demand = joint speed an undamped J^+ command of "
                   f"{record.config.task_speed_mps:g} task-unit/s along u_min needs{controller}"
                   ")")
    for col in ("J", "thresh", "elbow deg", "t s", "tick", "w", "kappa", "demand", "note"):
        table.add_column(col, justify="left" if col in ("J", "note") else "right")
    first_down = {(e.kind, e.threshold, e.tick): e for e in record.events if e.direction == "down"}
    for o in record.outcomes:
        tick = o.first_down_tick
        ev = None if tick is None else first_down.get((o.kind, o.threshold, tick))
        notes = []
        cells = [short_kind(record, o.kind), f"{o.threshold:g}"]
        if ev is None:
            cells += ["-"] * 6
            notes.append(o.outcome.replace("_", " "))
        else:
            elbow = ev.elbow_deg if ev.elbow_deg_interpolated is None else ev.elbow_deg_interpolated
            cells += [f"{elbow:.3f}", f"{ev.t_s:.3f}", str(ev.tick), number(ev.w, 3),
                      number(ev.kappa, 3, none="unbounded"),
                      number(ev.demand_rad_s, 3, none="unbounded")]
            if ev.singularity_kind:
                notes.append(f"{ev.singularity_kind} singularity")
            if ev.saturated:
                notes.append("J+ demand over limit" if servo else "over limit")
        if o.upward:
            notes.append(f"{o.upward} up")
        cells.append(", ".join(notes))
        table.add_row(*cells)
    return table


def extremes_table(record: EvidenceRecord) -> Table:
    """Per kind: min sigma_min and w, max kappa, min rank, first tick over a joint limit."""
    elbow = record.traces.elbow_deg
    table = _table("Extremes over the run")
    for col in ("J", "min sigma_min", "at elbow deg", "min w", "max kappa", "min rank",
                "1st over-limit tick"):
        table.add_column(col, justify="left" if col == "J" else "right")
    for s in record.summary:
        rows = record.traces.kinds[s.kind].rows
        table.add_row(
            short_kind(record, s.kind), number(s.min_sigma_min, 4, "e"),
            number(elbow[s.min_sigma_min_tick], 3, "f"),
            number(s.min_w, 4, "e"), number(s.max_kappa, 4, none="unbounded"),
            f"{s.min_rank} of {min(rows, len(record.robot.joint_names))}",
            "-" if s.first_saturated_tick is None else str(s.first_saturated_tick),
        )
    return table


def refined_table(record: EvidenceRecord) -> Table | None:
    """Per kind: the refined minimum (summary.refined) of sigma_min, its time, angle, rank and
    ticks; one row per dip (summary.minima) when the run has more than one."""
    rows = [s for s in record.summary if s.refined is not None]
    if not rows:
        return None
    several = any(len(s.minima) > 1 for s in rows)
    table = _table("Refined minima: a search on the model between the ticks around each dip of "
                   "sigma_min" if several else "Refined minimum: a search on the model between "
                   "the ticks around the sampled minimum")
    for col in ("J", "refined min", "t s", "at elbow deg", "rank", "between ticks", "evals",
                "note"):
        table.add_column(col, justify="left" if col in ("J", "note") else "right")
    for s in rows:
        assert s.refined is not None
        full = min(record.traces.kinds[s.kind].rows, len(record.robot.joint_names))
        for r in s.minima if len(s.minima) > 1 else [s.refined]:
            sampled = s.min_rank if r.sampled_rank is None else r.sampled_rank
            notes = ["exact rank loss between ticks"] if r.rank < sampled else []
            if len(s.minima) > 1 and r.from_tick == s.refined.from_tick \
                    and r.to_tick == s.refined.to_tick:
                notes.append("deepest sampled")
            table.add_row(short_kind(record, s.kind), number(r.sigma_min, 4, "e"),
                          number(r.t_s, 4, "f"), number(r.elbow_deg, 4, "f"),
                          f"{r.rank} of {full}", f"{r.from_tick}-{r.to_tick}",
                          str(r.evaluations), ", ".join(notes))
    return table


def _prismatic(record: EvidenceRecord) -> list[str]:
    """The units note names the prismatic joints (if any): enough to choose the unit shown."""
    note = record.metrics.units_note
    if "Prismatic arm joint(s) " not in note:
        return []
    return note.split("Prismatic arm joint(s) ", 1)[1].split(":", 1)[0].split(", ")


STRAIGHT_AGREES_DEG = 0.05
"""A full-Jacobian rank loss within this of the straight elbow is "at" it; farther, it is named."""


def straight_elbow_lines(record: EvidenceRecord) -> list[str]:
    """The straight elbow the run used and where it came from (the model's geometry, a given
    angle, or a preset), a warning when a given angle is far from the geometry, and where the
    full Jacobian's rank loss in the run's own posture lies when that is elsewhere."""
    cfg, info = record.config, record.straight_elbow
    elbow = cfg.elbow_joint
    angle = cfg.straight_elbow_deg if info is None else info.angle_deg
    ext = record.full_extension
    if info is None:
        where = (f"the {cfg.robot} preset's stated angle" if cfg.robot
                 else "the lab's straight_elbow_deg")
        if ext is not None and cfg.robot:
            where += f" ({ext.note})"
    elif info.source == "found":
        where = ("found from the model's geometry (full extension: shoulder, elbow and wrist "
                 "centre in line"
                 + ("" if info.distance_m is None else f", {info.distance_m:.4g} m apart") + ")")
    else:
        where = "given by --straight-elbow / straight_elbow_deg"
        if info.model_angle_deg is not None:
            where += f"; the model's geometry gives {info.model_angle_deg:.4f} deg"
    lines = [f"Straight elbow: {angle:.4f} deg ({elbow}), {where}."]
    if info is not None and any(f.code == "straight_elbow_off_geometry" for f in record.failures):
        assert info.model_angle_deg is not None
        lines.append(f"Warning: the given straight elbow is {abs(angle - info.model_angle_deg):.4g}"
                     f" deg from the model's geometry ({info.model_angle_deg:.4f} deg).")
    if ext is not None and ext.statement is not None:
        lines.append(ext.statement)
    for s in record.summary:
        if s.kind != "full" or s.refined is None:
            continue
        full = min(record.traces.kinds[s.kind].rows, len(record.robot.joint_names))
        r = s.refined
        if r.rank < full and abs(r.elbow_deg - angle) > STRAIGHT_AGREES_DEG:
            lines.append(f"In this run's posture the full {short_kind(record, s.kind)} Jacobian "
                         "loses rank "
                         f"at elbow {r.elbow_deg:.4f} deg (refined minimum {r.sigma_min:.3g}), "
                         f"{abs(r.elbow_deg - angle):.3g} deg from the straight elbow.")
    return lines


def print_run_summary(record: EvidenceRecord, console: Console, saved: Path | None) -> None:
    """Print the crossing and extremes tables, failure labels, latency, and where files went."""
    console.print(kinds_legend(record))
    print_fitted(console, crossings_table(record), drop=("t s", "w"))
    print_fitted(console, extremes_table(record))
    refined = refined_table(record)
    if refined is not None:
        print_fitted(console, refined, drop=("evals", "t s"))
    console.print("Crossing elbow deg: interpolated between the two ticks around the crossing "
                  "(tick values in the record's events).", highlight=False)
    for line in straight_elbow_lines(record):
        console.print(line, highlight=False, markup=False)
    if isinstance(record, ServoRecord):
        from jacolab.report.servo_table import servo_outcome_table

        print_fitted(console, servo_outcome_table([record]))
    if record.crosscheck is not None:
        from jacolab.report.crosscheck_table import print_crosscheck

        print_crosscheck(record.crosscheck, console, why=False)
    if record.failures:
        console.print("[bold]Failure labels[/bold]")
        for f in record.failures:
            tick = "" if f.tick is None else f" (tick {f.tick})"
            console.print(f"  - {f.category}: {f.code}{tick}: {f.message}", highlight=False)
    else:
        console.print(f"Failure labels: none. {record.failures_note}")
    if record.joint_limits is not None:
        near = record.joint_limits.closest
        unit = "m" if near.joint in _prismatic(record) else "rad"
        console.print(f"Closest approach to a joint position limit: {near.distance:.4g} {unit} "
                      f"from the {near.side} limit of {near.joint} at t = {near.t_s:.4g} s "
                      f"(tick {near.tick}).", highlight=False)
    if record.robot.geometry_note is not None:
        console.print(f"Note: {record.robot.geometry_note}.", highlight=False, markup=False)
    lat = record.latency
    console.print(
        f"Per-tick latency ({lat.measured}): p50 {lat.p50_s * 1e6:.1f} us, p95 "
        f"{lat.p95_s * 1e6:.1f} us, max {lat.max_s * 1e6:.1f} us over {lat.n_samples} ticks; "
        f"budget {lat.budget_s * 1e3:.3g} ms ({lat.over_budget} ticks over).", highlight=False,
    )
    if saved is not None:
        console.print(f"Record: {saved}", highlight=False, soft_wrap=True)
        for a in record.artifacts:
            what = "Plot:  " if a.path.endswith(".png") else "File:  "
            console.print(f"{what} {saved.parent / a.path}", highlight=False, soft_wrap=True)
    else:
        console.print("Record not saved (--no-save).")
