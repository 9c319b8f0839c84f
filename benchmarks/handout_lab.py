"""A handout-style singularity lab, the reference ``jacolab run`` is timed against.

What a typical course handout's script does, written plainly: load the UR5 in PyBullet (meshes
and all, as ``p.loadURDF`` does by default), sweep the elbow from 90 to 0 deg on a cosine profile
at the control rate, and every tick set each joint with ``resetJointState``, take
``calculateJacobian``, ``np.linalg.svd`` of the full 6x6 (singular values only), and
``w = sqrt(det(J J^T))`` with ``np.linalg.det``; then draw one pyplot figure (sigma_min and w
against time) and save it. One Jacobian kind, no record, no cross-check.

The robot and posture come on the command line (``benchmarks/run.py`` passes the lab's), so
this script does the same sweep as ``jacolab run lab-ur5`` without importing jacolab::

    python benchmarks/handout_lab.py --urdf PATH --tool-link tool0 --elbow 2 \
        --posture 0,-1.2,0,-1.6,1.6,0 --out /tmp/handout
"""

import argparse
import math
import os

import numpy as np
import pybullet as p


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--urdf", required=True)
    ap.add_argument("--tool-link", required=True)
    ap.add_argument("--elbow", type=int, required=True, help="index of the elbow joint")
    ap.add_argument("--posture", required=True, help="comma-separated joint values (rad)")
    ap.add_argument("--from-deg", type=float, default=90.0)
    ap.add_argument("--to-deg", type=float, default=0.0)
    ap.add_argument("--duration", type=float, default=3.0)
    ap.add_argument("--rate", type=float, default=1000.0)
    ap.add_argument("--out", required=True)
    args = ap.parse_args()

    p.connect(p.DIRECT)
    robot = p.loadURDF(args.urdf, useFixedBase=True)
    joints = [j for j in range(p.getNumJoints(robot))
              if p.getJointInfo(robot, j)[2] != p.JOINT_FIXED]
    tool = [p.getJointInfo(robot, j)[12].decode() for j in range(p.getNumJoints(robot))].index(
        args.tool_link)
    q = [float(x) for x in args.posture.split(",")]
    n = round(args.duration * args.rate)
    t = np.arange(n + 1) / args.rate
    elbow = np.radians(args.from_deg) + np.radians(args.to_deg - args.from_deg) * (
        1 - np.cos(np.pi * t / args.duration)) / 2
    sigma_min, w = [], []
    for k in range(n + 1):
        q[args.elbow] = float(elbow[k])
        for j, value in zip(joints, q, strict=True):
            p.resetJointState(robot, j, value)
        lin, ang = p.calculateJacobian(robot, tool, [0, 0, 0], q, [0.0] * len(q), [0.0] * len(q))
        jac = np.vstack([np.array(lin), np.array(ang)])
        s = np.linalg.svd(jac, compute_uv=False)
        sigma_min.append(s[-1])
        w.append(math.sqrt(max(np.linalg.det(jac @ jac.T), 0.0)))
    p.disconnect()

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    os.makedirs(args.out, exist_ok=True)
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(t, sigma_min, label="sigma_min")
    ax.plot(t, w, label="w")
    ax.set_xlabel("time [s]")
    ax.legend()
    fig.savefig(os.path.join(args.out, "sigma_w.png"), dpi=110)
    print("min sigma_min", min(sigma_min))


if __name__ == "__main__":
    main()
