"""Align two records run at different rates on a common axis, so their traces compare.

Two runs of the same lab at different control rates (``--rate 500`` vs 1000 Hz) have different
ticks, so tick ``k`` of one is not tick ``k`` of the other. :func:`trace_alignment` pairs them up
on an axis both share:

* two **scripted sweeps** on the **elbow angle**, when both elbow traces are strictly monotone
  in the same direction: both drive the elbow along the same path, so every per-tick value is a
  function of the elbow angle;
* two **closed-loop servo runs**, or two **monitored motions**, on **time** (``traces.t_s``,
  strictly increasing in every record): a servo run's elbow follows from the loop, and a motion's
  elbow may turn back, so the elbow angle is no axis for them. A closed loop's control period
  is 1/rate, so at another rate it is another controller: what remains after the alignment is
  the loop's own difference, never "only sampling", and the verdict says so.

Then, on that axis:

* the record with more ticks (the finer one; the other record when both have as many) is the
  *source*: each of its per-tick columns is **linearly interpolated** along the axis onto the
  axis values of the other record (the *target*), at the target ticks inside the range both
  records cover; target ticks outside it are left out;
* a target point equal to a source point (to 1e-9 of the source step: the same instant sampled
  by both rates, e.g. every other tick of 1000 Hz at 500 Hz) takes the source value as it is, so
  null values (an unbounded kappa) survive;
* an integer, boolean or text column (``rank``, ``saturated``, ``joint_limits.joint``) is not
  interpolated: the target's value agrees when it equals the value at either neighbouring source
  tick (the change happened between them), else the nearer neighbour's value is compared;
* a null neighbour makes the interpolated value null;
* ``kappa`` and ``demand_rad_s`` grow like 1/sigma_min towards a rank loss, where a straight line
  between two ticks misses them badly; their reciprocals (sigma_min/sigma_max, sigma_min/speed)
  are smooth there, so they are interpolated as reciprocals (:data:`RECIPROCAL_COLUMNS`);
* on the elbow axis, ``traces.t_s`` is the time axis the records are *not* aligned on: shown,
  never deciding (the durations are compared in ``config.duration_s``); on the time axis it is
  the axis itself, shown, and ``traces.elbow_deg`` is compared like any other trace.

Linear interpolation between ticks ``h`` apart (along the axis) is off by up to
``h**2 / 8 * |f''|``: equal records at different rates agree to about that, not bit for bit,
except at the points both rates sampled. Loosen ``--rtol`` / ``--atol`` to the accuracy you
need; the per-tick table shows the largest error of every column.

Values that a run takes at ticks its own rate chooses (event values at the first tick past a
threshold, tick indices, sampled minima and maxima, the ellipse ticks, the cross-check postures
picked from the trajectory, label messages) cannot agree bit for bit at another rate:
:func:`sampled_reason` names them, and :mod:`jacolab.compare.pair` shows them without letting
them decide. Crossing angles are compared with a tolerance of one elbow step of the coarser
record at the crossing (:meth:`Alignment.crossing_step_deg`): both records report the first tick
past the same crossing, so their angles differ by less than that step. The sub-tick
(interpolated) crossing angles get the same tolerance: each lies between the two ticks around
the crossing, so two rates' values also differ by less than the coarser step.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from jacolab.compare.flatten import leaf_key, section, split_path
from jacolab.record.models import EvidenceRecord

SNAP = 1e-9
"""A target point within SNAP x (source step) of a source point is that source tick."""
Axis = Literal["elbow_deg", "t_s"]
"""The trace two records are aligned on: the elbow angle [deg] or time [s]."""
AXIS_WORDS: dict[str, tuple[str, str]] = {"elbow_deg": ("the elbow angle", "deg"),
                                          "t_s": ("time", "s")}
CROSSING_ANGLE_COLUMNS = (
    "elbow_deg", "first_down_elbow_deg",
    "elbow_deg_interpolated", "first_down_elbow_deg_interpolated",
)
RECIPROCAL_COLUMNS = frozenset({"kappa", "demand_rad_s"})
"""Per-tick columns interpolated as 1/x (unbounded at a rank loss, their reciprocal is not)."""
SAMPLED_SECTIONS = frozenset({"ellipses"})
MOTION_SAMPLING_FIELDS = frozenset({"rate_hz", "median_step_s", "min_step_s", "max_step_s",
                                    "max_gap_factor"})
CROSSCHECK_PANEL_FIELDS = frozenset({"panel", "panel_size", "n_trajectory", "n_crossing",
                                     "max_abs_linear", "max_abs_angular", "max_abs_det",
                                     "per_posture_linear", "per_posture_angular",
                                     "per_posture_det", "worst_posture", "diagnosis", "summary"})


@dataclass(frozen=True)
class Alignment:
    """How the ``source`` record's ticks map onto the ``target`` record's points on ``axis``."""

    axis: Axis
    """The trace aligned on: ``elbow_deg`` for sweeps, ``t_s`` for servo runs and motions."""
    closed_loop: bool
    """Both records are closed-loop servo runs (another rate is another controller)."""
    interpolated: Literal["reference", "other"]
    """Which record's traces were interpolated (the one with more ticks)."""
    target_ticks: np.ndarray
    """Ticks of the target record inside the common range of ``axis`` (the compared points)."""
    lo: np.ndarray
    """Source tick below (in sweep order) each compared point."""
    weight: np.ndarray
    """Weight of source tick ``lo + 1``: value = (1 - weight) src[lo] + weight src[lo + 1]."""
    ref_ticks: int
    other_ticks: int
    ref_rate_hz: float
    other_rate_hz: float
    overlap: tuple[float, float]
    """The range of ``axis`` both records cover, in its unit (deg or s)."""
    coincident: int
    """Compared points where a source tick lies at the same place on the axis (no interpolation
    needed)."""
    target_elbow_deg: np.ndarray
    """The target record's whole elbow trace (for the crossing-angle step)."""

    @property
    def target(self) -> Literal["reference", "other"]:
        return "other" if self.interpolated == "reference" else "reference"

    @property
    def n_points(self) -> int:
        return len(self.target_ticks)

    def crossing_step_deg(self, tick: int | None) -> float:
        """The coarser (target) record's elbow step into ``tick``: |elbow[tick] - elbow[tick-1]|."""
        e = self.target_elbow_deg
        if tick is None or not 0 < tick < len(e):
            return float(np.max(np.abs(np.diff(e)))) if len(e) > 1 else 0.0
        return abs(float(e[tick] - e[tick - 1]))

    @property
    def axis_words(self) -> str:
        """The axis in words: "the elbow angle" or "time"."""
        return AXIS_WORDS[self.axis][0]

    @property
    def axis_unit(self) -> str:
        """The axis's unit: "deg" or "s"."""
        return AXIS_WORDS[self.axis][1]

    def describe(self) -> str:
        """One paragraph: what was interpolated onto what, how, and over which range."""
        src, tgt = self.interpolated, self.target
        n_src = self.ref_ticks if src == "reference" else self.other_ticks
        n_tgt = self.other_ticks if src == "reference" else self.ref_ticks
        a, b = self.overlap
        points = "elbow angles" if self.axis == "elbow_deg" else "tick times"
        loop = (" Both are closed-loop servo runs, whose control period is 1/rate: at another "
                "rate the loop is another controller, so a difference left after the "
                "alignment is the loop's own, not only sampling's." if self.closed_loop else "")
        return (f"Aligned on {self.axis_words}: the rates differ ({_g(self.ref_rate_hz)} Hz, "
                f"{self.ref_ticks} ticks in the reference; {_g(self.other_rate_hz)} Hz, "
                f"{self.other_ticks} ticks in the other), so the per-tick traces of the {src} "
                f"record ({n_src} ticks) were linearly interpolated in {self.axis_words} onto "
                f"{self.n_points} of the {n_tgt} {points} of the {tgt} record, those inside "
                f"the range both cover ({_g(a)} to {_g(b)} {self.axis_unit}); "
                f"{self.coincident} of them fall on a tick of both records and are taken as "
                "they are. Integer and boolean columns (rank, saturated) agree where they "
                "equal either neighbouring tick. The tolerance applies to these interpolated "
                f"values.{loop}")


