"""The CI reproducibility check: every lab's golden reference reproduces, and tampering shows.

Each ``records/golden/<lab>.json`` is a compact GoldenReference: the rerun of its stored spec is
compared at the stored ticks and on the whole-run results with the tolerance the file states
(each column by its tolerance class, :mod:`jacolab.record.columns`; a rerun on the machine
that wrote the goldens is bit-exact, on another CPU or BLAS kernel equivalent).
``test_every_golden_reproduces`` is the only test that reruns every lab (one lab per
parametrized case, nothing shared); the tamper tests edit a copy of the planar golden and
compare it with ONE planar run (module fixture), so the edits cost a comparison each, not a rerun.
"""

from __future__ import annotations

import copy
import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

from jacolab.cli.app import app
from jacolab.compare.classes import allowance, context_from_flat, ill_conditioned_tick
from jacolab.compare.flatten import flatten
from jacolab.compare.golden import (
    GOLDEN_TOLERANCE,
    _rerun_view,
    compare_golden,
    golden_dir,
    golden_path,
    select_ticks,
)
from jacolab.compare.pair import Tolerance, judge_column
from jacolab.errors import RecordError
from jacolab.record.golden import load_golden
from jacolab.record.models import EvidenceRecord
from jacolab.rerun.golden import REFRESH_COMMAND, check_golden
from jacolab.spec.catalog import lab_names
from tests import warm
from tests.text import prose

LABS = lab_names()
Data = dict[str, Any]


def _bump(x: float) -> float:
    """``x`` moved by ten times what the golden tolerance allows at ``x``."""
    return x + 10 * (GOLDEN_TOLERANCE.atol + GOLDEN_TOLERANCE.rtol * abs(x))


def _tampered(value: Any) -> Any:
    """One stored value changed by more than the tolerance, keeping its JSON type."""
    if isinstance(value, bool):
        return not value
    if isinstance(value, int):
        return value + 1
    if isinstance(value, float):
        return _bump(value)
    if isinstance(value, str):
        return value + "x"
    if value is None:
        return 0.0
    if isinstance(value, list):
        if not value:
            return [0]
        out = copy.deepcopy(value)
        inner = out
        while isinstance(inner[-1], list) and inner[-1]:
            inner = inner[-1]
        inner[-1] = _tampered(inner[-1])
        return out
    if isinstance(value, dict):
        return {**value, "x": 1}
    raise AssertionError(value)


def _last_finite(value: Any, allow: np.ndarray) -> tuple[tuple[int, ...], float] | None:
    """The index of the last float entry whose allowance is finite and positive, and that
    allowance; None when there is none (no float, or every entry not compared)."""
    arr = np.array(value, dtype=object)
    for index in reversed(list(np.ndindex(arr.shape))):
        entry, limit = arr[index], float(allow[index])
        if isinstance(entry, float) and math.isfinite(limit) and limit > 0:
            return index, limit
    return None


def _moved(value: Any, allow: np.ndarray, factor: float) -> Any | None:
    """``value`` with its last comparable float moved by ``factor`` x its allowance (None when
    it has none)."""
    hit = _last_finite(value, allow)
    if hit is None:
        return None
    index, limit = hit
    if not index:
        return float(value) + factor * limit
    out = copy.deepcopy(value)
    inner = out
    for i in index[:-1]:
        inner = inner[i]
    inner[index[-1]] = inner[index[-1]] + factor * limit
    return out


