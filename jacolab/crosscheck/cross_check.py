"""Cross-checks: independent Jacobians of one arm compared on one panel of postures.

Methods (all at the **tool link frame origin, world-aligned axes, rows [v; omega]**):

* ``pybullet``: ``p.calculateJacobian`` (:meth:`jacolab.robot.kinematic.KinematicArm.jacobian`),
  what labs monitor;
* ``finite_difference``: central differences of PyBullet forward kinematics, column ``i``::

      J_v[:, i] = (p(q + h e_i) - p(q - h e_i)) / 2h
      J_w[:, i] = log(R(q + h e_i) R(q - h e_i)^T) / 2h     (log: SO(3) -> axis * angle)

  For a revolute joint the rotation ratio is exactly a rotation by 2h about the joint's world axis,
  so the angular block has no truncation error; the linear block's truncation error is
  ``r_i h^2 / 6`` with ``r_i = |J_v[:, i]|`` (the tool point moves on a circle of radius r_i).
  PyBullet returns poses in float32, so each coordinate carries a rounding error of about one
  float32 ulp ``eps32 |x|`` (``eps32 = 2^-23``), which a difference divides by ``h``;
* ``pinocchio``: :class:`jacolab.robot.pinocchio_model.PinocchioJacobian`, ``LOCAL_WORLD_ALIGNED``,
  on the very same URDF file, joints and tool frame matched by name;
* ``mujoco`` (servo labs in MuJoCo physics): ``mj_jacSite`` at a site on the tool link origin
  (:class:`jacolab.robot.mujoco_model.MujocoArm`), what such a lab's controller sees; compared
  with Pinocchio at ``EXACT_TOL`` (both double precision; 1.7e-15 measured);
* ``analytic``: the closed form of :mod:`jacolab.kinematics.closed_forms` where one exists (the
  planar arm's whole Jacobian; the UR5's determinant).

Tolerances (absolute, per Jacobian entry):

* two double-precision methods: ``EXACT_TOL = 1e-9``. Both evaluate the same chain of rigid
  transforms, so they differ by rounding, ~1e-16 (measured); 1e-9 leaves seven orders of margin
  and is still six below the smallest convention mistake on these arms (millimetre offsets);
* against finite differences, from the error model above with ``h = FD_STEP_RAD = 1e-2``::

      tol_linear  = 3 (eps32 max(1, |p|_inf) / h + r_max h^2 / 6)
      tol_angular = 3 (4 eps32 / h)

  ``h = 1e-2`` balances the two linear terms for arms of about a metre (at 1e-6 the rounding
  term alone is ~0.1, at 1e-1 truncation is ~2e-3); the safety factor 3 covers rounding
  accumulated inside PyBullet's float32 transform chain. The angular term: a float32 quaternion
  entry is off by up to eps32/2, a rotation-matrix entry (quadratic in it) by up to ~2 eps32, and
  two of them enter each difference over 2h (measured up to 2.2 eps32 / h);
* determinants: ``EXACT_TOL`` absolute (the determinants here are below 1).

When a pair disagrees, :func:`diagnose` names the odd method out (the one that disagrees with
every other method while those agree) and tries the known convention mistakes on a method that
agrees: axes of the tool frame (Pinocchio ``LOCAL``), the velocity of the point at the world
origin (Pinocchio ``WORLD``), the link's centre of mass instead of its frame origin, and
``[angular; linear]`` row order. A mistake that reproduces the odd method's numbers is named.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from jacolab.crosscheck.finite_diff import EPS32, FD_STEP_RAD, fd_jacobian
from jacolab.crosscheck.frame_mistakes import MISTAKES
from jacolab.crosscheck.worked_example import worked_example
from jacolab.files import file_sha256
from jacolab.formatting import number
from jacolab.kinematics.closed_forms import UR5_CLOSED_FORM, ClosedForm, planar_closed_form
from jacolab.record.crosscheck import (
    CheckMethod,
    CrossCheckSection,
    PairCheck,
    PanelPosture,
)
from jacolab.record.models import CrossingEvent, FailureLabel, finite_or_none
from jacolab.robot.engines import KinematicModel, open_frame_jacobian
from jacolab.robot.kinematic import KinematicArm
from jacolab.robot.pinocchio_model import PinocchioJacobian, Reference
from jacolab.robot.planar import (
    PLANAR_JOINTS,
    PLANAR_L1_M,
    PLANAR_L2_M,
    PLANAR_SOURCE_NAME,
)
from jacolab.robot.sources import PRESETS, resolve_urdf

FloatArray = NDArray[np.float64]
Point = Literal["origin", "com"]

EXACT_TOL = 1e-9
FD_SAFETY = 3.0
TRANSFORM_SLACK = 1e-5
"""Extra allowance when matching a convention mistake: its transform uses float32 poses."""

N_RANDOM = 24
N_TRAJECTORY = 8
MAX_CROSSING = 16

ENGINE_METHODS: dict[str, str] = {
    "mujoco": "MuJoCo mj_kinematics + mj_comPos + mj_jacSite at a site on the tool link origin "
              "(the URDF compiled through MjSpec; what a MuJoCo servo lab's controller sees)",
}
"""Engines a lab may add to the cross-check (``extra``), each compared with Pinocchio."""

POINT_NOTE = ("tool link frame origin (URDF frame, not the centre of mass), world-aligned axes, "
              "rows [v_x, v_y, v_z, omega_x, omega_y, omega_z], columns in joint_names order")


# --------------------------------------------------------------------------------- panel


def random_postures(lower: FloatArray, upper: FloatArray, n: int, seed: int) -> FloatArray:
    """``n`` postures uniform inside the joint limits (``[-pi, pi]`` for an unlimited joint)."""
    lo = np.where(lower < upper, lower, -math.pi)
    hi = np.where(lower < upper, upper, math.pi)
    return np.random.default_rng(seed).uniform(lo, hi, size=(n, lower.shape[0]))


def build_panel(
    arm: KinematicArm,
    seed: int,
    n_random: int = N_RANDOM,
    trajectory: Sequence[tuple[int, FloatArray]] = (),
    crossings: Sequence[tuple[int, str, FloatArray]] = (),
) -> list[PanelPosture]:
    """Random postures, then sweep samples ``(tick, q)``, then crossings ``(tick, what, q)``."""
    rand = random_postures(arm.limits.lower_rad, arm.limits.upper_rad, n_random, seed)
    panel = [PanelPosture(source="random", label=f"random {i} (seed {seed})", q_rad=q.tolist())
             for i, q in enumerate(rand)]
    panel += [PanelPosture(source="trajectory", tick=k, label=f"trajectory tick {k}",
                           q_rad=np.asarray(q).tolist()) for k, q in trajectory]
    panel += [PanelPosture(source="crossing", tick=k, label=f"crossing tick {k} ({what})",
                           q_rad=np.asarray(q).tolist()) for k, what, q in crossings]
    return panel


def lab_panel_parts(
    q_sweep: FloatArray, events: Sequence[CrossingEvent]
) -> tuple[list[tuple[int, FloatArray]], list[tuple[int, str, FloatArray]]]:
    """Evenly spaced sweep ticks (ends included) and the ticks of the first crossing events."""
    n = q_sweep.shape[0]
    ticks = sorted({round(float(x)) for x in np.linspace(0, n - 1, min(N_TRAJECTORY, n))})
    trajectory = [(k, q_sweep[k]) for k in ticks]
    crossings: list[tuple[int, str, FloatArray]] = []
    seen: set[int] = set()
    for e in events:
        if e.tick in seen or len(crossings) >= MAX_CROSSING:
            continue
        seen.add(e.tick)
        crossings.append((e.tick, f"{e.kind} sigma_min {e.direction} through {e.threshold:g}",
                          q_sweep[e.tick]))
    return trajectory, crossings


# --------------------------------------------------------------------------------- closed forms


def closed_form_for(
    urdf_path: Path, tool_link: str, joint_names: Sequence[str]
) -> ClosedForm | None:
    """The closed form that applies to this arm, recognised by URDF bytes and joint names."""
    sha = file_sha256(urdf_path)
    names = tuple(joint_names)
    if names == UR5_CLOSED_FORM.joint_names and sha == file_sha256(
        resolve_urdf(PRESETS["ur5"].urdf)
    ):
        return UR5_CLOSED_FORM
    if (names == PLANAR_JOINTS and tool_link == PRESETS["planar"].tool_link
            and sha == file_sha256(resolve_urdf(f"generated:{PLANAR_SOURCE_NAME}"))):
        return planar_closed_form(PLANAR_L1_M, PLANAR_L2_M, PLANAR_JOINTS)
    return None


def label_singularity_kinds(
    events: Sequence[CrossingEvent], q_sweep: FloatArray, closed_form: ClosedForm | None
) -> None:
    """Set ``singularity_kind`` on every event from the closed form's smallest factor (in place)."""
    if closed_form is None or closed_form.kind is None:
        return
    for e in events:
        e.singularity_kind = closed_form.kind(q_sweep[e.tick])


