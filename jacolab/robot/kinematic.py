"""The only module that talks to PyBullet: an arm loaded in DIRECT mode, addressed by joint name.

Conventions (checked against finite differences and Pinocchio in the tests):

* :meth:`KinematicArm.jacobian` is ``p.calculateJacobian`` at the **origin of the tool link's URDF
  frame**, expressed in **world-aligned axes**, rows ``[v_x, v_y, v_z, w_x, w_y, w_z]`` (m/s and
  rad/s per rad/s), one column per arm joint in :attr:`KinematicArm.joint_names` order.
* The arm joints are the movable joints on the kinematic chain from the base to the tool link, in
  chain order (:attr:`KinematicArm.joint_types`: revolute, continuous or prismatic; a prismatic
  joint's position is in m, its column in m/s and rad/s per m/s); other movable joints (a
  gripper's fingers) are held at zero and their columns dropped.
* A URDF whose mesh files are missing (copied on its own) is loaded without its visual and
  collision geometry, which kinematics never uses (:attr:`KinematicArm.geometry_note`).
* The URDF is checked by :func:`jacolab.robot.urdf_check.check_urdf` before PyBullet loads it
  (duplicate names, zero axes, non-finite origins, inverted limits, chain size).
* :meth:`KinematicArm.tool_pose` is the tool link frame's world position (m) and rotation matrix,
  which PyBullet returns in single precision (see ``../shared/FACTS.md``).
* The URDF is loaded with ``URDF_IGNORE_VISUAL_SHAPES``: visual meshes only feed PyBullet's
  renderer, never kinematics or Jacobians, and parsing them was most of the load time (UR5
  182 -> 8 ms, Panda 276 -> 7 ms, measured; the golden records reproduce unchanged).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from jacolab.errors import RobotModelError, UnknownNameError, arm_joint_index
from jacolab.robot._quiet import capture_output, import_pybullet
from jacolab.robot.urdf_check import check_urdf

FloatArray = NDArray[np.float64]


def _stated_or_unlimited(values: list[float]) -> FloatArray:
    """URDF velocity limits, ``inf`` where the URDF states none (PyBullet reports 0 there, e.g.
    for a continuous joint without a ``<limit>``): no joint speed can exceed an unstated limit."""
    raw = np.array(values, dtype=np.float64)
    return np.where(raw > 0.0, raw, np.inf)


def _joint_type(p: Any, info: tuple[Any, ...]) -> str:
    """``revolute``, ``continuous`` (revolute without position limits: PyBullet reports
    lower > upper), ``prismatic``, or PyBullet's name for anything else."""
    if info[2] == p.JOINT_PRISMATIC:
        return "prismatic"
    if info[2] == p.JOINT_REVOLUTE:
        return "continuous" if info[8] > info[9] else "revolute"
    return {p.JOINT_SPHERICAL: "spherical", p.JOINT_PLANAR: "planar"}.get(info[2], "other")


@dataclass(frozen=True)
class JointLimits:
    """Per-arm-joint limits from the URDF: positions (rad), velocities (rad/s; ``inf`` where the
    URDF states none), efforts (N m)."""

    lower_rad: FloatArray
    upper_rad: FloatArray
    velocity_rad_s: FloatArray
    effort_nm: FloatArray

    def with_velocity(self, velocity_rad_s: FloatArray) -> JointLimits:
        """These limits with ``velocity_rad_s`` (one per arm joint, finite, > 0; a lab's cited
        data-sheet values) instead of the URDF's velocities; a ValueError otherwise."""
        v = np.array(velocity_rad_s, dtype=np.float64)
        if v.shape != self.lower_rad.shape or not np.all(np.isfinite(v) & (v > 0.0)):
            raise ValueError(f"need {self.lower_rad.shape[0]} finite positive velocity limits, "
                             f"got {v.tolist()}")
        return JointLimits(self.lower_rad, self.upper_rad, v, self.effort_nm)


