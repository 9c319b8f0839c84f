"""``jacolab validate`` rejects a golden reference whose whole-run figures contradict its own
stored samples and statistics, naming the field; an unedited copy validates.

Every test edits a copy (in tmp) of the shipped ``records/golden/lab-ur5.json``.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from jacolab._data import golden_dir
from jacolab.cli.app import app
from jacolab.record.golden import load_golden
from jacolab.record.golden_consistency import golden_consistency_problems
from tests.text import prose

runner = CliRunner()
SHIPPED = golden_dir() / "lab-ur5.json"


def _copy(tmp_path: Path, edit: Callable[[dict[str, Any]], None] | None = None) -> Path:
    data = json.loads(SHIPPED.read_text())
    if edit is not None:
        edit(data)
    path = tmp_path / "lab-ur5.json"
    path.write_text(json.dumps(data))
    return path


def _validate(path: Path) -> tuple[int, str]:
    result = runner.invoke(app, ["validate", str(path)])
    print(result.output)
    assert "Traceback" not in result.output
    return result.exit_code, prose(result.output)


def _summary(data: dict[str, Any], kind: str) -> dict[str, Any]:
    return next(s for s in data["summary"] if s["kind"] == kind)


def test_every_shipped_golden_is_consistent() -> None:
    for path in sorted(golden_dir().glob("*.json")):
        assert golden_consistency_problems(load_golden(path)) == [], path.name


def test_an_unedited_copy_validates(tmp_path: Path) -> None:
    code, text = _validate(_copy(tmp_path))
    assert code == 0 and "1 valid, 0 invalid" in text


def _scale(kind: str, field: str, factor: float) -> Callable[[dict[str, Any]], None]:
    def edit(data: dict[str, Any]) -> None:
        _summary(data, kind)[field] *= factor
    return edit


def _whole_run_min(data: dict[str, Any]) -> None:
    data["whole_run"]["traces.kinds.position.sigma_min"]["min"][0] *= 1.01


def _event_sigma(data: dict[str, Any]) -> None:
    data["events"][0]["sigma_min"] *= 1.01


def _outcome_elbow(data: dict[str, Any]) -> None:
    o = next(o for o in data["outcomes"] if o["first_down_tick"] is not None)
    o["first_down_elbow_deg"] += 0.5


def _rank(data: dict[str, Any]) -> None:
    _summary(data, "full")["min_rank"] = 4


def _unstored_tick(data: dict[str, Any]) -> None:
    s = _summary(data, "position")
    s["min_w_tick"] = next(t for t in range(data["n_ticks"]) if t not in data["ticks"])


def _kappa_unbounded(data: dict[str, Any]) -> None:
    _summary(data, "position")["max_kappa"] = None


@pytest.mark.parametrize(("edit", "field"), [
    (_scale("position", "min_sigma_min", 1.01), "summary[position].min_sigma_min"),
    (_scale("full", "min_sigma_min", 2.0), "summary[full].min_sigma_min"),
    (_scale("position", "min_w", 1.01), "summary[position].min_w"),
    (_scale("position", "max_kappa", 1.01), "summary[position].max_kappa"),
    (_kappa_unbounded, "summary[position].max_kappa"),
    (_rank, "summary[full].min_rank"),
    (_whole_run_min, "whole_run['traces.kinds.position.sigma_min'].min"),
    (_unstored_tick, "summary[position].min_w_tick"),
    (_event_sigma, "events[0].sigma_min"),
    (_outcome_elbow, "first_down_elbow_deg"),
], ids=["sigma_min", "sigma_min-at-rank-loss", "w", "kappa", "kappa-null", "rank", "whole-run",
        "unstored-tick", "event", "outcome"])
def test_a_contradiction_is_rejected_naming_the_field(
    tmp_path: Path, edit: Callable[[dict[str, Any]], None], field: str
) -> None:
    code, text = _validate(_copy(tmp_path, edit))
    assert code == 2 and "inconsistent" in text and field in text