# --------------------------------------------------------------------------------- evaluation


@dataclass
class PanelValues:
    """Every method's Jacobian (P x 6 x n) on the panel, and the poses the diagnosis needs."""

    jacobians: dict[str, FloatArray]
    det_analytic: FloatArray | None
    position: FloatArray
    rotation: FloatArray
    com: FloatArray
    com_offset_m: float


def evaluate_panel(
    arm: KinematicArm,
    pin_jac: PinocchioJacobian,
    q_panel: FloatArray,
    closed_form: ClosedForm | None,
    h: float,
    pybullet_point: Point,
    extra: Mapping[str, KinematicModel] | None = None,
) -> PanelValues:
    """Evaluate every method (``extra``: more engines by name) at every panel posture."""
    n_post, dof = q_panel.shape
    extra = extra or {}
    names = ["pybullet", "finite_difference", "pinocchio", *extra]
    if closed_form is not None and closed_form.jacobian is not None:
        names.append("analytic")
    jac = {m: np.empty((n_post, 6, dof)) for m in names}
    pos = np.empty((n_post, 3))
    rot = np.empty((n_post, 3, 3))
    com = np.empty((n_post, 3))
    det = None if closed_form is None else np.empty(n_post)
    offset = 0.0
    for k, q in enumerate(q_panel):
        arm.set_q(q)
        if pybullet_point == "origin":
            jac["pybullet"][k] = arm.jacobian()
        else:
            jac["pybullet"][k] = arm.jacobian_at(arm.tool_com()[1])
        pos[k], rot[k] = arm.tool_pose()
        com[k], local = arm.tool_com()
        offset = float(np.linalg.norm(local))
        jac["finite_difference"][k] = fd_jacobian(arm, q, h)
        jac["pinocchio"][k] = pin_jac.jacobian(q)
        for name, model in extra.items():
            model.set_q(q)
            jac[name][k] = model.jacobian()
        if closed_form is not None and det is not None:
            det[k] = closed_form.det(q)
            if closed_form.jacobian is not None:
                jac["analytic"][k] = closed_form.jacobian(q)
    return PanelValues(jac, det, pos, rot, com, offset)


