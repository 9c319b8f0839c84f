"""OMPL in joint space: the problem, the two objectives, and one seeded planning run.

The state space is ``RealVectorStateSpace(n)`` bounded by the URDF joint limits (+-pi for a
continuous joint); every state inside them is valid (no obstacles: the validity callback returns
a Python ``bool``, never ``numpy.bool``, which OMPL's bindings reject with ``std::bad_cast``).
Two objectives:

* ``plain``: :class:`ompl.base.PathLengthOptimizationObjective` (Euclidean joint-space length,
  rad), and the solution then simplified (``SimpleSetup.simplifySolution``);
* ``manipulability``: a ``PathLengthOptimizationObjective`` subclass whose ``motionCost`` is
  ``integral (1 + weight * p(q)) ds`` along the edge, sampled every
  :data:`~jacolab.plan.evaluator.COST_STEP_RAD` (:meth:`~jacolab.plan.evaluator.
  SingularityEvaluator.edge_cost`), and whose ``motionCostHeuristic`` is the plain length, an
  admissible lower bound (the integrand is >= 1). Without that override an informed planner
  (BIT*) would take the straight line as proven optimal. Not simplified: the simplifier
  shortens by length and would undo the detour.

OMPL's random generator takes a seed only before it first draws (``ompl.util.RNG.setSeed``; a
later call is refused), so each run is made in a forked child process that seeds it first:
every plan of a process gets its own seed, and the parent never starts OMPL's generator (the
child leaves with ``os._exit``, as multiprocessing's fork children do, so nanobind's leak report
at interpreter exit never runs).

The budget: with ``iterations`` N, the run stops once the planner has made N iterations (its own
``numIterations()`` for BIT*, RRT*, Informed RRT* and SORRT*; for the other planners the number
of times the planner polled its termination condition, which these planners do once per loop),
or at the wall-clock cap ``budget_s``, whichever comes first (``plannerOrTerminationCondition``;
the count is evaluated first, at every poll). An iteration budget is the same work on every
machine, so the same seed gives the same path; a run the cap ended did less work on a slow
machine, and :attr:`PlanResult.ended_by` says so. With ``iterations=None`` the budget is the
wall-clock time alone, so an anytime planner refines further on a faster machine.
"""

from __future__ import annotations

import itertools
import math
import multiprocessing
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from jacolab.errors import PlanError
from jacolab.plan.evaluator import COST_STEP_RAD, SingularityEvaluator
from jacolab.plan.extra import require

FloatArray = NDArray[np.float64]

PLANNERS = ("BITstar", "RRTstar", "InformedRRTstar", "SORRTstar", "AORRTC", "PRMstar",
            "RRTConnect", "PRM", "RRT", "FMT")
"""OMPL's geometric planners jacolab offers (those ompl 2.0's bindings expose)."""

DEFAULT_PLANNER = "BITstar"
ITERATION_COUNTED = ("BITstar", "RRTstar", "InformedRRTstar", "SORRTstar")
"""Planners whose own ``numIterations()`` the iteration budget counts; the others' termination
polls are counted."""
MAX_ITERATIONS = 10_000_000
ENDED_BY = ("iterations", "time", "planner")
"""What ended a run: the iteration budget, the wall-clock cap, or the planner itself (BIT* stops
once its path is proven optimal; a non-anytime planner at its first solution)."""
OBJECTIVES = ("plain", "manipulability")

PLAIN_COST = "path length (Euclidean joint-space distance, rad), then simplified"
MANIP_COST = ("integral of (1 + weight * w_ref / max(w_full, 1e-9 w_ref)) ds along every edge "
              f"(samples every {COST_STEP_RAD:g} rad, trapezoid rule); heuristic: path length")


def check_planner(name: str) -> str:
    """``name`` if it is in :data:`PLANNERS`, else a PlanError naming the valid planners."""
    if name not in PLANNERS:
        raise PlanError(f"Unknown planner {name!r}; the planners are: {', '.join(PLANNERS)} "
                        f"(default {DEFAULT_PLANNER}).")
    return name


def check_iterations(iterations: int | None) -> int | None:
    """``iterations`` if None or in ``1..MAX_ITERATIONS``, else a PlanError naming the range."""
    if iterations is None:
        return None
    if isinstance(iterations, bool) or not isinstance(iterations, int) or not (
            1 <= iterations <= MAX_ITERATIONS):
        raise PlanError(f"--iterations {iterations!r} is not a valid iteration budget: give a "
                        f"whole number of planner iterations from 1 to {MAX_ITERATIONS:,} (the "
                        "run also stops at the --time cap), or --iterations 0 for a budget of "
                        "wall-clock time alone.")
    return iterations


def iteration_unit(planner: str) -> str:
    """What one unit of the iteration budget is for ``planner``."""
    if planner in ITERATION_COUNTED:
        return "planner iterations (numIterations)"
    return "termination-condition polls (one per planner loop)"


@dataclass(frozen=True)
class PlanResult:
    """One planning run: its path and what OMPL reported."""

    objective: str
    waypoints_q_rad: FloatArray
    """k x n waypoints, start first; ends at the goal when ``exact``."""
    status: str
    """OMPL's PlannerStatus as text (``Exact solution``, ``Approximate solution``, ...)."""
    exact: bool
    planning_time_s: float
    """Wall-clock time of ``solve`` (and of the simplification, for ``plain``)."""
    cost_evaluations: int
    """Edges the objective's ``motionCost`` was asked for (0 for the built-in plain cost)."""
    states_checked: int
    """States the validity callback was asked about."""
    cost_value: float
    """The path's cost under its objective (rad for plain; weighted rad for manipulability)."""
    iterations_run: int = 0
    """Iterations made (or termination polls, for a planner not in :data:`ITERATION_COUNTED`)."""
    ended_by: str = "time"
    """One of :data:`ENDED_BY`."""


