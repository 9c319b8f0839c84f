"""The column registry: which tolerance class every compared value of a record belongs to.

``jacolab compare``, ``jacolab reproduce`` and ``jacolab golden`` flatten a record (or a golden
reference) into named columns (:mod:`jacolab.compare.flatten`: ``traces.kinds.full.sigma_min``,
``summary[full].refined.elbow_deg``, ``failures[full,rank_deficient,control].value`` ...). Each
column belongs to exactly one :class:`ToleranceClass`, found by :func:`rule_for` from the first
matching entry of :data:`RULES`; the class says how far two runs may differ and *why*, from the
conditioning of the computation that produced the value. The arithmetic of each class (how much
error a value is allowed, given the rest of the reference record) is
:mod:`jacolab.compare.classes`.

The figures behind the constants (measured 2026-12-22, ``../shared/FACTS.md``): LAPACK's SVD is
backward stable, so a computed singular value is off by up to about ``c eps sigma_max``
(``eps = 2.2e-16``) whatever its size; across OpenBLAS kernels (Haswell, Nehalem, Sandybridge)
well-separated singular values agree to about 1e-15 relative, singular values at an exact rank
loss are pure rounding (4.95e-17 vs 8.01e-17 vs 0), the location of a flat minimum moves by about
``sqrt(eps)`` relative, and PyBullet's closed loop on the Panda moves joint angles by up to
1.1e-10 rad and measured twists by up to 3.6e-7 of their scale (a branch in its constraint
solver, at a well-conditioned tick: kappa 18).

Golden references store the same columns under other names (``samples.traces...``,
``samples.servo...``, ``whole_run.<column>.<statistic>``); :func:`canonical` maps them back so one
rule serves records and goldens alike.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum
from functools import lru_cache

from jacolab.kinematics.noise_floor import SIGMA_NOISE_FLOOR_RTOL


class ToleranceClass(StrEnum):
    """How a value may differ between two runs of the same spec on different machines
    (:data:`CLASS_REASONS` gives each class's reason)."""

    WELL_CONDITIONED = "well_conditioned"
    NOISE_FLOOR = "noise_floor"
    EXTREMUM_LOCATION = "extremum_location"
    CLOSED_LOOP = "closed_loop"
    LABEL = "label"
    EXACT = "exact"


CLASS_REASONS: dict[ToleranceClass, str] = {
    ToleranceClass.WELL_CONDITIONED: (
        "Computed by backward-stable arithmetic away from any rank loss: differences are a few "
        "ulp of the value's scale, so a tight normwise relative tolerance (``rtol``, default "
        "1e-9, about 1e7 ulp) holds everywhere and a 1% change is 1e7 times outside it. Vectors "
        "(a joint vector, a unit direction, a twist) are compared normwise, against the norm of "
        "the reference row: a component that is zero up to rounding in a unit vector is not a "
        "'relative' change."),
    ToleranceClass.NOISE_FLOOR: (
        "A singular value, or a quantity built on one (``w``, ``kappa``, the joint-speed "
        "demand, a least-squares residual, a cross-check residual), whose rounding error is "
        "absolute, about ``c eps sigma_max``, not relative. Below :data:`NOISE_FLOOR_REL` x "
        "``sigma_max`` a value is rounding: both sides below the floor are equal, whatever the "
        "bits (a sigma_min at an exact rank loss is 0 on one kernel and 8e-17 on another). "
        "Ratios over sigma_min (``kappa``, demand) inherit a relative error of "
        "``NOISE_FLOOR_REL x kappa``; a singular vector one of ``NOISE_FLOOR_REL x sigma_max / "
        "gap`` (gap to the next singular value)."),
    ToleranceClass.EXTREMUM_LOCATION: (
        "Where a refined minimum lies (its path parameter, time, elbow angle, joint vector, "
        "final bracket). At a minimum the function is flat, so a rounding change ``df`` of the "
        "function moves the minimiser by ``sqrt(2 df / f'')`` (or ``df / slope`` at a V-shaped "
        "rank loss): the tolerance, in the value's own units, comes from the curvature measured "
        "at the minimum in the reference record. The value at the minimum is compared by its "
        "own class (noise floor)."),
    ToleranceClass.CLOSED_LOOP: (
        "A closed-loop trace (physics in the loop). Before the controller's Jacobian is "
        "ill-conditioned (kappa at most :data:`KAPPA_ILL_CONDITIONED`), traces are compared "
        "against their column's scale with :data:`CLOSED_LOOP_RTOL`, which covers the physics "
        "engine's rounding branches; from the first ill-conditioned tick on, rounding is "
        "amplified by kappa at every tick and the traces are not compared: the outcome (stopped "
        "or not, which tick, peak speed ratio, failure labels) decides instead."),
    ToleranceClass.LABEL: (
        "Formatted text: a failure label's message, a cross-check summary sentence. It prints "
        "numbers of other classes to a few digits, so the text never decides; the label's "
        "structured fields (category, code, kind, tick, and its ``value`` by the value's own "
        "class) do."),
    ToleranceClass.EXACT: (
        "Configuration, names, counts, ticks, booleans and integers: equal or different."),
}
"""Why each class compares as it does; stated in every golden reference's tolerance."""


NOISE_FLOOR_REL = SIGMA_NOISE_FLOOR_RTOL
"""A singular value below ``NOISE_FLOOR_REL x sigma_max`` (1e-12) is rounding: the one floor of
:mod:`jacolab.kinematics.noise_floor`, shared with the figures (SVD backward error is
``c eps sigma_max`` with ``eps = 2.2e-16``; measured rank-loss values are below 1e-16 x
sigma_max, so the floor leaves a factor of about 1e4)."""

CLOSED_LOOP_RTOL = 1e-5
"""Closed-loop traces agree to this fraction of their column's scale before the loop is
ill-conditioned (measured across OpenBLAS kernels: at most 3.6e-7 for the Panda's measured twist,
7.5e-8 for measured joint speeds, 7e-11 for joint angles; a 1% change is still 1000 times
outside)."""

KAPPA_ILL_CONDITIONED = CLOSED_LOOP_RTOL / NOISE_FLOOR_REL
"""The controller's input is ill-conditioned once its condition number exceeds 1e7: a rounding
perturbation of ``NOISE_FLOOR_REL`` in the Jacobian then changes the command by more than
:data:`CLOSED_LOOP_RTOL`, and the loop feeds that change back every tick."""

FLOAT32_EPS = 2.0 ** -23
"""Unit roundoff of single precision: PyBullet returns link poses as float32, so a pose component
of size ``p`` is known to ``p x FLOAT32_EPS``, and a twist differenced over ``dt`` to
``2 p FLOAT32_EPS / dt``."""


@dataclass(frozen=True)
class Rule:
    """One entry of the registry: the class of the columns matching ``pattern``, and how."""

    pattern: str
    """A regular expression on the canonical column name (see :func:`canonical`)."""
    tclass: ToleranceClass
    how: str
    """Which allowance of the class applies (:mod:`jacolab.compare.classes` implements each):
    ``normwise``, ``singular_values``, ``sigma_min``, ``w``, ``over_sigma_min``,
    ``singular_vector``, ``residual``, ``crosscheck_residual``, ``fd_residual``, ``location``,
    ``trace``, ``twist_fk``, ``outcome``, ``label_value``, ``text``, ``exact``."""
    reason: str


_K = r"[^.\]]+"  # one element name or key
_TRACE = r"traces\.kinds\." + _K
_SUMMARY = r"summary\[" + _K + r"\]"

RULES: tuple[Rule, ...] = (
    # formatted text never decides; the structured fields do
    Rule(r"failures\[.*\]\.message", ToleranceClass.LABEL, "text",
         "a sentence printing figures of other classes to a few digits"),
    Rule(r"crosscheck\.(summary|diagnoses)", ToleranceClass.LABEL, "text",
         "a sentence printing the cross-check residuals to three digits"),
    Rule(r"full_extension\.(statement|run_rad|reached_(sigma_min|elbow_deg|t_s))",
         ToleranceClass.LABEL, "text",
         "a restatement of summary[full].refined (and its joint vector), compared there by "
         "their own classes"),
    Rule(r"failures\[.*\]\.value", ToleranceClass.LABEL, "label_value",
         "the label's measured figure, compared by the class of its quantity"),
    # the refined minimum: its value by the noise floor, its location by the curvature
    Rule(_SUMMARY + r"\.(refined|minima\[\d+\])\.(sigma_min|sampled_sigma_min)",
         ToleranceClass.NOISE_FLOOR, "sigma_min",
         "a singular value; at an exact rank loss pure rounding"),
    Rule(_SUMMARY + r"\.(refined|minima\[\d+\])\.(s|t_s|elbow_deg|q_rad|bracket_elbow_deg)",
         ToleranceClass.EXTREMUM_LOCATION, "location",
         "where a flat minimum lies moves with the rounding of the function"),
    # singular values and what is built on them
    Rule(_TRACE + r"\.sigma", ToleranceClass.NOISE_FLOOR, "singular_values",
         "singular values carry an absolute rounding error of c eps sigma_max"),
    Rule(r"(" + _TRACE + r"\.sigma_min|servo\.trace\.control_sigma_min|" + _SUMMARY
         + r"\.min_sigma_min|events\[.*\]\.sigma_min|servo\.outcome\.min_sigma_min|"
         r"servo\.events\[.*\]\.sigma_min|ellipses\[.*\]\.semi_axes_mps|"
         r"servo\.ellipses\[.*\]\.semi_axes_mps|servo\.force_duals\[.*\]\.sigma.*)",
         ToleranceClass.NOISE_FLOOR, "sigma_min",
         "a singular value carries an absolute rounding error of c eps sigma_max"),
    Rule(r"(" + _TRACE + r"\.w|" + _SUMMARY + r"\.min_w|events\[.*\]\.w)",
         ToleranceClass.NOISE_FLOOR, "w",
         "w is a product of singular values: rounding of sigma_min times the others"),
    Rule(r"(" + _TRACE + r"\.(kappa|demand_rad_s)|servo\.trace\.control_kappa|" + _SUMMARY
         + r"\.(max_kappa|max_demand_rad_s)|events\[.*\]\.(kappa|joint_speed_rad_s)|"
         r"servo\.events\[.*\]\.kappa)",
         ToleranceClass.NOISE_FLOOR, "over_sigma_min",
         "a ratio over sigma_min: relative error NOISE_FLOOR_REL x kappa"),
    Rule(_TRACE + r"\.u_min", ToleranceClass.NOISE_FLOOR, "singular_vector",
         "a singular vector: error NOISE_FLOOR_REL x sigma_max / gap"),
    Rule(r"servo\.trace\.residual_(cmd|sent)|servo\.outcome\.max_residual_cmd",
         ToleranceClass.NOISE_FLOOR, "residual",
         "a least-squares residual |J qd - v|, rounding of size eps |J| |qd|"),
    Rule(r"crosscheck\.pairs\[[^\]]*finite_difference[^\]]*\]\.(max_abs|per_posture)_"
         r"(linear|angular|det)", ToleranceClass.NOISE_FLOOR, "fd_residual",
         "a finite difference of single-precision poses: rounding of 2 FLOAT32_EPS |p| / h"),
    Rule(r"crosscheck\.pairs\[.*\]\.worst_posture", ToleranceClass.LABEL, "text",
         "the panel index of a pair's largest residual: the argmax of values at their rounding "
         "floor (~1e-16 between analytic Jacobians, float32 rounding for finite differences), "
         "which moves with the last bits (measured: 9 vs 31 under Nehalem for mujoco vs "
         "pinocchio); the pair's residuals and agree flag decide"),
    Rule(r"crosscheck\.pairs\[.*\]\.(max_abs|per_posture)_(linear|angular|det)",
         ToleranceClass.NOISE_FLOOR, "crosscheck_residual",
         "the largest difference between two Jacobians that agree: rounding, absolute"),
    # the closed loop
    Rule(r"servo\.trace\.twist_fk", ToleranceClass.CLOSED_LOOP, "twist_fk",
         "differenced single-precision poses over dt, in the loop"),
    Rule(r"servo\.trace\..*", ToleranceClass.CLOSED_LOOP, "trace",
         "a state or command of the closed loop, physics in the loop"),
    Rule(r"servo\.outcome\.(peak_joint_speed_ratio|peak_command_ratio|max_path_deviation_m|"
         r"distance_along_line_m|max_distance_along_line_m|final_speed_mps|final_elbow_deg|"
         r"time_to_stop_s|safety_stop\..*)",
         ToleranceClass.CLOSED_LOOP, "outcome",
         "a figure of the closed loop's outcome, compared after the trace is not"),
)

_COMPILED = tuple((re.compile(rule.pattern), rule) for rule in RULES)

DEFAULT_RULE = Rule(".*", ToleranceClass.WELL_CONDITIONED, "normwise",
                    "backward-stable arithmetic away from a rank loss")
EXACT_RULE = Rule(".*", ToleranceClass.EXACT, "exact", "not a floating-point result")

STATISTICS = ("min", "max", "mean")


def canonical(path: str) -> tuple[str, str | None]:
    """The record column a (golden or record) column name stands for, and its statistic.

    ``samples.traces.kinds.full.w`` -> ``("traces.kinds.full.w", None)``;
    ``samples.servo.tool_pos_m`` -> ``("servo.trace.tool_pos_m", None)``;
    ``whole_run.traces.kinds.full.w.min`` -> ``("traces.kinds.full.w", "min")``;
    ``whole_run.servo.trace.damping.mean`` -> ``("servo.trace.damping", "mean")``.
    Record columns come back unchanged with statistic None.
    """
    if path.startswith("samples.servo."):
        return "servo.trace." + path[len("samples.servo."):], None
    if path.startswith("samples."):
        return path[len("samples."):], None
    if path.startswith("whole_run."):
        column, _, stat = path[len("whole_run."):].rpartition(".")
        return column, stat
    return path, None


@lru_cache(maxsize=1 << 16)
def rule_for(path: str) -> Rule:
    """The registry entry of a column (its canonical name); :data:`DEFAULT_RULE` otherwise."""
    name, _ = canonical(path)
    for pattern, rule in _COMPILED:
        if pattern.fullmatch(name):
            return rule
    return DEFAULT_RULE


def first_ill_conditioned_tick(control_kappa: Sequence[float | None]) -> int | None:
    """The first tick whose control condition number is unbounded (null) or above
    :data:`KAPPA_ILL_CONDITIONED`; None when the loop stays well conditioned throughout."""
    for tick, kappa in enumerate(control_kappa):
        if kappa is None or kappa > KAPPA_ILL_CONDITIONED:
            return tick
    return None


def class_table() -> dict[str, str]:
    """``{class name: reason}`` for every class, as golden references and the docs state it."""
    return {tclass.value: CLASS_REASONS[tclass] for tclass in ToleranceClass}


# ---- the numbers of a record (``jacolab compare --numbers-only``) ------------------------------

NUMBER_SECTIONS = frozenset({"traces", "summary", "outcomes", "events", "ellipses", "failures",
                             "joint_limits", "straight_elbow", "crosscheck"})
"""Sections that hold what a run measured: per-tick traces, extremes, crossings and outcomes,
ellipses, failure labels, joint-limit distances, the straight elbow found from the geometry, the
cross-check residuals. Everything else (config, robot and its URDF hash, a motion file's path,
hash and unit, provenance, ids, latency, artifacts, metric definitions) says how the numbers
were obtained, not what they are."""
NUMBER_PREFIXES = ("servo.trace.", "servo.events", "servo.outcome.", "servo.force_duals",
                   "servo.ellipses", "plan.paths", "plan.straight_length_rad", "plan.w_ref")
"""The measured parts of the servo and plan sections (their other fields are settings)."""


@lru_cache(maxsize=1 << 16)
def is_number_column(path: str) -> bool:
    """True when column ``path`` is one of the record's numbers (:data:`NUMBER_SECTIONS`,
    :data:`NUMBER_PREFIXES`): what ``jacolab compare --numbers-only`` compares. Golden columns
    (``samples.*``, ``whole_run.*``) are numbers by construction."""
    name, _ = canonical(path)
    top = name.split(".", 1)[0].split("[", 1)[0]
    return top in NUMBER_SECTIONS or name.startswith(NUMBER_PREFIXES)