def join_values(head: PanelValues, tail: PanelValues | None) -> PanelValues:
    """``head``'s postures followed by ``tail``'s (``tail`` None: ``head``), as if
    :func:`evaluate_panel` had evaluated them in one call: ``com_offset_m`` is the last
    posture's."""
    if tail is None:
        return head
    det = (None if head.det_analytic is None or tail.det_analytic is None
           else np.concatenate([head.det_analytic, tail.det_analytic]))
    return PanelValues(
        {m: np.concatenate([head.jacobians[m], tail.jacobians[m]]) for m in head.jacobians},
        det, np.concatenate([head.position, tail.position]),
        np.concatenate([head.rotation, tail.rotation]), np.concatenate([head.com, tail.com]),
        tail.com_offset_m if tail.position.shape[0] else head.com_offset_m)


@dataclass
class PreparedCheck:
    """A cross-check's set-up done ahead of its panel (:func:`prepare_check`): the closed form,
    Pinocchio's model, and every method's values at the panel's first postures ``q_head``
    (the seeded random ones), with the wall time (s) this took."""

    closed_form: ClosedForm | None
    pin_jac: PinocchioJacobian
    q_head: FloatArray
    head: PanelValues
    h: float
    elapsed_s: float

    def values_for(self, arm: KinematicArm, q_panel: FloatArray) -> PanelValues:
        """Every method's values on ``q_panel``: the prepared ones where its first postures are
        ``q_head`` exactly (bit for bit), the rest evaluated now on ``arm``."""
        k = self.q_head.shape[0]
        if q_panel.shape[0] >= k and np.array_equal(q_panel[:k], self.q_head):
            tail = evaluate_panel(arm, self.pin_jac, q_panel[k:], self.closed_form, self.h,
                                  "origin") if q_panel.shape[0] > k else None
            return join_values(self.head, tail)
        return evaluate_panel(arm, self.pin_jac, q_panel, self.closed_form, self.h, "origin")


