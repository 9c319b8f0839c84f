"""Physics for the closed-loop labs: an arm stepped by PyBullet under joint velocity control.

Besides :mod:`jacolab.robot.kinematic`, this is the only module that talks to PyBullet. It reuses
:class:`~jacolab.robot.kinematic.KinematicArm` (held, not inherited) for URDF loading and joint
indexing (same joint names, limits, Jacobian conventions) and adds what a kinematic replay lacks:

* a **fixed time step** ``time_step_s`` (the control period: one physics step per control tick),
  gravity ``-gravity_mps2`` along world z;
* joints in ``VELOCITY_CONTROL`` whose maximum motor force is the URDF **effort** limit (N m):
  the drive tracks a target velocity as far as its torque allows. The caller clamps the target
  to the URDF velocity limit, as a real drive does; :meth:`PhysicsArm.command_velocity` refuses a
  target above ``limit * (1 + 1e-12)`` so that a missing clamp cannot go unnoticed;
* **measured** state: :meth:`PhysicsArm.measure` returns the joint positions (rad) and
  velocities (rad/s) the simulator integrated, and :meth:`PhysicsArm.tool_pose` the tool link
  frame's world pose at that state (single precision, as PyBullet returns it).

Joints that move but are not on the arm chain (the Panda's fingers) are held by a zero-velocity
motor with their own effort limit.

It is a :class:`~jacolab.robot.plant.Plant` (the closed loop's seam).

PyBullet in DIRECT mode is deterministic: the same URDF, start state and command sequence give
bit-identical states (measured in ``tests/test_servo.py``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from jacolab.robot.kinematic import JointLimits, KinematicArm

FloatArray = NDArray[np.float64]

DEFAULT_GRAVITY_MPS2 = 9.81


class PhysicsArm:
    """A URDF arm in its own PyBullet DIRECT client, advanced by :meth:`step` (one time step);
    a :class:`~jacolab.robot.plant.Plant`.

    It is built on a :class:`~jacolab.robot.kinematic.KinematicArm` (same URDF loading, joint
    names, limits and tool frame) that it holds but never poses kinematically: its state comes
    only from :meth:`reset` and :meth:`step`. Use as a context manager, or call :meth:`close`.
    """

    def __init__(
        self,
        urdf_path: Path,
        tool_link: str,
        *,
        time_step_s: float,
        gravity_mps2: float = DEFAULT_GRAVITY_MPS2,
    ) -> None:
        if not time_step_s > 0.0:
            raise ValueError(f"time_step_s must be positive, got {time_step_s!r}")
        self._arm = KinematicArm(urdf_path, tool_link)
        try:
            p, c, body = self._arm.pybullet, self._arm.client_id, self._arm.body_id
            self._p, self._client, self._body = p, c, body
            self.time_step_s = float(time_step_s)
            self._steps = 0
            p.setTimeStep(self.time_step_s, physicsClientId=c)
            p.setPhysicsEngineParameter(fixedTimeStep=self.time_step_s, physicsClientId=c)
            p.setGravity(0.0, 0.0, -float(gravity_mps2), physicsClientId=c)
            self._joints = self._arm.arm_joint_ids
            self._others = self._arm.other_movable_joint_ids
            infos = [p.getJointInfo(body, j, physicsClientId=c) for j in self._others]
            self._other_forces = [max(float(i[10]), 0.0) for i in infos]
            self._forces = self.limits.effort_nm.tolist()
            self._vmax = self.limits.velocity_rad_s * (1.0 + 1e-12)
        except BaseException:
            self._arm.close()
            raise

    @property
    def joint_names(self) -> list[str]:
        """Arm joint names, chain order (as :class:`~jacolab.robot.kinematic.KinematicArm`)."""
        return self._arm.joint_names

    @property
    def limits(self) -> JointLimits:
        """The arm joints' URDF limits."""
        return self._arm.limits

    def set_velocity_limits(self, velocity_rad_s: FloatArray) -> None:
        """Use these velocity limits (rad/s) instead of the URDF's, for the drives' check too."""
        self._arm.set_velocity_limits(velocity_rad_s)
        self._vmax = self.limits.velocity_rad_s * (1.0 + 1e-12)

    @property
    def dof(self) -> int:
        """Number of arm joints."""
        return self._arm.dof

    def joint_index(self, name: str) -> int:
        """Return the position of arm joint ``name`` in :attr:`joint_names`."""
        return self._arm.joint_index(name)

    def tool_pose(self) -> tuple[FloatArray, FloatArray]:
        """The tool link frame's world position (m) and 3 x 3 rotation at the simulated state."""
        return self._arm.tool_pose()

    @property
    def time_s(self) -> float:
        """Simulated time since :meth:`reset` (s): ``time_step_s`` times the steps taken."""
        return self._steps * self.time_step_s

    def reset(self, q_rad: FloatArray) -> None:
        """Place the arm at ``q_rad`` (rad, :attr:`joint_names` order) at rest; others at zero;
        time 0."""
        p, c = self._p, self._client
        self._steps = 0
        for j, value in zip(self._joints, q_rad, strict=True):
            p.resetJointState(self._body, j, float(value), 0.0, physicsClientId=c)
        for j in self._others:
            p.resetJointState(self._body, j, 0.0, 0.0, physicsClientId=c)
        if self._others:
            p.setJointMotorControlArray(
                self._body, self._others, p.VELOCITY_CONTROL,
                targetVelocities=[0.0] * len(self._others), forces=self._other_forces,
                physicsClientId=c,
            )
        self.command_velocity(np.zeros(self.dof))

    def command_velocity(self, qd_rad_s: FloatArray) -> None:
        """Set each arm drive's target velocity (rad/s); motor force capped at the effort limit."""
        qd = np.asarray(qd_rad_s, dtype=np.float64)
        if np.any(np.abs(qd) > self._vmax):
            raise ValueError("command_velocity got a target above a URDF velocity limit; clamp it")
        self._p.setJointMotorControlArray(
            self._body, self._joints, self._p.VELOCITY_CONTROL, targetVelocities=qd.tolist(),
            forces=self._forces, physicsClientId=self._client,
        )

    def step(self) -> None:
        """Advance the simulation by one time step."""
        self._p.stepSimulation(physicsClientId=self._client)
        self._steps += 1

    def measure(self) -> tuple[FloatArray, FloatArray]:
        """Return the measured arm joint positions (rad) and velocities (rad/s)."""
        states = self._p.getJointStates(self._body, self._joints, physicsClientId=self._client)
        q = np.array([s[0] for s in states], dtype=np.float64)
        qd = np.array([s[1] for s in states], dtype=np.float64)
        return q, qd

    def joint_link_origin(self, index: int) -> FloatArray:
        """World position (m) of the frame of the link that arm joint ``index`` drives, now."""
        state = self._p.getLinkState(self._body, self._joints[index],
                                     computeForwardKinematics=True, physicsClientId=self._client)
        return np.array(state[4], dtype=np.float64)

    def close(self) -> None:
        """Disconnect the PyBullet client (idempotent)."""
        self._arm.close()

    def __enter__(self) -> PhysicsArm:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