def _g(x: float) -> str:
    return f"{x:.6g}"


def _monotone(e: np.ndarray) -> int:
    """+1 strictly increasing, -1 strictly decreasing, 0 otherwise (or fewer than 2 ticks)."""
    if len(e) < 2 or not np.all(np.isfinite(e)):
        return 0
    d = np.diff(e)
    return 1 if np.all(d > 0) else (-1 if np.all(d < 0) else 0)


def is_sweep(record: EvidenceRecord) -> bool:
    """A scripted sweep (not a recorded motion, not a closed loop)."""
    return record.kind == "sweep"


def run_kind(record: EvidenceRecord) -> Literal["sweep", "servo", "motion"]:
    """What produced the record's ticks: a scripted sweep, a closed loop or a monitored motion
    (its ``kind``; a kind registered later aligns as a sweep)."""
    if record.kind in ("servo", "motion"):
        return "servo" if record.kind == "servo" else "motion"
    return "sweep"


def trace_alignment(ref: EvidenceRecord, other: EvidenceRecord) -> Alignment | None:
    """The alignment of two records at different rates, or None to compare tick by tick.

    Two sweeps align on the elbow angle, two servo runs or two motions on time (module
    docstring). None when the rates are equal (behaviour unchanged), when the records are of
    different kinds (a sweep and a servo run), when the axis trace is not strictly monotone or
    the two run in opposite directions, or when their ranges do not overlap.
    """
    kind = run_kind(ref)
    if ref.config.rate_hz == other.config.rate_hz or run_kind(other) != kind:
        return None
    axis: Axis = "elbow_deg" if kind == "sweep" else "t_s"
    e_ref = np.asarray(getattr(ref.traces, axis), dtype=float)
    e_oth = np.asarray(getattr(other.traces, axis), dtype=float)
    direction = _monotone(e_ref)
    if direction == 0 or _monotone(e_oth) != direction:
        return None
    interpolated: Literal["reference", "other"] = (
        "reference" if len(e_ref) > len(e_oth) else "other")
    src, tgt = (e_ref, e_oth) if interpolated == "reference" else (e_oth, e_ref)
    low, high = max(src.min(), tgt.min()), min(src.max(), tgt.max())
    if not low < high:
        return None
    inside = np.flatnonzero((tgt >= low) & (tgt <= high))
    xs = src * direction  # increasing
    x = tgt[inside] * direction
    hi = np.clip(np.searchsorted(xs, x, side="left"), 1, len(xs) - 1)
    lo = hi - 1
    step = xs[hi] - xs[lo]
    weight = np.clip((x - xs[lo]) / step, 0.0, 1.0)
    weight = np.where(weight < SNAP, 0.0, np.where(weight > 1 - SNAP, 1.0, weight))
    coincident = int(np.sum((weight == 0.0) | (weight == 1.0)))
    return Alignment(axis, kind == "servo", interpolated, inside, lo, weight, len(e_ref),
                     len(e_oth), ref.config.rate_hz, other.config.rate_hz,
                     (float(low), float(high)), coincident,
                     np.asarray(other.traces.elbow_deg if interpolated == "reference"
                                else ref.traces.elbow_deg, dtype=float))


