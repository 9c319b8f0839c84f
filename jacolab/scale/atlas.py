"""``jacolab atlas``: sigma_min and w of the full and position Jacobians over a 2-D joint slice.

Two arm joints ``a`` and ``b`` sweep ``n`` values each (``linspace`` over their URDF limits,
clipped to [-pi, pi]); every other joint holds the posture: a lab's resolved posture with its
elbow at ``elbow_from_deg`` when ROBOT is a lab name, or the preset's posture with the elbow bent
90 deg from straight (where the sweep labs start; the other way when the limits forbid it, as
the Panda's joint 4 does) when ROBOT is a preset. Every grid point's 6 x n
Jacobian is Pinocchio's ``computeFrameJacobian`` at the tool frame origin, world-aligned axes
(the monitor's convention, :class:`jacolab.robot.pinocchio_model.PinocchioArm`); its metrics come
from one stacked SVD per chunk (:mod:`jacolab.kinematics.batch`), singular values only.

The grid is cut into chunks of whole rows (``chunk_points`` points each): in this process by
default, or as tasks on local worker processes / a Dask cluster (:mod:`jacolab.scale.engines`),
each a pure function of its inputs returning float32 arrays that the client stitches together.
Where the arm has a closed form (UR5), its factors' zero sets are named: elbow ``sin q3 = 0``,
wrist ``sin q5 = 0``, shoulder ``a2 c2 + a3 c23 + d5 s234 = 0``.

The record also names a lab (:func:`slice_lab`: ROBOT itself when it is a lab, else the shipped
``lab-<preset>``): its sigma_min thresholds (the figure's contour lines; jacolab's defaults when
there is no lab) and, when the slice contains it, its elbow sweep as a segment (``sweep_path``).
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from jacolab.errors import SpecError, UnknownNameError
from jacolab.files import file_sha256
from jacolab.kinematics.batch import stacked_metrics
from jacolab.kinematics.closed_forms import UR5_CLOSED_FORM, ur5_factor_arrays
from jacolab.record.atlas import (
    AtlasArray,
    AtlasAxis,
    AtlasRecord,
    AtlasSweepPath,
    ZeroSet,
    save_atlas,
)
from jacolab.record.models import new_record_id
from jacolab.scale.engines import engine_name, run_tasks
from jacolab.spec.lab import DEFAULT_THRESHOLDS, ResolvedSpec

DEFAULT_CHUNK_POINTS = 32768
UNITS = {"sigma_min": "task unit/s per rad/s", "w": "product of sigma units",
         "det": "det of the 6x6 (m^3 per rad^6 for the UR5's rows)"}
UR5_ZERO_SETS = (
    ("elbow", "sin(q3) = 0 (elbow straight or folded)"),
    ("wrist", "sin(q5) = 0 (wrist axes 4 and 6 parallel)"),
    ("shoulder", "a2*cos(q2) + a3*cos(q2+q3) + d5*sin(q2+q3+q4) = 0 (wrist centre over the "
     "shoulder axis)"),
)


@dataclass(frozen=True)
class AtlasSlice:
    """What an atlas samples: the arm, the two swept axes and the posture of the others."""

    robot: str
    urdf_source: str
    urdf_path: Path
    tool_link: str
    joint_names: tuple[str, ...]
    posture_rad: tuple[float, ...]
    axis_a: AtlasAxis
    axis_b: AtlasAxis
    closed_form: str | None = None
    """``ur5-determinant`` when the arm is the UR5 the closed form was derived for (recognised
    by URDF bytes and joint names, as the cross-check does)."""
    thresholds: tuple[float, ...] = ()
    """The sigma_min thresholds of the lab (:func:`slice_lab`), or jacolab's defaults."""
    thresholds_source: str | None = None
    sweep_path: AtlasSweepPath | None = None

    def postures(self, rows: slice | None = None) -> NDArray[np.float64]:
        """Grid postures (rows x n_a x dof) for rows ``rows`` of axis b (all by default)."""
        b = self.axis_b.values()[rows or slice(None)]
        a = self.axis_a.values()
        q = np.empty((b.size, a.size, len(self.joint_names)))
        q[:] = self.posture_rad
        q[:, :, self.joint_names.index(self.axis_a.joint)] = a[None, :]
        q[:, :, self.joint_names.index(self.axis_b.joint)] = b[:, None]
        return q


