"""Terminal tables of a record's crosscheck section (rich); reads the section, computes nothing."""

from __future__ import annotations

from collections.abc import Sequence

from rich import box
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from jacolab.formatting import number
from jacolab.record.crosscheck import CrossCheckSection, PairCheck
from jacolab.report.fit import fits, print_fitted

METHOD_LABEL = {"pybullet": "PyBullet", "finite_difference": "FD", "pinocchio": "Pinocchio",
                "analytic": "analytic", "mujoco": "MuJoCo"}


def _e(x: float | None) -> str:
    return number(x, 3, "e")


def _pair_label(p: PairCheck) -> str:
    text = f"{METHOD_LABEL[p.method_a]} vs {METHOD_LABEL[p.method_b]}"
    return text + (" (det)" if p.quantity == "determinant" else "")


def pairs_table(section: CrossCheckSection) -> Table:
    """Per method pair: what is compared (``J`` the Jacobian, ``det`` its determinant), the max
    abs difference over the panel (``lin`` the linear rows [m/rad], ``ang`` the angular rows
    [rad/rad]; for ``det`` the determinant's, in ``lin``), the tolerance (linear / angular where
    they differ) and the verdict."""
    table = Table(title=f"Cross-check: {section.panel_size} postures ({section.n_random} random, "
                  f"seed {section.seed}; {section.n_trajectory} trajectory; {section.n_crossing} "
                  f"crossing), verdict: {section.verdict.upper()}")
    table.box, table.show_edge, table.pad_edge = box.SIMPLE_HEAD, False, False
    for col in ("pair", "of", "max |d| lin", "max |d| ang", "tolerance", "verdict"):
        table.add_column(escape(col),
                         justify="left" if col in ("pair", "of", "verdict") else "right")
    for p in section.pairs:
        if p.quantity == "determinant":
            of, lin, ang, tol = "det", _e(p.max_abs_det), "-", _e(p.tolerance_det)
        else:
            of, lin, ang = "J", _e(p.max_abs_linear), _e(p.max_abs_angular)
            tol = (_e(p.tolerance_linear) if p.tolerance_linear == p.tolerance_angular
                   else f"{_e(p.tolerance_linear)}/{_e(p.tolerance_angular)}")
        label = f"{METHOD_LABEL[p.method_a]} vs {METHOD_LABEL[p.method_b]}"
        table.add_row(label, of, lin, ang, tol, "agree" if p.agree else "DISAGREE")
    return table


def postures_table(section: CrossCheckSection, pairs: Sequence[PairCheck] | None = None) -> Table:
    """Per panel posture: each Jacobian pair's max abs error, linear / angular (``pairs``: the
    pairs shown, default all)."""
    shown = section.pairs if pairs is None else pairs
    jac_pairs = [p for p in shown if p.quantity == "jacobian"]
    det_pairs = [p for p in shown if p.quantity == "determinant"]
    table = Table(title="Cross-check per posture: max |dJ| linear / angular"
                  + (" and |d det|" if det_pairs else ""))
    table.add_column("#", justify="right")
    table.add_column("posture")
    for p in jac_pairs + det_pairs:
        table.add_column(_pair_label(p), justify="right")
    for i, posture in enumerate(section.panel):
        cells = [str(i), posture.label]
        for p in jac_pairs:
            lin = p.per_posture_linear[i] if p.per_posture_linear else None
            ang = p.per_posture_angular[i] if p.per_posture_angular else None
            cells.append(f"{_e(lin)} / {_e(ang)}")
        cells += [_e(p.per_posture_det[i] if p.per_posture_det else None) for p in det_pairs]
        table.add_row(*cells)
    return table


def worked_example_table(section: CrossCheckSection) -> Table | None:
    """The planar worked example: per elbow angle and method, w, sigmas, kappa, joint speed."""
    ex = section.worked_example
    if ex is None:
        return None
    table = Table(title=f"Planar two-link worked example (l1 = {ex.l1_m:g} m, l2 = {ex.l2_m:g} m, "
                  f"q1 = {ex.q1_deg:g} deg; joint speed for {ex.task_speed_mps:g} m/s along "
                  "the weakest direction)")
    table.box, table.show_edge, table.pad_edge = box.SIMPLE_HEAD, False, False
    for col in ("elbow [deg]", "method", "w [m^2]", "sigma_min", "sigma_max", "kappa", "rank",
                "joint speed [rad/s]"):
        table.add_column(escape(col), justify="left" if col == "method" else "right")
    for r in ex.rows:
        table.add_row(
            f"{r.elbow_deg:g}", METHOD_LABEL[r.method], f"{r.w:.6g}", f"{r.sigma_min:.6g}",
            f"{r.sigma_max:.6g}", number(r.kappa, 6, none="unbounded"),
            str(r.rank),
            number(r.joint_speed_rad_s, 6, none="unbounded"),
        )
    return table


def _print_postures(section: CrossCheckSection, console: Console) -> None:
    """The per-posture table; split into several tables of fewer pairs when the pairs do not
    fit the console side by side (each keeps the # and posture columns)."""
    pairs = list(section.pairs)
    for per in range(len(pairs), 0, -1):
        groups = [pairs[i:i + per] for i in range(0, len(pairs), per)]
        if per == 1 or all(fits(postures_table(section, g), console.width) for g in groups):
            break
    for group in groups:
        print_fitted(console, postures_table(section, group))


def print_crosscheck(
    section: CrossCheckSection, console: Console, postures: bool = False, why: bool = True
) -> None:
    """Print the pair table, the diagnoses, optionally every posture, the worked example, and
    (``why``) the reasoning behind each tolerance."""
    print_fitted(console, pairs_table(section))
    for d in section.diagnoses:
        console.print(f"  diagnosis: {d}", highlight=False, soft_wrap=True, markup=False)
    if postures:
        _print_postures(section, console)
    example = worked_example_table(section)
    if example is not None:
        print_fitted(console, example, drop=("sigma_max",))
    if not why:
        console.print("Tolerances and their reasons: the record's crosscheck section, or "
                      "`jacolab check`.", highlight=False, markup=False)
        return
    notes = list(dict.fromkeys(p.tolerance_note for p in section.pairs))
    console.print("Why these tolerances:", highlight=False, markup=False)
    for note in notes:
        console.print(f"  - {note}", highlight=False, soft_wrap=True, markup=False)
    console.print(f"  - {section.fd_step_note}", highlight=False, soft_wrap=True, markup=False)
    console.print(f"Cross-check wall time {section.wall_time_s * 1e3:.0f} ms.", highlight=False)
