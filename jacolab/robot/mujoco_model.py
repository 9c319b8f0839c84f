"""MuJoCo: a URDF arm compiled through ``MjSpec`` and its ``mj_jacSite`` Jacobian (``mujoco``).

MuJoCo cannot load example-robot-data's URDFs as they are (``package://`` mesh paths). What works
(``../shared/FACTS.md``, ``mujoco`` 4.2) and what :func:`compile_urdf` does:

1. insert ``<mujoco><compiler meshdir="<the collision meshes' folder>" strippath="true"
   discardvisual="true" fusestatic="false"/></mujoco>`` right after ``<robot>``: MuJoCo reads only
   the collision meshes (file names stripped to their base name, looked up in that folder), drops
   the visual ones, and keeps every URDF link as its own body (a fixed joint is not fused away,
   so the tool link exists);
2. load it with ``mujoco.MjSpec.from_string``, add a site ``jacolab_tool`` at the **origin of the
   tool link's URDF frame** (MuJoCo's body frame of a URDF link is the link frame);
3. add a velocity actuator per movable joint (``set_to_velocity(kv)``) whose force is limited to
   the URDF effort limit (as PyBullet's motor force), set ``implicitfast`` and
   ``body.gravcomp = 1`` (the default Euler integrator with ``kv = 200`` tracks a velocity
   command badly, 4 rad/s off; ``implicitfast`` with gravity compensation to ~1e-4 rad/s,
   measured), and compile (~20 ms for the Panda with its meshes).

A URDF whose collision meshes are not all in one existing folder is compiled without its
collision geometry (kinematics never uses it; the plant then has no contacts):
:attr:`MujocoArm.geometry_note` says so.

:class:`MujocoArm` is the kinematic model (:class:`~jacolab.robot.engines.KinematicModel`):
``mj_kinematics`` + ``mj_comPos`` + ``mj_jacSite`` at the tool site, rows ``[jacp; jacr]`` (m/s
and rad/s per rad/s, world axes), the arm joints' columns picked by their ``dofadr``: the
project's convention, which it matches against Pinocchio to ~1e-15 (``tests/robot``). Joint
names and chain order come from MuJoCo's body tree; the velocity and effort limits from the
URDF's ``<limit>`` (MuJoCo does not import velocity limits).
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from jacolab.errors import (
    RobotModelError,
    UnknownNameError,
    arm_joint_index,
    require_extra,
)
from jacolab.robot.kinematic import JointLimits
from jacolab.robot.urdf_check import check_urdf

FloatArray = NDArray[np.float64]

TOOL_SITE = "jacolab_tool"
"""Name of the site added at the tool link's frame origin."""
DEFAULT_KV = 200.0
"""Velocity actuator gain (N m s/rad): force = kv (target - qd), clipped to the effort limit."""
DEFAULT_ARMATURE = 0.1
"""Rotor inertia reflected to each joint (kg m^2), which a URDF does not state: the value
mujoco_menagerie's Panda gives every joint. Without it a 12 N m wrist drive accelerates the
0.007 kg m^2 of link 7 by 1.8 rad/s in one 1 ms step, and a force-limited velocity actuator
limit-cycles (clipped steps are explicit; measured: 1.4 rad/s off a 0.7 rad/s target)."""


def import_mujoco() -> Any:
    """Return the ``mujoco`` module, or :class:`~jacolab.errors.MissingExtraError` naming the
    ``live`` extra."""
    return require_extra("mujoco", "live", "MuJoCo physics (engine or plant 'mujoco')")


def mujoco_version() -> str:
    """The installed MuJoCo version (``mujoco.__version__``)."""
    return str(import_mujoco().__version__)


def _resolve_mesh(filename: str, urdf_path: Path) -> Path:
    """Where a URDF mesh file name points: ``package://example-robot-data/...`` and other
    ``package://`` names under example-robot-data's folder, relative names beside the URDF."""
    if filename.startswith("package://"):
        from jacolab.robot.sources import example_robot_data_dir

        rest = filename[len("package://"):]
        robots = example_robot_data_dir()
        prefix = "example-robot-data/robots/"
        if rest.startswith(prefix):
            return robots / rest[len(prefix):]
        return robots / rest
    if filename.startswith("file://"):
        return Path(filename[len("file://"):])
    path = Path(filename)
    return path if path.is_absolute() else urdf_path.parent / path


