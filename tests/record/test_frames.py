"""Records as data: to_dataframe, jacolab export (CSV, Parquet), the short repr and HTML summary."""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

import jacolab
from jacolab.cli.app import app
from jacolab.errors import MissingExtraError, OutputError, RecordError
from jacolab.record.frames import export
from jacolab.record.models import EvidenceRecord

if importlib.util.find_spec("pandas") is None:  # found, not imported: collection stays light
    pytest.skip("could not import 'pandas' (the jacolab[data] extra)", allow_module_level=True)
SHORT = {"duration_s": 0.2, "rate_hz": 100.0}
runner = CliRunner()


@pytest.fixture(scope="module")
def saved(tmp_path_factory: pytest.TempPathFactory) -> tuple[EvidenceRecord, Path]:
    """A short lab-ur5 run (both kinds), saved without plots; its record.json."""
    out = tmp_path_factory.mktemp("records")
    rec = jacolab.run_lab("lab-ur5", out=out, plots=False, **SHORT)
    return rec, out / rec.lab / rec.record_id / "record.json"


@pytest.fixture(scope="module")
def servo_record() -> EvidenceRecord:
    return jacolab.run_lab("lab-ur5-servo", out=None, duration_s=0.1)


@pytest.mark.parametrize("kind", ["full", "position"])
def test_one_row_per_tick_and_the_record_values(saved: tuple[EvidenceRecord, Path],
                                                kind: str) -> None:
    rec = saved[0]
    frame = rec.to_dataframe(kind)
    trace = rec.traces.kinds[kind]  # type: ignore[index]
    assert len(frame) == len(rec.traces.t_s)
    m = trace.rows
    expected = ["tick", "t_s", "elbow_deg", *(f"q_{j}_rad" for j in rec.robot.joint_names),
                "sigma_min", "w", "kappa", "rank", "demand_rad_s", "saturated",
                *(f"sigma_{i + 1}" for i in range(m)),
                *(f"u_min_{r}" for r in rec.metrics.row_order[kind])]  # type: ignore[index]
    assert list(frame.columns[:len(expected)]) == expected
    assert frame["sigma_min"].tolist() == trace.sigma_min
    assert frame["elbow_deg"].tolist() == rec.traces.elbow_deg
    assert frame[f"sigma_{m}"].tolist() == trace.sigma_min  # descending: the last is the min
    assert frame["rank"].tolist() == trace.rank
    j = rec.robot.joint_names.index(rec.robot.elbow_joint)
    assert frame[f"q_{rec.robot.elbow_joint}_rad"].tolist() == [q[j] for q in rec.traces.q_rad]
    for k, kappa in enumerate(trace.kappa):  # null (unbounded) -> NaN
        assert math.isnan(frame["kappa"][k]) if kappa is None else frame["kappa"][k] == kappa
    assert frame.attrs["kind"] == kind and frame.attrs["record_id"] == rec.record_id


def test_the_default_kind_is_the_first_and_a_bad_kind_names_the_record_kinds(
    saved: tuple[EvidenceRecord, Path],
) -> None:
    rec = saved[0]
    assert rec.to_dataframe().equals(rec.to_dataframe(next(iter(rec.traces.kinds))))
    with pytest.raises(RecordError, match=r"no Jacobian kind 'joint'; its kinds are: full, "
                                          r"position"):
        rec.to_dataframe("joint")


def test_a_servo_record_adds_the_closed_loop_columns(servo_record: EvidenceRecord) -> None:
    frame = servo_record.to_dataframe("full")
    st = servo_record.servo.trace  # type: ignore[union-attr]
    assert len(frame) == len(servo_record.traces.t_s) == len(st.line_deviation_m)
    assert frame["line_deviation_m"].tolist() == st.line_deviation_m
    assert frame["status"].tolist() == st.status
    joint = servo_record.robot.joint_names[2]
    assert frame[f"qd_sent_{joint}_rad_s"].tolist() == [qd[2] for qd in st.qd_sent_rad_s]
    assert "twist_achieved_v_x_mps" in frame and "twist_cmd_omega_z_rad_s" in frame


