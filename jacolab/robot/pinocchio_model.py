"""Pinocchio's frame Jacobian of the very URDF file PyBullet loaded, columns matched by joint name;
and :class:`PinocchioArm`, the same arm interface as the PyBullet one (``--engine pinocchio``).

``pin.buildModelFromUrdf`` orders joints depth-first through the kinematic tree and lays out its
configuration vector by ``idx_q`` (a continuous joint takes two entries, ``cos q`` and ``sin q``),
which need not be PyBullet's joint order; so every arm joint is looked up **by name** and its
``idx_q`` / ``idx_v`` used, and every other joint is held at Pinocchio's neutral value (zero, as
PyBullet holds it). The tool frame is looked up by name (the link's ``BODY`` frame).

Rows are Pinocchio's ``[linear; angular]``, the same order as PyBullet's.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from jacolab.errors import RobotModelError, UnknownNameError, arm_joint_index

FloatArray = NDArray[np.float64]
Reference = Literal["LOCAL_WORLD_ALIGNED", "LOCAL", "WORLD"]


class PinocchioJacobian:
    """``computeJointJacobians`` + ``getFrameJacobian(frame, reference)`` at one tool frame.

    ``reference`` is ``LOCAL_WORLD_ALIGNED`` for the convention jacolab monitors (tool frame
    origin, world-aligned axes); ``LOCAL`` and ``WORLD`` exist so the cross-check can be shown to
    catch them.
    """

    def __init__(
        self,
        urdf_path: Path,
        tool_link: str,
        joint_names: Sequence[str],
        reference: Reference = "LOCAL_WORLD_ALIGNED",
    ) -> None:
        import pinocchio as pin

        from jacolab.robot.urdf_check import check_urdf

        check_urdf(urdf_path, tool_link)  # Pinocchio trusts its input as PyBullet does
        self._pin: Any = pin
        try:
            self.model = pin.buildModelFromUrdf(str(urdf_path))
        except (RuntimeError, ValueError) as exc:
            raise RobotModelError(
                f"Pinocchio could not load the URDF {urdf_path}: {exc}."
            ) from None
        self.data = self.model.createData()
        self.reference = reference
        self._ref = getattr(pin.ReferenceFrame, reference)
        frames = [f.name for f in self.model.frames]
        if not self.model.existFrame(tool_link):
            raise UnknownNameError("link", tool_link, frames, f"Pinocchio's model of {urdf_path}")
        self._frame = self.model.getFrameId(tool_link)
        joint_list = list(self.model.names)[1:]
        self._q_slots: list[tuple[int, int]] = []
        self._columns: list[int] = []
        for name in joint_names:
            if not self.model.existJointName(name):
                raise UnknownNameError(
                    "joint", name, joint_list, f"Pinocchio's model of {urdf_path}"
                )
            joint = self.model.joints[self.model.getJointId(name)]
            if joint.nv != 1 or joint.nq not in (1, 2):
                raise RobotModelError(
                    f"Joint {name!r} has nq = {joint.nq}, nv = {joint.nv} in Pinocchio; the "
                    "cross-check handles one-degree-of-freedom joints only."
                )
            self._q_slots.append((joint.idx_q, joint.nq))
            self._columns.append(joint.idx_v)
        self._neutral = pin.neutral(self.model)

    def configuration(self, q_rad: Sequence[float]) -> FloatArray:
        """Pinocchio's configuration vector for arm joint values ``q_rad`` (joint_names order)."""
        q = self._neutral.copy()
        for (idx, nq), value in zip(self._q_slots, q_rad, strict=True):
            if nq == 1:
                q[idx] = value
            else:  # continuous joint: (cos q, sin q)
                q[idx], q[idx + 1] = math.cos(value), math.sin(value)
        return q

    def jacobian(self, q_rad: Sequence[float]) -> FloatArray:
        """The 6 x n frame Jacobian at ``q_rad`` in this object's reference frame."""
        pin = self._pin
        q = self.configuration(q_rad)
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        full = pin.getFrameJacobian(self.model, self.data, self._frame, self._ref)
        return np.asarray(full, dtype=np.float64)[:, self._columns]

    def joint_positions(self, q_rad: Sequence[float], joints: Sequence[str]) -> list[FloatArray]:
        """World positions (m, double precision) of the named joints' frames at ``q_rad``; the
        name of the tool link gives the tool frame's origin."""
        pin = self._pin
        pin.forwardKinematics(self.model, self.data, self.configuration(q_rad))
        out = []
        for name in joints:
            if self.model.existJointName(name):
                out.append(np.array(self.data.oMi[self.model.getJointId(name)].translation))
            else:
                pin.updateFramePlacements(self.model, self.data)
                out.append(np.array(self.data.oMf[self.model.getFrameId(name)].translation))
        return out

