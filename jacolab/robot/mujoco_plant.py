"""The MuJoCo plant: a URDF arm stepped by ``mj_step`` under joint velocity control.

A :class:`~jacolab.robot.plant.Plant` (``[servo] physics = "mujoco"``), the second physics
engine behind the closed loop after PyBullet's :class:`~jacolab.robot.physics.PhysicsArm`. The
model is compiled by :func:`jacolab.robot.mujoco_model.compile_urdf`:

* a fixed time step ``time_step_s`` (``opt.timestep``: one ``mj_step`` per control tick), the
  ``implicitfast`` integrator, gravity ``-gravity_mps2`` along world z with **gravity
  compensation** on every body (``body.gravcomp = 1``: the drives do not carry the arm's weight,
  as a torque-controlled arm's gravity model does);
* one velocity actuator per movable joint, force ``kv (target - qd)`` (``kv = 200`` N m s/rad)
  clipped to the URDF effort limit (N m), as PyBullet's motor force, and an armature (rotor
  inertia, 0.1 kg m^2, :data:`~jacolab.robot.mujoco_model.DEFAULT_ARMATURE`) on every joint;
  the caller clamps targets to the URDF velocity limit and :meth:`MujocoPlant.command_velocity`
  refuses a target above ``limit * (1 + 1e-12)``;
* joints off the arm chain (the Panda's fingers) are **held**: their actuators' target is 0;
* the collision meshes of the URDF (contacts between non-adjacent links, MuJoCo's default);
* **measured** state: :meth:`MujocoPlant.measure` returns ``qpos``/``qvel`` of the arm joints as
  MuJoCo integrated them, :meth:`MujocoPlant.tool_pose` the tool site's pose there (double
  precision, kinematics recomputed at the current positions).

MuJoCo is deterministic on one machine: the same model, start state and commands give
bit-identical states (``tests/robot/test_mujoco.py``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from jacolab.robot.kinematic import JointLimits
from jacolab.robot.mujoco_model import (
    DEFAULT_ARMATURE,
    DEFAULT_KV,
    compile_urdf,
    contiguous_view,
    mujoco_version,
)

FloatArray = NDArray[np.float64]


class MujocoPlant:
    """A URDF arm in MuJoCo physics, advanced by :meth:`step`; a :class:`~jacolab.robot.plant.
    Plant`. Use as a context manager, or call :meth:`close`."""

    def __init__(
        self, urdf_path: Path, tool_link: str, *, time_step_s: float, gravity_mps2: float = 9.81,
        kv: float = DEFAULT_KV, armature: float = DEFAULT_ARMATURE,
    ) -> None:
        if not time_step_s > 0.0:
            raise ValueError(f"time_step_s must be positive, got {time_step_s!r}")
        self._c = compile_urdf(Path(urdf_path), tool_link, kv=kv, gravity_mps2=gravity_mps2,
                               time_step_s=time_step_s, armature=armature)
        self._mj = self._c.mujoco
        self._data = self._mj.MjData(self._c.model)
        self.time_step_s = float(time_step_s)
        self.kv = float(kv)
        self.armature = float(armature)
        self.tool_link = tool_link
        self.limits: JointLimits = self._c.limits
        self._vmax = self.limits.velocity_rad_s * (1.0 + 1e-12)
        self._steps = 0
        self.version = mujoco_version()
        # views of the arm's entries in MjData (None when not consecutive): the live node's
        # allocation-free measure_q_into, measure_qd_into and command_within_limits
        self._qpos_arm = contiguous_view(self._data.qpos, self._c.qpos_adr)
        self._qvel_arm = contiguous_view(self._data.qvel, self._c.dof_adr)
        self._ctrl_arm = contiguous_view(self._data.ctrl, self._c.arm_actuators)

    @property
    def joint_names(self) -> list[str]:
        """Arm joint names, chain order."""
        return list(self._c.joint_names)

    @property
    def dof(self) -> int:
        """Number of arm joints."""
        return len(self._c.joint_names)

    @property
    def geometry_note(self) -> str | None:
        """Set when the collision geometry had to be left out (see ``mujoco_model``)."""
        return self._c.geometry_note

    def joint_index(self, name: str) -> int:
        """Return the position of arm joint ``name`` in :attr:`joint_names`."""
        from jacolab.errors import arm_joint_index

        return arm_joint_index(self.joint_names, name, self.tool_link)

    def set_velocity_limits(self, velocity_rad_s: FloatArray) -> None:
        """Use these velocity limits (rad/s) instead of the URDF's, for the drives' check too."""
        self.limits = self.limits.with_velocity(velocity_rad_s)
        self._vmax = self.limits.velocity_rad_s * (1.0 + 1e-12)

    @property
    def time_s(self) -> float:
        """Simulated time since :meth:`reset` (s): ``time_step_s`` times the steps taken."""
        return self._steps * self.time_step_s

    def reset(self, q_rad: FloatArray) -> None:
        """Place the arm at ``q_rad`` (rad) at rest, other joints at zero, zero command, time 0."""
        mj, model, data = self._mj, self._c.model, self._data
        mj.mj_resetData(model, data)
        data.qpos[self._c.qpos_adr] = np.asarray(q_rad, dtype=np.float64)
        data.ctrl[:] = 0.0
        mj.mj_forward(model, data)
        self._steps = 0

    def command_velocity(self, qd_rad_s: FloatArray) -> None:
        """Set each arm actuator's target velocity (rad/s); force capped at the effort limit."""
        qd = np.asarray(qd_rad_s, dtype=np.float64)
        if np.any(np.abs(qd) > self._vmax):
            raise ValueError("command_velocity got a target above a URDF velocity limit; clamp it")
        self._data.ctrl[self._c.arm_actuators] = qd

    def step(self) -> None:
        """Advance the simulation by one time step (``mj_step``)."""
        self._mj.mj_step(self._c.model, self._data)
        self._steps += 1

    def measure(self) -> tuple[FloatArray, FloatArray]:
        """Return the measured arm joint positions (rad) and velocities (rad/s)."""
        return (np.array(self._data.qpos[self._c.qpos_adr], dtype=np.float64),
                np.array(self._data.qvel[self._c.dof_adr], dtype=np.float64))

    def measure_q_into(self, q_out: FloatArray) -> None:
        """The positions of :meth:`measure`, written into ``q_out`` (no allocation)."""
        if self._qpos_arm is not None:
            np.copyto(q_out, self._qpos_arm)
        else:
            q_out[:] = self._data.qpos[self._c.qpos_adr]

    def measure_qd_into(self, qd_out: FloatArray) -> None:
        """The velocities of :meth:`measure`, written into ``qd_out`` (no allocation)."""
        if self._qvel_arm is not None:
            np.copyto(qd_out, self._qvel_arm)
        else:
            qd_out[:] = self._data.qvel[self._c.dof_adr]

    def command_within_limits(self, qd_rad_s: FloatArray) -> None:
        """:meth:`command_velocity` for a command the caller has already clipped to
        ``limits.velocity_rad_s`` (the live node's tick): the same write, without the check."""
        if self._ctrl_arm is not None:
            np.copyto(self._ctrl_arm, qd_rad_s)
        else:
            self._data.ctrl[self._c.arm_actuators] = qd_rad_s

    def tool_pose(self) -> tuple[FloatArray, FloatArray]:
        """The tool site's world position (m) and 3 x 3 rotation at the current positions."""
        self._mj.mj_kinematics(self._c.model, self._data)
        s = self._c.site_id
        return (np.array(self._data.site_xpos[s], dtype=np.float64),
                np.array(self._data.site_xmat[s], dtype=np.float64).reshape(3, 3))

    def joint_link_origin(self, index: int) -> FloatArray:
        """World position (m) of the frame of the body that arm joint ``index`` moves, now."""
        self._mj.mj_kinematics(self._c.model, self._data)
        joint = self._mj.mj_name2id(self._c.model, self._mj.mjtObj.mjOBJ_JOINT,
                                    self._c.joint_names[index])
        return np.array(self._data.xpos[self._c.model.jnt_bodyid[joint]], dtype=np.float64)

    def contacts(self) -> int:
        """Number of active contacts after the last step."""
        return int(self._data.ncon)

    def close(self) -> None:
        """Nothing to release (idempotent)."""

    def __enter__(self) -> MujocoPlant:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
