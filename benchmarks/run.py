"""jacolab's speed, as ratios against references measured in the same run.

Run from the repository root::

    python benchmarks/run.py                 # everything, about 3 minutes on 2 cores
    python benchmarks/run.py --only tick     # one section (tick, process, scaling, sweep, atlas,
                                             # plan, node)
    python benchmarks/run.py --tiny          # seconds: the smoke mode the test suite runs

It prints one table per section, then every ratio with its target, and writes the figures to a
JSON file (``--json``, default ``benchmarks/results.json``). Absolute times are context only:
the machine is shared, so each reference is timed **in the same process, in interleaved rounds**
(round r runs every variant once, in an order rotated by r) and only ratios are read.

Sections

* ``tick``: the lab-ur5 trajectory (3001 ticks) through :func:`jacolab.run.monitor.run_sweep`
  (both kinds, everything the record holds), with the PyBullet and the Pinocchio arm, against
  loops written here from raw library calls doing exactly the record's per-tick work:
  ``resetJointStatesMultiDof`` + ``calculateJacobian`` + ``np.linalg.svd`` with U, V of the 6x6
  and the 3x6; the same with singular values only; Pinocchio ``computeFrameJacobian`` + the same
  SVDs; and batched variants (Jacobians in the loop, one stacked SVD after it). Per variant: the
  whole loop's time per tick (median over rounds) and per-tick samples (``perf_counter_ns``
  around each tick's work, pooled over rounds: p50, p95). jacolab's per-tick samples are the
  record's own latency samples (the in-loop work, the decision path when directions are batched
  after the loop).
* ``process``: whole ``python`` processes, interleaved after one untimed warm-up round:
  ``jacolab run lab-ur5`` (4 plots), ``--no-plots``, ``benchmarks/handout_lab.py`` (a
  handout-style script: one kind, one plot) and ``benchmarks/lean_lab.py`` (the record's traces
  with raw calls, to JSON). Median wall times, and median CPU times: user + system time of the
  process and of the descendants it waited for (``os.wait4``; the plot worker and its second
  drawing process count), so drawing in parallel can lower the wall ratio but never the CPU
  one. The timed processes run without ``PYTHONDONTWRITEBYTECODE`` (:func:`child_env`).
* ``scaling``: ``run_lab("lab-ur5", out=None)`` in this process at 300, 3k and 30k ticks; the
  marginal per-tick cost between 3k and 30k against that between 300 and 3k; peak traced memory
  per tick at 30k (``tracemalloc``).
* ``sweep``: :func:`jacolab.scale.sweep.run_grid` on a 40-run lab-ur5 grid (elbow_to_deg 0..9
  x seed 0..3): 1 vs 2 local worker processes, and a standing Dask ``LocalCluster`` of 2 worker
  processes against the 2-process pool; two rounds, the second in reverse order. Then the
  issue's command as whole processes, interleaved like ``process``: ``jacolab sweep lab-ur5
  --grid seed=0:8`` with ``--workers 1``, ``--workers 2`` and ``--scheduler`` the same standing
  cluster (process start-up, the pool's start and the summary plot counted; wall times only:
  the pool's forkserver is not a waited-for child, so its CPU time would not be counted).
* ``atlas``: a 512 x 512 UR5 atlas (elbow x wrist 2), whole call, and per grid point.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:  # run from a checkout: this tree's jacolab, not an installed one
    sys.path.insert(0, str(ROOT))

SECTIONS = ("tick", "process", "animation", "scaling", "sweep", "atlas", "plan", "node")
ANIMATION_LIMIT_S = 10.0
"""Issue 12: the default animation of a default lab renders headless in under 10 s."""

Loop = Callable[[np.ndarray], tuple[float, np.ndarray]]
"""A timed loop: trajectory (ticks x joints) -> (wall seconds, per-tick samples in ns)."""


def _p(values: np.ndarray | list[float], q: float) -> float:
    return float(np.percentile(np.asarray(values, dtype=np.float64), q))


# ---------------------------------------------------------------- the lab-ur5 trajectory


def lab_trajectory(lab: str, ticks: int | None) -> dict[str, Any]:
    """The resolved lab spec, its URDF path and tool link, and its trajectory (ticks x joints)."""
    from jacolab.robot.kinematic import KinematicArm
    from jacolab.robot.sources import resolve_urdf
    from jacolab.run.sweep import sweep_positions
    from jacolab.spec.lab import load_lab, resolve_spec, robot_source

    spec = load_lab(lab)
    if ticks is not None:
        spec = spec.model_copy(update={"rate_hz": (ticks - 1) / spec.duration_s})
    source, tool = robot_source(spec)
    urdf = resolve_urdf(source)
    with KinematicArm(urdf, tool) as arm:
        spec = resolve_spec(spec, arm.joint_names, arm.limits.lower_rad.tolist(),
                            arm.limits.upper_rad.tolist())
        _, q = sweep_positions(spec, arm.joint_names)
        names = list(arm.joint_names)
    return {"spec": spec, "urdf": urdf, "tool": tool, "q": q, "joint_names": names}


# ---------------------------------------------------------------- raw reference loops


def raw_pybullet_loops(urdf: Path, tool_link: str) -> dict[str, Loop]:
    """Loops over raw PyBullet calls (own DIRECT client), the record's per-tick work."""
    import pybullet as p

    client = p.connect(p.DIRECT)
    body = p.loadURDF(str(urdf), useFixedBase=True, physicsClientId=client,
                      flags=p.URDF_USE_INERTIA_FROM_FILE | p.URDF_IGNORE_VISUAL_SHAPES)
    infos = [p.getJointInfo(body, j, physicsClientId=client)
             for j in range(p.getNumJoints(body, physicsClientId=client))]
    joints = [j for j, info in enumerate(infos) if info[2] != p.JOINT_FIXED]
    tool = [info[12].decode() for info in infos].index(tool_link)
    zeros = [0.0] * len(joints)
    origin = [0.0, 0.0, 0.0]
    svd = np.linalg.svd
    clock = time.perf_counter_ns

    def jac_at(row: list[float]) -> np.ndarray:
        p.resetJointStatesMultiDof(body, joints, [[v] for v in row], physicsClientId=client)
        lin, ang = p.calculateJacobian(body, tool, origin, row, zeros, zeros,
                                       physicsClientId=client)
        return np.array((lin, ang), dtype=np.float64).reshape(6, -1)

    def with_uv(q: np.ndarray) -> tuple[float, np.ndarray]:
        lat = np.empty(len(q), dtype=np.int64)
        start = time.perf_counter()
        for k in range(len(q)):
            t0 = clock()
            jac = jac_at(q[k].tolist())
            svd(jac, full_matrices=False)
            svd(jac[:3], full_matrices=False)
            lat[k] = clock() - t0
        return time.perf_counter() - start, lat

    def sv_only(q: np.ndarray) -> tuple[float, np.ndarray]:
        lat = np.empty(len(q), dtype=np.int64)
        start = time.perf_counter()
        for k in range(len(q)):
            t0 = clock()
            jac = jac_at(q[k].tolist())
            svd(jac, compute_uv=False)
            svd(jac[:3], compute_uv=False)
            lat[k] = clock() - t0
        return time.perf_counter() - start, lat

    def batched(q: np.ndarray) -> tuple[float, np.ndarray]:
        lat = np.empty(len(q), dtype=np.int64)
        start = time.perf_counter()
        stack = np.empty((len(q), 6, len(joints)))
        for k in range(len(q)):
            t0 = clock()
            stack[k] = jac_at(q[k].tolist())
            lat[k] = clock() - t0
        svd(stack, full_matrices=False)
        svd(stack[:, :3], full_matrices=False)
        return time.perf_counter() - start, lat

    return {"raw PyBullet, SVD with U,V": with_uv, "raw PyBullet, singular values only": sv_only,
            "raw PyBullet, batched SVD after the loop": batched}


