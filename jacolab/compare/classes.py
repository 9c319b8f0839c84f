"""The arithmetic of the tolerance classes: how much two runs may differ, value by value.

:mod:`jacolab.record.columns` says which class (and which allowance of it) each column belongs
to, and why. This module turns that into numbers: :func:`allowance` gives, for one column of the
reference, the largest absolute difference each entry may show, computed from the reference
record itself (its singular values, condition numbers, the curvature at its refined minimum, the
tick its closed loop becomes ill-conditioned). ``tol`` (``--rtol``/``--atol``, default 1e-9 /
1e-12) is the tight tolerance of well-conditioned values; every class adds to it only what its
conditioning justifies, so loosening ``tol`` loosens everything and a 1% change of a
well-conditioned value is still caught at the default.

Notation: ``F`` = :data:`~jacolab.record.columns.NOISE_FLOOR_REL`, ``S`` = the largest singular
value of the run (``sigma_max`` over every tick and kind), ``|x|`` the reference value (a row's
Euclidean norm for vectors).

============================  ===================================================================
allowance                     largest difference allowed
============================  ===================================================================
``normwise``                  ``atol + rtol |x|``
``singular_values``,          ``atol + rtol |x| + F S``: both below the floor ``F S`` are equal
``sigma_min``
``w``                         ``atol + rtol |x| + F S^m`` (``m`` singular values in the product)
``over_sigma_min``            ``atol + |x| (rtol + F S / sigma_min)``: kappa, the demand
``singular_vector``           ``atol + rtol + F S / gap`` (unit vectors; ``gap`` to the next one)
``residual``                  ``atol + rtol |x| + F S |qd|`` (``|J qd - v|``)
``crosscheck_residual``       ``atol + rtol |x| + F max(S, 1)^m``
``fd_residual``               ``atol + rtol |x| + 2 FLOAT32_EPS max(1, |p|) / h`` (a finite
                              difference of step ``h`` of single-precision poses)
``location``                  ``atol + rtol |x| + dx r``: ``dx`` the path-parameter uncertainty
                              from the curvature, ``r`` the value's change per unit parameter
``trace``, ``outcome``        ``atol + CLOSED_LOOP_RTOL x`` the column's scale, up to the first
                              ill-conditioned tick; not compared after it
``twist_fk``                  ``trace`` plus ``2 FLOAT32_EPS max(1, |p|) / dt``
``text``                      not compared (the structured fields decide)
============================  ===================================================================
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from jacolab.compare.flatten import parent
from jacolab.record.columns import (
    CLOSED_LOOP_RTOL,
    FLOAT32_EPS,
    NOISE_FLOOR_REL,
    Rule,
    ToleranceClass,
    canonical,
    first_ill_conditioned_tick,
    rule_for,
)

FloatArray = NDArray[np.float64]
NOT_COMPARED = None
"""What :func:`allowance` returns for a column the class does not compare (text; closed-loop
statistics over a run that became ill-conditioned)."""

PER_TICK_PREFIXES = ("traces.", "servo.trace.", "joint_limits.distance")
_KIND_IN = (re.compile(r"traces\.kinds\.([^.]+)\."), re.compile(r"summary\[([^\]]+)\]"),
            re.compile(r"(?:servo\.)?events\[([^,\]]+),"), re.compile(r"failures\[([^,\]]+),"))


def _array(value: Any) -> FloatArray:
    """A JSON number or (nested) list of numbers and nulls as floats, null as NaN."""
    if value is None:
        return np.array(np.nan)
    return np.array(value, dtype=np.float64)


def _rows(values: FloatArray) -> FloatArray:
    """Per-row magnitude: ``|x|`` of a 1-D column, each row's norm of a 2-D one (NaN as 0)."""
    clean = np.nan_to_num(values, nan=0.0)
    if clean.ndim <= 1:
        return np.abs(clean)
    return np.linalg.norm(clean.reshape(clean.shape[0], -1), axis=1)


