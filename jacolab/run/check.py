"""``jacolab check``: cross-check one arm's Jacobians, on its lab's panel when it has a lab.

A preset with a lab (``labs/*.toml`` naming ``robot = "<preset>"``; ``lab-<preset>`` first) is
checked on exactly the panel ``jacolab run`` uses: seeded random postures inside the joint limits,
the sweep's evenly spaced ticks and its crossing ticks (the lab is run without saving). A preset
without a lab, or ``--urdf PATH --tool-link NAME`` without ``--elbow-joint``, gets the random
postures only; with ``--elbow-joint`` a custom arm is swept like ``jacolab run --urdf`` and checked
on that panel.

``mistake`` makes one convention mistake on purpose (``pinocchio-local``, ``pinocchio-world``,
``pybullet-com``) and re-checks the same panel, to show what a disagreement and its diagnosis
look like.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from jacolab.errors import JacolabError, SpecError
from jacolab.record.crosscheck import CrossCheckSection
from jacolab.robot.engines import open_model
from jacolab.robot.kinematic import KinematicArm
from jacolab.robot.sources import get_preset, resolve_urdf


@dataclass(frozen=True)
class CheckResult:
    """The crosscheck section and a one-line account of what was checked."""

    section: CrossCheckSection
    subject: str
    note: str | None = None
    """Why a deliberate mistake could not show (``pybullet-com`` on a link whose centre of mass
    is its frame origin), else None."""

    @property
    def agree(self) -> bool:
        """True when every method pair agreed within its tolerance."""
        return self.section.verdict == "agree"


def labs_for_robot(robot: str) -> list[str]:
    """Names of the valid labs whose spec names preset ``robot``; ``lab-<robot>`` first."""
    from jacolab.spec.catalog import lab_names
    from jacolab.spec.lab import load_lab

    found = []
    for name in lab_names():
        try:
            spec = load_lab(name)
        except JacolabError:
            continue
        if spec.robot == robot:
            found.append(name)
    return sorted(found, key=lambda n: (n != f"lab-{robot}", n))


MISTAKES: dict[str, dict[str, Any]] = {
    "pinocchio-local": {"pinocchio_reference": "LOCAL"},
    "pinocchio-world": {"pinocchio_reference": "WORLD"},
    "pybullet-com": {"pybullet_point": "com"},
}
"""Deliberate convention mistakes ``jacolab check --mistake`` can make, as cross_check options."""


def _mistake_options(mistake: str | None) -> dict[str, Any]:
    if mistake is None:
        return {}
    if mistake not in MISTAKES:
        raise SpecError(f"--mistake {mistake!r} is not one of {', '.join(MISTAKES)}.")
    return MISTAKES[mistake]


COM_COINCIDES_M = 1e-9
"""A centre-of-mass offset below this (m) makes the ``pybullet-com`` mistake invisible."""


def _mistake_note(arm: KinematicArm, tool_link: str, options: dict[str, Any]) -> str | None:
    """Say so when the mistake asked for cannot change the Jacobian of this tool link.

    ``pybullet-com`` evaluates PyBullet's Jacobian at the tool link's centre of mass instead of
    its frame origin; the two differ by ``[I, -[R c]x; 0, I]`` with ``c`` the URDF
    ``<inertial><origin>`` offset, so with ``|c| = 0`` the mistake changes nothing.
    """
    if options.get("pybullet_point") != "com":
        return None
    offset = arm.tool_com()[1]
    if float(np.linalg.norm(offset)) >= COM_COINCIDES_M:
        return None
    size = float(np.linalg.norm(offset))
    return (f"The pybullet-com mistake changes nothing here: the tool link {tool_link!r} has "
            "its centre of mass at its frame origin (its URDF <inertial> origin is zero or "
            f"absent, |c| = {size:.1e} m), so the Jacobians at the centre of mass and at the "
            "frame origin are the same. Choose a --tool-link whose <inertial> origin is "
            "offset to see this mistake caught.")


def _random_only(urdf_source: str, tool_link: str, seed: int, subject: str,
                 options: dict[str, Any]) -> CheckResult:
    from jacolab.crosscheck.cross_check import build_panel, cross_check

    with open_model("pybullet", resolve_urdf(urdf_source), tool_link) as arm:
        section = cross_check(arm, build_panel(arm, seed), seed=seed, **options)
        note = _mistake_note(arm, tool_link, options)
    return CheckResult(section, subject, note)


def _recheck(record: Any, subject: str, options: dict[str, Any]) -> CheckResult:
    """The lab's crosscheck, or the same panel re-checked with a deliberate mistake."""
    section = record.crosscheck
    assert section is not None
    if not options:
        return CheckResult(section, subject)
    from jacolab.crosscheck.cross_check import cross_check

    with open_model("pybullet", resolve_urdf(record.robot.urdf_source),
                    record.robot.tool_link) as arm:
        redone = cross_check(arm, section.panel, seed=section.seed, **options)
        note = _mistake_note(arm, record.robot.tool_link, options)
    return CheckResult(redone, subject + " (with a deliberate mistake)", note)


def check_arm(
    robot: str | None = None,
    *,
    urdf: str | None = None,
    tool_link: str | None = None,
    elbow_joint: str | None = None,
    seed: int | None = None,
    mistake: str | None = None,
) -> CheckResult:
    """Cross-check a preset (``robot``) or a URDF (``urdf`` + ``tool_link``); see the module."""
    from jacolab.run.lab import run_lab

    options = _mistake_options(mistake)
    if robot is not None and urdf is not None:
        raise SpecError(f"Give either a robot ({robot!r}) or --urdf ({urdf!r}), not both.")
    if robot is not None:
        preset = get_preset(robot)
        labs = labs_for_robot(robot)
        if labs:
            record = run_lab(labs[0], out=None, seed=seed)
            return _recheck(record, f"{robot} on the panel of lab {labs[0]}", options)
        return _random_only(preset.urdf, preset.tool_link, seed or 0,
                            f"{robot} on random postures (no lab names this robot)", options)
    if urdf is None or tool_link is None:
        raise SpecError("Name a robot preset (ur5, kuka, panda, planar), or give "
                        "--urdf PATH --tool-link NAME (and --elbow-joint NAME to sweep it).")
    if elbow_joint is None:
        return _random_only(urdf, tool_link, seed or 0, f"{urdf} ({tool_link}) on random postures",
                            options)
    record = run_lab(None, out=None, urdf=urdf, tool_link=tool_link,
                     elbow_joint=elbow_joint, seed=seed)
    return _recheck(record, f"{urdf} ({tool_link}) on its {elbow_joint} sweep", options)