def prepare_check(
    arm: KinematicArm, seed: int, n_random: int = N_RANDOM, h: float = FD_STEP_RAD
) -> PreparedCheck:
    """What :func:`crosscheck_for_lab` does before it knows the run's postures: find the closed
    form, build Pinocchio's model (its import included) and evaluate every method at the
    ``n_random`` seeded random postures its panel starts with (:func:`build_panel`). Leaves
    ``arm`` at the last of them."""
    started = time.perf_counter()
    closed_form = closed_form_for(arm.urdf_path, arm.tool_link, arm.joint_names)
    pin_jac = open_frame_jacobian(arm.urdf_path, arm.tool_link, arm.joint_names)
    q_head = random_postures(arm.limits.lower_rad, arm.limits.upper_rad, n_random, seed)
    head = evaluate_panel(arm, pin_jac, q_head, closed_form, h, "origin")
    return PreparedCheck(closed_form, pin_jac, q_head, head, h, time.perf_counter() - started)


def fd_tolerances(values: PanelValues, h: float) -> tuple[float, float, str]:
    """``(tol_linear, tol_angular, why)`` for a comparison against finite differences."""
    p_inf = float(np.max(np.abs(values.position))) if values.position.size else 1.0
    fd_lin = values.jacobians["finite_difference"][:, :3, :]
    r_max = float(np.max(np.linalg.norm(fd_lin, axis=1))) if fd_lin.size else 1.0
    rounding = EPS32 * max(1.0, p_inf) / h
    truncation = r_max * h**2 / 6.0
    tol_lin = FD_SAFETY * (rounding + truncation)
    tol_ang = FD_SAFETY * 4.0 * EPS32 / h
    why = (f"float32 FK, central step h = {h:g} rad: linear 3*(eps32*max(1,|p|)/h + r_max*h^2/6) "
           f"with eps32 = 2^-23, |p| = {p_inf:.3g} m, r_max = {r_max:.3g} m "
           f"(rounding {rounding:.2g} + truncation {truncation:.2g}); angular 3*(4*eps32/h), "
           "no truncation for revolute joints")
    return tol_lin, tol_ang, why


def _block_errors(a: FloatArray, b: FloatArray) -> tuple[FloatArray, FloatArray]:
    diff = np.abs(a - b)
    return diff[:, :3, :].max(axis=(1, 2)), diff[:, 3:, :].max(axis=(1, 2))