def raw_pinocchio_loops(urdf: Path, tool_link: str, names: list[str]) -> dict[str, Loop]:
    """Loops over raw Pinocchio calls: ``computeFrameJacobian`` (LOCAL_WORLD_ALIGNED)."""
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    frame = model.getFrameId(tool_link)
    idx = np.array([model.joints[model.getJointId(n)].idx_q for n in names])
    ref = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    svd = np.linalg.svd
    clock = time.perf_counter_ns
    cfj = pin.computeFrameJacobian

    def with_uv(q: np.ndarray) -> tuple[float, np.ndarray]:
        full = pin.neutral(model)
        lat = np.empty(len(q), dtype=np.int64)
        start = time.perf_counter()
        for k in range(len(q)):
            t0 = clock()
            full[idx] = q[k]
            jac = cfj(model, data, full, frame, ref)
            svd(jac, full_matrices=False)
            svd(jac[:3], full_matrices=False)
            lat[k] = clock() - t0
        return time.perf_counter() - start, lat

    def sv_only(q: np.ndarray) -> tuple[float, np.ndarray]:
        full = pin.neutral(model)
        lat = np.empty(len(q), dtype=np.int64)
        start = time.perf_counter()
        for k in range(len(q)):
            t0 = clock()
            full[idx] = q[k]
            jac = cfj(model, data, full, frame, ref)
            svd(jac, compute_uv=False)
            svd(jac[:3], compute_uv=False)
            lat[k] = clock() - t0
        return time.perf_counter() - start, lat

    def batched(q: np.ndarray) -> tuple[float, np.ndarray]:
        full = pin.neutral(model)
        lat = np.empty(len(q), dtype=np.int64)
        start = time.perf_counter()
        stack = np.empty((len(q), 6, model.nv))
        for k in range(len(q)):
            t0 = clock()
            full[idx] = q[k]
            stack[k] = cfj(model, data, full, frame, ref)
            lat[k] = clock() - t0
        svd(stack, full_matrices=False)
        svd(stack[:, :3], full_matrices=False)
        return time.perf_counter() - start, lat

    return {"raw Pinocchio, SVD with U,V": with_uv, "raw Pinocchio, singular values only": sv_only,
            "raw Pinocchio, batched SVD after the loop": batched}


def jacolab_loops(lab: dict[str, Any]) -> tuple[dict[str, Loop], list[Any]]:
    """``run_sweep`` with the PyBullet arm and with the Pinocchio arm (both kinds)."""
    from jacolab.robot.kinematic import KinematicArm
    from jacolab.robot.pinocchio_model import PinocchioArm
    from jacolab.run.monitor import run_sweep

    spec = lab["spec"]
    pb_arm = KinematicArm(lab["urdf"], lab["tool"])
    pin_arm = PinocchioArm(lab["urdf"], lab["tool"])

    def loop(arm: Any) -> Loop:
        def run(q: np.ndarray) -> tuple[float, np.ndarray]:
            start = time.perf_counter()
            result = run_sweep(arm, q, spec.kinds, task_speed=spec.task_speed_mps,
                               rank_rtol=spec.rank_rtol)
            return time.perf_counter() - start, np.asarray(result.latency_ns)
        return run

    return ({"jacolab run_sweep (PyBullet)": loop(pb_arm),
             "jacolab run_sweep (--engine pinocchio)": loop(pin_arm)}, [pb_arm, pin_arm])


def interleaved(loops: dict[str, Loop], q: np.ndarray, rounds: int) -> dict[str, dict[str, Any]]:
    """Run every loop once per round, in an order rotated by the round; summarise per loop."""
    names = list(loops)
    walls: dict[str, list[float]] = {n: [] for n in names}
    samples: dict[str, list[np.ndarray]] = {n: [] for n in names}
    for name in names:  # warm-up, not counted
        loops[name](q[: min(len(q), 50)])
    for r in range(rounds):
        for name in names[r % len(names):] + names[: r % len(names)]:
            wall, lat = loops[name](q)
            walls[name].append(wall / len(q))
            samples[name].append(lat)
    out = {}
    for name in names:
        pooled = np.concatenate(samples[name]) * 1e-3
        out[name] = {"wall_us_per_tick_median": statistics.median(walls[name]) * 1e6,
                     "wall_us_per_tick_rounds": [w * 1e6 for w in walls[name]],
                     "tick_us_p50": _p(pooled, 50), "tick_us_p95": _p(pooled, 95),
                     "samples": int(pooled.size)}
    return out


