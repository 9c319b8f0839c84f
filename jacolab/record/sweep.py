"""The sweep summary (``jacolab sweep``): every run of a grid, its config hash and its outcome.

A summary is not an evidence record: it indexes records (each run is one record as usual, under
``<out>/<lab>/<record_id>/``) and is rewritten atomically as runs finish, so an interrupted sweep
leaves a valid summary of the runs done so far. Strict JSON, validated on write and read.
"""

from __future__ import annotations

from datetime import datetime
from pathlib import Path
from typing import Literal

from pydantic import Field, ValidationError

from jacolab.base import StrictModel
from jacolab.errors import OutputError, RecordError
from jacolab.files import atomic_write

SWEEP_FILE = "sweep.json"
GridValue = float | int | str


class FirstCrossing(StrictModel):
    """Where the sigma_min of one kind first fell below one threshold (null: never)."""

    kind: Literal["full", "position"]
    threshold: float
    first_down_elbow_deg: float | None
    first_down_tick: int | None
    first_down_elbow_deg_interpolated: float | None = Field(
        None, description="The same crossing's sub-tick elbow angle (deg): sigma_min linear "
        "between its two ticks (the record's outcome of the same name); null in older summaries.")


class KindMinimum(StrictModel):
    """The smallest sigma_min of one kind over a run, sampled and refined (the record's
    ``summary[]``), with what the summary figure needs to draw and label it."""

    sigma_min: float = Field(description="Sampled minimum (ticks only; min_sigma_min).")
    elbow_deg: float = Field(description="Elbow angle at the sampled minimum's tick (deg).")
    rank: int = Field(description="Smallest numerical rank over the ticks (min_rank).")
    full_rank: int = Field(description="min(m, n): the rank of a non-singular Jacobian.")
    refined_sigma_min: float | None = Field(
        None, description="The refined minimum between ticks (summary[].refined.sigma_min, <= "
        "the sampled one); null when the record has none.")
    refined_elbow_deg: float | None = Field(None, description="Where it occurs (deg).")
    refined_rank: int | None = Field(None, description="Numerical rank there.")
    sigma_unit: str = Field(description="Unit of sigma for this kind's rows, e.g. 'm/s per "
                            "rad/s of joint speed' (mixed for the full 6xN).")


class SweepRun(StrictModel):
    """One point of the grid."""

    index: int = Field(description="Position in the grid's expansion order (first key slowest).")
    params: dict[str, GridValue] = Field(description="The swept keys' values at this point.")
    config_sha256: str = Field(description="SHA-256 of the resolved spec's canonical JSON.")
    status: Literal["ran", "skipped", "failed"] = Field(
        description="ran: recorded now; skipped: its record already existed (resume); failed."
    )
    record: str | None = Field(description="record.json path relative to the sweep's --out.")
    record_sha256: str | None = Field(
        None, description="SHA-256 of that record.json's bytes when the summary was written "
        "(`jacolab validate` recomputes it); null for a failed run and in older summaries.")
    min_sigma_min: dict[str, float] = Field(default_factory=dict,
                                            description="Minimum sigma_min over the run per kind.")
    crossings: list[FirstCrossing] = Field(default_factory=list)
    minima: dict[str, KindMinimum] = Field(
        default_factory=dict, description="Per kind: sampled and refined minimum of sigma_min, "
        "the rank there and the unit (the summary figure's minimum panel); empty in older "
        "summaries.")
    error: str | None = None


class SweepSummary(StrictModel):
    """A grid of lab runs and what each gave."""

    lab: str
    grid: dict[str, list[GridValue]]
    grid_sha256: str = Field(description="SHA-256 of the lab name and the grid (summary folder).")
    created_at: datetime
    engine: str = Field(description="local (processes) or dask (scheduler address).")
    workers: int
    wall_s: float
    runs: list[SweepRun]

    @property
    def counts(self) -> dict[str, int]:
        """Number of runs per status."""
        out = {"ran": 0, "skipped": 0, "failed": 0}
        for run in self.runs:
            out[run.status] += 1
        return out


def save_summary(summary: SweepSummary, path: Path) -> Path:
    """Validate and write ``summary`` to ``path`` atomically (a summary may be rewritten)."""
    text = SweepSummary.model_validate(summary.model_dump()).model_dump_json(indent=1)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        with atomic_write(path) as tmp:
            tmp.write_text(text + "\n", encoding="utf-8")
    except OSError as exc:
        raise OutputError(f"Cannot write the sweep summary {path}: {exc.strerror}.") from None
    return path


def load_summary(path: Path) -> SweepSummary:
    """Read and validate a sweep summary: a regular file of at most
    :data:`~jacolab.record.io.MAX_RECORD_BYTES`, strict JSON (no NaN, no Infinity) nested at
    most :data:`~jacolab.record.io.MAX_JSON_DEPTH` deep, then the schema."""
    from jacolab.record.io import load_json, read_record_text

    try:
        file, text = read_record_text(path)
        data = load_json(text, str(file))
        return SweepSummary.model_validate(data)
    except (RecordError, ValidationError) as exc:
        raise OutputError(f"{path} is not a valid sweep summary: {exc}") from None
