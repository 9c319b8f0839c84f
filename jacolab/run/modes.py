"""Lab modes: one seam per kind of run, and the one :func:`execute` every mode runs through.

A **lab mode** measures one kind of run (a scripted sweep, a recorded motion, a closed loop in
physics; a planner or a live controller next). It is a small object (:class:`LabMode`): its
name, the record kind it writes, the spec section it reads, the record sections it adds, the
figures its records get, a ``check`` of the options it was given, and ``measure``, which turns a
:class:`LabSession` (the spec, the URDF, the arm model) into :class:`Measured` (the inputs of
:func:`jacolab.run.assemble.assemble_record`). Everything around that is done once, here, for
every mode: the URDF is resolved, the arm model opened (:func:`jacolab.robot.engines.open_model`),
the record assembled (cross-check, provenance, robot, metrics, traces), a custom URDF attached,
and the record saved atomically.

Adding a mode is a new module plus one :func:`register_mode` call (and, for a new record kind,
one :func:`jacolab.record.models.register_record_kind`)::

    register_mode(MyMode())
    record = execute("my-mode", spec, out=None)
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from importlib import import_module
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from jacolab.errors import RobotModelError, SpecError
from jacolab.kinematics.metrics import MetricColumns
from jacolab.record.io import ArtifactWriter, check_record_fits, write_record
from jacolab.record.models import (
    CrossingEvent,
    EvidenceRecord,
    FailureLabel,
    KindSummary,
    Latency,
    MetricDefinition,
    StraightElbowInfo,
    ThresholdOutcome,
    VelocityEllipse,
)
from jacolab.robot.engines import KinematicModel, open_model
from jacolab.robot.kinematic import KinematicArm
from jacolab.robot.sources import resolve_urdf
from jacolab.run.assemble import RunContext, assemble_record
from jacolab.run.crosscheck_worker import crosscheck_worker
from jacolab.run.monitor import Progress, TickHelper
from jacolab.run.portable import attach_urdf_copy
from jacolab.run.provenance import GitQuery
from jacolab.spec.lab import LabSpec, ResolvedSpec, robot_source

FloatArray = NDArray[np.float64]


@contextlib.contextmanager
def engine_model(engine_name: str, arm: KinematicArm) -> Iterator[KinematicModel]:
    """The model a mode measures or controls: the session's PyBullet ``arm`` itself for
    ``"pybullet"``, else ``engine_name``'s own model of the same URDF and tool link (closed on
    exit), whose arm joints must be PyBullet's (a RobotModelError naming both lists)."""
    if engine_name == "pybullet":
        yield arm
        return
    with open_model(engine_name, arm.urdf_path, arm.tool_link) as model:
        if model.joint_names != arm.joint_names:
            raise RobotModelError(
                f"{engine_name} and PyBullet find different arm joints in {arm.urdf_path}: "
                f"{model.joint_names} vs {arm.joint_names}; use engine = 'pybullet'.")
        yield model


@dataclass(frozen=True)
class LabSession:
    """What a mode measures with: the spec, the URDF and the arm, opened by :func:`execute`."""

    spec: LabSpec
    urdf_source: str
    urdf_path: Path
    arm: KinematicArm
    """The PyBullet kinematic model of the URDF: joint names, limits and types, and the arm the
    cross-check re-poses. A mode may open more (another engine, a physics plant)."""
    options: Mapping[str, Any]
    """Mode-specific options (servo overrides, a motion file ...), checked by the mode."""
    posture: Sequence[float] | None
    progress: Progress | None
    command: str
    started: datetime
    helper: TickHelper | None = None
    """A forked copy of this process that can measure part of a replay's ticks
    (:func:`jacolab.run.monitor.run_sweep`), or None."""

    def elbow_deg(self, spec: ResolvedSpec, q_rad: FloatArray) -> FloatArray:
        """Elbow angle (deg) per tick of ``q_rad`` (ticks x joints)."""
        return np.degrees(q_rad[:, self.arm.joint_index(spec.elbow_joint)])


@dataclass
class Measured:
    """A mode's measurements: the inputs of :func:`jacolab.run.assemble.assemble_record`."""

    spec: ResolvedSpec
    t_s: FloatArray
    q_rad: FloatArray
    metrics: Mapping[str, MetricColumns]
    crossings: tuple[list[CrossingEvent], list[ThresholdOutcome], list[KindSummary]]
    latency: Latency
    ellipses: list[VelocityEllipse]
    failures: list[FailureLabel]
    definitions: Sequence[MetricDefinition] = ()
    jacobians: FloatArray | None = None
    rows: Sequence[str] | None = None
    sections: dict[str, Any] = field(default_factory=dict)
    """The record sections the mode adds (``servo=...``, ``motion=...``)."""
    straight_elbow: StraightElbowInfo | None = None
    model: KinematicModel | None = None
    """The model the monitor loop evaluated when it is not the session's arm."""
    model_name: str = "PyBullet calculateJacobian"
    crosscheck_models: Mapping[str, KinematicModel] = field(default_factory=dict)
    """More engines' models of the same URDF (``{"mujoco": ...}``) the cross-check compares
    against Pinocchio on its panel, as it compares PyBullet's."""