def section_tick(args: argparse.Namespace) -> dict[str, Any]:
    lab = lab_trajectory("lab-ur5", args.ticks)
    loops = raw_pybullet_loops(lab["urdf"], lab["tool"])
    loops |= raw_pinocchio_loops(lab["urdf"], lab["tool"], lab["joint_names"])
    mine, arms = jacolab_loops(lab)
    loops |= mine
    try:
        rows = interleaved(loops, lab["q"], args.rounds)
    finally:
        for arm in arms:
            arm.close()
    w = {k: v["wall_us_per_tick_median"] for k, v in rows.items()}
    p50 = {k: v["tick_us_p50"] for k, v in rows.items()}
    ratios = [
        ("per tick, all record outputs: jacolab / raw PyBullet loop with U,V",
         w["jacolab run_sweep (PyBullet)"] / w["raw PyBullet, SVD with U,V"], 1.15),
        ("per tick, decision path (in-loop tick p50): jacolab / raw singular-values-only loop",
         p50["jacolab run_sweep (PyBullet)"] / p50["raw PyBullet, singular values only"], 1.25),
        ("per tick, --engine pinocchio / raw Pinocchio loop with U,V",
         w["jacolab run_sweep (--engine pinocchio)"] / w["raw Pinocchio, SVD with U,V"], 1.3),
        ("per tick: jacolab (PyBullet) / raw PyBullet batched SVD",
         w["jacolab run_sweep (PyBullet)"] / w["raw PyBullet, batched SVD after the loop"], None),
        ("per tick: jacolab --engine pinocchio / raw Pinocchio batched SVD",
         w["jacolab run_sweep (--engine pinocchio)"]
         / w["raw Pinocchio, batched SVD after the loop"], None),
        ("per tick: raw PyBullet with U,V / raw Pinocchio with U,V",
         w["raw PyBullet, SVD with U,V"] / w["raw Pinocchio, SVD with U,V"], None),
    ]
    return {"ticks": len(lab["q"]), "rounds": args.rounds, "loops": rows,
            "ratios": [_ratio(*r) for r in ratios]}


# ---------------------------------------------------------------- whole processes


def child_env() -> dict[str, str]:
    """The environment of the timed processes: this one's, without ``PYTHONDONTWRITEBYTECODE``.

    An installed jacolab has its bytecode compiled (pip compiles at install; an editable
    install writes ``__pycache__`` on first import), as numpy, PyBullet and matplotlib, which the
    handout script imports, have theirs in site-packages. With the variable set (some sandboxes
    and CI images set it) every ``jacolab`` process would recompile its ~80 modules from source
    while the reference script did not, a cost no user pays. The untimed warm-up round below
    writes the cache."""
    env = dict(os.environ)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    return env


def _run_child(argv: list[str], env: dict[str, str]) -> tuple[float, float]:
    """Run ``argv`` to completion; (wall seconds, CPU seconds). CPU is user + system time of
    the process and of every descendant it waited for (``os.wait4``: jacolab's plot worker and
    its second drawing process count)."""
    start = time.perf_counter()
    proc = subprocess.Popen(argv, cwd=ROOT, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, env=env)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - start
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        raise subprocess.CalledProcessError(proc.returncode, argv)
    return wall, usage.ru_utime + usage.ru_stime


def _time_processes(commands: dict[str, Callable[[int], list[str]]], reps: int, *,
                    warm_up: bool = True
                    ) -> tuple[dict[str, float], dict[str, dict[str, Any]]]:
    """Run every command ``reps`` times, interleaved (repetition ``r`` starts ``r`` commands
    further on, so no command always runs first); ``commands[key](r)`` is its argv at
    repetition ``r`` (``-1``: the untimed warm-up round, which fills the OS file cache and
    jacolab's bytecode cache). Returns the median wall time per key and a row per key (median
    and p95 wall, median CPU time, every run)."""
    env = child_env()
    keys = list(commands)
    if warm_up:
        for key in keys:
            _run_child(commands[key](-1), env)
    times: dict[str, list[float]] = {k: [] for k in commands}
    cpus: dict[str, list[float]] = {k: [] for k in commands}
    for r in range(reps):
        for key in keys[r % len(keys):] + keys[: r % len(keys)]:
            wall, cpu = _run_child(commands[key](r), env)
            times[key].append(wall)
            cpus[key].append(cpu)
    med = {k: statistics.median(v) for k, v in times.items()}
    rows = {k: {"median_s": med[k], "p95_s": _p(v, 95), "cpu_median_s": statistics.median(cpus[k]),
                "runs_s": v, "cpu_runs_s": cpus[k]} for k, v in times.items()}
    return med, rows