def atlas_slice(robot: str | None, joints: Sequence[str], n: int,
                posture: Sequence[float] | None = None, *, urdf: str | None = None,
                tool_link: str | None = None) -> AtlasSlice:
    """Resolve the arm, the two joints and the posture into a slice.

    The arm is ROBOT, a preset or a lab (a name, or the path of a lab .toml file, which may
    drive a custom URDF), or a custom arm given by ``urdf`` and ``tool_link`` alone (named
    ``custom-<file stem>``, as ``jacolab run --urdf`` names it; its other joints hold 0 rad
    unless ``posture`` says otherwise, and its thresholds are jacolab's defaults).
    """
    from jacolab.robot.engines import open_model
    from jacolab.robot.sources import PRESETS, resolve_urdf
    from jacolab.spec.catalog import is_lab_path, lab_names
    from jacolab.spec.lab import custom_lab_name, load_lab, resolve_spec, robot_source

    if len(joints) != 2 or joints[0] == joints[1]:
        raise SpecError(f"--joints {','.join(joints)!r}: give two different arm joints, "
                        "e.g. --joints elbow_joint,wrist_2_joint.")
    if n < 2 or n > 4096:
        raise SpecError(f"--grid {n}: give 2 to 4096 points per axis.")
    spec = None
    bend: tuple[str, float] | None = None
    if urdf is not None or tool_link is not None:
        if robot is not None:
            raise SpecError(f"Give either a robot or lab ({robot!r}) or --urdf with --tool-link "
                            f"({urdf!r}), not both.")
        if urdf is None or tool_link is None:
            missing = "--urdf PATH" if urdf is None else "--tool-link NAME"
            raise SpecError(f"A custom arm's atlas needs --urdf PATH and --tool-link NAME; "
                            f"missing: {missing}.")
        source, tool, name = urdf, tool_link, custom_lab_name(urdf)
        fixed: dict[str, float] = {}
    elif robot is None:
        raise SpecError(f"Name the arm: a robot preset ({', '.join(sorted(PRESETS))}), a lab "
                        f"({', '.join(lab_names())}) or a lab .toml file, or --urdf PATH "
                        "--tool-link NAME for your own arm.")
    elif robot in PRESETS:
        preset = PRESETS[robot]
        source, tool, name = preset.urdf, preset.tool_link, robot
        fixed = dict(preset.posture_rad)
        bend = (preset.elbow_joint, preset.straight_elbow_rad)  # 90 deg from straight, below
    elif robot in lab_names() or is_lab_path(robot):
        spec = load_lab(robot)
        source, tool = robot_source(spec)
        name = spec.name
        fixed = {}
    else:
        raise SpecError(f"Unknown robot {robot!r}: give a robot preset "
                        f"({', '.join(sorted(PRESETS))}), a lab ({', '.join(lab_names())}) or "
                        "a lab .toml file, or --urdf PATH --tool-link NAME for your own arm.")
    path = resolve_urdf(source)
    arm = open_model("pinocchio", path, tool)
    names = arm.joint_names
    lab: ResolvedSpec | None = None
    if spec is not None:
        lab = resolve_spec(spec, names, arm.limits.lower_rad.tolist(),
                           arm.limits.upper_rad.tolist())
        fixed = dict(lab.posture_rad)
        fixed[lab.elbow_joint] = math.radians(lab.elbow_from_deg)
    elif robot is not None:
        lab = slice_lab(robot, names, arm.limits.lower_rad.tolist(), arm.limits.upper_rad.tolist())
    if bend is not None:  # the preset's elbow bent 90 deg from straight, the way its limits allow
        elbow, straight = bend
        i = names.index(elbow)
        lo, hi = float(arm.limits.lower_rad[i]), float(arm.limits.upper_rad[i])
        up = straight + math.pi / 2
        fixed[elbow] = up if lo > hi or lo <= up <= hi else straight - math.pi / 2
    for j in joints:
        if j not in names:
            raise UnknownNameError("joint", j, names, f"the arm chain of {name}")
    if posture is not None:
        if len(posture) != len(names):
            raise SpecError(f"--posture has {len(posture)} values but {name} has {len(names)} "
                            f"arm joints ({', '.join(names)}); give one value (rad) per joint.")
        fixed = dict(zip(names, (float(v) for v in posture), strict=True))
    from jacolab.robot.urdf_check import check_urdf

    types = {j.name: j.type for j in check_urdf(path, tool).joints}
    for j in joints:
        if types.get(j) == "prismatic":
            revolute = [nm for nm in names if types.get(nm) in ("revolute", "continuous")]
            raise SpecError(
                f"--joints {','.join(joints)}: {j!r} of {name} is a prismatic joint (it slides, "
                "in m); an atlas sweeps revolute joints in rad. Its revolute arm joints are: "
                f"{', '.join(revolute) or 'none'}.")
    held = tuple(float(fixed.get(nm, 0.0)) for nm in names)
    _check_held_in_limits(name, names, held, joints, arm.limits.lower_rad.tolist(),
                          arm.limits.upper_rad.tolist(), types,
                          "--posture" if posture is not None else
                          "The held posture (the preset's or lab's; 0 for a custom arm's other "
                          "joints)")
    axes = []
    for j in joints:
        i = names.index(j)
        lo, hi = float(arm.limits.lower_rad[i]), float(arm.limits.upper_rad[i])
        lo, hi = (max(lo, -math.pi), min(hi, math.pi)) if lo < hi else (-math.pi, math.pi)
        axes.append(AtlasAxis(joint=j, start_rad=lo, stop_rad=hi, n=n))
    from jacolab.crosscheck.cross_check import closed_form_for

    form = closed_form_for(path, tool, names)
    if lab is None:
        thresholds, thresholds_source, sweep = DEFAULT_THRESHOLDS, "jacolab defaults", None
    else:
        thresholds, thresholds_source = tuple(lab.thresholds), lab.name
        sweep = _sweep_path(lab, names, held, axes)
    return AtlasSlice(robot=name, urdf_source=source, urdf_path=path, tool_link=tool,
                      joint_names=tuple(names), posture_rad=held, axis_a=axes[0], axis_b=axes[1],
                      closed_form=form.name if form is UR5_CLOSED_FORM else None,
                      thresholds=thresholds, thresholds_source=thresholds_source,
                      sweep_path=sweep)