@dataclass(frozen=True)
class _Prepared:
    xml: str
    geometry_note: str | None


def _prepare_urdf(urdf_path: Path) -> _Prepared:
    """The URDF text with the ``<mujoco><compiler .../></mujoco>`` element inserted (module doc)."""
    text = urdf_path.read_text(encoding="utf-8")
    root = ET.fromstring(text)
    meshes = [m.attrib.get("filename", "") for c in root.iter("collision")
              for m in c.iter("mesh")]
    folders = {_resolve_mesh(f, urdf_path).parent for f in meshes}
    note = None
    if meshes and (len(folders) != 1 or not all(
            (_resolve_mesh(f, urdf_path)).is_file() for f in meshes)):
        for link in root.iter("link"):
            for c in link.findall("collision"):
                link.remove(c)
        text = ET.tostring(root, encoding="unicode")
        note = ("collision meshes not all in one existing folder: compiled without collision "
                "geometry (no contacts; kinematics unchanged)")
    meshdir = next(iter(folders)) if meshes and note is None else urdf_path.parent
    compiler = (f'<mujoco><compiler meshdir="{meshdir}" strippath="true" discardvisual="true" '
                'fusestatic="false"/></mujoco>')
    match = re.search(r"<robot\b[^>]*>", text)
    if match is None:
        raise RobotModelError(f"The URDF {urdf_path} has no <robot> element.")
    return _Prepared(text[:match.end()] + compiler + text[match.end():], note)


def _urdf_limits(urdf_path: Path) -> dict[str, tuple[float, float]]:
    """``joint name -> (velocity rad/s or inf, effort N m or 0)`` from the URDF's ``<limit>``."""
    out = {}
    for joint in ET.parse(urdf_path).getroot().iter("joint"):
        limit = joint.find("limit")
        v = float(limit.attrib.get("velocity", 0.0)) if limit is not None else 0.0
        e = float(limit.attrib.get("effort", 0.0)) if limit is not None else 0.0
        out[joint.attrib["name"]] = (v if v > 0.0 else math.inf, max(e, 0.0))
    return out


@dataclass
class Compiled:
    """A compiled MuJoCo model of a URDF arm and what jacolab needs to address it."""

    mujoco: Any
    model: Any
    urdf_path: Path
    tool_link: str
    site_id: int
    joint_names: list[str]
    """Arm joints: the hinge/slide joints on the body chain from the world to the tool link."""
    qpos_adr: NDArray[np.intp]
    dof_adr: NDArray[np.intp]
    other_qpos_adr: NDArray[np.intp]
    """Movable joints off the arm chain (the Panda's fingers), held at zero."""
    limits: JointLimits
    geometry_note: str | None
    arm_actuators: NDArray[np.intp]
    other_actuators: NDArray[np.intp]