def plan(evaluator: SingularityEvaluator, start: FloatArray, goal: FloatArray, *,
         objective: str, planner: str, budget_s: float, seed: int, weight: float,
         iterations: int | None = None) -> PlanResult:
    """One seeded planning run in a forked child (module docstring); OMPL imported there.

    ``iterations`` N stops it after N planner iterations, ``budget_s`` s being the cap; None:
    ``budget_s`` alone."""
    require("ompl.geometric", "jacolab plan (OMPL)")
    check_planner(planner)
    check_iterations(iterations)
    args = (evaluator, np.asarray(start, float), np.asarray(goal, float), objective, planner,
            float(budget_s), int(seed), float(weight), iterations)
    try:
        ctx = multiprocessing.get_context("fork")
    except ValueError:  # no fork (not Linux/macOS): plan here; the seed holds once per process
        return _plan_here(*args)
    parent, child = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_child, args=(child, args), daemon=True)
    proc.start()
    child.close()
    try:
        outcome = parent.recv()
    except EOFError:
        outcome = ("error", f"the planning process ended with exit code {proc.exitcode}")
    finally:
        proc.join()
        parent.close()
    if outcome[0] == "error":
        raise PlanError(f"OMPL planning failed ({planner}, {objective}): {outcome[1]}")
    result: PlanResult = outcome[1]
    return result


def _child(conn: Any, args: tuple[Any, ...]) -> None:
    try:
        conn.send(("ok", _plan_here(*args)))
    except Exception as exc:  # reported to the parent, which raises a PlanError
        conn.send(("error", f"{type(exc).__name__}: {exc}"))
    finally:
        conn.close()


def _plan_here(evaluator: SingularityEvaluator, start: FloatArray, goal: FloatArray,
               objective: str, planner: str, budget_s: float, seed: int,
               weight: float, iterations: int | None = None) -> PlanResult:
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_ERROR)
    ou.RNG.setSeed(seed)
    n = evaluator.dof
    space = ob.RealVectorStateSpace(n)
    bounds = ob.RealVectorBounds(n)
    for i in range(n):
        bounds.setLow(i, float(evaluator.lower_rad[i]))
        bounds.setHigh(i, float(evaluator.upper_rad[i]))
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)
    checked = [0]

    def valid(state: Any) -> bool:
        checked[0] += 1
        return bool(space.satisfiesBounds(state))

    setup.setStateValidityChecker(valid)
    s0, g0 = space.allocState(), space.allocState()
    for i in range(n):
        s0[i], g0[i] = float(start[i]), float(goal[i])
    setup.setStartAndGoalStates(s0, g0)
    si = setup.getSpaceInformation()

    def vec(state: Any) -> FloatArray:
        return np.array([state[i] for i in range(n)])

    evaluations = [0]
    if objective == "manipulability":
        def cost_of(a: FloatArray, b: FloatArray) -> float:
            return evaluator.edge_cost(a, b, weight)

        class Manipulability(ob.PathLengthOptimizationObjective):
            def motionCost(self, s1: Any, s2: Any) -> Any:
                evaluations[0] += 1
                return ob.Cost(cost_of(vec(s1), vec(s2)))

            def motionCostHeuristic(self, s1: Any, s2: Any) -> Any:
                return ob.Cost(float(np.linalg.norm(vec(s1) - vec(s2))))

        obj = Manipulability(si)
    elif objective == "plain":
        obj = ob.PathLengthOptimizationObjective(si)
    else:
        raise PlanError(f"Unknown objective {objective!r}; the objectives are "
                        f"{', '.join(OBJECTIVES)}.")
    setup.setOptimizationObjective(obj)
    algorithm = getattr(og, planner)(si)
    setup.setPlanner(algorithm)
    polls = [0]
    if planner in ITERATION_COUNTED:
        def made() -> int:
            return int(algorithm.numIterations())
    else:
        def made() -> int:
            return polls[0]

    cap = iterations if iterations is not None else math.inf

    def enough() -> bool:
        if made() >= cap:
            return True
        polls[0] += 1
        return False

    started = time.perf_counter()
    status = setup.solve(ob.plannerOrTerminationCondition(
        ob.PlannerTerminationCondition(enough), ob.timedPlannerTerminationCondition(budget_s)))
    solve_s = time.perf_counter() - started
    count = made()
    ended_by = ("iterations" if count >= cap else "time" if solve_s >= budget_s else "planner")
    exact = bool(setup.haveExactSolutionPath())
    if objective == "plain" and setup.haveSolutionPath():
        setup.simplifySolution()
    elapsed = time.perf_counter() - started
    if setup.haveSolutionPath():
        path = setup.getSolutionPath()
        waypoints = np.array([vec(path.getState(k)) for k in range(path.getStateCount())])
    else:
        waypoints = np.array([start])
    if objective == "manipulability":
        value = sum(evaluator.edge_cost(a, b, weight)
                    for a, b in itertools.pairwise(waypoints))
    else:
        value = float(np.linalg.norm(np.diff(waypoints, axis=0), axis=1).sum())
    return PlanResult(objective=objective, waypoints_q_rad=waypoints, status=str(status),
                      exact=exact, planning_time_s=elapsed, cost_evaluations=evaluations[0],
                      states_checked=checked[0], cost_value=float(value),
                      iterations_run=count, ended_by=ended_by)