def section_process(args: argparse.Namespace) -> dict[str, Any]:
    """Whole processes, interleaved: ``jacolab run lab-ur5`` with its figures and with
    ``--no-plots``, the handout-style script and the lean script; wall and CPU ratios."""
    lab = lab_trajectory("lab-ur5", None)
    spec = lab["spec"]
    names = lab["joint_names"]
    elbow = names.index(str(spec.elbow_joint))
    posture = ",".join(repr(spec.posture_rad.get(n, 0.0)) for n in names)
    common = ["--urdf", str(lab["urdf"]), "--tool-link", lab["tool"], "--elbow", str(elbow),
              "--posture", posture, "--from-deg", repr(spec.elbow_from_deg),
              "--to-deg", repr(spec.elbow_to_deg), "--duration", repr(spec.duration_s),
              "--rate", repr(spec.rate_hz)]
    py = sys.executable
    bench = ROOT / "benchmarks"
    tmp = Path(tempfile.mkdtemp(prefix="jacolab-bench-"))
    commands = {
        "jacolab run lab-ur5": [py, "-m", "jacolab", "run", "lab-ur5", "-q", "--out",
                                str(tmp / "run")],
        "jacolab run lab-ur5 --no-plots": [py, "-m", "jacolab", "run", "lab-ur5", "-q",
                                           "--no-plots", "--out", str(tmp / "noplots")],
        "handout-style script": [py, str(bench / "handout_lab.py"), *common, "--out",
                                 str(tmp / "handout")],
        "lean script (same traces, JSON)": [py, str(bench / "lean_lab.py"), *common,
                                            "--task-speed", repr(spec.task_speed_mps),
                                            "--out", str(tmp / "lean")],
    }
    try:
        med, rows = _time_processes({k: (lambda r, c=c: c) for k, c in commands.items()},
                                    args.reps)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    cpu = {k: v["cpu_median_s"] for k, v in rows.items()}
    h, lean = med["handout-style script"], med["lean script (same traces, JSON)"]
    ratios = [
        ("process wall: jacolab run lab-ur5 (4 plots) / handout-style script",
         med["jacolab run lab-ur5"] / h, 1.2),
        ("process CPU: jacolab run lab-ur5 (4 plots) / handout-style script",
         cpu["jacolab run lab-ur5"] / cpu["handout-style script"], 1.3),
        ("process wall: jacolab run lab-ur5 --no-plots / handout-style script",
         med["jacolab run lab-ur5 --no-plots"] / h, 0.6),
        ("process CPU: jacolab run lab-ur5 --no-plots / handout-style script",
         cpu["jacolab run lab-ur5 --no-plots"] / cpu["handout-style script"], None),
        ("process wall: lean script / jacolab run lab-ur5", lean / med["jacolab run lab-ur5"],
         None),
        ("process wall: lean script / jacolab run --no-plots",
         lean / med["jacolab run lab-ur5 --no-plots"], None),
    ]
    return {"reps": args.reps, "commands": {k: " ".join(v) for k, v in commands.items()},
            "processes": rows, "ratios": [_ratio(*r) for r in ratios]}


def section_animation(args: argparse.Namespace) -> dict[str, Any]:
    """``jacolab animate`` of a lab-ur5 record (defaults: 60 frames, GIF) against ``jacolab run
    lab-ur5`` (with its 4 plots) as the reference, whole processes in interleaved repetitions;
    also the animation's median against the issue's absolute 10 s limit."""
    py = sys.executable
    tmp = Path(tempfile.mkdtemp(prefix="jacolab-bench-anim-"))
    try:
        made = subprocess.run([py, "-m", "jacolab", "run", "lab-ur5", "-q", "--no-plots",
                               "--out", str(tmp / "source")], cwd=ROOT, check=True,
                              capture_output=True, text=True)
        record = made.stdout.strip().splitlines()[-1]
        commands: dict[str, Callable[[int], list[str]]] = {
            "jacolab animate (60 frames, GIF)": lambda r: [
                py, "-m", "jacolab", "animate", record, "-q", "--out", str(tmp / f"{r}.gif")],
            "jacolab run lab-ur5": lambda r: [py, "-m", "jacolab", "run", "lab-ur5", "-q",
                                              "--out", str(tmp / f"run{r}")],
        }
        med, rows = _time_processes(commands, args.reps)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    anim, run = med["jacolab animate (60 frames, GIF)"], med["jacolab run lab-ur5"]
    ratios = [
        ("animation: jacolab animate / jacolab run lab-ur5", anim / run, None),
        (f"animation: jacolab animate median s / the {ANIMATION_LIMIT_S:g} s limit",
         anim / ANIMATION_LIMIT_S, 1.0),
    ]
    return {"reps": args.reps, "processes": rows, "ratios": [_ratio(*r) for r in ratios]}


# ---------------------------------------------------------------- cost against ticks


def section_scaling(args: argparse.Namespace) -> dict[str, Any]:
    import gc
    import tracemalloc

    from jacolab.run.lab import run_lab

    rates = (20.0, 40.0, 80.0) if args.tiny else (100.0, 1000.0, 10000.0)
    duration = 1.0 if args.tiny else 3.0
    run_lab("lab-ur5", out=None, duration_s=duration, rate_hz=rates[0])  # warm-up
    times: dict[float, list[float]] = {r: [] for r in rates}
    for rep in range(args.reps):
        for rate in rates[rep % 3:] + rates[: rep % 3]:
            gc.collect()
            start = time.perf_counter()
            run_lab("lab-ur5", out=None, duration_s=duration, rate_hz=rate)
            times[rate].append(time.perf_counter() - start)
    ticks = [round(duration * r) + 1 for r in rates]
    med = [statistics.median(times[r]) for r in rates]
    low = (med[1] - med[0]) / (ticks[1] - ticks[0])
    high = (med[2] - med[1]) / (ticks[2] - ticks[1])
    gc.collect()
    tracemalloc.start()
    run_lab("lab-ur5", out=None, duration_s=duration, rate_hz=rates[2])
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return {
        "ticks": ticks, "median_s": med, "reps": args.reps,
        "marginal_us_per_tick": {f"{ticks[0]}-{ticks[1]}": low * 1e6,
                                 f"{ticks[1]}-{ticks[2]}": high * 1e6},
        "peak_traced_bytes": peak, "peak_bytes_per_tick": peak / ticks[2],
        "ratios": [_ratio(f"marginal cost per tick, {ticks[1]}-{ticks[2]} ticks / "
                          f"{ticks[0]}-{ticks[1]} ticks", high / low, 1.1)],
    }


# ---------------------------------------------------------------- sweeps and atlases


def _cpu_s(who: int) -> float:
    import resource

    usage = resource.getrusage(who)
    return usage.ru_utime + usage.ru_stime


def _timed_sweep(grid: dict[str, list[Any]], out: Path,
                 **engine: Any) -> tuple[float, float, int]:
    """Wall time, the client's CPU time (this process: resolving, receiving and writing the
    records; the workers are the forkserver's or the cluster's children, not counted), runs."""
    import resource

    from jacolab.scale.sweep import run_grid

    start = time.perf_counter()
    cpu = _cpu_s(resource.RUSAGE_SELF)
    summary, _ = run_grid("lab-ur5", grid, out=out, **engine)
    cpu = _cpu_s(resource.RUSAGE_SELF) - cpu
    return time.perf_counter() - start, cpu, summary.counts["ran"]