def _check_held_in_limits(arm: str, names: Sequence[str], held: Sequence[float],
                          swept: Sequence[str], lower: Sequence[float], upper: Sequence[float],
                          types: dict[str, str], given: str) -> None:
    """Refuse a held joint outside its URDF limits (a posture the arm cannot take): the slice
    would map metrics of a configuration that does not exist. Unlimited joints (continuous, or
    ``lower > upper`` as the engines report them) and the swept joints are not checked."""
    for nm, value, lo, hi in zip(names, held, lower, upper, strict=True):
        if nm in swept or lo > hi or not (math.isfinite(lo) and math.isfinite(hi)):
            continue
        tol = 1e-9 * max(1.0, abs(lo), abs(hi))
        if not lo - tol <= value <= hi + tol:
            unit = "m" if types.get(nm) == "prismatic" else "rad"
            raise SpecError(
                f"{given} holds {nm} of {arm} at {value:g} {unit}, outside its URDF limits "
                f"[{lo:g}, {hi:g}] {unit}: the arm cannot take that posture. Give --posture "
                f"with {nm} between {lo:g} and {hi:g} (one value per arm joint, in chain order: "
                f"{', '.join(names)}), or sweep {nm} as one of --joints.")


def slice_lab(robot: str, names: Sequence[str], lower_rad: Sequence[float],
              upper_rad: Sequence[float]) -> ResolvedSpec | None:
    """The lab whose thresholds and sweep an atlas of ROBOT shows, resolved on the arm: ROBOT
    itself when it is a lab, else the shipped ``lab-<preset>`` when it drives that preset;
    None otherwise."""
    from jacolab.spec.catalog import lab_names
    from jacolab.spec.lab import load_lab, resolve_spec

    labs = lab_names()
    name = robot if robot in labs else f"lab-{robot}" if f"lab-{robot}" in labs else None
    if name is None:
        return None
    spec = load_lab(name)
    if name != robot and spec.robot != robot:
        return None
    return resolve_spec(spec, names, lower_rad, upper_rad)


