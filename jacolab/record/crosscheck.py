"""The record's ``crosscheck`` section: typed pydantic models, strict JSON (no NaN, no Infinity).

Built by :mod:`jacolab.crosscheck.cross_check`; held by
:class:`jacolab.record.models.EvidenceRecord` as ``crosscheck``. Errors are maximum absolute
differences of Jacobian entries over the panel, per block: ``linear`` = rows v_x, v_y, v_z (m/s per
rad/s, i.e. m per rad), ``angular`` = rows omega_x, omega_y, omega_z (rad/s per rad/s);
``det`` = |det(A) - det(B)| of the square block named by the closed form.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field

from jacolab.base import StrictModel

Finite = Annotated[float, Field(allow_inf_nan=False)]
MethodName = Literal["pybullet", "finite_difference", "pinocchio", "analytic", "mujoco"]


class CheckMethod(StrictModel):
    """One way of computing the Jacobian, and the convention it was asked for."""

    name: MethodName
    description: str
    convention: str = Field(description="Point, axes and row order this method was set up with.")


class PanelPosture(StrictModel):
    """One posture of the panel, joint_names order (rad)."""

    source: Literal["random", "trajectory", "crossing"]
    tick: int | None = Field(None, description="Sweep tick, for trajectory and crossing postures.")
    label: str
    q_rad: list[Finite]


class PairCheck(StrictModel):
    """Two methods compared on every panel posture."""

    pair: str = Field(description="'<method_a> vs <method_b>'.")
    method_a: MethodName
    method_b: MethodName
    quantity: Literal["jacobian", "determinant"]
    max_abs_linear: Finite | None = None
    max_abs_angular: Finite | None = None
    max_abs_det: Finite | None = None
    per_posture_linear: list[Finite] | None = None
    per_posture_angular: list[Finite] | None = None
    per_posture_det: list[Finite] | None = None
    worst_posture: int = Field(description="Panel index of the largest error relative to its "
                               "tolerance.")
    tolerance_linear: Finite | None = None
    tolerance_angular: Finite | None = None
    tolerance_det: Finite | None = None
    tolerance_note: str = Field(description="Why these tolerances.")
    agree: bool
    diagnosis: str | None = Field(None, description="For a disagreement: which known convention "
                                  "mistake explains it, or that none does.")


class WorkedExampleRow(StrictModel):
    """One elbow angle of the planar worked example, by one method (position rows v_x, v_y, v_z)."""

    elbow_deg: Finite
    method: MethodName
    w: Finite = Field(description="prod(sigma) (m^2 per rad^2); equals |det J_xy|.")
    sigma_min: Finite
    sigma_max: Finite
    kappa: Finite | None = Field(description="null when the rank is lost at this method's "
                                 "resolution (see rank_rule).")
    rank: int
    joint_speed_rad_s: Finite | None = Field(description="task_speed / sigma_min: joint speed "
                                             "norm for the task speed along u_min; null when "
                                             "unbounded.")
    rank_rule: str


class WorkedExample(StrictModel):
    """The planar two-link worked example: the elbow sweep's table, three methods side by side."""

    l1_m: Finite
    l2_m: Finite
    q1_deg: Finite
    task_speed_mps: Finite
    rows: list[WorkedExampleRow]
    note: str


class CrossCheckSection(StrictModel):
    """Independent Jacobians compared on one panel of postures, with tolerances and a verdict."""

    verdict: Literal["agree", "disagree"]
    summary: str
    point: str = Field(description="Where every method is asked for the Jacobian, and in which "
                       "axes and row order.")
    seed: int = Field(description="Seed of the random postures.")
    panel_size: int
    n_random: int
    n_trajectory: int
    n_crossing: int
    panel: list[PanelPosture]
    methods: list[CheckMethod]
    fd_step_rad: Finite
    fd_step_note: str
    closed_form: str | None = Field(description="The closed form compared, or null (none known "
                                    "for this arm).")
    tool_com_offset_m: Finite = Field(description="|centre of mass - frame origin| of the tool "
                                      "link: a Jacobian taken at the wrong one of the two points "
                                      "differs by up to this times |omega| (m per rad).")
    pairs: list[PairCheck]
    diagnoses: list[str]
    wall_time_s: Finite = Field(description="Wall time of the whole cross-check, Pinocchio "
                                "import and model load included.")
    worked_example: WorkedExample | None = None
