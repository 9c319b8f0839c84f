"""jacolab plan: OMPL paths on presets, the plan record, the measured result, bad input."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pydantic
import pytest

from tests.run.cli_runner import CliRunner

pytest.importorskip("ompl")

import itertools

from jacolab.cli import app
from jacolab.errors import PlanError
from jacolab.plan import mode as plan_mode
from jacolab.plan.mode import run_plan
from jacolab.record.io import load_record
from jacolab.record.plan import PlanRecord
from jacolab.robot.sources import get_preset, resolve_urdf

# The straight line keeps the wrist at q5 = 0.12 rad: near the wrist singularity all along.
UR5_START = [-1.0, -1.5, 1.2, -1.2, 0.12, 0.0]
UR5_GOAL = [1.0, -1.0, 1.8, -1.5, 0.12, 0.5]


@pytest.fixture(scope="module")
def ur5(tmp_path_factory: pytest.TempPathFactory) -> tuple[PlanRecord, Path]:
    out = tmp_path_factory.mktemp("plan")
    from jacolab.api import run_plan as api_run_plan

    # the default budget: 500 iterations per path (deterministic), not wall-clock time
    record = api_run_plan("ur5", start=UR5_START, goal=UR5_GOAL, seed=3, out=out)
    path = out / record.lab / record.record_id / "record.json"
    loaded = load_record(path)
    assert isinstance(loaded, PlanRecord)
    return loaded, path


def _independent_w(urdf: Path, tool: str, q: np.ndarray) -> np.ndarray:
    """w of the full Jacobian by Pinocchio directly on the URDF (not the planner's evaluator)."""
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    frame = model.getFrameId(tool)
    out = []
    for qk in q:
        jac = pin.computeFrameJacobian(model, data, qk, frame,
                                       pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        out.append(np.prod(np.linalg.svd(jac, compute_uv=False)))
    return np.array(out)


def _measure(waypoints: list[list[float]], urdf: Path, tool: str) -> tuple[float, float, float]:
    """(length, length-weighted mean w, min w) from the waypoints, sampled every 0.005 rad."""
    wp = np.asarray(waypoints)
    pts, s = [wp[:1]], [np.zeros(1)]
    total = 0.0
    for a, b in itertools.pairwise(wp):
        d = float(np.linalg.norm(b - a))
        t = np.linspace(0, 1, max(2, int(np.ceil(d / 0.005)) + 1))[1:]
        pts.append(a + t[:, None] * (b - a))
        s.append(total + d * t)
        total += d
    q, arc = np.vstack(pts), np.concatenate(s)
    w = _independent_w(urdf, tool, q)
    mean = float(np.sum(0.5 * (w[1:] + w[:-1]) * np.diff(arc)) / total)
    return total, mean, float(w.min())


def test_ur5_manipulability_path_buys_twice_the_mean_w_recomputed_independently(
    ur5: tuple[PlanRecord, Path],
) -> None:
    record, _ = ur5
    preset = get_preset("ur5")
    urdf = resolve_urdf(preset.urdf)
    paths = {p.name: p for p in record.plan.paths}
    lo, hi = np.array(record.robot.lower_rad), np.array(record.robot.upper_rad)
    for p in paths.values():
        wp = np.asarray(p.waypoints_q_rad)
        assert p.reached
        np.testing.assert_array_equal(wp[0], UR5_START)
        np.testing.assert_allclose(wp[-1], UR5_GOAL, atol=1e-9)
        assert ((wp >= lo) & (wp <= hi)).all()
    plain = _measure(paths["plain"].waypoints_q_rad, urdf, preset.tool_link)
    manip = _measure(paths["manipulability"].waypoints_q_rad, urdf, preset.tool_link)
    straight = float(np.linalg.norm(np.subtract(UR5_GOAL, UR5_START)))
    assert manip[1] >= 2.0 * plain[1], (plain, manip)
    assert manip[2] >= plain[2] * (1 - 1e-9), (plain, manip)
    assert manip[0] <= 2.0 * plain[0], (plain, manip)
    assert plain[0] <= 1.25 * straight
    # the record's own figures agree with the independent ones
    for name, mine in (("plain", plain), ("manipulability", manip)):
        full = next(k for k in paths[name].profile.kinds if k.kind == "full")
        assert full.mean_w == pytest.approx(mine[1], rel=2e-3)
        assert paths[name].length_rad == pytest.approx(mine[0], rel=1e-12)


def test_the_plan_record_traces_the_manipulability_path_as_a_timed_motion(
    ur5: tuple[PlanRecord, Path],
) -> None:
    record, path = ur5
    assert record.kind == "plan" and record.plan.traced == "manipulability"
    assert record.plan.planner == "BITstar" and record.plan.seed == 3
    assert record.plan.budget_kind == "iterations"
    assert record.plan.iterations == plan_mode.DEFAULT_ITERATIONS
    ended = {p.name: (p.ended_by, p.iterations_run) for p in record.plan.paths}
    assert ended["manipulability"] == ("iterations", plan_mode.DEFAULT_ITERATIONS), ended
    assert ended["plain"][0] == "planner", ended  # BIT* proves the straight line optimal
    q = np.asarray(record.traces.q_rad)
    np.testing.assert_allclose(q[0], UR5_START)
    np.testing.assert_allclose(q[-1], UR5_GOAL)
    manip = next(p for p in record.plan.paths if p.name == "manipulability")
    assert [s.model_dump() for s in manip.monitored] == [s.model_dump() for s in record.summary]
    assert all(s.refined is not None for s in record.summary)
    assert "plan_paths.png" in {a.path for a in record.artifacts}
    assert (path.parent / "plan_paths.png").stat().st_size > 10_000
    with pytest.raises(pydantic.ValidationError, match="frozen"):
        record.plan = record.plan  # type: ignore[misc]
    profile = manip.profile
    assert len(profile.s_rad) > 10 * len(manip.waypoints_q_rad)  # dense, not just waypoints
    assert set(profile.edge) == set(range(len(manip.waypoints_q_rad) - 1))


def test_a_goal_not_reached_is_a_labelled_record_not_a_traceback(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    real = plan_mode.plan

    def short(*args: object, **kwargs: object) -> object:
        result = real(*args, **kwargs)  # type: ignore[arg-type]
        wp = result.waypoints_q_rad
        half = wp[:1] + 0.5 * (wp[-1:] - wp[:1])
        return dataclasses.replace(result, waypoints_q_rad=np.vstack([wp[:1], half]),
                                   exact=False, status="Approximate solution")

    monkeypatch.setattr(plan_mode, "plan", short)
    record = run_plan("ur5", start=UR5_START, goal=UR5_GOAL, seed=1, budget_s=0.05, out=None)
    codes = [f.code for f in record.failures]
    assert codes[0] == "goal_not_reached" and record.failures[0].category == "planning"
    assert not any(p.reached for p in record.plan.paths)


@pytest.mark.parametrize(("args", "words"), [
    (["--start", "400,-1.5,1.2,-1.2,0.12,0"], "shoulder_pan_joint = 400 rad is outside its "
     "limits"),
    (["--start", "-60,-90,70,-70,7,0"], "add --degrees"),
    (["--start", "1,2"], "has 2 value(s); the arm has 6 joints"),
    (["--start", "1,x,0,0,0,0"], "'x' is not a number"),
    (["--planner", "TRRT"], "the planners are: BITstar"),
    (["--time", "0"], "--time 0.0 must be a positive"),
    (["--iterations", "-3"], "--iterations -3 is not a valid iteration budget: give a whole "
     "number of planner iterations from 1 to 10,000,000"),
])
def test_bad_plan_input_exits_2_naming_the_value(args: list[str], words: str) -> None:
    base = {"--start": ",".join(map(str, UR5_START)), "--goal": ",".join(map(str, UR5_GOAL))}
    for i in range(0, len(args), 2):
        base[args[i]] = args[i + 1]
    argv = ["plan", "ur5", "--no-save", *[x for kv in base.items() for x in kv]]
    result = CliRunner().invoke(app, argv)
    assert result.exit_code == 2, result.output
    assert words in " ".join(result.output.split()), result.output


def test_degrees_are_accepted_with_the_flag() -> None:
    with pytest.raises(PlanError, match="outside its limits"):
        run_plan("ur5", start=[400, 0, 0, 0, 10, 0], goal=UR5_GOAL, degrees=True, out=None)


def test_plan_json_on_the_cli() -> None:
    argv = ["plan", "ur5", "--no-save", "--json", "--iterations", "50", "--seed", "2",
            "--start", ",".join(map(str, UR5_START)), "--goal", ",".join(map(str, UR5_GOAL))]
    result = CliRunner().invoke(app, argv)
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    assert [p["name"] for p in data["paths"]] == ["plain", "manipulability"]
    assert data["budget_kind"] == "iterations" and data["iterations"] == 50


def test_the_same_seed_and_iteration_budget_give_bit_identical_paths() -> None:
    """Two runs, each in its own forked child: the same waypoints to the bit, and each ended
    by its iteration budget (not by the clock). A different seed gives another path."""
    from jacolab.plan.evaluator import SingularityEvaluator
    from jacolab.plan.planner import plan

    preset = get_preset("ur5")
    evaluator = SingularityEvaluator(resolve_urdf(preset.urdf), preset.tool_link, seed=3)
    try:
        runs = [plan(evaluator, np.array(UR5_START), np.array(UR5_GOAL),
                     objective="manipulability", planner="BITstar", budget_s=60.0, seed=seed,
                     weight=2.0, iterations=150) for seed in (3, 3, 4)]
    finally:
        evaluator.close()
    assert [(r.ended_by, r.iterations_run) for r in runs] == [("iterations", 150)] * 3
    assert runs[0].waypoints_q_rad.tobytes() == runs[1].waypoints_q_rad.tobytes()
    assert runs[0].cost_value == runs[1].cost_value
    assert runs[2].waypoints_q_rad.tobytes() != runs[0].waypoints_q_rad.tobytes()


def test_a_missing_plan_extra_is_one_line_naming_the_pip_install() -> None:
    """With OMPL not importable (``sys.modules['ompl'] = None``, as when it is not installed),
    ``jacolab plan`` exits 2 with the install command, and no traceback."""
    import subprocess
    import sys

    code = ("import sys; sys.modules['ompl'] = None; sys.modules['ompl.base'] = None; "
            "sys.argv = ['jacolab', 'plan', 'ur5', '--start', '0,-1,1,-1,0.12,0', '--goal', "
            "'0.5,-1,1,-1,0.12,0', '--no-save']; "
            "from jacolab.__main__ import main; main()")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, check=False)
    text = done.stdout + done.stderr
    assert done.returncode == 2, text
    assert "pip install 'jacolab[plan]'" in text and "Traceback" not in text, text


def test_reproduce_plans_a_plan_record_again_to_the_same_paths(
    ur5: tuple[PlanRecord, Path],
) -> None:
    """``jacolab reproduce`` of a plan record plans again from its plan section (iteration
    budget, seed): the same waypoints, and the traces equivalent."""
    from jacolab.rerun.reproduce import reproduce

    record, path = ur5
    result = reproduce(path, save=False)
    assert result.exit_code == 0, result.comparison
    again = result.new
    assert isinstance(again, PlanRecord)
    assert [p.waypoints_q_rad for p in again.plan.paths] == [
        p.waypoints_q_rad for p in record.plan.paths]