@dataclass
class ClassContext:
    """What the allowances need from the reference: built once per comparison.

    Built from a record's or a golden reference's flattened JSON by :func:`context_from_flat`;
    per-tick columns of a golden hold only the stored ticks, so ``row_ticks`` maps a row of a
    per-tick column to its run tick (``range(n)`` for a record).
    """

    row_ticks: list[int]
    sigma_scale: float
    """S: the largest singular value over the run and every kind (>= a tiny positive floor)."""
    sigma: dict[str, FloatArray] = field(default_factory=dict)
    """Per kind: the singular values of the stored rows, descending (rows x m)."""
    min_sigma_min: dict[str, float] = field(default_factory=dict)
    """Per kind: the smallest sigma_min over the run."""
    max_kappa: dict[str, float] = field(default_factory=dict)
    """Per kind: the largest bounded condition number over the run (ticks that kept rank)."""
    control_kind: str | None = None
    ill_tick: int | None = None
    """The first tick whose control kappa is above KAPPA_ILL_CONDITIONED (servo runs), or None."""
    servo: bool = False
    dt_s: float | None = None
    pose_scale_m: float = 1.0
    golden: bool = False
    """True for a golden reference: per-tick columns are ``samples.*`` at ``row_ticks``."""
    flat: Mapping[str, Any] = field(default_factory=dict)

    def row_of(self, tick: int) -> int | None:
        """The row of per-tick columns holding run tick ``tick``, or None when not stored."""
        try:
            return self.row_ticks.index(tick)
        except ValueError:
            return None

    def m(self, kind: str | None) -> int:
        """How many singular values the kind has (the largest over kinds when unknown)."""
        if kind in self.sigma:
            return int(self.sigma[kind].shape[1])
        return max((int(s.shape[1]) for s in self.sigma.values()), default=6)

    def sigma_min_rows(self, kind: str) -> FloatArray | None:
        """sigma_min of the stored rows of ``kind`` (the last singular value), or None."""
        s = self.sigma.get(kind)
        return None if s is None else s[:, -1]


def _per_tick_name(name: str) -> bool:
    return name.startswith(PER_TICK_PREFIXES)


def context_from_flat(
    flat: Mapping[str, Any], *, golden: bool = False, other_ill_tick: int | None = None
) -> ClassContext:
    """The :class:`ClassContext` of a flattened record (or golden reference when ``golden``).

    ``other_ill_tick``: the compared run's first ill-conditioned tick; the earlier of the two
    ends the closed-loop comparison (either run's loop may be the first to lose conditioning).
    """
    prefix = "samples." if golden else ""
    row_ticks = (list(flat.get("ticks", [])) if golden
                 else list(range(len(flat.get("traces.t_s", [])))))
    sigma: dict[str, FloatArray] = {}
    scale = 0.0
    min_smin: dict[str, float] = {}
    max_kappa: dict[str, float] = {}
    pattern = re.compile(re.escape(prefix) + r"traces\.kinds\.([^.]+)\.sigma$")
    for path, value in flat.items():
        hit = pattern.fullmatch(path)
        if hit is None or not isinstance(value, list) or not value:
            continue
        kind = hit.group(1)
        rows = _array(value)
        if rows.ndim != 2:
            continue
        sigma[kind] = rows
        scale = max(scale, float(np.nanmax(rows[:, 0])))
        min_smin[kind] = float(np.nanmin(rows[:, -1]))
        kappa = flat.get(f"{prefix}traces.kinds.{kind}.kappa")
        bounded = _array(kappa) if isinstance(kappa, list) and kappa else np.array([np.nan])
        max_kappa[kind] = float(np.nanmax(bounded)) if np.isfinite(bounded).any() else 1.0
        if golden:
            top = flat.get(f"whole_run.traces.kinds.{kind}.kappa.max")
            if isinstance(top, list) and top:
                max_kappa[kind] = max(max_kappa[kind], float(top[0]))
            stats = flat.get(f"whole_run.traces.kinds.{kind}.sigma.max")
            if isinstance(stats, list) and stats:
                scale = max(scale, float(stats[0]))
            low = flat.get(f"whole_run.traces.kinds.{kind}.sigma_min.min")
            if isinstance(low, list) and low:
                min_smin[kind] = float(low[0])
    servo = any(p.startswith(prefix + ("servo." if golden else "servo.trace.")) for p in flat)
    if golden:
        ill = flat.get("closed_loop_ill_tick")
        ill_tick = ill if isinstance(ill, int) else None
    else:
        kappa = flat.get("servo.trace.control_kappa")
        ill_tick = first_ill_conditioned_tick(kappa) if isinstance(kappa, list) else None
    if other_ill_tick is not None:
        ill_tick = other_ill_tick if ill_tick is None else min(ill_tick, other_ill_tick)
    pose = flat.get(prefix + ("servo.tool_pos_m" if golden else "servo.trace.tool_pos_m"))
    pose_scale = float(np.nanmax(np.abs(_array(pose)))) if isinstance(pose, list) and pose else 1.0
    dt = flat.get("servo.dt_s")
    control = flat.get("config.servo.control_jacobian")
    return ClassContext(
        row_ticks=row_ticks, sigma_scale=max(scale, 1e-300), sigma=sigma,
        min_sigma_min=min_smin, max_kappa=max_kappa,
        control_kind=control if isinstance(control, str) else None,
        ill_tick=ill_tick, servo=servo, dt_s=float(dt) if isinstance(dt, int | float) else None,
        pose_scale_m=pose_scale, golden=golden, flat=flat)