def _jacobian_pair(
    a: str, b: str, values: PanelValues, tol: tuple[float, float], why: str
) -> PairCheck:
    lin, ang = _block_errors(values.jacobians[a], values.jacobians[b])
    ratio = np.maximum(lin / tol[0], ang / tol[1])
    return PairCheck(
        pair=f"{a} vs {b}", method_a=a, method_b=b, quantity="jacobian",
        max_abs_linear=float(lin.max()), max_abs_angular=float(ang.max()),
        per_posture_linear=lin.tolist(), per_posture_angular=ang.tolist(),
        worst_posture=int(ratio.argmax()), tolerance_linear=tol[0], tolerance_angular=tol[1],
        tolerance_note=why, agree=bool(ratio.max() <= 1.0),
    )


def _det_pair(values: PanelValues, closed_form: ClosedForm) -> PairCheck:
    assert values.det_analytic is not None
    rows = list(closed_form.det_rows)
    dets = np.linalg.det(values.jacobians["pybullet"][:, rows, :])
    err = np.abs(dets - values.det_analytic)
    return PairCheck(
        pair="analytic vs pybullet (determinant)", method_a="analytic", method_b="pybullet",
        quantity="determinant", max_abs_det=float(err.max()), per_posture_det=err.tolist(),
        worst_posture=int(err.argmax()), tolerance_det=EXACT_TOL,
        tolerance_note=f"{closed_form.det_formula}; both in double precision, so rounding only "
        f"(~1e-16); tolerance {EXACT_TOL:g} absolute",
        agree=bool(err.max() <= EXACT_TOL),
    )


def compare_methods(
    values: PanelValues, closed_form: ClosedForm | None, h: float
) -> list[PairCheck]:
    """Every pair of methods on the panel, with its tolerance and verdict."""
    fd_lin, fd_ang, fd_why = fd_tolerances(values, h)
    exact_why = (f"both double precision, same rigid-transform chain: rounding only (~1e-16); "
                 f"tolerance {EXACT_TOL:g} absolute")
    pairs = [
        _jacobian_pair("pybullet", "pinocchio", values, (EXACT_TOL, EXACT_TOL), exact_why),
        _jacobian_pair("pybullet", "finite_difference", values, (fd_lin, fd_ang), fd_why),
        _jacobian_pair("pinocchio", "finite_difference", values, (fd_lin, fd_ang), fd_why),
    ]
    pairs += [_jacobian_pair(m, "pinocchio", values, (EXACT_TOL, EXACT_TOL), exact_why)
              for m in values.jacobians if m in ENGINE_METHODS]
    if "analytic" in values.jacobians:
        pairs += [
            _jacobian_pair("analytic", "pybullet", values, (EXACT_TOL, EXACT_TOL), exact_why),
            _jacobian_pair("analytic", "finite_difference", values, (fd_lin, fd_ang), fd_why),
        ]
    if closed_form is not None:
        pairs.append(_det_pair(values, closed_form))
    return pairs


# --------------------------------------------------------------------------------- diagnosis


def _odd_one_out(pairs: Sequence[PairCheck]) -> str | None:
    """The method that disagrees with every other Jacobian method while those all agree."""
    jac_pairs = [p for p in pairs if p.quantity == "jacobian"]
    methods = sorted({p.method_a for p in jac_pairs} | {p.method_b for p in jac_pairs})
    for m in methods:
        mine = [p for p in jac_pairs if m in (p.method_a, p.method_b)]
        rest = [p for p in jac_pairs if m not in (p.method_a, p.method_b)]
        if mine and rest and not any(p.agree for p in mine) and all(p.agree for p in rest):
            return m
    return None