def compile_urdf(
    urdf_path: Path, tool_link: str, *, kv: float = DEFAULT_KV, gravity_mps2: float = 9.81,
    time_step_s: float | None = None, armature: float = DEFAULT_ARMATURE,
) -> Compiled:
    """Compile ``urdf_path`` through ``MjSpec`` with a tool site and velocity actuators."""
    mujoco = import_mujoco()
    urdf_path = Path(urdf_path)
    check_urdf(urdf_path, tool_link)
    prepared = _prepare_urdf(urdf_path)
    try:
        spec = mujoco.MjSpec.from_string(prepared.xml)
    except Exception as exc:  # mujoco raises ValueError with the compiler's message
        raise RobotModelError(f"MuJoCo could not load the URDF {urdf_path}: {exc}") from None
    bodies = [b.name for b in spec.bodies]
    if tool_link not in bodies:
        raise UnknownNameError("link", tool_link, bodies, f"MuJoCo's model of {urdf_path}")
    spec.body(tool_link).add_site(name=TOOL_SITE, pos=[0.0, 0.0, 0.0])
    limits = _urdf_limits(urdf_path)
    for joint in spec.joints:
        actuator = spec.add_actuator(name=joint.name, target=joint.name,
                                     trntype=mujoco.mjtTrn.mjTRN_JOINT)
        actuator.set_to_velocity(kv=kv)
        effort = limits.get(joint.name, (math.inf, 0.0))[1]
        if effort > 0.0:
            actuator.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
            actuator.forcerange = [-effort, effort]
    for joint in spec.joints:
        joint.armature = armature
    for body in spec.bodies:
        body.gravcomp = 1.0
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.gravity = [0.0, 0.0, -float(gravity_mps2)]
    if time_step_s is not None:
        spec.option.timestep = float(time_step_s)
    try:
        model = spec.compile()
    except Exception as exc:
        raise RobotModelError(f"MuJoCo could not compile the URDF {urdf_path}: {exc}") from None
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, TOOL_SITE)
    chain: list[int] = []
    body = int(model.site_bodyid[site])
    while body > 0:
        adr, num = int(model.body_jntadr[body]), int(model.body_jntnum[body])
        chain = [j for j in range(adr, adr + num)][::-1] + chain if num else chain
        body = int(model.body_parentid[body])
    movable = {int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)}
    if any(int(model.jnt_type[j]) not in movable for j in chain):
        raise RobotModelError(f"The MuJoCo model of {urdf_path} has a free or ball joint on the "
                              "arm chain; the MuJoCo engine handles hinge and slide joints only.")
    chain.sort()
    names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in chain]
    others = [j for j in range(model.njnt) if j not in chain]
    lower = np.array([model.jnt_range[j, 0] if model.jnt_limited[j] else 0.0 for j in chain])
    upper = np.array([model.jnt_range[j, 1] if model.jnt_limited[j] else -1.0 for j in chain])
    act_of = {int(model.actuator_trnid[a, 0]): a for a in range(model.nu)}
    return Compiled(
        mujoco=mujoco, model=model, urdf_path=urdf_path, tool_link=tool_link, site_id=site,
        joint_names=names,
        qpos_adr=np.array([model.jnt_qposadr[j] for j in chain], dtype=np.intp),
        dof_adr=np.array([model.jnt_dofadr[j] for j in chain], dtype=np.intp),
        other_qpos_adr=np.array([model.jnt_qposadr[j] for j in others], dtype=np.intp),
        limits=JointLimits(
            lower_rad=lower.astype(np.float64), upper_rad=upper.astype(np.float64),
            velocity_rad_s=np.array([limits.get(n, (math.inf, 0.0))[0] for n in names]),
            effort_nm=np.array([limits.get(n, (math.inf, 0.0))[1] for n in names]),
        ),
        geometry_note=prepared.geometry_note,
        arm_actuators=np.array([act_of[j] for j in chain], dtype=np.intp),
        other_actuators=np.array([act_of[j] for j in others], dtype=np.intp),
    )


def _contiguous_slice(index: NDArray[np.intp]) -> slice | None:
    """``index`` as a slice when it is a run of consecutive addresses (the Panda's are
    0..6), so copies through it are views, not fancy indexing; None otherwise."""
    if len(index) and np.array_equal(index, np.arange(index[0], index[0] + len(index))):
        return slice(int(index[0]), int(index[0]) + len(index))
    return None


def contiguous_view(array: Any, index: NDArray[np.intp]) -> Any:
    """A view of ``array[index]`` when ``index`` is a consecutive run, else None."""
    run = _contiguous_slice(index)
    return None if run is None else array[run]