def kind_of(path: str, ctx: ClassContext) -> str | None:
    """The Jacobian kind a column concerns (``control_*`` columns: the controller's kind)."""
    name, _ = canonical(path)
    for pattern in _KIND_IN:
        hit = pattern.match(name)
        if hit is not None and hit.group(1) in ctx.sigma:
            return hit.group(1)
    if name.startswith("servo.trace.control_") or name.startswith("servo.events"):
        return ctx.control_kind
    return None


def ill_conditioned_tick(flat: Mapping[str, Any], *, golden: bool = False) -> int | None:
    """The first ill-conditioned closed-loop tick of a flattened record or golden, or None."""
    if golden:
        ill = flat.get("closed_loop_ill_tick")
        return ill if isinstance(ill, int) else None
    kappa = flat.get("servo.trace.control_kappa")
    return first_ill_conditioned_tick(kappa) if isinstance(kappa, list) else None


# ---- the allowances ---------------------------------------------------------------------------

def _tight(x: FloatArray, atol: float, rtol: float, per_tick: bool) -> FloatArray:
    """``atol + rtol |x|``: elementwise for a per-tick column of scalars, normwise per row for
    a per-tick column of vectors, normwise over the whole value otherwise."""
    if per_tick:
        mag = _rows(x)
        return atol + rtol * (mag.reshape(mag.shape + (1,) * (x.ndim - 1)))
    if x.ndim == 0:
        return np.asarray(atol + rtol * abs(float(np.nan_to_num(x))))
    norm = float(np.linalg.norm(np.nan_to_num(x, nan=0.0)))
    return np.full(x.shape, atol + rtol * norm)


def _row_broadcast(values: FloatArray, x: FloatArray) -> FloatArray:
    """A per-row vector shaped to broadcast against per-tick column ``x``."""
    return values.reshape(values.shape + (1,) * (x.ndim - 1))


def _loop_allowance(x: FloatArray, atol: float, rtol_loop: float, per_tick: bool) -> FloatArray:
    """``atol + rtol_loop x`` the column's scale: its largest row norm over the run for a
    per-tick column, the value's norm otherwise."""
    if per_tick:
        scale = float(np.max(_rows(x))) if x.size else 0.0
        return np.full(x.shape, atol + rtol_loop * scale)
    return _tight(x, atol, rtol_loop, False)


def _location_rate(ctx: ClassContext, prefix: str, what: str) -> float:
    """How fast ``what`` (``s``, ``elbow_deg``, ``t_s``, ``q_rad``) changes per unit of the
    path parameter of the refined minimum at ``prefix`` (``summary[full].refined``,
    ``summary[full].minima[0]``): the larger of its steps to ``from_tick`` and ``to_tick``."""
    if what == "s":
        return 1.0
    ticks = [ctx.flat.get(f"{prefix}.from_tick"), _min_tick(ctx, prefix),
             ctx.flat.get(f"{prefix}.to_tick")]
    column = {"elbow_deg": "traces.elbow_deg", "bracket_elbow_deg": "traces.elbow_deg",
              "t_s": "traces.t_s", "q_rad": "traces.q_rad"}[what]
    values = ctx.flat.get(("samples." if ctx.golden else "") + column)
    rows = [ctx.row_of(t) if isinstance(t, int) else None for t in ticks]
    if not isinstance(values, list) or rows[1] is None:
        return math.inf
    arr = _array(values)
    mid = arr[rows[1]]
    steps = [float(np.linalg.norm(np.atleast_1d(arr[r] - mid))) for r in (rows[0], rows[2])
             if r is not None and r != rows[1]]
    return max(steps, default=0.0)


def _min_tick(ctx: ClassContext, prefix: str) -> int | None:
    """The sampled tick a refined minimum's search started from: its own ``tick``, else (older
    records, ``summary[kind].refined``) the kind's ``min_sigma_min_tick``."""
    tick = ctx.flat.get(f"{prefix}.tick")
    if isinstance(tick, int) and not isinstance(tick, bool):
        return tick
    tick = ctx.flat.get(f"{prefix.rsplit('.', 1)[0]}.min_sigma_min_tick")
    return tick if isinstance(tick, int) else None


