"""Where robot models come from: URDF sources and the named arm presets the labs use.

A URDF source is a string:

* ``example-robot-data:<path>``: a file of the installed ``example-robot-data`` distribution
  (found through ``importlib.metadata``, never a hard-coded prefix), e.g. the UR5;
* ``pybullet_data:<path>``: a file of PyBullet's bundled data, e.g. the KUKA iiwa;
* ``generated:<name>``: a URDF jacolab writes itself (registered in :data:`GENERATED_URDFS`);
* anything else: a path on disk, relative to the working directory.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

from jacolab.errors import RobotModelError
from jacolab.robot import planar

ERD_ROBOTS = "cmeel.prefix/share/example-robot-data/robots"
PACKAGE_PREFIXES = ("example-robot-data:", "pybullet_data:", "generated:")
"""URDF sources that name a file inside a package (:func:`resolve_urdf`), not a path."""


def is_file_source(source: str) -> bool:
    """True when a URDF source is a plain file path, not one of :data:`PACKAGE_PREFIXES`."""
    return not source.startswith(PACKAGE_PREFIXES)

GENERATED_URDFS: dict[str, Callable[[], Path]] = {
    planar.PLANAR_SOURCE_NAME: planar.write_planar_urdf,
}
"""Generators for ``generated:<name>`` sources: each returns the path of a URDF it has written."""


def example_robot_data_dir() -> Path:
    """Return the ``robots`` folder of the installed ``example-robot-data`` distribution."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError as exc:
        raise RobotModelError(
            "The package example-robot-data is not installed, so the UR5 and Panda models are "
            "missing. Install the project with `pip install -e .` (README, first command)."
        ) from exc
    return Path(str(dist.locate_file(ERD_ROBOTS)))


def pybullet_data_dir() -> Path:
    """Return PyBullet's bundled data folder (``pybullet_data.getDataPath()``)."""
    import pybullet_data

    return Path(pybullet_data.getDataPath())


def resolve_urdf(source: str) -> Path:
    """Return the absolute path of the URDF named by ``source`` (see the module docstring)."""
    if "\0" in source:  # no file system path holds one (os.stat raises ValueError)
        raise RobotModelError(
            f"The URDF {source!r} holds a NUL character (\\0): no file path can. Give an "
            "existing .urdf file, or one of the sources example-robot-data:<path>, "
            "pybullet_data:<path>."
        )
    prefix, sep, rest = source.partition(":")
    if sep and prefix == "example-robot-data":
        path = example_robot_data_dir() / rest
    elif sep and prefix == "pybullet_data":
        path = pybullet_data_dir() / rest
    elif sep and prefix == "generated":
        if rest not in GENERATED_URDFS:
            valid = ", ".join(sorted(GENERATED_URDFS)) or "(none)"
            raise RobotModelError(
                f"Unknown generated URDF {rest!r} in source {source!r}. Valid: {valid}."
            )
        path = GENERATED_URDFS[rest]()
    else:
        path = Path(source).expanduser()
    try:
        path = path.resolve()
    except RuntimeError:  # a symbolic link loop (Python 3.11)
        raise RobotModelError(f"The URDF {source!r} is a symbolic link loop.") from None
    if path.exists() and not path.is_file():
        raise RobotModelError(
            f"The URDF {source!r} ({path}) is not a regular file (a folder, FIFO or device); "
            "give a .urdf file."
        )
    if not path.is_file():
        raise RobotModelError(
            f"The URDF {source!r} does not exist (looked for {path}). Give an existing .urdf file, "
            "or one of the sources example-robot-data:<path>, pybullet_data:<path>."
        )
    return path


def file_sha256(path: Path) -> str:
    """Return the hex SHA-256 of a file's bytes."""
    return hashlib.sha256(path.read_bytes()).hexdigest()


@dataclass(frozen=True)
class RobotPreset:
    """A named arm: where its URDF is, which link is the tool, which joint is the elbow.

    ``posture_rad`` holds a healthy value for every arm joint other than the elbow: away from the
    wrist and shoulder singularities and inside the joint limits, so that along the elbow sweep the
    elbow is the only joint that changes the Jacobian's rank. ``straight_elbow_rad`` is the elbow
    angle at which the arm is fully extended (shoulder, elbow and wrist centre in line: what
    :func:`jacolab.robot.straight_elbow.find_straight_elbow` finds on the model, checked by the
    tests for every preset), and ``straight_elbow_note`` says how it follows from the geometry.
    ``rank_loss_condition`` names the joint values without which full extension is not an exact
    rank loss of the full Jacobian (the Panda's offset elbow: ``panda_joint5 = 0``), with the
    reason. ``velocity_limit_note`` says what is known of the URDF's velocity limits when they
    are not the real arm's.
    """

    name: str
    description: str
    urdf: str
    tool_link: str
    elbow_joint: str
    posture_rad: Mapping[str, float] = field(default_factory=dict)
    straight_elbow_rad: float = 0.0
    straight_elbow_note: str = "upper arm and forearm in line at 0"
    rank_loss_condition: RankLossCondition | None = None
    velocity_limit_note: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "posture_rad", MappingProxyType(dict(self.posture_rad)))


