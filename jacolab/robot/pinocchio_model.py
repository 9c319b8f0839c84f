"""Pinocchio's frame Jacobian of the very URDF file PyBullet loaded, columns matched by joint name.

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

from jacolab.errors import RobotModelError, UnknownNameError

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