def location_uncertainty(ctx: ClassContext, prefix: str, kind: str) -> float:
    """``dx``: how far, in path-parameter units, rounding may move the refined minimum at
    ``prefix`` (``summary[full].refined``, ``summary[full].minima[0]``).

    With ``df = F S`` the rounding of sigma_min and ``f*`` the refined value at ``s*``, each side
    of the search (``s = -1`` at ``from_tick``, ``+1`` at ``to_tick``) gives a curvature
    ``c = 2 (f_side - f*) / (side - s*)^2`` and a slope ``(f_side - f*) / |side - s*|``;
    ``dx = max(sqrt(2 df / c), df / slope)`` with the flattest side (a smooth minimum and a
    V-shaped rank loss both covered). Infinite when a neighbour is not stored.
    """
    df = NOISE_FLOOR_REL * ctx.sigma_scale
    s_star = ctx.flat.get(f"{prefix}.s")
    f_star = ctx.flat.get(f"{prefix}.sigma_min")
    smin = ctx.sigma_min_rows(kind)
    if not isinstance(s_star, int | float) or not isinstance(f_star, int | float) or smin is None:
        return math.inf
    worst = 0.0
    for side, key in ((-1.0, "from_tick"), (1.0, "to_tick")):
        tick = ctx.flat.get(f"{prefix}.{key}")
        mid = _min_tick(ctx, prefix)
        if not isinstance(tick, int) or tick == mid:
            continue  # the search had no room on this side
        row = ctx.row_of(tick)
        if row is None:
            return math.inf
        rise = float(smin[row]) - float(f_star)
        run = abs(side - float(s_star))
        if rise <= 0.0 or run == 0.0:
            return math.inf
        curvature = 2.0 * rise / run ** 2
        slope = rise / run
        worst = max(worst, math.sqrt(2.0 * df / curvature), df / slope)
    return worst if worst > 0.0 else math.inf


def _scalar_amplification(path: str, ctx: ClassContext, kind: str | None) -> float | None:
    """``F S / sigma_min`` for a ratio over sigma_min that is not a per-tick column: an event's
    own sigma_min where the record states it beside the ratio, else ``F x`` the kind's largest
    bounded kappa (a summary extreme or a whole-run statistic ranges over those ticks)."""
    F, S = NOISE_FLOOR_REL, ctx.sigma_scale
    value = ctx.flat.get(f"{parent(path)}.sigma_min")
    if isinstance(value, int | float) and not isinstance(value, bool):
        return F * S / float(value) if value > F * S else math.inf
    if kind is not None and kind in ctx.max_kappa:
        return F * ctx.max_kappa[kind]
    return None