class PinocchioArm:
    """A URDF arm in Pinocchio with :class:`jacolab.robot.kinematic.KinematicArm`'s interface.

    ``jacolab run --engine pinocchio`` monitors with it: :meth:`set_q` / :meth:`jacobian` give the
    6 x dof Jacobian at the **origin of the tool link's URDF frame, world-aligned axes**
    (``computeFrameJacobian(..., LOCAL_WORLD_ALIGNED)``), rows ``[v; omega]``, one column per arm
    joint in :attr:`joint_names` order, which is PyBullet's convention (they agree to ~1e-16,
    see ``jacolab check``). The arm joints are the joints on the chain from the base to the tool
    frame, in chain order; other joints (a gripper's fingers) stay at Pinocchio's neutral value
    (zero) and their columns are dropped. Limits come from the URDF as Pinocchio reads them:
    positions (rad; ``lower > upper`` marks a continuous joint without limits, as PyBullet
    reports it), velocities (rad/s, ``inf`` where none is stated), efforts (N m).
    """

    def __init__(self, urdf_path: Path, tool_link: str) -> None:
        import pinocchio as pin

        from jacolab.robot.kinematic import JointLimits
        from jacolab.robot.urdf_check import check_urdf

        check_urdf(urdf_path, tool_link)  # what Pinocchio trusts (a negative mass) refused first
        self._pin: Any = pin
        self.urdf_path = Path(urdf_path)
        try:
            self.model = pin.buildModelFromUrdf(str(urdf_path))
        except (RuntimeError, ValueError) as exc:
            raise RobotModelError(
                f"Pinocchio could not load the URDF {urdf_path}: {exc}."
            ) from None
        model = self.model
        self.data = model.createData()
        frames = [f.name for f in model.frames]
        if not model.existFrame(tool_link):
            raise UnknownNameError("link", tool_link, frames, f"Pinocchio's model of {urdf_path}")
        self.tool_link = tool_link
        self._frame = model.getFrameId(tool_link)
        self._ref = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        chain: list[int] = []
        j = model.frames[self._frame].parentJoint
        while j > 0:
            chain.append(j)
            j = model.parents[j]
        chain.reverse()
        if not chain:
            raise RobotModelError(f"No joint moves the tool link {tool_link!r} in {urdf_path}.")
        self._chain = chain
        joints = [model.joints[j] for j in chain]
        for j, joint in zip(chain, joints, strict=True):
            if joint.nv != 1 or joint.nq not in (1, 2):
                raise RobotModelError(
                    f"Joint {model.names[j]!r} has nq = {joint.nq}, nv = {joint.nv} in "
                    "Pinocchio; the Pinocchio engine handles one-degree-of-freedom joints only."
                )
        self.joint_names: list[str] = [str(model.names[j]) for j in chain]
        self._idx_q = np.array([joint.idx_q for joint in joints], dtype=np.intp)
        self._idx_v = np.array([joint.idx_v for joint in joints], dtype=np.intp)
        self._continuous = [(int(joint.idx_q), i) for i, joint in enumerate(joints)
                            if joint.nq == 2]
        plain = [i for i, joint in enumerate(joints) if joint.nq == 1]
        self._plain_q = self._idx_q[plain]
        self._plain = np.array(plain, dtype=np.intp)
        self._all_columns = bool(model.nv == len(chain)
                                 and (self._idx_v == np.arange(model.nv)).all())
        lower = model.lowerPositionLimit[self._idx_q].astype(np.float64)
        upper = model.upperPositionLimit[self._idx_q].astype(np.float64)
        for _, i in self._continuous:
            lower[i], upper[i] = 0.0, -1.0
        velocity = model.velocityLimit[self._idx_v].astype(np.float64)
        self.limits = JointLimits(
            lower_rad=lower, upper_rad=upper,
            velocity_rad_s=np.where((velocity > 0.0) & (velocity < 1e300), velocity, np.inf),
            effort_nm=model.effortLimit[self._idx_v].astype(np.float64),
        )
        self._q = pin.neutral(model)

    @property
    def dof(self) -> int:
        """Number of arm joints (Jacobian columns)."""
        return len(self.joint_names)

    def joint_index(self, name: str) -> int:
        """Return the position of arm joint ``name`` in :attr:`joint_names`."""
        return arm_joint_index(self.joint_names, name, self.tool_link)

    def set_q(self, q_rad: FloatArray) -> None:
        """Set the arm joints to ``q_rad`` (rad, :attr:`joint_names` order)."""
        if self._continuous:  # (cos q, sin q) entries
            for idx, i in self._continuous:
                self._q[idx], self._q[idx + 1] = math.cos(q_rad[i]), math.sin(q_rad[i])
            self._q[self._plain_q] = np.asarray(q_rad)[self._plain]
        else:
            self._q[self._idx_q] = q_rad

    def jacobian(self) -> FloatArray:
        """Return a new 6 x dof Jacobian at the state last set by :meth:`set_q` (class docs)."""
        full = self._pin.computeFrameJacobian(self.model, self.data, self._q, self._frame,
                                              self._ref)
        return full if self._all_columns else full[:, self._idx_v]

    def jacobians(self, q_rad: FloatArray, out: FloatArray | None = None) -> FloatArray:
        """Jacobians at many postures: ``q_rad`` (N x dof, rad) -> N x 6 x dof (see
        :meth:`jacobian`); the arm is left at the last posture. ``out`` may be given to fill."""
        q_rad = np.asarray(q_rad, dtype=np.float64)
        stack = np.empty((q_rad.shape[0], 6, self.dof)) if out is None else out
        cfj, model, data, frame, ref = (self._pin.computeFrameJacobian, self.model, self.data,
                                        self._frame, self._ref)
        q, idx = self._q, self._idx_q
        if self._continuous or not self._all_columns:
            for k in range(q_rad.shape[0]):
                self.set_q(q_rad[k])
                stack[k] = self.jacobian()
        else:
            for k in range(q_rad.shape[0]):
                q[idx] = q_rad[k]
                stack[k] = cfj(model, data, q, frame, ref)
        return stack

    def tool_pose(self) -> tuple[FloatArray, FloatArray]:
        """Return the tool frame's world position (m) and 3 x 3 rotation (double precision)."""
        pin = self._pin
        pin.framesForwardKinematics(self.model, self.data, self._q)
        placement = self.data.oMf[self._frame]
        return (np.array(placement.translation, dtype=np.float64),
                np.array(placement.rotation, dtype=np.float64))

    def chain_points(self, q_rad: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Forward kinematics at many postures, for drawing the arm: ``q_rad`` (N x dof, rad) ->
        ``(points, linear)``.

        ``points`` (N x (dof + 2) x 3, m, world axes, double precision) holds the base frame's
        origin (the world origin: the arm's fixed base), the origin of each arm joint's frame in
        :attr:`joint_names` order (``oMi``), and the tool frame's origin (``oMf``, the point every
        Jacobian is taken at). ``linear`` (N x 3 x dof) is the linear block of :meth:`jacobian`
        there (m/s per rad/s). The arm is left at the last posture.
        """
        pin = self._pin
        q_rad = np.asarray(q_rad, dtype=np.float64)
        n = q_rad.shape[0]
        points = np.zeros((n, self.dof + 2, 3))
        linear = np.empty((n, 3, self.dof))
        for k in range(n):
            self.set_q(q_rad[k])
            pin.forwardKinematics(self.model, self.data, self._q)
            pin.updateFramePlacements(self.model, self.data)
            for i, j in enumerate(self._chain):
                points[k, i + 1] = self.data.oMi[j].translation
            points[k, -1] = self.data.oMf[self._frame].translation
            linear[k] = self.jacobian()[:3]
        return points, linear

    def close(self) -> None:
        """Nothing to release (the interface matches :class:`KinematicArm`)."""

    def __enter__(self) -> PinocchioArm:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
