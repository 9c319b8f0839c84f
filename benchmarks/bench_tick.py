"""Per-tick cost of jacolab's diagnostic, as ratios against references measured in the same run.

Run:  .venv/bin/python benchmarks/bench_tick.py [--ticks N] [--robot ur5|kuka|panda]

Three loops over the same postures, interleaved in rounds so machine noise hits all alike:

* ``bare``: set the state, ``calculateJacobian``, ``np.linalg.svd`` of the 6xN (singular values
  only): the textbook lab's minimal monitor, the reference;
* ``pinocchio``: ``computeJointJacobians`` + ``getFrameJacobian`` + the same SVD (an independent
  tool doing the same job);
* ``jacolab``: :func:`jacolab.run.monitor.run_sweep` with both kinds (what ``jacolab run`` times).

It prints the median per-tick time of each and the ratios to ``bare``. No absolute time is ever
asserted anywhere: a ratio measured in one run is the number to watch.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from jacolab.robot.kinematic import KinematicArm
from jacolab.robot.sources import PRESETS, resolve_urdf
from jacolab.run.monitor import run_sweep


def _postures(arm: KinematicArm, n: int) -> np.ndarray:
    rng = np.random.default_rng(0)
    lo = np.maximum(arm.limits.lower_rad, -np.pi)
    hi = np.minimum(arm.limits.upper_rad, np.pi)
    return lo + (hi - lo) * rng.uniform(0.1, 0.9, size=(n, arm.dof))


def _bare(arm: KinematicArm, q: np.ndarray) -> float:
    start = time.perf_counter()
    for row in q:
        arm.set_q(row)
        np.linalg.svd(arm.jacobian(), compute_uv=False)
    return (time.perf_counter() - start) / len(q)


def _jacolab(arm: KinematicArm, q: np.ndarray) -> float:
    start = time.perf_counter()
    run_sweep(arm, q, ("full", "position"), task_speed=0.1, rank_rtol=1e-10)
    return (time.perf_counter() - start) / len(q)


def _pinocchio_loop(urdf: str, tool: str, names: list[str]):
    import pinocchio as pin

    model = pin.buildModelFromUrdf(urdf)
    data = model.createData()
    frame = model.getFrameId(tool)
    idx = [model.idx_qs[model.getJointId(n)] for n in names]
    cols = [model.idx_vs[model.getJointId(n)] for n in names]

    def run(q: np.ndarray) -> float:
        full = pin.neutral(model)
        start = time.perf_counter()
        for row in q:
            full[idx] = row
            pin.computeJointJacobians(model, data, full)
            pin.updateFramePlacements(model, data)
            jac = pin.getFrameJacobian(model, data, frame, pin.LOCAL_WORLD_ALIGNED)[:, cols]
            np.linalg.svd(jac, compute_uv=False)
        return (time.perf_counter() - start) / len(q)

    return run


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--ticks", type=int, default=3000)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--robot", default="ur5", choices=sorted(PRESETS))
    args = parser.parse_args()
    preset = PRESETS[args.robot]
    urdf = resolve_urdf(preset.urdf)
    with KinematicArm(urdf, preset.tool_link) as arm:
        q = _postures(arm, args.ticks)
        pin_loop = _pinocchio_loop(str(urdf), preset.tool_link, arm.joint_names)
        samples: dict[str, list[float]] = {"bare": [], "pinocchio": [], "jacolab": []}
        for _ in range(args.rounds):
            samples["bare"].append(_bare(arm, q))
            samples["pinocchio"].append(pin_loop(q))
            samples["jacolab"].append(_jacolab(arm, q))
    ref = statistics.median(samples["bare"])
    print(f"robot {args.robot}, {args.ticks} ticks x {args.rounds} rounds (median per tick)")
    print(f"{'loop':<10} {'us/tick':>9} {'ratio to bare':>14}")
    for name, values in samples.items():
        med = statistics.median(values)
        print(f"{name:<10} {med * 1e6:9.1f} {med / ref:14.2f}")


if __name__ == "__main__":
    main()