def allowance(
    path: str, ref: Any, ctx: ClassContext, rtol: float, atol: float, rule: Rule | None = None
) -> FloatArray | None:
    """The largest difference each entry of column ``path`` may show (same shape as ``ref``,
    NaN-free; ``inf`` where not compared), or :data:`NOT_COMPARED` for the whole column.

    ``ref`` is the reference's value (a number or a list, nulls allowed); see the module table.
    """
    rule = rule or rule_for(path)
    name, stat = canonical(path)
    x = _array(ref)
    per_tick = stat is None and _per_tick_name(name) and x.ndim >= 1 \
        and x.shape[0] == len(ctx.row_ticks)
    how = rule.how
    if how == "text":
        return NOT_COMPARED
    kind = kind_of(path, ctx)
    S, F = ctx.sigma_scale, NOISE_FLOOR_REL
    if how == "label_value":
        quantity = ctx.flat.get(f"{parent(path)}.quantity")
        how = "sigma_min" if isinstance(quantity, str) and quantity.endswith("sigma_min") \
            else "normwise"
    closed_loop = ctx.servo and ctx.ill_tick is not None
    if stat is not None and closed_loop and _per_tick_name(name):
        return NOT_COMPARED  # statistics over ticks the loop no longer reproduces
    if how in ("singular_values", "sigma_min"):
        allow = _tight(x, atol, rtol, per_tick) + F * S
    elif how == "w":
        allow = _tight(x, atol, rtol, per_tick) + F * S ** ctx.m(kind)
    elif how == "over_sigma_min":
        amplification: FloatArray | None = None
        if per_tick and kind is not None:
            rows = ctx.sigma_min_rows(kind)
            if rows is not None:
                smin = _row_broadcast(rows, x)
                with np.errstate(divide="ignore", invalid="ignore"):
                    amplification = np.where(smin > F * S, F * S / smin, np.inf)
        elif not per_tick:
            scalar = _scalar_amplification(path, ctx, kind)
            amplification = None if scalar is None else np.asarray(scalar)
        if amplification is None:
            allow = _tight(x, atol, rtol, per_tick)
        else:
            mag = _rows(x) if per_tick else np.asarray(float(np.linalg.norm(np.nan_to_num(x))))
            mag = _row_broadcast(mag, x) if per_tick else mag
            with np.errstate(invalid="ignore"):
                allow = np.where(np.isinf(amplification), np.inf,
                                 atol + mag * (rtol + np.where(np.isinf(amplification), 0.0,
                                                               amplification)))
    elif how == "singular_vector":
        s = ctx.sigma.get(kind or "")
        gap = (s[:, -2] - s[:, -1]) if s is not None and s.shape[1] > 1 else None
        if gap is None:
            allow = _tight(x, atol, rtol, per_tick)
        else:
            with np.errstate(divide="ignore"):
                extra = np.where(gap > 0, F * S / np.where(gap > 0, gap, 1.0), np.inf)
            extra = _row_broadcast(extra, x) if per_tick else np.asarray(float(extra.max()))
            allow = _tight(x, atol, rtol, per_tick) + extra
    elif how == "residual":
        command = "qd_cmd_rad_s" if name.endswith("cmd") else "qd_sent_rad_s"
        prefix = "samples.servo." if ctx.golden else "servo.trace."
        qd = ctx.flat.get(prefix + command)
        qd_norm = _rows(_array(qd)) if isinstance(qd, list) and qd else np.asarray(1.0)
        extra = (_row_broadcast(qd_norm, x) if per_tick and qd_norm.shape[:1] == x.shape[:1]
                 else np.asarray(float(np.max(qd_norm))))
        allow = _tight(x, atol, rtol, per_tick) + F * S * extra
        if ctx.servo:  # the residual of a closed-loop command: the loop's tolerance too
            allow = allow + _loop_allowance(x, atol, max(rtol, CLOSED_LOOP_RTOL), per_tick)
    elif how == "crosscheck_residual":
        allow = _tight(x, atol, rtol, per_tick) + F * max(S, 1.0) ** ctx.m(None)
    elif how == "fd_residual":
        step = ctx.flat.get("crosscheck.fd_step_rad")
        h = float(step) if isinstance(step, int | float) and step > 0 else math.inf
        allow = (_tight(x, atol, rtol, per_tick)
                 + 2.0 * FLOAT32_EPS * max(1.0, ctx.pose_scale_m) / h)
    elif how == "location":
        prefix, what = path.rsplit(".", 1)
        dx = location_uncertainty(ctx, prefix, kind) if kind is not None else math.inf
        allow = _tight(x, atol, rtol, per_tick) + dx * _location_rate(ctx, prefix, what)
    elif how in ("trace", "twist_fk", "outcome"):
        allow = _loop_allowance(x, atol, max(rtol, CLOSED_LOOP_RTOL), per_tick)
        if how == "twist_fk" and ctx.dt_s:
            allow = allow + 2.0 * FLOAT32_EPS * max(1.0, ctx.pose_scale_m) / ctx.dt_s
    else:  # normwise: well conditioned
        allow = _tight(x, atol, rtol, per_tick)
    allow = np.broadcast_to(np.asarray(allow, dtype=np.float64), x.shape).copy()
    allow[np.isnan(allow)] = np.inf  # inf x 0: an undetermined allowance is not a tight one
    if per_tick and ctx.servo and ctx.ill_tick is not None:
        late = np.array([t >= ctx.ill_tick for t in ctx.row_ticks])
        allow[late] = np.inf
    return allow


def class_of(path: str) -> ToleranceClass:
    """The tolerance class of a column (shown beside a difference)."""
    return rule_for(path).tclass


def describe_allowance(path: str) -> str:
    """``class (allowance): reason`` of a column, for reports."""
    rule = rule_for(path)
    return f"{rule.tclass.value} ({rule.how}): {rule.reason}"


def late_rows(ctx: ClassContext) -> Sequence[int]:
    """Rows of per-tick columns at or after the first ill-conditioned tick (not compared)."""
    if not ctx.servo or ctx.ill_tick is None:
        return []
    return [i for i, t in enumerate(ctx.row_ticks) if t >= ctx.ill_tick]