class KinematicArm:
    """A URDF arm in its own PyBullet DIRECT client; state is set kinematically, never simulated.

    Use as a context manager, or call :meth:`close`.
    """

    def __init__(self, urdf_path: Path, tool_link: str) -> None:
        self.geometry_note: str | None = None
        self.urdf_path = Path(urdf_path)
        summary = check_urdf(self.urdf_path, tool_link)  # refuse what PyBullet crashes on, first
        self.mimics: dict[str, str] = {j.name: j.mimic for j in summary.joints
                                       if j.mimic is not None}
        """Joints written with ``<mimic joint="...">`` and the joint each follows (PyBullet
        ignores ``<mimic>``: it moves them independently)."""
        self._p: Any = import_pybullet()
        self._client = self._p.connect(self._p.DIRECT)
        try:
            self._body = self._load(self.urdf_path)
            self._index_joints(tool_link)
        except BaseException:
            self.close()
            raise

    def _load(self, path: Path) -> int:
        p = self._p
        with capture_output() as importer:
            try:
                return p.loadURDF(
                    str(path), useFixedBase=True, physicsClientId=self._client,
                    flags=p.URDF_USE_INERTIA_FROM_FILE | p.URDF_IGNORE_VISUAL_SHAPES,
                )
            except p.error as exc:
                failure = str(exc)
        if "cannot find" in importer.text:  # mesh files missing (a URDF copied on its own)
            body = self._load_without_geometry(path)
            if body is not None:
                return body
        said = " ".join(
            line.strip() for line in re.split(r"b3(?:Error|Warning)\[[^\]]*\]:", importer.text)
            if line.strip()
        )
        detail = f"; the importer said: {said}" if said else ""
        raise RobotModelError(
            f"PyBullet could not parse the URDF {path} ({failure}{detail}). Check that it is a "
            "valid URDF file (XML with <robot>, <link> and <joint> elements)."
        )

    def _load_without_geometry(self, path: Path) -> int | None:
        """Load ``path`` with every ``<visual>`` and ``<collision>`` removed (a temporary copy).

        Kinematics and Jacobians never use the meshes (``../shared/FACTS.md``); a URDF whose mesh
        files are not on this machine (a record's portable copy) still has all its joints,
        origins, axes, limits and inertials. Sets :attr:`geometry_note`; None if it fails too.
        """
        import tempfile
        import xml.etree.ElementTree as ET

        p = self._p
        try:
            tree = ET.parse(path)
        except (ET.ParseError, OSError):
            return None
        for link in tree.getroot().findall("link"):
            for tag in ("visual", "collision"):
                for child in link.findall(tag):
                    link.remove(child)
        with tempfile.TemporaryDirectory(prefix="jacolab-nomesh-") as folder:
            stripped = Path(folder) / path.name
            tree.write(stripped, encoding="utf-8", xml_declaration=True)
            with capture_output():
                try:
                    body = int(p.loadURDF(str(stripped), useFixedBase=True,
                                          physicsClientId=self._client,
                                          flags=p.URDF_USE_INERTIA_FROM_FILE))
                except p.error:
                    return None
        self.geometry_note = (f"{path.name}: mesh files not found, loaded without its visual "
                              "and collision geometry (kinematics unchanged)")
        return body

    def _index_joints(self, tool_link: str) -> None:
        p = self._p
        n = p.getNumJoints(self._body, physicsClientId=self._client)
        infos = [p.getJointInfo(self._body, j, physicsClientId=self._client) for j in range(n)]
        self.link_names: list[str] = [info[12].decode() for info in infos]
        self.all_joint_names: list[str] = [info[1].decode() for info in infos]
        self._movable = [j for j, info in enumerate(infos) if info[2] != p.JOINT_FIXED]
        if tool_link not in self.link_names:
            base = p.getBodyInfo(self._body, physicsClientId=self._client)[0].decode()
            raise UnknownNameError("link", tool_link, self.link_names, str(self.urdf_path)) from (
                None if tool_link != base else RobotModelError(
                    f"{tool_link!r} is the base link; a tool link must be moved by a joint."
                )
            )
        self.tool_link = tool_link
        self._tool = self.link_names.index(tool_link)
        chain: list[int] = []
        j = self._tool
        while j >= 0:
            if infos[j][2] != p.JOINT_FIXED:
                chain.append(j)
            j = infos[j][16]
        chain.reverse()
        if not chain:
            raise RobotModelError(
                f"No movable joint moves the tool link {tool_link!r} in {self.urdf_path}."
            )
        self._arm = chain
        self.joint_names: list[str] = [self.all_joint_names[j] for j in chain]
        self._arm_columns = [self._movable.index(j) for j in chain]
        self.limits = JointLimits(
            lower_rad=np.array([infos[j][8] for j in chain], dtype=np.float64),
            upper_rad=np.array([infos[j][9] for j in chain], dtype=np.float64),
            velocity_rad_s=_stated_or_unlimited([infos[j][11] for j in chain]),
            effort_nm=np.array([infos[j][10] for j in chain], dtype=np.float64),
        )
        self.joint_types: list[str] = [_joint_type(p, infos[j]) for j in chain]
        self._q_all = [0.0] * len(self._movable)
        self._zeros = [0.0] * len(self._movable)
        self._origin = [0.0, 0.0, 0.0]
        # the usual case, an arm with no other movable joint: no column selection per tick
        self._arm_is_every_movable = self._arm_columns == list(range(len(self._movable)))

    def set_velocity_limits(self, velocity_rad_s: FloatArray) -> None:
        """Use ``velocity_rad_s`` (one per arm joint, > 0) instead of the URDF's velocity limits
        (a lab's cited data-sheet values); :attr:`limits` changes, the URDF does not."""
        self.limits = self.limits.with_velocity(velocity_rad_s)

    @property
    def pybullet(self) -> Any:
        """The pybullet module this arm's client belongs to."""
        return self._p

    @property
    def client_id(self) -> int:
        """The PyBullet physics client id of this arm."""
        if self._client is None:
            raise RuntimeError("the arm's PyBullet client is closed")
        return int(self._client)

    @property
    def body_id(self) -> int:
        """The PyBullet body id of the arm."""
        return int(self._body)

    @property
    def arm_joint_ids(self) -> list[int]:
        """PyBullet joint indices of the arm joints, in :attr:`joint_names` order."""
        return list(self._arm)

    @property
    def other_movable_joint_ids(self) -> list[int]:
        """PyBullet joint indices of movable joints not on the arm chain (a gripper's fingers)."""
        return [j for j in self._movable if j not in self._arm]

    @property
    def dof(self) -> int:
        """Number of arm joints (Jacobian columns)."""
        return len(self._arm)

    def joint_index(self, name: str) -> int:
        """Return the position of arm joint ``name`` in :attr:`joint_names`."""
        return arm_joint_index(self.joint_names, name, self.tool_link)

    def set_q(self, q_rad: FloatArray) -> None:
        """Set the arm joints to ``q_rad`` (rad, :attr:`joint_names` order), zero velocity."""
        values = np.asarray(q_rad, dtype=np.float64).tolist()
        if len(values) != len(self._arm):
            raise ValueError(f"set_q got {len(values)} values for {len(self._arm)} arm joints")
        if self._arm_is_every_movable:
            self._q_all = values
        else:
            for col, value in zip(self._arm_columns, values, strict=True):
                self._q_all[col] = value
        self._p.resetJointStatesMultiDof(
            self._body, self._arm, [[v] for v in values], physicsClientId=self._client
        )

    def jacobian(self) -> FloatArray:
        """Return the 6 x dof Jacobian at the state last set by :meth:`set_q` (module docstring)."""
        lin, ang = self._p.calculateJacobian(
            self._body, self._tool, self._origin, self._q_all, self._zeros, self._zeros,
            physicsClientId=self._client,
        )
        full = np.array((lin, ang), dtype=np.float64).reshape(6, -1)
        if self._arm_is_every_movable:
            # column-major, as the column selection below returns it: the controllers' BLAS
            # calls round differently by layout, and every record so far used this one
            return np.asfortranarray(full)
        return full[:, self._arm_columns]

    def tool_pose(self) -> tuple[FloatArray, FloatArray]:
        """Return the tool link frame's world position (m) and 3 x 3 rotation at the set state."""
        state = self._p.getLinkState(
            self._body, self._tool, computeForwardKinematics=True, physicsClientId=self._client
        )
        pos = np.array(state[4], dtype=np.float64)
        rot = np.array(self._p.getMatrixFromQuaternion(state[5]), dtype=np.float64).reshape(3, 3)
        return pos, rot

    def tool_com(self) -> tuple[FloatArray, FloatArray]:
        """Return the tool link's centre of mass: world position (m), offset in the link frame (m).

        The offset is the URDF ``<inertial><origin>``; the world position comes from
        ``getLinkState`` (single precision).
        """
        p = self._p
        state = p.getLinkState(
            self._body, self._tool, computeForwardKinematics=True, physicsClientId=self._client
        )
        local = p.getDynamicsInfo(self._body, self._tool, physicsClientId=self._client)[3]
        return np.array(state[0], dtype=np.float64), np.array(local, dtype=np.float64)

    def jacobian_at(self, local_point_m: FloatArray) -> FloatArray:
        """Like :meth:`jacobian`, at a point given in the tool link frame (m) instead of its origin.

        Used by the cross-check to reproduce the centre-of-mass mistake on purpose.
        """
        lin, ang = self._p.calculateJacobian(
            self._body, self._tool, [float(x) for x in local_point_m], self._q_all, self._zeros,
            self._zeros, physicsClientId=self._client,
        )
        full = np.array((lin, ang), dtype=np.float64).reshape(6, -1)
        return full[:, self._arm_columns]

    def close(self) -> None:
        """Disconnect the PyBullet client (idempotent)."""
        client = getattr(self, "_client", None)
        if client is not None and self._p.isConnected(physicsClientId=client):
            self._p.disconnect(physicsClientId=client)
        self._client = None

    def __enter__(self) -> KinematicArm:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
