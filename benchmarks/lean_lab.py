"""The lean reference: the record's per-tick traces computed with raw library calls, to JSON.

Both Jacobian kinds (full 6xN, position 3xN) every tick, as ``jacolab run --no-plots`` records
them: sigma (all singular values), sigma_min, w = prod(sigma), kappa, rank (sigma_i > 1e-10
sigma_max), u_min with the sign rule, demand = v / sigma_min and saturation against the URDF
velocity limits. No cross-check, no provenance, no validation, no plots: the floor a run that
holds the same traces can be measured against. PyBullet without visual shapes (they feed only
the renderer), one ``resetJointStatesMultiDof`` per tick. Same command line as
``handout_lab.py`` plus ``--task-speed``; writes ``traces.json`` under ``--out``.
"""

import argparse
import json
import os

import numpy as np
import pybullet as p


def metrics(jac: np.ndarray, speed: float, limits: np.ndarray) -> dict:
    u, s, vt = np.linalg.svd(jac, full_matrices=False)
    k = s.shape[0]
    rank = int(np.count_nonzero(s > 1e-10 * s[0]))
    um, vm = u[:, k - 1], vt[k - 1]
    if um[np.argmax(np.abs(um))] < 0:
        um, vm = -um, -vm
    full = rank == k and s[-1] > 0
    return {"sigma": s.tolist(), "sigma_min": float(s[-1]), "w": float(np.prod(s)),
            "kappa": float(s[0] / s[-1]) if full else None, "rank": rank, "u_min": um.tolist(),
            "demand": speed / float(s[-1]) if full else None,
            "saturated": bool((np.abs(speed / s[-1] * vm) > limits).any()) if full else True}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--urdf", required=True)
    ap.add_argument("--tool-link", required=True)
    ap.add_argument("--elbow", type=int, required=True)
    ap.add_argument("--posture", required=True)
    ap.add_argument("--from-deg", type=float, default=90.0)
    ap.add_argument("--to-deg", type=float, default=0.0)
    ap.add_argument("--duration", type=float, default=3.0)
    ap.add_argument("--rate", type=float, default=1000.0)
    ap.add_argument("--task-speed", type=float, default=0.1)
    ap.add_argument("--out", required=True)
    args = ap.parse_args()

    p.connect(p.DIRECT)
    robot = p.loadURDF(args.urdf, useFixedBase=True, flags=p.URDF_IGNORE_VISUAL_SHAPES)
    info = [p.getJointInfo(robot, j) for j in range(p.getNumJoints(robot))]
    joints = [j for j, i in enumerate(info) if i[2] != p.JOINT_FIXED]
    limits = np.array([info[j][11] for j in joints])
    tool = [i[12].decode() for i in info].index(args.tool_link)
    q = np.array([float(x) for x in args.posture.split(",")])
    n = round(args.duration * args.rate)
    t = np.arange(n + 1) / args.rate
    elbow = np.radians(args.from_deg) + np.radians(args.to_deg - args.from_deg) * (
        1 - np.cos(np.pi * t / args.duration)) / 2
    zeros = [0.0] * len(joints)
    traces: dict[str, list] = {"full": [], "position": []}
    for k in range(n + 1):
        q[args.elbow] = elbow[k]
        ql = q.tolist()
        p.resetJointStatesMultiDof(robot, joints, [[v] for v in ql])
        lin, ang = p.calculateJacobian(robot, tool, [0, 0, 0], ql, zeros, zeros)
        jac = np.array((lin, ang)).reshape(6, -1)
        traces["full"].append(metrics(jac, args.task_speed, limits))
        traces["position"].append(metrics(jac[:3], args.task_speed, limits))
    p.disconnect()
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "traces.json"), "w") as f:
        json.dump({"t_s": t.tolist(), "elbow_rad": elbow.tolist(), "kinds": traces}, f)


if __name__ == "__main__":
    main()
