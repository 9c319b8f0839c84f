"""A record's per-tick traces as a pandas DataFrame: one row per tick, named columns with units.

:func:`to_dataframe` is what :meth:`jacolab.record.models.EvidenceRecord.to_dataframe` calls, and
what ``jacolab export`` writes (CSV or Parquet). pandas (and pyarrow, for Parquet) come with the
optional extra ``pip install 'jacolab[data]'``; they are imported only here, when a frame is
asked for, so ``import jacolab`` never needs them.

Columns of ``to_dataframe(kind)``, in this order (row ``k`` is tick ``k`` of ``record.traces``):

* ``tick``; ``t_s`` (s); ``elbow_deg`` (deg); ``q_<joint>_rad`` per arm joint (rad; m for a
  prismatic joint), in ``record.robot.joint_names`` order;
* the Jacobian kind's columns: ``sigma_min``, ``w``, ``kappa`` (empty where the rank was lost:
  unbounded), ``rank``, ``demand_rad_s`` (rad/s; empty where unbounded), ``saturated``, then
  ``sigma_1`` .. ``sigma_m`` (all singular values, descending) and ``u_min_<row>`` (the unit task
  direction of sigma_min, rows named by ``record.metrics.row_order``, e.g. ``u_min_v_x``,
  ``u_min_omega_z``). Singular values mix m/s and rad/s per rad/s for a 6xN kind (see
  ``record.metrics.units_note``);
* with joint-limit distances: ``limit_distance_rad`` and ``limit_joint``;
* for a servo record, the closed loop: ``tool_<x|y|z>_m``, ``line_along_m``,
  ``line_deviation_m``, ``twist_<cmd|achieved|fk>_<row>`` (``v_*`` m/s, ``omega_*`` rad/s),
  ``qd_<measured|cmd|sent>_<joint>_rad_s``, ``saturated_<joint>``, ``control_sigma_min``,
  ``control_kappa``, ``damping``, ``scale``, ``status``, ``residual_cmd``, ``residual_sent``.

A null in the record (an unbounded kappa or demand) is a missing value (NaN) in the frame.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from jacolab.errors import OutputError, RecordError, SpecError, require_extra
from jacolab.files import atomic_write

if TYPE_CHECKING:
    import pandas as pd

    from jacolab.record.models import EvidenceRecord

TWIST_ROWS = ("v_x", "v_y", "v_z", "omega_x", "omega_y", "omega_z")
TWIST_UNITS = ("mps", "mps", "mps", "rad_s", "rad_s", "rad_s")


def import_pandas() -> Any:
    """Import pandas, or raise :class:`MissingExtraError` naming the ``jacolab[data]`` extra."""
    return require_extra("pandas", "data", "Records as data frames")


def kind_names(record: EvidenceRecord) -> list[str]:
    """The Jacobian kinds the record traced, in stored order (e.g. ``['full', 'position']``)."""
    return list(record.traces.kinds)


def check_kind(record: EvidenceRecord, kind: str | None) -> str:
    """``kind``, or the record's first kind when None; a kind it lacks is a RecordError."""
    kinds = kind_names(record)
    if kind is None:
        return kinds[0]
    if kind not in kinds:
        raise RecordError(
            f"Record {record.record_id} (lab {record.lab}) has no Jacobian kind {kind!r}; its "
            f"kinds are: {', '.join(kinds)}.")
    return kind


def _row_names(record: EvidenceRecord, kind: str, m: int) -> list[str]:
    names = list(record.metrics.row_order.get(kind, []))  # type: ignore[call-overload]
    return names if len(names) == m else [str(i + 1) for i in range(m)]


def columns(record: EvidenceRecord, kind: str | None = None) -> dict[str, list[Any]]:
    """``{column name: per-tick values}`` of :func:`to_dataframe`, without pandas."""
    from jacolab.record.models import ServoRecord
    kind = check_kind(record, kind)
    tr = record.traces
    n = len(tr.t_s)
    out: dict[str, list[Any]] = {"tick": list(range(n)), "t_s": list(tr.t_s),
                                 "elbow_deg": list(tr.elbow_deg)}
    joints = record.robot.joint_names
    for j, name in enumerate(joints):
        out[f"q_{name}_rad"] = [q[j] for q in tr.q_rad]
    kt = tr.kinds[kind]  # type: ignore[index]
    out.update({"sigma_min": list(kt.sigma_min), "w": list(kt.w), "kappa": list(kt.kappa),
                "rank": list(kt.rank), "demand_rad_s": list(kt.demand_rad_s),
                "saturated": list(kt.saturated)})
    m = len(kt.sigma[0]) if kt.sigma else kt.rows
    for i in range(m):
        out[f"sigma_{i + 1}"] = [s[i] for s in kt.sigma]
    for i, row in enumerate(_row_names(record, kind, len(kt.u_min[0]) if kt.u_min else kt.rows)):
        out[f"u_min_{row}"] = [u[i] for u in kt.u_min]
    if record.joint_limits is not None:
        out["limit_distance_rad"] = list(record.joint_limits.distance)
        out["limit_joint"] = [joints[i] for i in record.joint_limits.joint]
    if isinstance(record, ServoRecord):
        out.update(_servo_columns(record))
    return out