def test_without_pandas_the_error_names_the_extra(saved: tuple[EvidenceRecord, Path],
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "pandas", None)  # as if pandas were not installed
    with pytest.raises(MissingExtraError, match=r"pip install 'jacolab\[data\]'"):
        saved[0].to_dataframe("full")
    done = runner.invoke(app, ["export", str(saved[1]), "--out", "unused.csv"])
    assert done.exit_code == 2 and "jacolab[data]" in done.output


def test_export_csv_and_parquet_round_trip_and_never_overwrite(
    saved: tuple[EvidenceRecord, Path], tmp_path: Path,
) -> None:
    pytest.importorskip("pyarrow")
    import pandas as pd

    rec = saved[0]
    both = export(rec, "csv", out=tmp_path / "ur5.csv")
    assert both == [tmp_path / "ur5-full.csv", tmp_path / "ur5-position.csv"]
    csv = pd.read_csv(both[0])
    frame = rec.to_dataframe("full")
    assert len(csv) == len(rec.traces.t_s) and list(csv.columns) == list(frame.columns)
    assert csv["sigma_min"].tolist() == frame["sigma_min"].tolist()  # 17 digits: exact
    (parquet,) = export(rec, "parquet", kind="position", out=tmp_path / "p.parquet")
    assert pd.read_parquet(parquet).equals(rec.to_dataframe("position"))
    before = parquet.read_bytes()
    with pytest.raises(OutputError, match="never overwrites"):
        export(rec, "parquet", kind="position", out=parquet)
    assert parquet.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.parquet", "ur5-full.csv",
                                                          "ur5-position.csv"]  # no temp left


def test_cli_export(saved: tuple[EvidenceRecord, Path], tmp_path: Path) -> None:
    import pandas as pd

    rec, path = saved
    target = tmp_path / "full.csv"
    done = runner.invoke(app, ["export", str(path.parent), "--kind", "full", "--out", str(target)])
    print(done.output)
    assert done.exit_code == 0 and done.stdout.strip() == str(target)
    assert len(pd.read_csv(target)) == len(rec.traces.t_s)
    again = runner.invoke(app, ["export", str(path), "--kind", "full", "--out", str(target)])
    assert again.exit_code == 2 and "already exists" in again.output
    bad = runner.invoke(app, ["export", str(path), "--format", "xlsx"])
    assert bad.exit_code == 2 and "csv, parquet" in bad.output and bad.exception is not None
    kind = runner.invoke(app, ["export", str(path), "--kind", "joint"])
    assert kind.exit_code == 2 and "its kinds are: full, position" in kind.output


def test_repr_is_short_and_says_what_the_record_found(saved: tuple[EvidenceRecord, Path],
                                                      servo_record: EvidenceRecord) -> None:
    rec = saved[0]
    text = repr(rec)
    assert len(text) < 500 and len(str(rec)) < 500 and len(repr(servo_record)) < 500
    assert text.startswith("SweepRecord(lab='lab-ur5', ")  # the record's kind, by its model
    assert f"record_id={rec.record_id!r}" in text and f"ticks={len(rec.traces.t_s)}" in text
    assert "kinds=['full', 'position']" in text and "min_sigma_min=<full=" in text
    assert "controller='dls-adaptive'" in repr(servo_record)
    # nested models keep pydantic's own repr
    assert repr(rec.robot).startswith("RobotInfo(name='ur5'")
    assert "min_sigma_min=" in repr(rec.summary[0])


def test_repr_html_is_a_small_escaped_table(saved: tuple[EvidenceRecord, Path]) -> None:
    rec = saved[0].model_copy(deep=True)
    rec.robot.name = "<b>ur5 & co</b>"
    page = rec._repr_html_()
    assert page.startswith("<table>") and page.endswith("</table>") and len(page) < 5000
    assert "&lt;b&gt;ur5 &amp; co&lt;/b&gt;" in page and "<b>ur5" not in page
    assert "min sigma_min" in page and rec.record_id in page


def test_dir_lists_the_public_api() -> None:
    names = dir(jacolab)
    for name in ("run_lab", "run_motion", "load_record", "EvidenceRecord", "LabSpec",
                 "to_dataframe", "export_record"):
        assert name in names and name in jacolab.__all__
    for name in jacolab.__all__:
        assert getattr(jacolab, name) is not None
    assert "TYPE_CHECKING" not in names and "annotations" not in names