def diagnose(pairs: list[PairCheck], values: PanelValues) -> list[str]:
    """Name what explains each disagreement, writing it into the pairs' ``diagnosis`` too."""
    bad = [p for p in pairs if not p.agree]
    if not bad:
        return []
    odd = _odd_one_out(pairs)
    if odd is None:
        text = ("No single method is the odd one out (" + "; ".join(
            f"{p.pair}: linear {number(p.max_abs_linear)}, angular {number(p.max_abs_angular)}"
            for p in bad) + "): more than one method is wrong, or the tolerances are.")
        for p in bad:
            p.diagnosis = text
        return [text]
    ref = next(m for m in ("pybullet", "pinocchio", "analytic", "finite_difference")
               if m != odd and m in values.jacobians)
    tol = next(p for p in pairs if p.quantity == "jacobian" and {p.method_a, p.method_b}
               == {odd, ref})
    raw = max(tol.max_abs_linear or 0.0, tol.max_abs_angular or 0.0)
    slack = max(tol.tolerance_linear or 0.0, tol.tolerance_angular or 0.0) + TRANSFORM_SLACK
    found: str | None = None
    for mistake in MISTAKES:
        wrong = np.stack([mistake.apply(j, p, r, c) for j, p, r, c in zip(
            values.jacobians[ref], values.position, values.rotation, values.com, strict=True)])
        residual = float(np.max(np.abs(wrong - values.jacobians[odd])))
        if residual <= slack and residual < 0.01 * raw:
            extra = (f" (|centre of mass - origin| = {values.com_offset_m:.3g} m)"
                     if mistake.code == "COM" else "")
            found = (f"{odd} disagrees with every other method (up to {raw:.3g}), and matches "
                    f"{ref} re-expressed with the mistake {mistake.code} to {residual:.2g}: the "
                    f"{odd} Jacobian {mistake.says}{extra}.")
            break
    if found is None:
        hint = (" The finite differences alone disagree with the exact methods: check the step "
                "h against float32 FK (see fd_step_note)." if odd == "finite_difference" else "")
        found = (f"{odd} disagrees with every other method (up to {raw:.3g}); none of the known "
                 f"convention mistakes ({', '.join(m.code for m in MISTAKES)}) reproduces its "
                 f"numbers from {ref}.{hint}")
    for p in bad:
        p.diagnosis = found
    return [found]


# --------------------------------------------------------------------------------- entry points