class LabMode(Protocol):
    """One kind of run. Register an instance with :func:`register_mode`."""

    name: str
    """The mode's name (a lab file's ``mode = ...``; ``motion`` for jacolab monitor)."""
    record_kind: str
    """The ``kind`` of the records it writes (:data:`jacolab.record.models.RECORD_KINDS`)."""
    spec_section: str | None
    """The LabSpec section it reads (``"servo"``), or None."""
    record_sections: tuple[str, ...]
    """The record sections it adds beyond every record's (``("servo",)``)."""
    figures: tuple[str, ...]
    """The figures its records get (drawn by :mod:`jacolab.report`, by record kind)."""

    def check(self, spec: LabSpec, options: Mapping[str, Any]) -> None:
        """Refuse a spec or options this mode cannot run (a SpecError naming what applies)."""
        ...

    def measure(self, session: LabSession) -> Measured:
        """Run and measure: the monitor loop over this mode's motion source."""
        ...


MONITOR_FIGURES: tuple[str, ...] = ("sigma_w", "kappa", "full_vs_position", "velocity_ellipse")
"""The figures of every monitored trace (sigma_min and w, kappa, full vs position, ellipses):
each mode's ``figures`` start with these and add its own."""

MODES: dict[str, LabMode] = {}
"""Every registered lab mode by name."""


def register_mode(mode: LabMode) -> LabMode:
    """Add ``mode`` to :data:`MODES` (a name registered twice is a ValueError)."""
    if mode.name in MODES and MODES[mode.name] is not mode:
        raise ValueError(f"lab mode {mode.name!r} is registered already")
    MODES[mode.name] = mode
    return mode


SHIPPED_MODES: dict[str, str] = {"sweep": "jacolab.run.sweep_mode",
                                 "servo": "jacolab.run.servo_lab",
                                 "motion": "jacolab.run.motion_lab"}
"""The module of each shipped mode (it registers its mode when imported). :func:`get_mode`
imports only the one asked for: a sweep never imports the servo loop or the motion readers."""


def get_mode(name: str) -> LabMode:
    """The registered mode ``name``; a SpecError naming the modes otherwise."""
    if name not in MODES and name in SHIPPED_MODES:
        import_module(SHIPPED_MODES[name])
    mode = MODES.get(name)
    if mode is None:
        _register_shipped()
        raise SpecError(f"Unknown lab mode {name!r}; the modes are: {', '.join(sorted(MODES))}.")
    return mode


def _register_shipped() -> None:
    """Import every shipped mode (each module registers its mode when imported)."""
    for module in SHIPPED_MODES.values():
        import_module(module)


def execute(
    mode_name: str,
    spec: LabSpec,
    *,
    options: Mapping[str, Any] | None = None,
    out: str | Path | None = None,
    write_artifacts: ArtifactWriter | None = None,
    posture: Sequence[float] | None = None,
    progress: Progress | None = None,
    command: str = "jacolab.run.modes.execute(...)",
    crosscheck_process: bool = False,
) -> EvidenceRecord:
    """Run ``spec`` in mode ``mode_name``: URDF, model, measurement, assembly, save; once.

    ``out`` None: nothing is written. The record is frozen; with ``out`` the returned record is
    the saved one (its artifacts listed). ``crosscheck_process``: prepare the cross-check and
    the provenance in a process forked once the arm is open, beside the measurement, where
    that can help (:mod:`jacolab.run.crosscheck_worker`); the record is the same. That process
    also measures the last 3/8 of a PyBullet sweep's ticks while this one measures the others
    (:func:`jacolab.run.monitor.run_sweep`).
    """
    mode = get_mode(mode_name)
    options = options or {}
    mode.check(spec, options)
    started = datetime.now(UTC)
    urdf_source, tool_link = robot_source(spec)
    urdf_path = resolve_urdf(urdf_source)
    with open_model("pybullet", urdf_path, tool_link) as arm:
        if mode_name in ("sweep", "servo") and out is not None:  # ticks known from the spec
            check_record_fits(spec.name, spec.n_ticks, len(arm.joint_names), spec.kinds)
        sweep_first = mode_name == "sweep" and spec.engine == "pybullet"
        with crosscheck_worker(crosscheck_process, arm, spec.seed,
                               sweep_first=sweep_first) as worker:
            session = LabSession(spec, urdf_source, urdf_path, arm, options, posture, progress,
                                 command, started, helper=worker if sweep_first else None)
            git = GitQuery.start()  # runs beside the measurement; read at assembly
            try:
                measured = mode.measure(session)
                ctx = RunContext(measured.spec, arm, urdf_source, urdf_path, started, command,
                                 model=measured.model, model_name=measured.model_name,
                                 crosscheck_models=measured.crosscheck_models, git=git,
                                 worker=worker)
                record = assemble_record(
                    ctx, kind=mode.record_kind, t_s=measured.t_s, q_rad=measured.q_rad,
                    metrics=measured.metrics, crossings=measured.crossings,
                    latency=measured.latency, ellipses=measured.ellipses,
                    failures=measured.failures, definitions=measured.definitions,
                    jacobians=measured.jacobians, rows=measured.rows,
                    straight_elbow=measured.straight_elbow, **measured.sections)
            finally:
                git.close()
        write_artifacts = attach_urdf_copy(record, urdf_path, write_artifacts)  # custom URDFs
    if out is not None:
        record, _ = write_record(record, Path(out), write_artifacts)
    return record