@pytest.mark.parametrize("lab", LABS)
def test_every_golden_reproduces_and_every_stored_column_catches_an_edit(lab: str) -> None:
    """Rerun the lab, check its golden; then edit each deciding column and see it differ.

    Each deciding column is judged by its tolerance class: a float moved by 10x the class's
    allowance there differs, moved by 0.1x it does not (so a last-bits change of a tolerant
    class passes and a change beyond it fails); an integer, string, boolean or null changed at
    all differs. The edits are compared with the same rerun, so nothing reruns per edit.
    The rerun need not be bit-exact (another CPU or BLAS kernel): only equivalent.
    """
    path = golden_path(lab)
    check = check_golden(path)
    assert check.exit_code == 0, check.message()
    comparison = check.comparison
    assert comparison is not None
    assert comparison.golden.ticks == select_ticks(comparison.new)
    stored = flatten(comparison.golden.model_dump(mode="json"))
    rerun = flatten(_rerun_view(comparison.new, comparison.golden.ticks, comparison.new_digest))
    ctx = context_from_flat(stored, golden=True,
                            other_ill_tick=ill_conditioned_tick(rerun, golden=True))
    tol = Tolerance(GOLDEN_TOLERANCE.rtol, GOLDEN_TOLERANCE.atol)
    deciding = [c.path for c in comparison.columns if not c.informational]
    assert any(p.startswith("samples.") for p in deciding) and "ticks" in deciding
    if comparison.golden.servo is not None:
        assert "servo.outcome.peak_joint_speed_ratio" in deciding
    missed, too_tight = [], []
    for p in deciding:
        allow = None
        if isinstance(stored[p], float | list) and stored[p] != []:
            try:
                allow = allowance(p, stored[p], ctx, tol.rtol, tol.atol)
            except ValueError:  # ragged or not numeric: tampered as a whole below
                allow = None
        far = _moved(stored[p], allow, 10.0) if allow is not None else None
        if far is None:
            far = _tampered(stored[p])
        else:
            near = _moved(stored[p], allow, 0.1)
            if judge_column(near, rerun[p], tol, p, ctx).differs and \
                    not judge_column(stored[p], rerun[p], tol, p, ctx).differs:
                too_tight.append(p)
        if not judge_column(far, rerun[p], tol, p, ctx).differs:
            missed.append(p)
    assert not missed, missed
    assert not too_tight, too_tight


def test_every_lab_has_a_golden_written_by_the_code_and_no_golden_lacks_a_lab() -> None:
    stems = sorted(p.stem for p in golden_dir().glob("*.json"))
    assert stems == sorted(LABS)
    for lab in LABS:
        golden = load_golden(golden_path(lab))  # validates: strict JSON, schema, tick rule
        assert golden.lab == lab
        assert golden.provenance.command.startswith("jacolab golden --update"), golden.lab
        assert golden.tolerance == GOLDEN_TOLERANCE


def test_all_goldens_together_are_under_one_megabyte() -> None:
    total = sum(p.stat().st_size for p in golden_dir().glob("*.json"))
    assert 0 < total < 1_000_000, total


# ---- tampering a copy of the planar golden, against one planar run --------------------------

@pytest.fixture(scope="module")
def planar_run() -> EvidenceRecord:
    """One rerun of lab-planar's golden spec, shared by the tamper tests (no save)."""
    from jacolab.run.lab import run_lab

    return run_lab(load_golden(golden_path("lab-planar")).config, out=None)


def _planar() -> Data:
    data: Data = json.loads(golden_path("lab-planar").read_text())
    return data


def _write(tmp_path: Path, data: Data | str) -> Path:
    path = tmp_path / "golden" / "lab-planar.json"
    path.parent.mkdir(exist_ok=True)
    path.write_text(data if isinstance(data, str) else json.dumps(data, indent=1))
    return path


