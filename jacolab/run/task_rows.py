"""Which task rows a run monitors (``--rows``), and rows the arm cannot move in at all.

``--rows vx,vy,wz`` monitors the sub-Jacobian of those rows of ``[J_v; J_omega]`` as the one kind
``full`` (a planar arm moving in x, y and about z has a square 3 x 3 task Jacobian there). The
rows of the 6 x n Jacobian are also watched over the whole run: a row whose largest magnitude over
every tick is at most :data:`ZERO_ROW_ATOL` is *identically zero*: no joint speed moves the tool in
that direction, so any kind that contains it has ``sigma_min = 0`` from the first tick, which
says nothing about a singularity. Such a kind's outcomes become ``zero_rows`` and its rank and
joint-speed labels are replaced by one ``evaluation/zero_task_rows`` label that names the rows and
the ``--rows`` to pass instead.

Both work on what the one monitor loop stores (:class:`~jacolab.run.monitor.Measurements`: the
6 x n Jacobian of every tick), after the loop.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from jacolab.errors import SpecError
from jacolab.kinematics.metrics import stacked_metrics
from jacolab.kinematics.rows import ROW_NAMES
from jacolab.record.models import EvidenceRecord, FailureLabel, finite_or_none
from jacolab.robot.kinematic import KinematicArm
from jacolab.run.events import failures_note
from jacolab.run.monitor import Measurements
from jacolab.spec.choices import ROW_KEYS
from jacolab.spec.lab import SpecBase

FloatArray = NDArray[np.float64]

ZERO_ROW_ATOL = 1e-12
"""A Jacobian row is identically zero when max over ticks of max |J_row| <= this (task unit/s per
rad/s): PyBullet's Jacobian entries are exact zeros there (1e-17 at worst), a moving row >= 1e-4."""

FULL_NAMES = ROW_NAMES["full"]
KIND_ROWS = {"full": list(range(6)), "position": [0, 1, 2]}
CONTROL_CODES = ("rank_deficient", "joint_speed_over_limit", "rank_deficient_between_ticks")


def row_index(rows: Sequence[str]) -> list[int]:
    """Row numbers of ``[J_v; J_omega]`` for row names (``vx`` -> 0 ... ``wz`` -> 5)."""
    return [ROW_KEYS.index(r) for r in rows]


def select_rows(meas: Measurements, spec: SpecBase, arm: KinematicArm) -> None:
    """With ``spec.rows``: replace the ``full`` kind's metrics by those of the selected rows of
    the stored Jacobians (one stacked SVD after the loop; in place). Without: nothing."""
    if spec.rows is None:
        return
    sub = meas.jacobians[:, row_index(spec.rows)]
    meas.kinds["full"] = stacked_metrics(
        sub, task_speed=spec.task_speed_mps, velocity_limits_rad_s=arm.limits.velocity_rad_s,
        rank_rtol=spec.rank_rtol)
    meas.decision_sigma["full"] = meas.kinds["full"].sigma


def check_rows_spec(spec: SpecBase) -> None:
    """``--rows`` with ``--length-scale`` is refused (the scale names rows 4-6 of the full J)."""
    if spec.rows is not None and spec.characteristic_length_m is not None:
        raise SpecError(
            f"--rows {','.join(spec.rows)} and --length-scale "
            f"{spec.characteristic_length_m:g} cannot be combined: choose the rows, or scale the "
            "full 6-row Jacobian's angular rows.")


def apply_task_rows(
    record: EvidenceRecord, jacobians: FloatArray, rows: Sequence[str] | None
) -> EvidenceRecord:
    """``record`` stating the monitored rows and explaining identically-zero rows (its sections
    are updated in place; the frozen record's failures come back in a copy)."""
    index = None if rows is None else row_index(rows)
    if index is not None:
        names = [FULL_NAMES[i] for i in index]
        record.metrics.row_order["full"] = names
        record.traces.kinds["full"].rows = len(names)
        record.metrics.units_note += (
            f" Monitored task rows (--rows): {', '.join(names)} only; the kind 'full' holds "
            "this sub-Jacobian, its rows in m/s (v) and rad/s (omega) per rad/s; its metrics come "
            "from the stored Jacobians after the loop (the per-tick timing is of the 6-row SVD).")
    row_max = np.abs(jacobians).max(axis=(0, 2))
    zero = [i for i in range(6) if row_max[i] <= ZERO_ROW_ATOL]
    if not zero:
        return record
    failures = list(record.failures)
    moving = [ROW_KEYS[i] for i in range(6) if i not in zero]
    for kind in record.traces.kinds:
        kind_rows = index if (kind == "full" and index is not None) else KIND_ROWS[kind]
        dead = [i for i in zero if i in kind_rows]
        # zero rows force sigma_min = 0 only when the rows left cannot reach the full rank
        # min(m, n): a 3 x 2 planar position Jacobian with v_z = 0 still has rank 2
        if not dead or len(kind_rows) - len(dead) >= min(len(kind_rows), jacobians.shape[2]):
            continue
        for o in record.outcomes:
            if o.kind == kind:
                o.outcome = "zero_rows"
        for s in record.summary:
            if s.kind == kind:
                s.refined = None  # sigma_min is 0 at every tick: nothing to refine
        failures = [f for f in failures if not (f.kind == kind and f.code in CONTROL_CODES)]
        dead_max = float(max(row_max[i] for i in dead))
        shown = "the selected" if kind == "full" and index is not None else (
            "the full 6xN" if kind == "full" else "the position-only 3xN")
        failures.append(FailureLabel(
            category="evaluation", code="zero_task_rows", tick=None, kind=kind,
            message=f"Row(s) {', '.join(FULL_NAMES[i] for i in dead)} of {shown} Jacobian are "
            f"zero at every tick (max |J| {dead_max:.3g} <= {ZERO_ROW_ATOL:g}): the arm cannot "
            "move the tool in those directions at all, so this kind's sigma_min is 0 from the "
            "start and its threshold outcomes say nothing about a singularity (shown as "
            "zero_rows, rank and joint-speed labels dropped). Monitor the rows it moves in: "
            f"--rows {','.join(moving)}.",
            value=finite_or_none(dead_max), quantity="max_abs_jacobian_row",
        ))
    return record.model_copy(update={"failures": failures,
                                     "failures_note": failures_note(failures)})
