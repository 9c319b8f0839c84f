"""Issue 18 item 13: a servo record says which command each figure belongs to: the crossing
table's demand and "over limit" are an undamped J^+ command's, the outcome's peak ratios the
chosen controller's; the record's metric definitions say so too."""

from __future__ import annotations

import io

import pytest
from rich.console import Console

from jacolab.report.fit import print_fitted
from jacolab.report.run_summary import crossings_table
from jacolab.report.servo_table import servo_outcome_table
from tests.servo.runs import ur5_shipped_1_6s
from tests.text import prose


@pytest.fixture(scope="module")
def servo():
    return ur5_shipped_1_6s()  # lab-ur5-servo as shipped, 1.6 s (shared with tests/servo)


def _text(table) -> str:
    console = Console(file=io.StringIO(), width=200)
    print_fitted(console, table)
    return prose(console.file.getvalue())  # type: ignore[attr-defined]


def test_the_crossing_table_names_the_undamped_command(servo) -> None:
    assert any(e.saturated for e in servo.events)  # the undamped demand is over a limit
    text = _text(crossings_table(servo))
    assert "undamped J^+ command" in text and "not the dls-adaptive controller's" in text
    assert "J+ demand over limit" in text


def test_the_outcome_table_names_the_controller(servo) -> None:
    assert servo.servo.outcome.peak_command_ratio < 1.0  # the controller stays under its limits
    text = _text(servo_outcome_table([servo]))
    assert "closed-loop outcome of the dls-adaptive controller" in text
    assert "peak qd/limit measured (this controller)" in text
    assert "peak qd/limit commanded (this controller, before the clamp)" in text


def test_the_metric_definitions_say_whose_command_each_figure_is(servo) -> None:
    defs = {d.name: d.definition for d in servo.metrics.definitions}
    whose = defs["demand and saturated: whose command"]
    assert "undamped pseudo-inverse command" in whose
    assert "not a command any controller sent" in whose
    assert "servo.outcome.peak_command_ratio" in whose
    peaks = defs["peak_joint_speed_ratio / peak_command_ratio"]
    assert "servo.controller" in peaks and "undamped" in peaks