@dataclass(frozen=True)
class RankLossCondition:
    """Full extension is an exact rank loss of the full Jacobian only with ``joint`` at
    ``value_rad``; ``reason`` says why (and what happens otherwise)."""

    joint: str
    value_rad: float
    reason: str


PANDA_ELBOW_OFFSET_M = 0.0825
"""The Panda URDF's elbow offset a: x of panda_joint4's origin (0.0825 m off joint 3's axis)
and, back again, of panda_joint5's (-0.0825 m)."""
PANDA_D3_M = 0.316
"""-y of panda_joint3's origin: shoulder (joint 2) to the elbow along the upper arm."""
PANDA_D5_M = 0.384
"""y of panda_joint5's origin: the elbow to the wrist centre (joint 6) along the forearm."""
PANDA_STRAIGHT_ELBOW_RAD = -(math.atan(PANDA_ELBOW_OFFSET_M / PANDA_D3_M)
                             + math.atan(PANDA_ELBOW_OFFSET_M / PANDA_D5_M))
"""The Panda's full extension, -(atan(a/d3) + atan(a/d5)) = -26.757 deg: shoulder centre, elbow
and wrist centre in line (the largest shoulder-to-wrist distance), inside joint 4's limits
[-176, -4] deg. The tests check it against the geometry finder on the URDF."""


PRESETS: dict[str, RobotPreset] = {
    preset.name: preset
    for preset in (
        RobotPreset(
            name="ur5",
            description="Universal Robots UR5 (example-robot-data ur5_robot.urdf), tool link tool0",
            urdf="example-robot-data:ur_description/urdf/ur5_robot.urdf",
            tool_link="tool0",
            elbow_joint="elbow_joint",
            posture_rad={
                "shoulder_pan_joint": 0.0,
                "shoulder_lift_joint": -1.0,
                "wrist_1_joint": -1.2,
                "wrist_2_joint": math.pi / 2,
                "wrist_3_joint": 0.0,
            },
        ),
        RobotPreset(
            name="kuka",
            description="KUKA LBR iiwa (pybullet_data kuka_iiwa/model.urdf), tool lbr_iiwa_link_7",
            urdf="pybullet_data:kuka_iiwa/model.urdf",
            tool_link="lbr_iiwa_link_7",
            elbow_joint="lbr_iiwa_joint_4",
            velocity_limit_note="pybullet_data's kuka_iiwa/model.urdf (an LBR iiwa 14 R820 "
            "geometry) states one placeholder velocity for every joint, not the real iiwa's axis "
            "speeds; labs/lab-kuka.toml gives the data sheet's (velocity_limits_deg_s)",
            posture_rad={
                "lbr_iiwa_joint_1": 0.0,
                "lbr_iiwa_joint_2": 0.6,
                "lbr_iiwa_joint_3": 0.0,
                "lbr_iiwa_joint_5": 0.0,
                "lbr_iiwa_joint_6": -0.9,
                "lbr_iiwa_joint_7": 0.0,
            },
        ),
        RobotPreset(
            name="panda",
            description="Franka Emika Panda (example-robot-data panda.urdf), tool panda_hand_tcp",
            urdf="example-robot-data:panda_description/urdf/panda.urdf",
            tool_link="panda_hand_tcp",
            elbow_joint="panda_joint4",
            straight_elbow_rad=PANDA_STRAIGHT_ELBOW_RAD,
            straight_elbow_note=(
                "full extension of its offset elbow, -(atan(a/d3) + atan(a/d5)) with "
                f"a = {PANDA_ELBOW_OFFSET_M:g} m, d3 = {PANDA_D3_M:g} m, d5 = {PANDA_D5_M:g} m "
                "(the URDF's): shoulder, elbow and wrist centre in line"),
            rank_loss_condition=RankLossCondition(
                joint="panda_joint5", value_rad=0.0,
                reason="joint 7's axis then lies on the shoulder-wrist line; with panda_joint5 "
                "!= 0 the full sigma_min only dips there (docs/panda_q5.py measures q5 = 0, 0.1, "
                "0.3 and 0.6 rad)"),
            posture_rad={
                "panda_joint1": 0.0,
                "panda_joint2": 0.3,
                "panda_joint3": 0.0,
                "panda_joint5": 0.0,
                "panda_joint6": 1.8,
                "panda_joint7": 0.785,
            },
        ),
        RobotPreset(
            name="planar",
            description=f"Planar two-link arm (generated URDF, l1 = {planar.PLANAR_L1_M:g} m, "
            f"l2 = {planar.PLANAR_L2_M:g} m, joints about z), tool link at the tip",
            urdf=f"generated:{planar.PLANAR_SOURCE_NAME}",
            tool_link=planar.PLANAR_TOOL_LINK,
            elbow_joint=planar.PLANAR_JOINTS[1],
            posture_rad={planar.PLANAR_JOINTS[0]: math.radians(planar.PLANAR_Q1_DEG)},
        ),
    )
}


def get_preset(name: str) -> RobotPreset:
    """Return the preset called ``name``; the error lists the valid names."""
    try:
        return PRESETS[name]
    except KeyError:
        raise RobotModelError(
            f"Unknown robot {name!r}. Valid robots: {', '.join(sorted(PRESETS))}; "
            "or give your own model with --urdf PATH --tool-link NAME --elbow-joint NAME."
        ) from None
