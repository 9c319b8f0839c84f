"""A record's joint trajectory replayed on its own URDF: the arm's points and the tool's velocity
ellipsoid at chosen ticks (what ``jacolab animate`` draws).

The record stores joint positions per tick (``traces.q_rad``) and singular values, but no arm
geometry and no ellipsoid directions; both are computed here from the model, for the chosen
ticks only: forward kinematics and the linear 3 x n block of the tool Jacobian in Pinocchio
(:meth:`jacolab.robot.pinocchio_model.PinocchioArm.chain_points`, double precision), then its
SVD (as :func:`jacolab.kinematics.metrics.velocity_ellipse_axes`, with the full 3 x 3 U).
Nothing is added to the record.

The URDF is found again as ``jacolab reproduce`` finds it (:func:`jacolab.run.portable.
rerun_urdf`: a custom file's source path if it holds the recorded bytes, else the record's
gzip copy, unpacked into a private temporary folder removed when the replay ends; a package
source such as ``example-robot-data:...`` resolved on this machine). A URDF
whose SHA-256 differs from the record's (another example-robot-data version) is used with a note.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from jacolab.errors import RobotModelError, SpecError
from jacolab.record.models import EvidenceRecord
from jacolab.run.portable import rerun_urdf

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

MIN_FRAMES = 2


@dataclass(frozen=True)
class ArmReplay:
    """The arm at ``ticks`` (F ticks of the record's traces).

    ``points_m`` (F x (n + 2) x 3, m, world axes): base origin, each arm joint's frame origin in
    ``record.robot.joint_names`` order, tool frame origin. ``semi_axes_mps`` (F x 3) and
    ``directions`` (F x 3 x 3, unit columns, world axes) describe the linear velocity ellipsoid
    ``{J_v q_dot : |q_dot| <= 1 rad/s}`` at the tool, semi-axes descending (m/s per rad/s).
    ``urdf`` is the file used; ``note`` says when it is not byte-identical to the record's.
    """

    ticks: IntArray
    points_m: FloatArray
    semi_axes_mps: FloatArray
    directions: FloatArray
    urdf: Path
    note: str

    @property
    def tool_m(self) -> FloatArray:
        """Tool frame origin per frame (F x 3, m)."""
        return self.points_m[:, -1]


def frame_ticks(n_ticks: int, frames: int) -> IntArray:
    """``frames`` ticks spread evenly over ``0 .. n_ticks - 1`` (first and last included), in
    order and distinct; fewer when the record has fewer ticks than ``frames``.

    Evenly in tick index, so evenly in time for a fixed-rate sweep: at ``frames / duration_s``
    frames per second the animation plays in real time.
    """
    if frames < MIN_FRAMES:
        raise SpecError(f"--frames {frames}: an animation needs at least {MIN_FRAMES} frames "
                        "(the first and the last tick of the sweep).")
    if n_ticks < 1:
        raise SpecError("The record holds no ticks to animate.")
    count = min(frames, n_ticks)
    return np.unique(np.round(np.linspace(0, n_ticks - 1, count)).astype(np.intp))


@contextlib.contextmanager
def record_urdf(record: EvidenceRecord, record_folder: Path | None) -> Iterator[tuple[Path, str]]:
    """The URDF file the record was made with, on this machine, and a note (module docstring);
    a record's unpacked copy is removed when the ``with`` block ends."""
    from jacolab.robot.sources import file_sha256, resolve_urdf

    robot = record.robot
    with contextlib.ExitStack() as stack:
        path, note = (stack.enter_context(rerun_urdf(record, record_folder))
                      if record_folder is not None else (None, ""))
        if path is None:
            path = resolve_urdf(record.config.urdf or robot.urdf_source)
        found = file_sha256(path)
        if found != robot.urdf_sha256:
            note = "; ".join(filter(None, [note, (
                f"URDF {path} differs from the record's (sha256 {found[:12]} here, "
                f"{robot.urdf_sha256[:12]} recorded): the arm is drawn from the file found")]))
        yield path, note


def replay_record(
    record: EvidenceRecord, ticks: IntArray, record_folder: Path | None = None
) -> ArmReplay:
    """Forward kinematics and velocity ellipsoids of ``record`` at ``ticks`` (module docstring).

    ``record_folder`` is where the record lives (for a custom URDF's copy); None for a record
    held in memory, whose URDF must then be on this machine.
    """
    from jacolab.robot.engines import open_model

    with record_urdf(record, record_folder) as (urdf, note):
        arm = open_model("pinocchio", urdf, record.robot.tool_link)
    if arm.joint_names != record.robot.joint_names:
        raise RobotModelError(
            f"The URDF {urdf} gives the arm joints {arm.joint_names} in Pinocchio, the record "
            f"{record.robot.joint_names}; it cannot be replayed on this model.")
    q = np.asarray(record.traces.q_rad, dtype=np.float64)[ticks]
    points, linear = arm.chain_points(q)
    # full U (3 x 3) so an arm of fewer than 3 joints still gets a right-handed frame; the
    # semi-axes beyond its rank are 0 (the planar arm's ellipse is flat)
    u, s, _ = np.linalg.svd(linear, full_matrices=True)
    semi = np.zeros((len(ticks), 3))
    semi[:, : s.shape[1]] = s
    return ArmReplay(ticks=ticks, points_m=points, semi_axes_mps=semi, directions=u,
                     urdf=urdf, note=note)