def _leaves(values: list[Any]) -> tuple[bool, bool]:
    """(has a float, has a str/bool) among the leaves of a nested list."""
    has_float = has_other = False
    stack = [values]
    while stack:
        for v in stack.pop():
            if isinstance(v, list):
                stack.append(v)
            elif isinstance(v, bool | str):
                has_other = True
            elif isinstance(v, float):
                has_float = True
    return has_float, has_other


def _interpolate_numbers(values: list[Any], al: Alignment, reciprocal: bool = False) -> list[Any]:
    a = np.array([[math.nan if v is None else v for v in row] if isinstance(row, list)
                  else (math.nan if row is None else row) for row in values], dtype=float)
    w = al.weight.reshape((-1,) + (1,) * (a.ndim - 1))
    lo, hi = a[al.lo], a[al.lo + 1]
    with np.errstate(invalid="ignore", divide="ignore"):
        mixed = (1.0 - w) * lo + w * hi
        if reciprocal:
            mixed = 1.0 / ((1.0 - w) / lo + w / hi)
    out = np.where(w == 0.0, lo, np.where(w == 1.0, hi, mixed))
    return _to_list(out)


def _to_list(a: np.ndarray) -> list[Any]:
    return [None if isinstance(v, float) and math.isnan(v) else v for v in a.tolist()] \
        if a.ndim == 1 else [_to_list(row) for row in a]


def _neighbour_values(values: list[Any], target: list[Any], al: Alignment) -> list[Any]:
    out = []
    for k, (lo, w) in enumerate(zip(al.lo.tolist(), al.weight.tolist(), strict=True)):
        below, above = values[lo], values[lo + 1]
        if w == 0.0:
            out.append(below)
        elif w == 1.0:
            out.append(above)
        else:
            out.append(target[k] if target[k] in (below, above) else
                       (below if w < 0.5 else above))
    return out