def cross_check(
    arm: KinematicArm,
    panel: Sequence[PanelPosture],
    *,
    seed: int,
    h: float = FD_STEP_RAD,
    pinocchio_reference: Reference = "LOCAL_WORLD_ALIGNED",
    pybullet_point: Point = "origin",
    worked: tuple[float, float, float] | None = None,
    extra: Mapping[str, KinematicModel] | None = None,
    prepared: PreparedCheck | None = None,
) -> CrossCheckSection:
    """Compare every method on ``panel`` and return the record's crosscheck section.

    ``pinocchio_reference`` and ``pybullet_point`` exist to reproduce convention mistakes on
    purpose (the tests show each one is caught and named); a lab always uses the defaults.
    ``worked = (q1_rad, task_speed_mps, rank_rtol)`` adds the planar worked example (planar arm
    only). ``prepared`` (:func:`prepare_check` on the same arm, with the defaults and no
    ``extra``) supplies the closed form, Pinocchio's model and the values at the panel's first
    postures; the section is the same as without it, its ``wall_time_s`` the preparation's plus
    this call's. The arm is left at the last panel posture evaluated.
    """
    started = time.perf_counter()
    q_panel = np.array([p.q_rad for p in panel], dtype=np.float64).reshape(len(panel), arm.dof)
    if prepared is not None and (pinocchio_reference != "LOCAL_WORLD_ALIGNED"
                                 or pybullet_point != "origin" or extra or h != prepared.h):
        raise ValueError("a prepared cross-check is for the default methods only, no extra")
    if prepared is not None:
        closed_form = prepared.closed_form
        values = prepared.values_for(arm, q_panel)
        started -= prepared.elapsed_s
    else:
        closed_form = closed_form_for(arm.urdf_path, arm.tool_link, arm.joint_names)
        pin_jac = open_frame_jacobian(arm.urdf_path, arm.tool_link, arm.joint_names,
                                      pinocchio_reference)
        values = evaluate_panel(arm, pin_jac, q_panel, closed_form, h, pybullet_point, extra)
    pairs = compare_methods(values, closed_form, h)
    diagnoses = diagnose(pairs, values)
    example = None
    if worked is not None and closed_form is not None and closed_form.name == "planar-2link":
        tol_lin = fd_tolerances(values, h)[0]
        example = worked_example(arm, closed_form, worked[0], worked[1], worked[2], tol_lin, h)
    agree = all(p.agree for p in pairs)
    methods = _methods(closed_form, pinocchio_reference, pybullet_point, h) + [
        CheckMethod(name=m, description=ENGINE_METHODS[m],
                    convention="tool link frame origin, world axes, rows [v; omega]")
        for m in (extra or {})]
    counts = {s: sum(1 for p in panel if p.source == s)
              for s in ("random", "trajectory", "crossing")}
    worst = ", ".join(f"{p.pair} {_worst(p)}" for p in pairs)
    blind = ("" if values.com_offset_m > EXACT_TOL else
             " The tool link's centre of mass is at its frame origin, so a centre-of-mass / "
             "origin mix-up cannot show on this link.")
    return CrossCheckSection(
        verdict="agree" if agree else "disagree",
        summary=(f"{len(pairs)} method pairs on {len(panel)} postures: "
                 + ("all agree within tolerance" if agree else
                    f"{sum(not p.agree for p in pairs)} disagree") + f" (max errors: {worst})."
                 + blind),
        point=POINT_NOTE, seed=seed, panel_size=len(panel), n_random=counts["random"],
        n_trajectory=counts["trajectory"], n_crossing=counts["crossing"], panel=list(panel),
        methods=methods, fd_step_rad=h,
        fd_step_note=(f"h = {h:g} rad. PyBullet FK is float32, so a central difference carries a "
                      "rounding error of about eps32*|p|/h (eps32 = 2^-23) and a truncation error "
                      "r*h^2/6; h = 1e-2 balances them for metre-sized arms (measured error "
                      "~1e-5; a step of 1e-6 would be wrong by ~1e-1)."),
        closed_form=None if closed_form is None else closed_form.description,
        tool_com_offset_m=values.com_offset_m, pairs=pairs, diagnoses=diagnoses,
        wall_time_s=time.perf_counter() - started, worked_example=example,
    )


def _worst(p: PairCheck) -> str:
    if p.quantity == "determinant":
        return f"det {number(p.max_abs_det)}"
    return f"lin {number(p.max_abs_linear)} / ang {number(p.max_abs_angular)}"


def _worst_value(p: PairCheck) -> tuple[float | None, str | None]:
    """``value`` and ``quantity`` of a disagreement label: the error furthest over its tolerance
    (``max_abs_det``, ``max_abs_linear`` or ``max_abs_angular``, in the pair's units)."""
    candidates = [("max_abs_det", p.max_abs_det, p.tolerance_det),
                  ("max_abs_linear", p.max_abs_linear, p.tolerance_linear),
                  ("max_abs_angular", p.max_abs_angular, p.tolerance_angular)]
    scored = [(err / tol if tol else err, name, err) for name, err, tol in candidates
              if err is not None]
    if not scored:
        return None, None
    _, name, err = max(scored)
    return finite_or_none(err), name


def _methods(
    closed_form: ClosedForm | None, reference: str, point: Point, h: float
) -> list[CheckMethod]:
    at = "tool link frame origin" if point == "origin" else "tool link centre of mass"
    out = [
        CheckMethod(name="pybullet", description="p.calculateJacobian (what the labs monitor)",
                    convention=f"{at}, world axes, rows [v; omega]"),
        CheckMethod(name="finite_difference",
                    description="central differences of PyBullet FK (getLinkState, float32): "
                    "linear from the frame origin, angular from log(R(q+h) R(q-h)^T) / 2h",
                    convention=f"tool link frame origin, world axes, h = {h:g} rad"),
        CheckMethod(name="pinocchio",
                    description="pin.buildModelFromUrdf on the same file; computeJointJacobians "
                    "+ getFrameJacobian; joints and tool frame matched by name",
                    convention=f"{reference}, rows [v; omega]"),
    ]
    if closed_form is not None:
        out.append(CheckMethod(name="analytic", description=closed_form.description,
                               convention="tool frame origin, world axes" if closed_form.jacobian
                               else "determinant only (independent of point and axes)"))
    return out


