"""The ``plan`` record kind (``jacolab plan``): two planned paths and their singularity profiles.

A :class:`PlanRecord` is an EvidenceRecord whose traces are the **manipulability** path run as a
timed motion through the monitor loop (events, refined minima and failure labels as for any
motion), plus a required ``plan`` section (:class:`PlanSection`): per path its waypoints, length,
planning time, OMPL's status, the dense singularity profile (:class:`PathProfile`) and the
monitor's summary of the path as a timed motion, so ``jacolab compare`` shows both paths.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from jacolab.base import StrictModel
from jacolab.record.models import (
    EvidenceRecord,
    FailureLabel,
    Finite,
    Kind,
    KindSummary,
    register_record_kind,
)

PathName = Literal["plain", "manipulability"]


class KindProfile(StrictModel):
    """One Jacobian kind's metrics at every profile sample of a path (row k is sample k)."""

    kind: Kind
    sigma_min: list[Finite]
    w: list[Finite]
    kappa: list[Finite | None] = Field(description="null at a rank loss (kappa unbounded).")
    min_sigma_min: Finite
    min_w: Finite
    mean_sigma_min: Finite = Field(
        description="Length-weighted mean: integral of sigma_min ds / length (trapezoid rule "
        "over the samples, s the joint-space arc length).")
    mean_w: Finite = Field(description="Length-weighted mean of w (as mean_sigma_min).")


class PathProfile(StrictModel):
    """The path sampled densely along every edge (not only at its waypoints) by the evaluator
    the planner's cost uses (Pinocchio Jacobian, SVD)."""

    step_rad: Finite = Field(description="Largest joint-space distance between samples (rad).")
    s_rad: list[Finite] = Field(description="Arc length of each sample from the start (rad).")
    edge: list[int] = Field(description="Index of the edge (waypoint i -> i + 1) of each sample.")
    q_rad: list[list[Finite]] = Field(description="Joint positions of each sample (rad).")
    kinds: list[KindProfile]


class PlannedPath(StrictModel):
    """One planned path."""

    name: PathName
    objective: str = Field(description="What the planner minimised (cost formula).")
    waypoints_q_rad: list[list[Finite]] = Field(
        description="Waypoints (rad, robot.joint_names order): the start first, the goal last "
        "when reached.")
    length_rad: Finite = Field(description="Euclidean joint-space length of the polyline (rad).")
    planning_time_s: Finite = Field(description="Wall-clock time of solve (+ simplify) (s).")
    iterations_run: int | None = Field(None, description="Iterations the planner made (the "
                                       "unit is plan.iteration_unit); null in a record made "
                                       "before the iteration budget.")
    ended_by: Literal["iterations", "time", "planner"] | None = Field(
        None, description="What ended the run: the iteration budget, the wall-clock cap (then "
        "the path depends on the machine's speed), or the planner itself (BIT* proved its path "
        "optimal); null in a record made before the iteration budget.")
    status: str = Field(description="OMPL's planner status (Exact solution, Approximate ...).")
    reached: bool = Field(description="The path ends at the goal (an exact solution).")
    goal_distance_rad: Finite = Field(description="Distance from the path's end to the goal.")
    cost_value: Finite = Field(description="The path's cost under its objective.")
    cost_evaluations: int = Field(description="Edges whose cost the objective computed.")
    states_checked: int = Field(description="States the validity callback checked.")
    profile: PathProfile
    duration_s: Finite = Field(description="Length of the path as a timed motion (s).")
    monitored: list[KindSummary] = Field(
        description="The monitor loop's summary of the path run as a timed motion.")
    monitored_failures: list[FailureLabel] = Field(
        description="Failure labels of the path as a timed motion (the manipulability path's "
        "are also the record's).")


class PlanSection(StrictModel):
    """What was planned, how, and the two paths."""

    start_q_rad: list[Finite]
    goal_q_rad: list[Finite]
    lower_rad: list[Finite] = Field(description="Planning bounds: the URDF limits (rad; +-pi "
                                    "for a continuous joint).")
    upper_rad: list[Finite]
    straight_length_rad: Finite = Field(description="|goal - start| (rad).")
    planner: str = Field(description="OMPL geometric planner (both paths).")
    budget_s: Finite = Field(description="Wall-clock cap per path (s); the whole budget when "
                             "budget_kind is 'time'.")
    budget_kind: Literal["iterations", "time"] = Field(
        "time", description="'iterations': each run stops after `iterations` (or at the budget_s "
        "cap), the same work on every machine, so the seed reproduces the path; 'time': the "
        "wall-clock budget_s alone (a record made before the iteration budget).")
    iterations: int | None = Field(None, description="Iteration budget per path (null: time).")
    iteration_unit: str | None = Field(None, description="What one iteration is for this "
                                       "planner (its numIterations, or termination polls).")
    seed: int = Field(description="ompl.util.RNG.setSeed before each planning run.")
    weight: Finite = Field(description="Weight of the singularity penalty in the "
                           "manipulability cost.")
    w_ref: Finite = Field(description="Median full-Jacobian w over 1024 seeded uniform "
                          "postures in the bounds: the penalty's scale.")
    penalty: str = Field(description="The singularity penalty p(q).")
    validity: str = Field(description="Which states are valid.")
    timing: str = Field(description="How a path becomes a timed motion for the monitor.")
    traced: PathName = Field(description="The path whose timed motion is the record's traces.")
    paths: list[PlannedPath]


@register_record_kind
class PlanRecord(EvidenceRecord):
    """A planning run (``jacolab plan``): traces of the manipulability path, both paths in
    ``plan``."""

    kind: Literal["plan"] = "plan"
    plan: PlanSection = Field(description="The planning problem and both planned paths.")
    servo: None = None
    motion: None = None
