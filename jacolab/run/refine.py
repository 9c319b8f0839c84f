"""The refined minimum of every kind: a search on the arm model between the ticks of a record.

For each monitored kind, the tick ``i`` of the sampled minimum of ``sigma_min`` and its
neighbours ``i-1``, ``i+1`` bound a golden-section search along the path through their joint
vectors (:func:`jacolab.kinematics.refine.refine_along_path`). Each evaluation sets the model to
``q(s)`` and takes the same Jacobian the monitor took: the kind's rows of ``[J_v; J_omega]``
(``--rows`` for ``full``; ``[J_v; L J_omega]`` with a length scale ``L``), then its singular
values. It applies to every motion source: a scripted sweep (the path is the sweep's own, one
joint moving), a recorded motion (the straight line between recorded samples) and a servo record
(the straight line between measured states, which the physics need not have followed exactly
between two ticks; the search says what the model's Jacobian does there).

A kind whose sampled ticks keep full rank but whose refined minimum loses it gets a
``control/rank_deficient_between_ticks`` label ("exact rank loss between ticks").
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from jacolab.kinematics.metrics import MetricColumns
from jacolab.kinematics.refine import numerical_rank, refine_along_path
from jacolab.kinematics.rows import ROWS
from jacolab.record.models import FailureLabel, KindSummary, RefinedMinimum, finite_or_none
from jacolab.robot.engines import KinematicModel
from jacolab.run.events import kind_phrase
from jacolab.spec.choices import ROW_KEYS
from jacolab.spec.lab import ResolvedSpec

FloatArray = NDArray[np.float64]

BETWEEN_TICKS_CODE = "rank_deficient_between_ticks"


def kind_singular_values(
    model: KinematicModel, kind: str, spec: ResolvedSpec
) -> Callable[[FloatArray], FloatArray]:
    """``q -> singular values`` of the kind's Jacobian on ``model``, as the monitor takes it."""
    rows: slice | list[int] = ROWS[kind]
    if kind == "full" and spec.rows is not None:
        rows = [ROW_KEYS.index(r) for r in spec.rows]
    scale = spec.characteristic_length_m

    def singular_values(q: FloatArray) -> FloatArray:
        model.set_q(q)
        jac = np.array(model.jacobian(), dtype=np.float64)
        if scale is not None:
            jac[3:] *= scale
        # with singular vectors, as the record's metrics are computed (LAPACK gesdd rounds the
        # values differently without them), so the search at the tick repeats the sampled value
        # + 0.0: an exactly zero value as +0, never -0.0, as in the record's metrics
        return np.asarray(np.linalg.svd(jac[rows], full_matrices=False)[1], dtype=np.float64) + 0.0

    return singular_values


def refined_minimum(
    model: KinematicModel, model_name: str, kind: str, metrics: MetricColumns,
    q_rad: FloatArray, t_s: FloatArray, elbow_index: int, spec: ResolvedSpec,
) -> RefinedMinimum:
    """The refined minimum of one kind's sigma_min (module docstring)."""
    n = q_rad.shape[0]
    i = int(np.argmin(metrics.sigma_min))
    prev = q_rad[i - 1] if i > 0 else None
    nxt = q_rad[i + 1] if i + 1 < n else None
    found = refine_along_path(kind_singular_values(model, kind, spec), prev, q_rad[i], nxt)
    if found.sigma[-1] > metrics.sigma_min[i]:  # a model other than the monitored one rounding
        found = replace(found, q_rad=q_rad[i].copy(), s=0.0, sigma=metrics.sigma[i].copy())

    def along(values: FloatArray, s: float) -> float:
        if s >= 0.0:
            return float(values[i] + s * (values[i + 1] - values[i])) if s > 0.0 else float(
                values[i])
        return float(values[i] + s * (values[i] - values[i - 1]))

    elbow_q = q_rad[:, elbow_index]
    bracket = sorted(math.degrees(along(elbow_q, s)) for s in found.bracket_s)
    return RefinedMinimum(
        sigma_min=float(found.sigma[-1]), rank=numerical_rank(found.sigma, spec.rank_rtol),
        elbow_deg=math.degrees(float(found.q_rad[elbow_index])), t_s=along(t_s, found.s),
        q_rad=found.q_rad.tolist(), s=found.s,
        from_tick=i - 1 if prev is not None else i, to_tick=i + 1 if nxt is not None else i,
        bracket_elbow_deg=bracket, evaluations=found.evaluations, model=model_name,
    )


def refine_summaries(
    summary: Sequence[KindSummary], metrics: Mapping[str, MetricColumns], model: KinematicModel,
    model_name: str, q_rad: FloatArray, t_s: FloatArray, elbow_index: int, spec: ResolvedSpec,
) -> None:
    """Set ``refined`` on every kind's summary (in place)."""
    for s in summary:
        s.refined = refined_minimum(model, model_name, s.kind, metrics[s.kind], q_rad, t_s,
                                    elbow_index, spec)


def between_ticks_failures(summary: Sequence[KindSummary], task_rows: Sequence[str] | None = None
                           ) -> list[FailureLabel]:
    """``rank_deficient_between_ticks`` for a kind whose refined rank drops and sampled does not
    (``task_rows``: the full kind's ``--rows``, named in the message)."""
    labels = []
    for s in summary:
        r = s.refined
        if r is None or r.rank >= s.min_rank:
            continue
        rows = kind_phrase(s.kind, task_rows)
        labels.append(FailureLabel(
            category="control", code=BETWEEN_TICKS_CODE, tick=s.min_sigma_min_tick, kind=s.kind,
            message=f"Exact rank loss between ticks: the {rows} Jacobian keeps rank {s.min_rank} "
            f"at every tick (smallest sampled sigma_min {s.min_sigma_min:.3g} at tick "
            f"{s.min_sigma_min_tick}), but a search on the model between ticks {r.from_tick} and "
            f"{r.to_tick} finds rank {r.rank} (sigma_min {r.sigma_min:.3g}) at elbow "
            f"{r.elbow_deg:.4f} deg: the arm passes through a singular posture between two "
            "ticks.",
            value=finite_or_none(r.sigma_min), quantity="sigma_min",
        ))
    return labels