def _sweep_path(lab: ResolvedSpec, names: Sequence[str], held: Sequence[float],
                axes: Sequence[AtlasAxis]) -> AtlasSweepPath | None:
    """The lab's elbow sweep as a segment of the slice, if the slice contains it: the elbow is
    a swept axis and every joint but the two axes holds the lab's posture (to 1e-9 rad)."""
    joints = [a.joint for a in axes]
    if lab.elbow_joint not in joints:
        return None
    other = axes[1 - joints.index(lab.elbow_joint)]
    for name, value in zip(names, held, strict=True):
        if name not in joints and abs(lab.posture_rad.get(name, 0.0) - value) > 1e-9:
            return None
    other_rad = lab.posture_rad.get(other.joint, 0.0)
    if not min(other.start_rad, other.stop_rad) <= other_rad <= max(other.start_rad,
                                                                    other.stop_rad):
        return None
    return AtlasSweepPath(lab=lab.name, elbow_joint=lab.elbow_joint, from_deg=lab.elbow_from_deg,
                          to_deg=lab.elbow_to_deg, other_joint=other.joint,
                          other_deg=math.degrees(other_rad))


@functools.lru_cache(maxsize=4)
def _arm(urdf_path: str, tool_link: str) -> Any:
    from jacolab.robot.engines import open_model

    return open_model("pinocchio", Path(urdf_path), tool_link)


def chunk_metrics(task: tuple[AtlasSlice, int, int]) -> dict[str, NDArray[np.float32]]:
    """The unit of work: metrics of rows ``start .. stop-1`` of the slice (float32 arrays, rows x
    n_a). Pure: it depends only on its arguments (the arm is cached per process)."""
    where, start, stop = task
    arm = _arm(str(where.urdf_path), where.tool_link)
    q = where.postures(slice(start, stop))
    shape = q.shape[:2]
    jac = arm.jacobians(q.reshape(-1, q.shape[-1]))
    out: dict[str, NDArray[np.float32]] = {}
    for kind, block in (("full", jac), ("position", jac[:, :3])):
        for metric, values in stacked_metrics(block).items():
            out[f"{kind}.{metric}"] = values.reshape(shape).astype(np.float32)
    return out


@dataclass
class AtlasResult:
    """The computed arrays (float32, n_b x n_a) and how they were computed."""

    where: AtlasSlice
    arrays: dict[str, NDArray[np.float32]]
    wall_s: float
    engine: str
    chunk_points: int


