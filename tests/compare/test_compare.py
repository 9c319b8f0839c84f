"""compare, validate and reproduce on real (short) runs: verdicts, named differences, exit codes.

The runs are short sweeps (0.2 s at 100 Hz: 21 ticks) so the module stays fast; the golden records
(tests/test_golden.py) cover the full-length labs.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from jacolab.cli.app import app
from jacolab.compare.pair import Tolerance, build_report, compare_pair
from jacolab.compare.table import build_table
from jacolab.errors import RecordError
from jacolab.record.discover import load_many
from jacolab.record.io import LoadedRecord, load_one
from jacolab.record.models import FailureLabel
from jacolab.record.validate import validate_paths
from jacolab.report.compare_render import render_json, render_markdown, verdict_lines
from tests import warm
from tests.text import prose

SHORT = {"duration_s": 0.2, "rate_hz": 100.0}
VARIANTS: dict[str, tuple[str, dict[str, Any]]] = {
    "base": ("lab-ur5", {}),
    "same": ("lab-ur5", {}),
    "threshold": ("lab-ur5", {"thresholds": [0.03]}),
    "elbow": ("lab-ur5", {"elbow_from_deg": 80.0}),
    "kind": ("lab-ur5", {"jacobian": "full"}),
    "robot": ("lab-kuka", {}),
}
FIRST_DIFFERENCE = {"threshold": "config.thresholds", "elbow": "config.elbow_from_deg",
                    "kind": "config.jacobian", "robot": "lab"}
runner = CliRunner()


@pytest.fixture(scope="session")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """record.json of each variant, saved under one records folder (plots for 'base' only)."""
    from jacolab.api import run_lab

    out = tmp_path_factory.mktemp("records")
    paths = {}
    for name, (lab, overrides) in VARIANTS.items():
        rec = run_lab(lab, out=out, plots=name == "base", **SHORT, **overrides)
        paths[name] = out / rec.lab / rec.record_id / "record.json"
    return paths


@pytest.fixture
def loaded(runs: dict[str, Path]) -> dict[str, LoadedRecord]:
    return {name: load_one(path) for name, path in runs.items()}


def _copy(lr: LoadedRecord, **updates: Any) -> LoadedRecord:
    return LoadedRecord(lr.path, lr.record.model_copy(deep=True, update=updates))


def _invoke(*args: str) -> Any:
    result = runner.invoke(app, list(args))
    print(result.output)
    return result


def test_two_runs_of_the_same_lab_and_seed_are_equivalent(loaded: dict[str, LoadedRecord]) -> None:
    pair = compare_pair(loaded["base"], loaded["same"], Tolerance())
    assert pair.equivalent, verdict_lines(pair)
    assert pair.max_errors() == (0.0, 0.0)  # kinematic replay reproduces bit for bit
    assert {c.path for c in pair.per_tick_errors()} >= {"traces.kinds.full.sigma_min",
                                                        "traces.q_rad"}


@pytest.mark.parametrize("variant", sorted(FIRST_DIFFERENCE))
def test_a_different_config_is_named(loaded: dict[str, LoadedRecord], variant: str) -> None:
    report = build_report([loaded["base"], loaded[variant]], [], Tolerance())
    pair = report.pairs[0]
    assert not pair.equivalent and report.exit_code == 1
    assert pair.first_difference is not None
    assert pair.first_difference.path == FIRST_DIFFERENCE[variant], verdict_lines(pair)
    assert f"First differing column: {FIRST_DIFFERENCE[variant]}" in verdict_lines(pair)[1]


def test_a_changed_trace_value_names_column_and_tick(loaded: dict[str, LoadedRecord]) -> None:
    other = _copy(loaded["same"])
    other.record.traces.kinds["position"].sigma_min[7] *= 1 + 1e-6
    pair = compare_pair(loaded["base"], other, Tolerance())
    first = pair.first_tick_difference
    assert first is not None and first.path == "traces.kinds.position.sigma_min"
    assert first.index == (7,)
    assert any("First differing tick: tick 7" in line for line in verdict_lines(pair))
    assert compare_pair(loaded["base"], other, Tolerance(rtol=1e-5)).equivalent


def test_timestamps_ids_latency_provenance_and_plots_never_decide(
    loaded: dict[str, LoadedRecord],
) -> None:
    base = loaded["base"]
    other = _copy(base, record_id="19990101T000000Z-000000")
    rec = other.record
    rec.latency.p95_s *= 10
    rec.provenance.numpy = "0.0.1"
    rec.provenance.platform = "elsewhere"
    rec.artifacts[0].sha256 = "0" * 64
    rec.failures.append(FailureLabel(category="control", code="latency_over_budget",
                                     message="p95 over budget"))
    other.record = rec.model_copy(update={"failures_note": "3 failure label(s)"})
    pair = compare_pair(base, other, Tolerance())
    assert pair.equivalent, verdict_lines(pair)
    shown = next(line for line in verdict_lines(pair) if line.startswith("Shown, never deciding"))
    assert "record_id" in shown and "latency.p95_s" in shown


def test_a_metric_defined_differently_is_not_comparable(loaded: dict[str, LoadedRecord]) -> None:
    other = _copy(loaded["same"])
    sigma_min = next(d for d in other.record.metrics.definitions if d.name == "sigma_min")
    sigma_min.unit = "mm/s per rad/s"
    pair = compare_pair(loaded["base"], other, Tolerance())
    assert not pair.equivalent
    assert pair.first_difference is not None
    assert pair.first_difference.path == "metrics.definitions[sigma_min].unit"
    for column in ("traces.kinds.full.sigma_min", "summary[full].min_sigma_min"):
        assert "'sigma_min' is defined differently" in pair.not_comparable[column]
    assert "traces.kinds.full.w" not in pair.not_comparable
    assert any(line.startswith("Not comparable") for line in verdict_lines(pair))


def test_a_different_frame_makes_jacobian_columns_not_comparable(
    loaded: dict[str, LoadedRecord],
) -> None:
    other = _copy(loaded["same"])
    other.record.metrics.frame = "tool link axes"
    pair = compare_pair(loaded["base"], other, Tolerance())
    assert "metrics.frame" in pair.not_comparable["traces.kinds.full.w"]
    assert "traces.elbow_deg" not in pair.not_comparable
    assert pair.first_difference is not None and pair.first_difference.path == "metrics.frame"


def test_a_different_urdf_is_flagged(loaded: dict[str, LoadedRecord]) -> None:
    other = _copy(loaded["same"])
    other.record.robot.urdf_sha256 = "f" * 64
    report = build_report([loaded["base"], other], [], Tolerance())
    assert report.pairs[0].urdf_differs
    assert any("URDF" in w for w in report.warnings)
    assert any(line.startswith("URDF sha256 differs") for line in verdict_lines(report.pairs[0]))


def test_more_than_two_records_without_baseline_only_report(runs: dict[str, Path]) -> None:
    records, invalid = load_many([runs["base"].parents[2]])
    assert len(records) == len(VARIANTS) and not invalid
    report = build_report(records, invalid, Tolerance())
    assert not report.pairs and report.exit_code == 0
    base_id = next(r.record_id for r in records if r.path == runs["base"])
    with_base = build_report(records, invalid, Tolerance(), baseline=base_id[:20])
    assert len(with_base.pairs) == len(VARIANTS) - 1 and with_base.exit_code == 1
    with pytest.raises(RecordError, match="matches no record"):
        build_report(records, invalid, Tolerance(), baseline="nope")


def test_table_marks_rows_and_shows_deltas_against_a_baseline(
    loaded: dict[str, LoadedRecord],
) -> None:
    records = [loaded["base"], loaded["elbow"], loaded["threshold"]]
    report = build_report(records, [], Tolerance(), baseline=loaded["base"].record_id)
    table = build_table(report, only_changed=True)
    marks = {row.label: row.mark for row in table.rows}
    assert marks["thresholds"] == "≠" and marks["elbow sweep [deg]"] == "≠"
    assert marks["record id"] == "~" and marks["latency p95 [us]"] == "~"
    assert "seed" not in marks  # --only-changed
    sigma = next(r for r in table.rows if r.label == "position: min sigma_min")
    assert "Δ" in sigma.cells[1] and "Δ" not in sigma.cells[0]
    assert table.headers[0].endswith("(reference)")


def test_table_shows_the_sub_tick_crossing_angle_and_the_refined_minimum(
    loaded: dict[str, LoadedRecord],
) -> None:
    record = loaded["base"].record
    report = build_report([loaded["base"], loaded["threshold"]], [], Tolerance())
    rows = {row.label: row for row in build_table(report).rows}
    for event in record.events:
        label = f"{event.kind}: sigma_min < {event.threshold:g} at elbow [deg]"
        assert event.elbow_deg_interpolated is not None
        assert f"{event.elbow_deg_interpolated:.4f}" in rows[label].cells[0]
    for summary in record.summary:
        assert summary.refined is not None
        cell = rows[f"{summary.kind}: refined min at elbow [deg]"].cells[0]
        assert cell == f"{summary.refined.elbow_deg:.4f}"


def test_markdown_and_json_say_the_same(loaded: dict[str, LoadedRecord]) -> None:
    report = build_report([loaded["base"], loaded["threshold"]], [], Tolerance())
    table = build_table(report)
    md = render_markdown(report, table)
    assert "| ≠ | thresholds |" in md and "**Verdict:" in md
    data = json.loads(render_json(report, table), parse_constant=pytest.fail)
    assert data["exit_code"] == 1 and data["verdicts"][0]["equivalent"] is False
    assert data["verdicts"][0]["first_difference"]["column"] == "config.thresholds"
    assert data["tolerance"] == {"rtol": 1e-9, "atol": 1e-12,
                                 "rule": "|x - ref| <= atol + rtol*|ref|"}


# ---- invalid input: truncated, hand-edited, newer, artifacts -------------------------------


def test_truncated_json_names_file_and_field(runs: dict[str, Path], tmp_path: Path) -> None:
    text = runs["same"].read_text()
    cut = tmp_path / "record.json"
    cut.write_text(text[: text.index('"sigma_min":[') + 40])
    records, invalid = load_many([cut])
    assert not records and len(invalid) == 1
    msg = invalid[0].message
    assert str(cut) in msg and "truncated" in msg and "traces.kinds.full.sigma_min[" in msg


def test_hand_edits_name_the_field(runs: dict[str, Path], tmp_path: Path) -> None:
    data = json.loads(runs["same"].read_text())
    bad_type = json.loads(json.dumps(data))
    bad_type["traces"]["kinds"]["full"]["w"][3] = "big"
    inconsistent = json.loads(json.dumps(data))
    inconsistent["summary"][0]["min_sigma_min"] = 0.5
    newer = dict(data, schema_version=99)
    for name, content in (("type", bad_type), ("summary", inconsistent), ("newer", newer)):
        (tmp_path / name).mkdir()
        (tmp_path / name / "record.json").write_text(json.dumps(content))
    _, invalid = load_many([tmp_path])
    msgs = {p.path.parent.name: p.message for p in invalid}
    assert "traces.kinds.full.w (the fourth value)" in msgs["type"]
    assert "summary[full].min_sigma_min" in msgs["summary"] and "hand-edited" in msgs["summary"]
    assert "schema_version 99" in msgs["newer"] and "newer" in msgs["newer"]
    assert all(str(tmp_path / n / "record.json") in m for n, m in msgs.items())


def test_validate_reports_edited_and_deleted_plots(runs: dict[str, Path], tmp_path: Path) -> None:
    folder = tmp_path / "lab-ur5" / "copy"
    shutil.copytree(runs["base"].parent, folder)
    assert all(r.ok for r in validate_paths([folder]))
    plots = sorted(folder.glob("*.png"))
    plots[0].write_bytes(plots[0].read_bytes() + b"edit")
    plots[1].unlink()
    (result,) = validate_paths([folder])
    assert not result.ok and len(result.problems) == 2
    assert any("modified after the run" in p and plots[0].name in p for p in result.problems)
    assert any("missing" in p and plots[1].name in p for p in result.problems)


# ---- the CLI ---------------------------------------------------------------------------------


def test_cli_compare_equivalent_different_and_invalid(
    runs: dict[str, Path], tmp_path: Path
) -> None:
    same = _invoke("compare", str(runs["base"]), str(runs["same"]))
    assert same.exit_code == 0 and "EQUIVALENT" in same.output and "rtol=1e-09" in same.output
    assert "traces.kinds.full.sigma_min" in same.output  # per-tick errors listed
    diff = _invoke("compare", str(runs["base"]), str(runs["elbow"]), "--only-changed")
    assert diff.exit_code == 1 and "config.elbow_from_deg" in diff.output
    broken = tmp_path / "golden" / "broken.json"
    broken.parent.mkdir()
    broken.write_text(runs["same"].read_text()[:5000])
    bad = _invoke("compare", str(runs["base"]), str(runs["same"]), str(tmp_path))
    assert bad.exit_code == 2 and str(broken) in bad.output and "EQUIVALENT" in bad.output
    assert _invoke("compare", str(runs["base"])).exit_code == 2  # nothing to compare


def test_cli_compare_json_markdown_and_plot(runs: dict[str, Path], tmp_path: Path) -> None:
    result = _invoke("compare", str(runs["base"]), str(runs["kind"]), "--format", "json")
    assert result.exit_code == 1
    assert json.loads(result.output)["verdicts"][0]["first_difference"]["column"] == (
        "config.jacobian")
    md = _invoke("compare", str(runs["base"]), str(runs["same"]), "--format", "markdown")
    assert md.exit_code == 0 and md.output.startswith("- 2 valid record(s)")
    png = tmp_path / "overlay.png"
    plotted = _invoke("compare", str(runs["base"].parents[2]), "--plot", str(png))
    assert plotted.exit_code == 0 and png.read_bytes()[:4] == b"\x89PNG"
    assert _invoke("compare", str(runs["base"]), "--format", "xml").exit_code == 2


def test_cli_validate_exit_codes(runs: dict[str, Path], tmp_path: Path) -> None:
    ok = _invoke("validate", str(runs["same"]), str(runs["base"]))
    assert ok.exit_code == 0 and "2 valid, 0 invalid" in ok.output
    cut = tmp_path / "record.json"
    cut.write_text(runs["same"].read_text()[:-10])
    bad = _invoke("validate", str(cut), str(tmp_path / "nowhere"))
    assert bad.exit_code == 2 and str(cut) in bad.output and "does not exist" in bad.output


def test_cli_reproduce_saves_beside_and_never_over(runs: dict[str, Path], tmp_path: Path) -> None:
    root = tmp_path / "records"
    shutil.copytree(runs["same"].parent, root / "lab-ur5" / runs["same"].parent.name)
    stored = root / "lab-ur5" / runs["same"].parent.name / "record.json"
    before = stored.read_bytes()
    result = _invoke("reproduce", str(stored))
    assert result.exit_code == 0 and "EQUIVALENT" in result.output
    assert "Environment: same" in prose(result.output)
    assert stored.read_bytes() == before
    new = [p for p in (root / "lab-ur5").glob("*/record.json") if p != stored]
    assert len(new) == 1 and str(new[0]) in result.output
    assert load_one(new[0]).record.config == load_one(stored).record.config
    again = _invoke("reproduce", str(stored), "--no-save")
    assert again.exit_code == 0 and "not saved" in again.output
    assert len(list((root / "lab-ur5").glob("*/record.json"))) == 2


def test_cli_reproduce_names_a_tampered_number_and_a_changed_environment(
    runs: dict[str, Path], tmp_path: Path
) -> None:
    data = json.loads(runs["same"].read_text())
    data["traces"]["kinds"]["full"]["u_min"][4][2] += 1e-6
    data["provenance"]["numpy"] = "1.0.0"
    path = tmp_path / "tampered.json"
    path.write_text(json.dumps(data))
    result = _invoke("reproduce", str(path), "--no-save")
    assert result.exit_code == 1 and "DIFFERENT" in result.output
    assert "traces.kinds.full.u_min" in result.output and "tick 4" in prose(result.output)
    assert result.output.index("numpy: 1.0.0 ->") < result.output.index("Verdict:")


def test_compare_through_a_subprocess(runs: dict[str, Path]) -> None:
    done = warm.run(["compare", str(runs["base"]), str(runs["threshold"]), "--format", "json"],
                    text=True)  # a child process (tests/warm.py)
    print(done.stdout[-2000:], done.stderr[-2000:])
    assert done.returncode == 1
    report = json.loads(done.stdout)
    assert report["verdicts"][0]["first_difference"]["column"] == "config.thresholds"


@pytest.mark.parametrize("fmt", ["table", "markdown", "json"])
def test_compare_with_no_valid_record_is_exit_2_without_traceback(tmp_path: Path,
                                                                   fmt: str) -> None:
    truncated = tmp_path / "cut.json"
    truncated.write_text('{"schema_version": 1')
    result = runner.invoke(app, ["compare", str(tmp_path / "missing"), str(truncated),
                                 "--format", fmt])
    print(result.output)
    assert result.exit_code == 2
    assert result.exception is None or isinstance(result.exception, SystemExit)
    assert "cut.json" in result.output and "missing" in result.output


def test_the_same_file_given_twice_is_said(runs: dict[str, Path]) -> None:
    one = runs["base"]
    again = one.parent / ".." / one.parent.name / one.name  # the same file, spelled otherwise
    result = runner.invoke(app, ["compare", str(one), str(again)])
    assert result.exit_code == 2
    text = prose(result.output)
    assert f"{again} was given more than once (the same record file)" in text
    assert "Nothing to compare: 1 valid record(s)" in text
