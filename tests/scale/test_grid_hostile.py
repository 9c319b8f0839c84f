"""Sweep grids and atlas chunks at the input boundary: a grid too big to run is refused with the
override named, an empty one is refused, a negative chunk size is refused (never a silent
default)."""

from __future__ import annotations

import pytest

from jacolab.cli.app import app
from jacolab.errors import SpecError
from jacolab.scale.grid import DEFAULT_MAX_RUNS, parse_grid
from tests.run.cli_runner import CliRunner
from tests.text import prose


def test_a_million_runs_is_refused_before_any_value_is_made() -> None:
    with pytest.raises(SpecError,
                       match=rf"1,000,000 runs, above the cap of {DEFAULT_MAX_RUNS:,}.*--max-runs"):
        parse_grid(["seed=0:1000000"])
    with pytest.raises(SpecError, match="above the cap"):
        parse_grid(["seed=0:1000000000000000000"])  # would not fit in memory as a list


def test_the_product_of_keys_is_capped_and_the_cap_can_be_raised() -> None:
    with pytest.raises(SpecError, match=r"seed \(100\) x elbow_to_deg \(20\)"):
        parse_grid(["seed=0:100", "elbow_to_deg=0:20"])
    grid = parse_grid(["seed=0:100", "elbow_to_deg=0:20"], max_runs=2000)
    assert len(grid["seed"]) * len(grid["elbow_to_deg"]) == 2000 > DEFAULT_MAX_RUNS


def test_a_grid_value_with_braces_is_named_not_formatted() -> None:
    """A value is user text: ``{0}`` in it once raised IndexError from ``str.format`` on the
    message naming where the value came from."""
    from jacolab.scale.grid import resolve_grid

    with pytest.raises(SpecError, match=r"from --grid profile at grid point profile=cos\{0\}ine"):
        resolve_grid("lab-planar", parse_grid(["profile=cos{0}ine,linear"]))


def test_an_empty_grid_is_refused() -> None:
    with pytest.raises(SpecError, match="lists no values"):
        parse_grid(["seed=,"])


def test_the_cli_names_the_override() -> None:
    result = CliRunner().invoke(app, ["sweep", "lab-planar", "--grid", "seed=0:1000000"])
    assert result.exit_code == 2
    assert "--max-runs 1000000" in prose(result.output)
    result = CliRunner().invoke(app, ["sweep", "lab-planar", "--grid", "seed=0:3",
                                      "--max-runs", "0"])
    assert result.exit_code == 2 and "--max-runs 0 is not allowed" in prose(result.output)


@pytest.mark.parametrize("chunk", ["-5", "0"])
def test_a_chunk_size_below_one_is_refused(chunk: str, tmp_path) -> None:
    result = CliRunner().invoke(app, ["atlas", "planar", "--joints", "j1,j2", "--grid", "8",
                                      "--chunk", chunk, "--out", str(tmp_path)])
    assert result.exit_code == 2, result.output
    assert f"--chunk {chunk} is not allowed" in prose(result.output)
    assert not any(tmp_path.iterdir())