def section_sweep(args: argparse.Namespace) -> dict[str, Any]:
    """1 vs 2 local worker processes, and Dask (a standing 2-process LocalCluster, its start-up
    not counted; the local pool's start-up is) on the same grid, each into a fresh folder."""
    if args.tiny:
        grid: dict[str, list[Any]] = {"elbow_to_deg": [0.0, 5.0], "seed": [0],
                                      "duration_s": [0.05]}
    else:
        grid = {"elbow_to_deg": [float(x) for x in range(10)], "seed": [0, 1, 2, 3]}
    runs = len(grid["elbow_to_deg"]) * len(grid["seed"])
    engines: dict[str, dict[str, Any]] = {"local, 1 worker": {"workers": 1},
                                          "local, 2 workers": {"workers": 2}}
    cluster = client = None
    if not args.tiny:
        from distributed import Client, LocalCluster

        start = time.perf_counter()
        cluster = LocalCluster(processes=True, n_workers=2, threads_per_worker=1,
                               dashboard_address=None)
        client = Client(cluster)
        client.wait_for_workers(2)
        started_s = time.perf_counter() - start
        engines["dask LocalCluster, 2 worker processes"] = {"scheduler": client}
    times: dict[str, list[float]] = {k: [] for k in engines}
    cpus: dict[str, list[float]] = {k: [] for k in engines}
    tmp = Path(tempfile.mkdtemp(prefix="jacolab-sweep-bench-"))
    keys = list(engines)
    cli_med: dict[str, float] = {}
    cli_rows: dict[str, dict[str, Any]] = {}
    try:
        for r in range(1 if args.tiny else 2):
            for key in keys if r % 2 == 0 else keys[::-1]:
                wall, cpu, ran = _timed_sweep(grid, tmp / f"{r}-{keys.index(key)}",
                                              **engines[key])
                assert ran == runs, f"{key}: {ran} of {runs} runs"
                times[key].append(wall)
                cpus[key].append(cpu)
        if not args.tiny:  # the command, whole processes (start-up and plot counted)
            address = cluster.scheduler_address  # type: ignore[union-attr]
            cli = ["-m", "jacolab", "sweep", "lab-ur5", "--grid", "seed=0:8", "-q"]

            def command(extra: list[str], name: str) -> Callable[[int], list[str]]:
                return lambda r: [sys.executable, *cli, *extra, "--out", str(tmp / f"{name}{r}")]

            cli_med, cli_rows = _time_processes({
                "jacolab sweep --workers 1": command(["--workers", "1"], "w1-"),
                "jacolab sweep --workers 2": command(["--workers", "2"], "w2-"),
                "jacolab sweep --scheduler (dask, 2)": command(["--scheduler", address], "d-"),
            }, args.reps)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    med = {k: statistics.median(v) for k, v in times.items()}
    out: dict[str, Any] = {
        "grid": grid, "runs": runs,
        "engines": {k: {"median_s": med[k], "s_per_run": med[k] / runs,
                        "client_cpu_s_per_run": statistics.median(cpus[k]) / runs}
                    for k in engines},
    }
    ratios = [("sweep speed-up: 2 local workers over 1 (1-worker time / 2-worker time)",
               med["local, 1 worker"] / med["local, 2 workers"], 1.7, True)]
    if "dask LocalCluster, 2 worker processes" in med:
        ratios.append(("sweep: Dask LocalCluster / local pool, 2 workers each",
                       med["dask LocalCluster, 2 worker processes"] / med["local, 2 workers"],
                       1.2))
    if cluster is not None:  # context, in no ratio: the timed sweeps use the standing cluster
        out["startup"] = {"dask LocalCluster start": {"scheduler_and_2_workers_s": started_s}}
    if cli_med:
        out["processes"] = cli_rows
        out["reps"] = args.reps
        ratios += [
            ("process: jacolab sweep lab-ur5 --grid seed=0:8, --workers 1 / --workers 2",
             cli_med["jacolab sweep --workers 1"] / cli_med["jacolab sweep --workers 2"], 1.7,
             True),
            ("process: jacolab sweep seed=0:8, Dask LocalCluster (2) / --workers 2",
             cli_med["jacolab sweep --scheduler (dask, 2)"]
             / cli_med["jacolab sweep --workers 2"], 1.0),
        ]
    out["ratios"] = [_ratio(*r) for r in ratios]
    return out


def section_atlas(args: argparse.Namespace) -> dict[str, Any]:
    from jacolab.scale.atlas import compute_atlas

    sizes = (16, 32) if args.tiny else (128, 512)  # the 512 x 512 target is under 5 s
    compute_atlas("ur5", ("elbow_joint", "wrist_2_joint"), 8)  # warm-up
    out: dict[str, Any] = {"grids": {}}
    for n in sizes:
        runs = []
        for _ in range(1 if args.tiny else 3):
            start = time.perf_counter()
            compute_atlas("ur5", ("elbow_joint", "wrist_2_joint"), n)
            runs.append(time.perf_counter() - start)
        out["grids"][str(n)] = {"median_s": statistics.median(runs),
                                "us_per_point": statistics.median(runs) / n / n * 1e6}
    a, b = (out["grids"][str(n)]["us_per_point"] for n in sizes)
    out["ratios"] = [
        _ratio(f"atlas {sizes[1]}x{sizes[1]} UR5: seconds / 5 s target",
               out["grids"][str(sizes[1])]["median_s"] / 5.0, 1.0),
        _ratio(f"atlas cost per point, {sizes[1]}^2 / {sizes[0]}^2 grid", b / a, None),
    ]
    return out


