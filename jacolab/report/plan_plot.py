"""The plan figure, ``plan_paths.png``: w along both planned paths, and both in a 2-D projection.

Left: the full Jacobian's manipulability w of the ``plain`` and ``manipulability`` paths against
the arc length (rad) of each, from the record's dense profiles (log scale). Right: both paths in
the plane of the two joints that move most between start and goal (the samples of the profiles,
waypoints marked). Drawn from the record alone.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from jacolab.record.models import Artifact, EvidenceRecord
from jacolab.record.plan import PlanRecord
from jacolab.report.figure_style import figure_title, new_figure, save_figure

PATH_STYLE = {"plain": {"color": "#888888", "ls": "--"},
              "manipulability": {"color": "#1f77b4", "ls": "-"}}


def draw_plan(record: PlanRecord) -> Figure:
    """Both paths' w against arc length, and both in a 2-D joint projection."""
    fig = new_figure(11, 4.4, top_in=0.45, bottom_in=0.7)
    ax_w, ax_q = fig.subplots(1, 2)
    plan = record.plan
    names = record.robot.joint_names
    travel = np.abs(np.asarray(plan.goal_q_rad) - np.asarray(plan.start_q_rad))
    i, j = (int(k) for k in np.argsort(-travel)[:2])
    for path in plan.paths:
        style = PATH_STYLE.get(path.name, {})
        full = next(k for k in path.profile.kinds if k.kind == "full")
        w = np.maximum(np.asarray(full.w), 1e-300)
        ax_w.plot(path.profile.s_rad, w, lw=1.6, **style,
                  label=f"{path.name}: mean w {full.mean_w:.3g}, min {full.min_w:.3g}, "
                  f"length {path.length_rad:.3g} rad")
        q = np.asarray(path.profile.q_rad)
        wp = np.asarray(path.waypoints_q_rad)
        ax_q.plot(q[:, i], q[:, j], lw=1.6, **style, label=path.name)
        ax_q.plot(wp[:, i], wp[:, j], "o", ms=4, color=style.get("color"))
    ax_w.set_yscale("log")
    ax_w.set_xlabel("arc length along the path s [rad]")
    ax_w.set_ylabel("w, full Jacobian")
    ax_w.grid(alpha=0.3)
    ax_w.legend(fontsize=7.5, loc="best")
    ax_w.set_title(f"{figure_title(record)}: manipulability along the paths", fontsize=10)
    ax_q.plot(*plan.start_q_rad[i:i + 1], *plan.start_q_rad[j:j + 1], "k^", label="start")
    ax_q.plot(*plan.goal_q_rad[i:i + 1], *plan.goal_q_rad[j:j + 1], "ks", label="goal")
    ax_q.set_xlabel(f"{names[i]} [rad]")
    ax_q.set_ylabel(f"{names[j]} [rad]")
    ax_q.grid(alpha=0.3)
    ax_q.legend(fontsize=7.5, loc="best")
    ax_q.set_title(f"projection on the two joints that travel most ({plan.planner}, "
                   f"seed {plan.seed})", fontsize=9)
    return fig


def plot_plan(record: EvidenceRecord, folder: Path) -> Artifact:
    """Write ``plan_paths.png`` (:func:`draw_plan`) for a plan record."""
    assert isinstance(record, PlanRecord)
    return save_figure(draw_plan(record), folder, "plan_paths.png",
                       "w (full Jacobian) along the plain and manipulability paths against arc "
                       "length, and both paths in the plane of the two joints that travel most")
