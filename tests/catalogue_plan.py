"""Catalogue rows for ``jacolab plan`` (issue 19): start and goal joint vectors, planner and
budget. Appended to :data:`tests.catalogue_cases.CASES` (same Case machinery)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from tests.catalogue_cases import Case

PLAN = "jacolab plan: start, goal, planner and budget"
ZERO = "0,0,0,0,0,0"


def plan_args(*args: str) -> Callable[[Path], list[str]]:
    """``jacolab plan ur5 ARGS --no-save`` (no file needed)."""
    def setup(tmp: Path) -> list[str]:
        return ["plan", "ur5", *args, "--no-save"]
    return setup


PLAN_CASES = [
    Case(PLAN, "plan-start-outside-limits", "`--start` with a joint beyond its URDF limit", 2,
         "is outside its limits", plan_args("--start", "9,0,0,0,0,0", "--goal", ZERO)),
    Case(PLAN, "plan-start-wrong-length", "`--start` with 3 values for a 6-joint arm", 2,
         "the arm has 6 joints", plan_args("--start", "0,0,0", "--goal", ZERO)),
    Case(PLAN, "plan-degrees-without-flag", "a goal in degrees without `--degrees`", 2,
         "add --degrees", plan_args("--start", ZERO, "--goal", "0,-60,90,-40,10,0")),
    Case(PLAN, "plan-unknown-planner", "`--planner TRRT` (not exposed by OMPL's wheel)", 2,
         "the planners are: BITstar", plan_args("--start", ZERO, "--goal", "0.1,0,0,0,0,0",
                                                "--planner", "TRRT")),
    Case(PLAN, "plan-negative-budget", "`--time -1`", 2, "must be a positive number of seconds",
         plan_args("--start", ZERO, "--goal", "0.1,0,0,0,0,0", "--time", "-1")),
    Case(PLAN, "plan-bad-iterations", "`--iterations -3`", 2,
         "is not a valid iteration budget", plan_args("--start", ZERO, "--goal",
                                                      "0.1,0,0,0,0,0", "--iterations", "-3")),
    Case(PLAN, "plan-not-a-number", "`--start 0,x,0,0,0,0`", 2, "'x' is not a number",
         plan_args("--start", "0,x,0,0,0,0", "--goal", ZERO)),
]