def crosscheck_failures(section: CrossCheckSection) -> list[FailureLabel]:
    """One ``evaluation`` failure label per disagreeing pair."""
    return [
        FailureLabel(
            category="evaluation", code="crosscheck_disagreement",
            message=f"Cross-check {p.pair} disagrees ({_worst(p)} over {section.panel_size} "
            f"postures, worst at panel posture {p.worst_posture}): {p.diagnosis or ''}".rstrip(),
            value=_worst_value(p)[0], quantity=_worst_value(p)[1],
        )
        for p in section.pairs if not p.agree
    ]


PanelParts = tuple[list[tuple[int, FloatArray]], list[tuple[int, str, FloatArray]],
                   tuple[float, float, float] | None]
"""``(trajectory, crossings, worked)``: the run's part of a lab's panel (:func:`lab_panel`)."""


def lab_panel(
    arm: KinematicArm,
    q_sweep: FloatArray,
    events: Sequence[CrossingEvent],
    *,
    task_speed_mps: float,
    rank_rtol: float,
    elbow_joint: str,
) -> PanelParts:
    """The first half of :func:`crosscheck_for_lab`: label the events' singularity kinds (in
    place) and pick the run's postures of the panel (:func:`lab_panel_parts`) and the planar
    worked example; ``(trajectory, crossings, worked)``. :func:`build_panel` adds the seeded
    random postures (kept out of here: drawing them imports ``numpy.random``, about 14 ms of
    CPU, which a run whose cross-check is prepared in another process never needs)."""
    closed_form = closed_form_for(arm.urdf_path, arm.tool_link, arm.joint_names)
    label_singularity_kinds(events, q_sweep, closed_form)
    trajectory, crossings = lab_panel_parts(q_sweep, events)
    worked = None
    if closed_form is not None and closed_form.name == "planar-2link":
        other = next(i for i, n in enumerate(arm.joint_names) if n != elbow_joint)
        worked = (float(q_sweep[0, other]), task_speed_mps, rank_rtol)
    return trajectory, crossings, worked


def crosscheck_for_lab(
    arm: KinematicArm,
    q_sweep: FloatArray,
    events: Sequence[CrossingEvent],
    *,
    seed: int,
    task_speed_mps: float,
    rank_rtol: float,
    elbow_joint: str,
    extra: Mapping[str, KinematicModel] | None = None,
) -> tuple[CrossCheckSection, list[FailureLabel]]:
    """What ``run_lab`` calls: label the events' singularity kinds, cross-check the lab's panel.

    The panel is :data:`N_RANDOM` seeded random postures, :data:`N_TRAJECTORY` evenly spaced sweep
    ticks and up to :data:`MAX_CROSSING` crossing ticks; the planar arm adds its worked example
    (the first joint held at the sweep's value). :mod:`jacolab.run.crosscheck_worker` does the
    same in two halves, :func:`lab_panel` in the run and :func:`build_panel` and
    :func:`cross_check` in a forked process.
    """
    trajectory, crossings, worked = lab_panel(arm, q_sweep, events,
                                              task_speed_mps=task_speed_mps,
                                              rank_rtol=rank_rtol, elbow_joint=elbow_joint)
    panel = build_panel(arm, seed, N_RANDOM, trajectory, crossings)
    section = cross_check(arm, panel, seed=seed, worked=worked, extra=extra)
    return section, crosscheck_failures(section)
