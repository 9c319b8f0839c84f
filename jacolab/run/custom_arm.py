"""What a run states about a custom arm: its joint types in the units note, its straight elbow.

Presets state their straight-elbow angle; a custom arm's is found on its model
(:mod:`jacolab.robot.straight_elbow`) unless ``--straight-elbow DEG`` gives it.
"""

from __future__ import annotations

from collections.abc import Sequence


def prismatic_note(joint_names: Sequence[str], joint_types: Sequence[str]) -> str:
    """The units-note sentence for prismatic arm joints; empty when every joint is revolute."""
    prismatic = [n for n, t in zip(joint_names, joint_types, strict=True) if t == "prismatic"]
    if not prismatic:
        return ""
    return (f" Prismatic arm joint(s) {', '.join(prismatic)}: their positions (q_rad, limits, "
            "limit distance) are in m, their velocity limits in m/s, and their Jacobian columns "
            "in m/s per m/s (linear rows; the angular rows are rad/s per m/s, zero for a pure "
            "slide); v_min and joint speeds mix rad/s and m/s accordingly.")