def align_columns(ref_flat: dict[str, Any], other_flat: dict[str, Any],
                  al: Alignment) -> list[str]:
    """Replace every per-tick column of both flattened records by its aligned values, in place.

    Returns the aligned column names. A per-tick column has one entry per tick in each record.
    """
    aligned = []
    src, tgt = (ref_flat, other_flat) if al.interpolated == "reference" else (other_flat,
                                                                             ref_flat)
    n_src, n_tgt = ((al.ref_ticks, al.other_ticks) if al.interpolated == "reference"
                    else (al.other_ticks, al.ref_ticks))
    for path in list(src):
        s, t = src[path], tgt.get(path)
        if not (isinstance(s, list) and isinstance(t, list) and len(s) == n_src
                and len(t) == n_tgt):
            continue
        t_points = [t[i] for i in al.target_ticks.tolist()]
        has_float, has_other = _leaves(s)
        try:
            s_points = (_interpolate_numbers(s, al, leaf_key(path) in RECIPROCAL_COLUMNS)
                        if has_float and not has_other
                        else _neighbour_values(s, t_points, al))
        except ValueError:  # ragged rows: leave the column as it is (compared as shapes)
            continue
        src[path], tgt[path] = s_points, t_points
        aligned.append(path)
    return aligned


def sampled_reason(path: str, axis: Axis = "elbow_deg") -> str | None:
    """Why a column's value depends on which ticks the rate produced, or None.

    Such columns are shown, never deciding, when two records are aligned (on ``axis``).
    """
    if path == "config.rate_hz":
        return "the rates differ (the reason the traces were aligned)"
    top = section(path)
    parts = [p.split("[", 1)[0] for p in split_path(path)]
    key = leaf_key(path)
    if path == "traces.t_s":
        return ("the time axis: the traces are aligned on the elbow angle instead"
                if axis == "elbow_deg" else "the time axis the traces are aligned on")
    if key == "dt_s":
        return "the control period, 1/rate"
    if top == "motion" and key in MOTION_SAMPLING_FIELDS:
        return "how the motion file was sampled (its traces are compared instead)"
    if top == "motion" and key in ("path", "sha256", "rate_hz_given"):
        return "the motion file: another rate is another file (its traces are compared instead)"
    if top == "traces":
        return None  # aligned and compared
    if key == "tick" or key.endswith(("_tick", "_ticks")) or key == "n_samples" or (
            key == "t_s" and top != "traces"):
        return "a tick index or the time of a tick the rate chose"
    if top in SAMPLED_SECTIONS:
        return "taken at a tick the rate chose"
    if top == "summary" and key != "min_rank":
        return "an extreme over the sampled ticks (the traces are compared instead)"
    if top == "full_extension" and (key.startswith("reached_") or key in (
            "run_rad", "condition_met", "statement")):
        return "the refined minimum restated, found from the sampled ticks (the traces are "\
            "compared instead)"
    if top in ("events", "outcomes") and not path.endswith("[#]"):
        if key in CROSSING_ANGLE_COLUMNS:
            return None  # compared within one elbow step
        if top == "events" and key not in ("kind", "threshold", "direction"):
            return "a value at the first tick past the threshold"
        return None
    if top == "joint_limits" and "closest" in parts:
        return "taken at a tick the rate chose"
    if top == "crosscheck" and any(p in CROSSCHECK_PANEL_FIELDS for p in parts):
        return "the cross-check panel includes postures taken at ticks of the trajectory"
    if top == "failures" and key == "message":
        return "a sentence quoting figures measured at ticks"
    if top == "failures" and key == "value":
        return "a figure measured at the tick the label names"
    return None


def is_crossing_angle(path: str) -> bool:
    """An event's or outcome's elbow angle: compared within one elbow step when aligned."""
    return section(path) in ("events", "outcomes") and leaf_key(path) in CROSSING_ANGLE_COLUMNS


def crossing_column_tick(flat: Mapping[str, Any], path: str) -> int | None:
    """The target record's tick of a crossing-angle column (events[..].tick, first_down_tick)."""
    head = path.rsplit(".", 1)[0]
    tick = flat.get(f"{head}.tick", flat.get(f"{head}.first_down_tick"))
    return tick if isinstance(tick, int) and not isinstance(tick, bool) else None