def _servo_columns(record: EvidenceRecord) -> dict[str, list[Any]]:
    from jacolab.record.models import ServoRecord
    assert isinstance(record, ServoRecord)
    st = record.servo.trace
    joints = record.robot.joint_names
    out: dict[str, list[Any]] = {}
    for i, axis in enumerate("xyz"):
        out[f"tool_{axis}_m"] = [p[i] for p in st.tool_pos_m]
    out["line_along_m"] = list(st.line_along_m)
    out["line_deviation_m"] = list(st.line_deviation_m)
    for name, twists in (("cmd", st.twist_cmd), ("achieved", st.twist_achieved),
                         ("fk", st.twist_fk)):
        for i in range(len(twists[0]) if twists else 0):
            out[f"twist_{name}_{TWIST_ROWS[i]}_{TWIST_UNITS[i]}"] = [t[i] for t in twists]
    for name, speeds in (("measured", st.qd_measured_rad_s), ("cmd", st.qd_cmd_rad_s),
                         ("sent", st.qd_sent_rad_s)):
        for j, joint in enumerate(joints):
            out[f"qd_{name}_{joint}_rad_s"] = [qd[j] for qd in speeds]
    for j, joint in enumerate(joints):
        out[f"saturated_{joint}"] = [s[j] for s in st.saturated]
    for name in ("control_sigma_min", "control_kappa", "damping", "scale", "status",
                 "residual_cmd", "residual_sent"):
        out[name] = list(getattr(st, name))
    return out


def to_dataframe(record: EvidenceRecord, kind: str | None = None) -> pd.DataFrame:
    """One row per tick of ``record``, for Jacobian ``kind`` (default: the record's first kind).

    The columns are listed in this module's docstring; nulls (unbounded kappa, demand) are NaN.
    Raises :class:`MissingExtraError` without pandas, :class:`RecordError` for a kind the record
    did not trace (the message lists its kinds).
    """
    pandas = import_pandas()
    data = columns(record, kind)
    frame = pandas.DataFrame(data)
    for name in ("kappa", "demand_rad_s", "control_kappa"):
        if name in frame:
            frame[name] = frame[name].astype("float64")  # None -> NaN
    frame.attrs.update({"lab": record.lab, "record_id": record.record_id,
                        "kind": check_kind(record, kind)})
    return frame


EXPORT_FORMATS = ("csv", "parquet")


def export_paths(record: EvidenceRecord, fmt: str, kinds: list[str],
                 out: Path | None = None) -> dict[str, Path]:
    """``{kind: file}`` that :func:`export` writes: ``out`` for one kind (``<stem>-<kind>`` for
    several), else ``<lab>-<record_id>-<kind>.<fmt>`` in the current folder."""
    if out is None:
        return {k: Path(f"{record.lab}-{record.record_id}-{k}.{fmt}") for k in kinds}
    if len(kinds) == 1:
        return {kinds[0]: out}
    return {k: out.with_name(f"{out.stem}-{k}{out.suffix or '.' + fmt}") for k in kinds}


def check_columns(record: EvidenceRecord, kinds: list[str], wanted: list[str] | None
                  ) -> list[str] | None:
    """``wanted`` (or None: every column) checked against the columns of each of ``kinds``; a
    name that is not one of them is a :class:`SpecError` that lists the valid ones."""
    if wanted is None:
        return None
    if not wanted:
        raise SpecError("--columns is empty; give column names separated by commas, e.g. "
                        "--columns t_s,elbow_deg,sigma_min.")
    for k in kinds:
        valid = list(columns(record, k))
        unknown = [c for c in wanted if c not in valid]
        if unknown:
            raise SpecError(
                f"--columns: {', '.join(repr(c) for c in unknown)} "
                f"{'is not a column' if len(unknown) == 1 else 'are not columns'} of record "
                f"{record.record_id} (kind {k}); its columns are: {', '.join(valid)}.")
    return list(dict.fromkeys(wanted))


def export(record: EvidenceRecord, fmt: str, *, kind: str | None = None,
           out: Path | None = None, columns: list[str] | None = None) -> list[Path]:
    """Write the per-tick frame of ``kind`` (default: every kind, one file each) as CSV or Parquet.

    ``columns`` (default: all, in the module docstring's order) picks and orders the columns
    written; a name the frame lacks is a :class:`SpecError` listing the valid ones.

    Each file is written atomically (a temporary sibling renamed into place) and never over an
    existing file (:class:`OutputError`). CSV: comma-separated, a header row, empty fields for
    nulls, floats with 17 significant digits (round-trip exact). Parquet needs pyarrow.
    """
    if fmt not in EXPORT_FORMATS:
        raise SpecError(f"--format {fmt!r} is not one of {', '.join(EXPORT_FORMATS)} (the "
                        "valid formats).")
    kinds = [check_kind(record, kind)] if kind is not None else kind_names(record)
    picked = check_columns(record, kinds, columns)
    targets = export_paths(record, fmt, kinds, out)
    for path in targets.values():
        if path.exists() or path.is_symlink():
            raise OutputError(f"{path} already exists; jacolab export never overwrites a file. "
                              "Choose another --out, or remove it first.")
        if not path.parent.is_dir():
            raise OutputError(f"Cannot write {path}: the folder {path.parent} does not exist.")
    if fmt == "parquet":
        require_extra("pyarrow", "data", "Parquet export", "or use --format csv")
    written = []
    for k, path in targets.items():
        frame = to_dataframe(record, k)
        if picked is not None:
            frame = frame[picked]
        try:
            with atomic_write(path, overwrite=False) as tmp:
                if fmt == "csv":
                    frame.to_csv(tmp, index=False, float_format="%.17g")
                else:
                    frame.to_parquet(tmp, index=False)
        except FileExistsError:
            raise OutputError(f"{path} appeared while it was being written; jacolab export "
                              "never overwrites a file.") from None
        written.append(path)
    return written