def section_plan(args: argparse.Namespace) -> dict[str, Any]:
    """``jacolab plan ur5`` (BIT*, the docs' UR5 start and goal): planning time and states
    checked per second of each path, against the planner's own evaluator timed alone in the
    same run (w of a batch of postures, the per-state work of the manipulability cost)."""
    from jacolab.api import run_plan
    from jacolab.plan.evaluator import SingularityEvaluator
    from jacolab.robot.sources import get_preset, resolve_urdf

    budget = 0.2 if args.tiny else 1.0
    start, goal = [-1.0, -1.5, 1.2, -1.2, 0.12, 0.0], [1.0, -1.0, 1.8, -1.5, 0.12, 0.5]
    preset = get_preset("ur5")
    evaluator = SingularityEvaluator(resolve_urdf(preset.urdf), preset.tool_link)
    postures = np.random.default_rng(0).uniform(-3.0, 3.0, (4096, evaluator.dof))
    evaluator.w(postures[:64])  # warm-up
    t0 = time.perf_counter()
    evaluator.w(postures)
    raw_states_s = len(postures) / (time.perf_counter() - t0)
    # a wall-clock budget here (iterations=None): this section times the planner against it
    record = run_plan("ur5", out=None, plots=False, start=start, goal=goal, seed=3,
                      budget_s=budget, iterations=None)
    paths = record.plan.paths  # type: ignore[attr-defined]
    out: dict[str, Any] = {"budget_s": budget, "evaluator_states_per_s": raw_states_s,
                           "paths": {}}
    for p in paths:
        rate = p.states_checked / p.planning_time_s if p.planning_time_s > 0 else 0.0
        out["paths"][p.name] = {"planning_time_s": p.planning_time_s,
                                "states_checked": p.states_checked,
                                "cost_evaluations": p.cost_evaluations,
                                "states_per_s": rate, "length_rad": p.length_rad}
    manip = out["paths"].get("manipulability", {})
    out["ratios"] = [
        _ratio("plan: manipulability planning time / budget",
               manip.get("planning_time_s", 0.0) / budget, 1.5),
        _ratio("plan: edge cost evaluations per second / evaluator postures per second",
               manip.get("cost_evaluations", 0) / max(manip.get("planning_time_s", 1e-9), 1e-9)
               / raw_states_s, None),
    ]
    return out


def _rss_bytes() -> int:
    """This process's resident set size (Linux /proc/self/statm; 0 elsewhere)."""
    try:
        pages = int(Path("/proc/self/statm").read_text().split()[1])
    except (OSError, ValueError, IndexError):
        return 0
    return pages * os.sysconf("SC_PAGE_SIZE")


def _node_tick_loops(tiny: bool) -> dict[str, Any]:
    """The node's controller tick in a tight loop on the MuJoCo Panda (a ``mj_step`` between
    ticks, as in the node), interleaved rounds: the allocation-free
    :class:`~jacolab.live.tick.ControllerTick` against the same tick through
    :func:`~jacolab.servo.control.control` (measure, ``set_q`` + ``jacobian``, ``control``,
    ``np.clip``, ``command_velocity``: the node's tick before it), and the raw ``mj_jacSite`` +
    singular values. Per variant: wall p50 / p99 (``perf_counter_ns``) and CPU p50 / p99
    (``thread_time_ns``) in us."""
    import functools

    from jacolab.live.node import control_params, start_posture
    from jacolab.live.tick import ControllerTick
    from jacolab.robot.engines import open_model
    from jacolab.robot.plant import open_plant
    from jacolab.robot.sources import get_preset, resolve_urdf
    from jacolab.servo.control import control

    preset = get_preset("panda")
    urdf = resolve_urdf(preset.urdf)
    params = control_params()
    n, rounds = (200, 1) if tiny else (2000, 5)
    out: dict[str, dict[str, list[int]]] = {}
    with open_plant("mujoco", urdf, preset.tool_link, time_step_s=0.002,
                    gravity_mps2=9.81) as plant, \
            open_model("mujoco", urdf, preset.tool_link) as model:
        limits = plant.limits.velocity_rad_s
        tick = ControllerTick(plant, model, "dls-adaptive", params, limits)
        twist = np.array([0.05, 0.0, 0.05, 0.0, 0.0, 0.0])
        tick.twist[:] = twist

        def jac_at(q: np.ndarray) -> np.ndarray:
            model.set_q(q)
            return np.asarray(model.jacobian())

        def via_control() -> None:
            q, _ = plant.measure()
            jac = jac_at(q)
            res = control("dls-adaptive", jac, twist, params,
                          next_jacobian=functools.partial(lambda q0, dq: jac_at(q0 + dq), q))
            qd = res.qd_rad_s
            if not np.isfinite(qd).all():
                qd = np.nan_to_num(qd, nan=0.0, posinf=0.0, neginf=0.0)
            plant.command_velocity(np.clip(qd, -limits, limits))

        def raw() -> None:
            q, _ = plant.measure()
            model.set_q(q)
            np.linalg.svd(model.jacobian(), compute_uv=False)

        variants = {"ControllerTick.run (the node's tick)": tick.run,
                    "control() path (the tick before)": via_control,
                    "raw mj_jacSite + SVD values": raw}
        names = list(variants)
        perf, cpu = time.perf_counter_ns, time.thread_time_ns
        with tick.errstate():
            for r in range(rounds):
                for name in names[r % len(names):] + names[:r % len(names)]:
                    plant.reset(start_posture(plant.joint_names))
                    fn = variants[name]
                    wall, cpu_ns = [], []
                    for _ in range(n):
                        c0 = cpu()
                        t0 = perf()
                        fn()
                        t1 = perf()
                        c1 = cpu()
                        wall.append(t1 - t0)
                        cpu_ns.append(c1 - c0)
                        plant.step()
                    row = out.setdefault(name, {"wall": [], "cpu": []})
                    row["wall"] += wall
                    row["cpu"] += cpu_ns
    return {name: {"wall_p50_us": _p(row["wall"], 50) / 1e3,
                   "wall_p99_us": _p(row["wall"], 99) / 1e3,
                   "cpu_p50_us": _p(row["cpu"], 50) / 1e3,
                   "cpu_p99_us": _p(row["cpu"], 99) / 1e3}
            for name, row in out.items()}