class MujocoArm:
    """A URDF arm in MuJoCo with :class:`~jacolab.robot.kinematic.KinematicArm`'s interface;
    its Jacobian is ``mj_jacSite`` at a site on the tool link's frame origin (module docs)."""

    def __init__(self, urdf_path: Path, tool_link: str) -> None:
        self._c = compile_urdf(Path(urdf_path), tool_link)
        self._data = self._c.mujoco.MjData(self._c.model)
        self._jacp = np.zeros((3, self._c.model.nv))  # mj_jacSite's outputs, reused each call
        self._jacr = np.zeros((3, self._c.model.nv))
        self._data.qpos[:] = 0.0
        self._qpos_arm = contiguous_view(self._data.qpos, self._c.qpos_adr)
        self._jac_rows = np.zeros((6, self._c.model.nv))  # [jacp; jacr] for jacobian_into
        self._jac_p, self._jac_r = self._jac_rows[:3], self._jac_rows[3:]
        cols = _contiguous_slice(self._c.dof_adr)
        self._jac_arm = None if cols is None else self._jac_rows[:, cols]
        self.urdf_path = Path(urdf_path)
        self.tool_link = tool_link
        self.joint_names: list[str] = list(self._c.joint_names)
        self.limits = self._c.limits
        self.geometry_note = self._c.geometry_note

    @property
    def dof(self) -> int:
        """Number of arm joints (Jacobian columns)."""
        return len(self.joint_names)

    def joint_index(self, name: str) -> int:
        """Return the position of arm joint ``name`` in :attr:`joint_names`."""
        return arm_joint_index(self.joint_names, name, self.tool_link)

    def set_velocity_limits(self, velocity_rad_s: FloatArray) -> None:
        """Use these velocity limits (rad/s) instead of the URDF's."""
        self.limits = self.limits.with_velocity(velocity_rad_s)

    def set_q(self, q_rad: FloatArray) -> None:
        """Set the arm joints to ``q_rad`` (rad, :attr:`joint_names` order); others at zero."""
        self._data.qpos[:] = 0.0
        self._data.qpos[self._c.qpos_adr] = q_rad

    def jacobian(self) -> FloatArray:
        """The 6 x dof ``mj_jacSite`` Jacobian at the state set by :meth:`set_q` (a new array;
        kinematics recomputed, rows [v; omega], world axes, arm columns; the work buffers are
        kept between calls)."""
        c, data = self._c, self._data
        c.mujoco.mj_kinematics(c.model, data)
        c.mujoco.mj_comPos(c.model, data)
        c.mujoco.mj_jacSite(c.model, data, self._jacp, self._jacr, c.site_id)
        return np.concatenate((self._jacp[:, c.dof_adr], self._jacr[:, c.dof_adr]))

    def jacobian_into(self, q_rad: FloatArray, out: FloatArray) -> None:
        """Write the 6 x dof Jacobian at the arm positions ``q_rad`` into ``out``: the values
        of ``set_q(q_rad)`` then :meth:`jacobian`, without allocating (the live node's tick).
        Joints off the arm stay at zero (only :meth:`set_q` and this method write positions)."""
        c, data = self._c, self._data
        if self._qpos_arm is not None:
            np.copyto(self._qpos_arm, q_rad)
        else:
            data.qpos[c.qpos_adr] = q_rad
        c.mujoco.mj_kinematics(c.model, data)
        c.mujoco.mj_comPos(c.model, data)
        c.mujoco.mj_jacSite(c.model, data, self._jac_p, self._jac_r, c.site_id)
        if self._jac_arm is not None:
            np.copyto(out, self._jac_arm)
        else:
            np.take(self._jac_rows, c.dof_adr, axis=1, out=out, mode="clip")

    def tool_pose(self) -> tuple[FloatArray, FloatArray]:
        """The tool frame's world position (m) and 3 x 3 rotation (double precision)."""
        self._c.mujoco.mj_kinematics(self._c.model, self._data)
        s = self._c.site_id
        return (np.array(self._data.site_xpos[s], dtype=np.float64),
                np.array(self._data.site_xmat[s], dtype=np.float64).reshape(3, 3))

    def close(self) -> None:
        """Nothing to release (MuJoCo's model and data are freed with the object)."""

    def __enter__(self) -> MujocoArm:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