def _plain_row(data: Data) -> int:
    """A stored row whose tick is evenly spaced only (no event, extreme or neighbour)."""
    ticks = data["ticks"]
    special = {e["tick"] + d for e in data["events"] for d in (-1, 0, 1)} | {
        s[k] for s in data["summary"] for k in s if k.endswith("_tick") and s[k] is not None}
    return next(i for i in range(len(ticks) // 2, len(ticks)) if ticks[i] not in special)


def _sample_sigma_min(d: Data) -> None:
    row = d["samples"]["traces"]["kinds"]["position"]["sigma_min"]
    row[_plain_row(d)] *= 1 + 1e-6


def _sample_q(d: Data) -> None:
    d["samples"]["traces"]["q_rad"][_plain_row(d)][1] += 1e-6


def _shift_tick(d: Data) -> None:
    i = _plain_row(d)
    assert d["ticks"][i] + 1 not in d["ticks"]
    d["ticks"][i] += 1


def _drop_tick_and_its_rows(d: Data) -> None:
    """Remove one tick and its row from every sample column: the file stays valid."""
    i = _plain_row(d)
    del d["ticks"][i]

    def cut(node: Any) -> None:
        for value in node.values():
            if isinstance(value, dict):
                cut(value)
            elif isinstance(value, list) and len(value) == len(d["ticks"]) + 1:
                del value[i]
    cut(d["samples"])


EDITS: dict[str, tuple[Callable[[Data], None], str]] = {
    "a trace sample at a stored tick": (_sample_sigma_min,
                                        "samples.traces.kinds.position.sigma_min"),
    "a joint angle at a stored tick": (_sample_q, "samples.traces.q_rad"),
    "a summary extreme": (
        lambda d: d["summary"][0].update(min_sigma_min=d["summary"][0]["min_sigma_min"] + 1e-9),
        "summary[position].min_sigma_min"),
    "the tick of a summary extreme": (
        lambda d: d["summary"][0].update(min_w_tick=d["summary"][0]["min_w_tick"] + 1),
        "summary[position].min_w_tick"),
    "an event's elbow angle": (
        lambda d: d["events"][0].update(elbow_deg=d["events"][0]["elbow_deg"] + 1e-6),
        ".elbow_deg"),
    "an outcome": (
        lambda d: d["outcomes"][0].update(first_down_tick=d["outcomes"][0]["first_down_tick"] + 1),
        ".first_down_tick"),
    "a config value": (lambda d: d["config"].update(elbow_from_deg=89.0), "config.elbow_from_deg"),
    "a failure label": (lambda d: d["failures"][0].update(tick=d["failures"][0]["tick"] + 1),
                        "failures["),
    "a cross-check error": (
        lambda d: d["crosscheck"]["pairs"][0].update(max_abs_linear=1e-6), "crosscheck.pairs["),
    "a cross-check verdict": (lambda d: d["crosscheck"].update(verdict="disagree"),
                              "crosscheck.verdict"),
    "a whole-run statistic": (
        lambda d: d["whole_run"]["traces.kinds.position.w"]["mean"].__setitem__(
            0, d["whole_run"]["traces.kinds.position.w"]["mean"][0] * (1 + 1e-6)),
        "whole_run.traces.kinds.position.w.mean"),
    "the tolerance itself (loosened)": (lambda d: d["tolerance"].update(atol=1.0),
                                        "tolerance.atol"),
    "a tick of the tick list": (_shift_tick, "ticks"),
    "a tick and its rows, consistently": (_drop_tick_and_its_rows, "ticks"),
    "the run length": (lambda d: d.update(n_ticks=d["n_ticks"] + 1), "n_ticks"),
    "a metric unit": (lambda d: d["metrics"]["definitions"][0].update(unit="mm"),
                      "metrics.definitions["),
    "the URDF hash": (lambda d: d["robot"].update(urdf_sha256="0" * 64), "robot.urdf_sha256"),
}


@pytest.mark.parametrize("edit", list(EDITS))
def test_an_edited_value_is_a_difference_naming_its_column(
    edit: str, planar_run: EvidenceRecord, tmp_path: Path
) -> None:
    change, column = EDITS[edit]
    data = _planar()
    change(data)
    check = check_golden(_write(tmp_path, data), record=planar_run)
    message = check.message()
    assert check.exit_code == 1, message
    assert check.comparison is not None
    assert any(column in c.path for c in check.comparison.differing), message
    assert REFRESH_COMMAND in message


def test_a_sample_difference_names_its_run_tick(planar_run: EvidenceRecord, tmp_path: Path) -> None:
    data = _planar()
    tick = data["ticks"][_plain_row(data)]
    _sample_sigma_min(data)
    message = check_golden(_write(tmp_path, data), record=planar_run).message()
    assert f"first differing tick {tick} in samples.traces.kinds.position.sigma_min" in message


def _drop_tick(d: Data) -> None:
    del d["ticks"][3]


INVALID: dict[str, tuple[Callable[[str], str], str]] = {
    "a tick dropped (rows no longer match)": (
        lambda t: json.dumps(_edited(t, _drop_tick)), "rows but ticks has"),
    "ticks not increasing": (
        lambda t: json.dumps(_edited(t, lambda d: d["ticks"].__setitem__(1, d["ticks"][0]))),
        "strictly increasing"),
    "a tick outside the run": (
        lambda t: json.dumps(_edited(t, lambda d: d["ticks"].__setitem__(-1, 10 ** 6))),
        "n_ticks"),
    "a NaN token": (lambda t: t.replace('"rtol": 1e-09', '"rtol": NaN', 1), "NaN"),
    "an unknown key": (lambda t: json.dumps(_edited(t, lambda d: d.update(extra=1))), "extra"),
    "a number turned into a list": (
        lambda t: json.dumps(_edited(t, lambda d: d["summary"][0].update(min_w=[1.0]))),
        "summary.0.min_w"),
    "truncated": (lambda t: t[: len(t) // 2], "truncated"),
    "nested too deeply": (lambda t: t.replace('"ticks": [', '"ticks": ' + "[" * 100_000, 1),
                          "too deeply"),
    "lab not the config's name": (
        lambda t: json.dumps(_edited(t, lambda d: d.update(lab="lab-ur5"))), "config.name"),
    "the format marker": (
        lambda t: t.replace("jacolab-golden-reference", "jacolab-golden-referencf", 1),
        "not a golden reference"),
}


def _edited(text: str, change: Callable[[Data], None]) -> Data:
    data: Data = json.loads(text)
    change(data)
    return data


@pytest.mark.parametrize("case", list(INVALID))
def test_an_invalid_golden_is_refused_with_exit_2(case: str, tmp_path: Path) -> None:
    make, words = INVALID[case]
    path = _write(tmp_path, make(golden_path("lab-planar").read_text()))
    check = check_golden(path)  # refused before any rerun
    assert check.exit_code == 2, check.message()
    assert "stale or invalid golden reference" in check.message()
    assert words in check.message(), check.message()
    with pytest.raises(RecordError):
        load_golden(path)


def test_a_full_record_where_a_golden_belongs_says_so(
    planar_run: EvidenceRecord, tmp_path: Path
) -> None:
    check = check_golden(_write(tmp_path, planar_run.model_dump_json()))
    assert check.exit_code == 2 and "full EvidenceRecord" in check.message()
    assert REFRESH_COMMAND in check.message()


def test_compare_golden_with_a_looser_tolerance_than_stated(planar_run: EvidenceRecord) -> None:
    """--rtol/--atol override the stated tolerance for the verdict; the stated one still shows."""
    golden = load_golden(golden_path("lab-planar"))
    data = golden.model_dump(mode="json")
    data["events"][0]["elbow_deg"] += 1e-6
    edited = type(golden).model_validate(data)
    assert not compare_golden(edited, planar_run).equivalent
    assert compare_golden(edited, planar_run, Tolerance(rtol=1e-6, atol=1e-6)).equivalent


# ---- the commands ---------------------------------------------------------------------------

def test_golden_update_writes_what_the_check_accepts(tmp_path: Path) -> None:
    runner = CliRunner()
    folder = tmp_path / "golden"
    made = runner.invoke(app, ["golden", "--update", "lab-planar", "--dir", str(folder)])
    assert made.exit_code == 0 and (folder / "lab-planar.json").is_file(), made.output
    assert not [p for p in folder.iterdir() if p.name != "lab-planar.json"]  # no temp left
    checked = runner.invoke(app, ["golden", "lab-planar", "--dir", str(folder)])
    assert checked.exit_code == 0 and "equivalent" in checked.output, checked.output
    (folder / "lab-planar.json").unlink()
    gone = runner.invoke(app, ["golden", "lab-planar", "--dir", str(folder)])
    assert gone.exit_code == 2 and "golden --update" in gone.output
    escape = runner.invoke(app, ["golden", "--update", "../../escape", "--dir", str(folder)])
    assert escape.exit_code == 2 and "not a plain name" in escape.output
    assert not list(tmp_path.rglob("escape*"))


def test_validate_and_compare_treat_goldens_as_goldens(tmp_path: Path) -> None:
    runner = CliRunner()
    good = _write(tmp_path, golden_path("lab-planar").read_text())
    bad = good.with_name("lab-broken.json")
    bad.write_text(good.read_text().replace('"atol": 1e-12', '"atol": -1.0', 1))
    result = runner.invoke(app, ["validate", str(tmp_path)])
    assert result.exit_code == 2, result.output
    assert prose(f"OK       {good} (golden reference of lab-planar") in prose(result.output)
    assert prose(f"INVALID  {bad}") in prose(result.output) and "tolerance.atol" in result.output
    bad.unlink()
    assert runner.invoke(app, ["validate", str(tmp_path)]).exit_code == 0
    compared = runner.invoke(app, ["compare", str(tmp_path)])
    assert "is a golden reference, not a record" in compared.output
    assert "jacolab golden lab-planar" in compared.output and "0 invalid" in compared.output


def test_reproduce_api_on_a_golden_points_to_the_golden_check() -> None:
    from jacolab.rerun.reproduce import reproduce

    with pytest.raises(RecordError, match="golden reference, not a record"):
        reproduce(golden_path("lab-planar"), save=False)


def test_reproduce_cli_on_a_tampered_golden_through_a_subprocess(tmp_path: Path) -> None:
    data = _planar()
    tick = data["ticks"][_plain_row(data)]
    _sample_sigma_min(data)
    path = _write(tmp_path, data)
    done = warm.run(["reproduce", str(path), "--no-save"], text=True)  # a child process
    print(done.stdout[-4000:], done.stderr[-2000:])
    assert done.returncode == 1
    assert "DIFFERENT" in done.stdout and "samples.traces.kinds.position.sigma_min" in done.stdout
    assert f"tick {tick}" in prose(done.stdout) and "New record not saved" in prose(done.stdout)