def _node_tick_gaps(tiny: bool) -> dict[str, Any]:
    """Why a tick costs more CPU inside the node than back to back: the same
    :class:`~jacolab.live.tick.ControllerTick` (``dls-adaptive``, a ``mj_step`` after each) with
    a different gap before each tick, interleaved rounds: none (back to back), a 1.7 ms
    ``time.sleep`` (the node's wait), a 1.7 ms busy-wait on ``perf_counter`` (the thread keeps
    its core unless the scheduler takes it), and a 4 MB array sum (evicts the data caches, no
    wait). Per gap: the tick's CPU time (``thread_time_ns``) p50 / p99 in us, and its p50 split
    by whether the thread was switched out during the gap (``RUSAGE_THREAD`` voluntary +
    involuntary context switches; the sleep's own switch not counted)."""
    import resource

    from jacolab.live.node import control_params, start_posture
    from jacolab.live.tick import ControllerTick
    from jacolab.robot.engines import open_model
    from jacolab.robot.plant import open_plant
    from jacolab.robot.sources import get_preset, resolve_urdf

    preset = get_preset("panda")
    urdf = resolve_urdf(preset.urdf)
    n, rounds = (20, 1) if tiny else (300, 4)
    clock, cpu = time.perf_counter, time.thread_time_ns
    junk = np.ones(4_000_000 // 8)

    who = getattr(resource, "RUSAGE_THREAD", resource.RUSAGE_SELF)  # the thread: Linux only

    def switches() -> int:
        r = resource.getrusage(who)
        return r.ru_nvcsw + r.ru_nivcsw

    def spin() -> None:
        end = clock() + 0.0017
        while clock() < end:
            pass

    gaps: dict[str, tuple[Any, int]] = {  # the gap, and the switches it makes by itself
        "back to back": (lambda: None, 0), "sleep 1.7 ms": (lambda: time.sleep(0.0017), 1),
        "busy-wait 1.7 ms": (spin, 0), "sum 4 MB": (junk.sum, 0)}
    rows: dict[str, list[tuple[int, bool]]] = {name: [] for name in gaps}
    with open_plant("mujoco", urdf, preset.tool_link, time_step_s=0.002,
                    gravity_mps2=9.81) as plant, \
            open_model("mujoco", urdf, preset.tool_link) as model:
        tick = ControllerTick(plant, model, "dls-adaptive", control_params(),
                              plant.limits.velocity_rad_s)
        tick.twist[:] = [0.05, 0.0, 0.05, 0.0, 0.0, 0.0]
        names = list(gaps)
        with tick.errstate():
            for r in range(rounds):
                for name in names[r % len(names):] + names[:r % len(names)]:
                    gap, own = gaps[name]
                    plant.reset(start_posture(plant.joint_names))
                    for _ in range(n):
                        s0 = switches()
                        gap()
                        s1 = switches()
                        c0 = cpu()
                        tick.run()
                        c1 = cpu()
                        rows[name].append((c1 - c0, s1 - s0 > own))
                        plant.step()
    out: dict[str, Any] = {}
    for name, row in rows.items():
        kept = [c for c, switched in row if not switched]
        lost = [c for c, switched in row if switched]
        out[name] = {"cpu_p50_us": _p([c for c, _ in row], 50) / 1e3,
                     "cpu_p99_us": _p([c for c, _ in row], 99) / 1e3,
                     "kept_core": len(kept),
                     "kept_core_cpu_p50_us": _p(kept, 50) / 1e3 if kept else None,
                     "switched_out": len(lost),
                     "switched_out_cpu_p50_us": _p(lost, 50) / 1e3 if lost else None}
    return out


def section_node(args: argparse.Namespace) -> dict[str, Any]:
    """The live node's controller tick on the MuJoCo Panda (Jacobian, SVD, command): first in a
    tight loop (:func:`_node_tick_loops`), then ``jacolab node`` at 500 Hz driven by its own
    client: the tick's p50 / p99 / max wall time against the issue's 200 us, its CPU time p50 /
    p99 (``thread_time``: what the tick costs when preemption on a loaded machine is taken
    out), late periods, and resident memory sampled every second over the run (flat when
    streaming)."""
    import threading

    from jacolab.live.node import drive_line, run_node

    loops = _node_tick_loops(args.tiny)
    gaps = _node_tick_gaps(args.tiny)
    seconds = 1.0 if args.tiny else args.node_seconds
    rss: list[tuple[float, int]] = []
    done = threading.Event()

    def sample() -> None:
        start = time.perf_counter()
        while not done.wait(1.0):
            rss.append((time.perf_counter() - start, _rss_bytes()))

    with tempfile.TemporaryDirectory() as tmp:
        port = 7600 + os.getpid() % 300  # loopback only (the node listens on 127.0.0.1)
        sampler = threading.Thread(target=sample, daemon=True)
        driver = threading.Thread(target=drive_line, kwargs={
            "port": port, "duration_s": max(0.2, seconds - 1.0)}, daemon=True)
        sampler.start()
        driver.start()
        result = run_node(duration_s=seconds, bag=Path(tmp) / "bag", port=port)
        done.set()
        driver.join(timeout=30)
    late = result.late_ticks / max(result.ticks, 1)
    rss_mb = [b / 1e6 for _, b in rss]
    growth = (rss_mb[-1] - rss_mb[len(rss_mb) // 4]) if len(rss_mb) >= 4 else 0.0
    raw = loops["raw mj_jacSite + SVD values"]
    out: dict[str, Any] = {
        "tick_loops": loops,
        "tick_gaps": gaps,
        "node": {"seconds": seconds, "rate_hz": result.rate_hz, "ticks": result.ticks,
                 "late_ticks": result.late_ticks, "late_fraction": late,
                 "tick_p50_us": result.tick_p50_us, "tick_p99_us": result.tick_p99_us,
                 "tick_max_us": result.tick_max_us, "tick_cpu_p50_us": result.tick_cpu_p50_us,
                 "tick_cpu_p99_us": result.tick_cpu_p99_us, "twists": result.twists_received,
                 "rss_mb_first_quarter": rss_mb[len(rss_mb) // 4] if rss_mb else None,
                 "rss_mb_last": rss_mb[-1] if rss_mb else None},
        # resident memory at each tenth of the run (MB): flat, or growing how fast (the last
        # sample can fall after the loop, while the bag closes and the percentiles are taken)
        "rss_mb_tenths": [rss_mb[min(len(rss_mb) - 1, i * len(rss_mb) // 10)]
                          for i in range(1, 11)] if rss_mb else [],
    }
    out["ratios"] = [
        _ratio("node: controller tick p99 / 200 us", result.tick_p99_us / 200.0, 1.0),
        _ratio("node: controller tick CPU time p99 / 200 us", result.tick_cpu_p99_us / 200.0,
               1.0),
        _ratio("node: late ticks at 500 Hz (fraction)", late, 0.01),
        _ratio("node: tick p50 / raw mj_jacSite + SVD p50 (both in the node loop / tight loop)",
               result.tick_p50_us / raw["wall_p50_us"], None),
        _ratio("node: tight-loop tick CPU p50, ControllerTick / control() path",
               loops["ControllerTick.run (the node's tick)"]["cpu_p50_us"]
               / loops["control() path (the tick before)"]["cpu_p50_us"], None),
        _ratio("node: resident memory growth after the first quarter (MB)", growth, 5.0),
    ]
    return out


# ---------------------------------------------------------------- report


def _ratio(name: str, value: float, target: float | None,
           higher: bool = False) -> dict[str, Any]:
    """A ratio and its target: met when ``value <= target`` (``>=`` when ``higher``)."""
    met = None if target is None else bool(value >= target if higher else value <= target)
    return {"name": name, "value": value, "target": target,
            "direction": ">=" if higher else "<=", "met": met}


def _print_section(name: str, result: dict[str, Any]) -> None:
    print(f"\n== {name} ==")
    if "loops" in result:
        print(f"{result['ticks']} ticks x {result['rounds']} interleaved rounds")
        print(f"{'loop':<44} {'wall us/tick':>12} {'tick p50 us':>12} {'tick p95 us':>12}")
        for loop, row in result["loops"].items():
            print(f"{loop:<44} {row['wall_us_per_tick_median']:12.2f} "
                  f"{row['tick_us_p50']:12.2f} {row['tick_us_p95']:12.2f}")
    if "processes" in result:
        print(f"{result['reps']} interleaved repetitions")
        print(f"{'process':<36} {'median s':>9} {'p95 s':>9} {'CPU s':>9}")
        for proc, row in result["processes"].items():
            print(f"{proc:<36} {row['median_s']:9.3f} {row['p95_s']:9.3f} "
                  f"{row['cpu_median_s']:9.3f}")
    if "marginal_us_per_tick" in result:
        for ticks, med in zip(result["ticks"], result["median_s"], strict=True):
            print(f"run_lab at {ticks:>6} ticks: {med:7.3f} s")
        for span, value in result["marginal_us_per_tick"].items():
            print(f"marginal cost {span} ticks: {value:7.1f} us/tick")
        print(f"peak traced memory {result['peak_traced_bytes'] / 1e6:.1f} MB = "
              f"{result['peak_bytes_per_tick']:.0f} B/tick")
    if "node" in result and isinstance(result["node"], dict):
        print("node " + ", ".join(f"{k} {v:.4g}" for k, v in result["node"].items()
                                  if isinstance(v, int | float)))
    for key in ("engines", "startup", "grids", "paths", "tick_loops", "tick_gaps"):
        for what, row in result.get(key, {}).items():
            print(f"{what:<36} " + ", ".join(f"{k} {v:.4g}" for k, v in row.items()
                                             if isinstance(v, int | float)))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", default=",".join(SECTIONS),
                    help=f"comma-separated sections ({', '.join(SECTIONS)})")
    ap.add_argument("--ticks", type=int, default=None, help="ticks of the tick section")
    ap.add_argument("--rounds", type=int, default=7, help="interleaved rounds (tick section)")
    ap.add_argument("--reps", type=int, default=5, help="repetitions (process, scaling)")
    ap.add_argument("--tiny", action="store_true", help="smoke mode: tiny sizes, 1 round")
    ap.add_argument("--node-seconds", type=float, default=10.0,
                    help="how long the node section runs the node (s; 600 for the memory check)")
    ap.add_argument("--json", type=Path, default=ROOT / "benchmarks" / "results.json")
    args = ap.parse_args(argv)
    only = [s.strip() for s in args.only.split(",") if s.strip()]
    bad = sorted(set(only) - set(SECTIONS))
    if bad:
        ap.error(f"unknown section(s) {', '.join(bad)}; choose from {', '.join(SECTIONS)}")
    if args.tiny:
        args.ticks, args.rounds, args.reps = args.ticks or 40, 1, 1
        only = [s for s in only if s not in ("process", "animation")]  # seconds each
    runners = {"tick": section_tick, "process": section_process,
               "animation": section_animation, "scaling": section_scaling,
               "sweep": section_sweep, "atlas": section_atlas, "plan": section_plan,
               "node": section_node}
    results: dict[str, Any] = {
        "machine": {"python": platform.python_version(), "platform": platform.platform(),
                    "cpus": os.cpu_count(), "numpy": np.__version__},
        "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "tiny": args.tiny, "sections": {},
    }
    for name in only:
        start, load = time.perf_counter(), os.getloadavg()[0]
        results["sections"][name] = runners[name](args)
        results["sections"][name]["section_s"] = time.perf_counter() - start
        # the machine is shared: its 1-minute load average says how many cores were free
        results["sections"][name]["load_average_1min"] = [load, os.getloadavg()[0]]
        _print_section(name, results["sections"][name])
        print(f"(load average {load:.1f} -> {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)")
    ratios = [r for s in results["sections"].values() for r in s.get("ratios", [])]
    results["ratios"] = ratios
    print("\n== ratios (measured in this run) ==")
    for r in ratios:
        target = "" if r["target"] is None else f"  target {r['direction']} {r['target']:g}: " + (
            "met" if r["met"] else "NOT met")
        print(f"{r['value']:7.3f}  {r['name']}{target}")
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(results, indent=1, allow_nan=False) + "\n", encoding="utf-8")
    print(f"\nwrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