def compute_atlas(
    robot: str | None,
    joints: Sequence[str],
    n: int,
    *,
    posture: Sequence[float] | None = None,
    urdf: str | None = None,
    tool_link: str | None = None,
    chunk_points: int = DEFAULT_CHUNK_POINTS,
    workers: int | None = None,
    scheduler: str | Any | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> AtlasResult:
    """Compute the atlas arrays; chunks run here unless ``workers`` > 1 or ``scheduler``.
    The arm: ``robot``, or ``urdf`` and ``tool_link`` (:func:`atlas_slice`)."""
    start = time.perf_counter()
    if isinstance(chunk_points, bool) or not isinstance(chunk_points, int) or chunk_points < 1:
        raise SpecError(f"--chunk {chunk_points!r} is not allowed: the grid points per chunk "
                        "must be a whole number >= 1 (default "
                        f"{DEFAULT_CHUNK_POINTS}).")
    if workers is not None and (isinstance(workers, bool) or workers < 1):
        raise SpecError(f"--workers {workers}: give at least 1 worker process (or leave it out "
                        "to compute the chunks in this process).")
    where = atlas_slice(robot, joints, n, posture, urdf=urdf, tool_link=tool_link)
    rows = max(1, chunk_points // where.axis_a.n)
    tasks = [(where, r, min(r + rows, where.axis_b.n)) for r in range(0, where.axis_b.n, rows)]
    parts: dict[int, dict[str, NDArray[np.float32]]] = {}
    if scheduler is None and (workers is None or workers <= 1):
        engine = "in-process"
        for i, task in enumerate(tasks):
            parts[i] = chunk_metrics(task)
            if progress:
                progress(i + 1, len(tasks))
    else:
        engine = engine_name(scheduler) if scheduler is not None else f"local x{workers}"
        for i, result, error in run_tasks(chunk_metrics, tasks, workers=workers,
                                          scheduler=scheduler):
            if error is not None:
                raise SpecError(f"An atlas chunk failed on a worker: {error}")
            parts[i] = result
            if progress:
                progress(len(parts), len(tasks))
    arrays = {name: np.concatenate([parts[i][name] for i in range(len(tasks))])
              for name in parts[0]}
    return AtlasResult(where, arrays, time.perf_counter() - start, engine, rows * where.axis_a.n)


def zero_set_fields(where: AtlasSlice) -> dict[str, NDArray[np.float64]]:
    """The closed-form factors over the slice's grid (n_b x n_a each), if the arm has one."""
    if where.closed_form is None:
        return {}
    return ur5_factor_arrays(where.postures())


def atlas_record(result: AtlasResult, command: str) -> AtlasRecord:
    """The record describing ``result`` (the arrays' hash is filled in when saved)."""
    from jacolab.run.provenance import collect_provenance

    where = result.where
    factors = zero_set_fields(where)
    zero_sets = [ZeroSet(kind=k, formula=f, drawn=bool(
        np.nanmin(factors[k]) < 0 < np.nanmax(factors[k]))) for k, f in UR5_ZERO_SETS] \
        if factors else []
    arrays = [AtlasArray.model_validate(
        {"name": name, "kind": name.split(".")[0], "metric": name.split(".")[1],
         "unit": UNITS[name.split(".")[1]], "shape": list(a.shape), "dtype": "float32",
         "min": float(a.min()), "max": float(a.max())}) for name, a in result.arrays.items()]
    return AtlasRecord(
        record_id=new_record_id(), created_at=datetime.now(UTC), robot=where.robot,
        urdf_source=where.urdf_source, urdf_sha256=file_sha256(where.urdf_path),
        tool_link=where.tool_link, joint_names=list(where.joint_names),
        posture_rad=list(where.posture_rad), axis_a=where.axis_a, axis_b=where.axis_b,
        method="Pinocchio computeFrameJacobian (LOCAL_WORLD_ALIGNED) per grid point; stacked "
        "numpy SVD (singular values only) per chunk; w = prod(sigma); det = np.linalg.det of "
        "the 6x6 (square full Jacobians only)",
        point=f"origin of the URDF frame of link {where.tool_link!r}, world-aligned axes; full "
        "= rows [v; omega] (unscaled, mixed units), position = rows v",
        arrays=arrays, arrays_sha256="", closed_form=where.closed_form, zero_sets=zero_sets,
        thresholds=list(where.thresholds), thresholds_source=where.thresholds_source,
        sweep_path=where.sweep_path,
        wall_s=result.wall_s, engine=result.engine, chunk_points=result.chunk_points,
        provenance=collect_provenance(command),
    )


def run_atlas(
    robot: str | None,
    joints: Sequence[str],
    n: int,
    *,
    out: Path,
    command: str,
    write_plot: Callable[[AtlasRecord, dict[str, Any], dict[str, Any], Path], Path] | None = None,
    **kwargs: Any,
) -> tuple[AtlasRecord, Path]:
    """Compute, record and save an atlas under ``<out>/atlas/<arm>/<record_id>/`` (``<arm>``: the
    preset, the lab's name, or ``custom-<stem>`` for ``urdf=``); ``kwargs`` go to
    :func:`compute_atlas`."""
    result = compute_atlas(robot, joints, n, **kwargs)
    record = atlas_record(result, command)
    figures: list[tuple[str, Callable[[Path], object]]] = []
    if write_plot is not None:
        fields = zero_set_fields(result.where)
        plot = write_plot

        def draw(path: Path) -> Path:
            return plot(record, result.arrays, fields, path)

        figures.append(("atlas.png", draw))
    path = save_atlas(record, result.arrays, Path(out) / "atlas" / record.robot, figures)
    return record, path
