"""``jacolab sweep``: run a grid of lab runs on workers; records and a summary written here.

The unit of work is :func:`record_of`, a pure function from a resolved spec to an
EvidenceRecord (the run depends only on the spec), shipped to local processes or Dask workers.
Without per-run plots the workers run :func:`record_json_of` instead: the worker serialises the
record itself (``to_json``, the bytes ``save_record`` would write) and sends back those bytes,
their SHA-256 and the few fields the summary lists (:class:`RunResult`), so the serialisation
runs on the workers, in parallel, and the client neither unpickles an EvidenceRecord nor
re-serialises it: it writes the bytes (``save_record_json``: the same staging folder, fsync,
atomic rename, never over an existing record) and checks that the file on disk has the hash the
worker computed before it lists the run. With ``--plots`` the client draws each record's figures,
so the workers send the record itself (``record_of``) and the client saves it with
``save_record``. The client keeps the summary (``<out>/sweeps/<lab>-<grid hash>/sweep.json``) up
to date after every run, and at the end draws the summary plot beside it. Resume: a point whose
config hash matches a record already under ``<out>/<lab>/`` is skipped and listed with that
record.
"""

from __future__ import annotations

import hashlib
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, Literal

from jacolab.errors import OutputError
from jacolab.files import file_sha256
from jacolab.record.io import ArtifactWriter, save_record, save_record_json, to_json
from jacolab.record.models import EvidenceRecord
from jacolab.record.sweep import (
    SWEEP_FILE,
    FirstCrossing,
    GridValue,
    KindMinimum,
    SweepRun,
    SweepSummary,
    save_summary,
)
from jacolab.scale.engines import dask_client, engine_name, engine_workers, run_tasks
from jacolab.scale.grid import GridPoint, existing_records, grid_hash, resolve_grid
from jacolab.spec.lab import LabSpec

Progress = Callable[[int, int, SweepRun], None]
PLOT_FILE = "sweep.png"


def record_of(spec: LabSpec) -> EvidenceRecord:
    """Run one resolved spec and return its record, unsaved (the workers' unit of work)."""
    from jacolab.run.lab import run_lab

    return run_lab(spec, out=None, command=f"jacolab sweep {spec.name} (one grid point)")


@dataclass(frozen=True)
class RunResult:
    """One finished run as a worker sends it back (:func:`record_json_of`): the record's JSON,
    where it goes, and what the summary lists of it.

    ``data`` is ``to_json(record).encode("utf-8")``, the exact bytes :func:`save_record` writes
    for a record without artifacts; ``sha256`` is the SHA-256 of ``data`` (hex), which the
    client compares with the file it wrote. ``outcome`` holds the :class:`SweepRun` fields
    taken from the record (:func:`_outcome`: ``min_sigma_min``, ``crossings``, ``minima``) as
    plain data, validated into the summary's models by the client."""

    lab: str
    record_id: str
    n_ticks: int
    data: bytes
    sha256: str
    outcome: dict[str, Any]


def record_json_of(spec: LabSpec) -> RunResult:
    """Run one resolved spec (:func:`record_of`) and return its record serialised, with its
    hash and summary fields (:class:`RunResult`): the workers' unit of work without per-run
    plots. Serialising a lab-ur5 record (1.9 MB of JSON) costs about 7 ms of CPU here instead
    of unpickling (6 to 26 ms measured) and serialising it again on the client."""
    record = record_of(spec)
    data = to_json(record).encode("utf-8")
    return RunResult(lab=record.lab, record_id=record.record_id, n_ticks=len(record.traces.t_s),
                     data=data, sha256=hashlib.sha256(data).hexdigest(),
                     outcome=_outcome(record))


def summary_folder(out: Path, lab: str, grid: Mapping[str, Sequence[GridValue]],
                   name: str | None = None) -> Path:
    """Where a sweep's summary and plot go: ``<out>/sweeps/<name>-<first 12 of grid hash>``.

    ``name`` is the lab's name (default ``lab``): for a lab given as a file path
    (``./my-lab.toml``) its file stem, while the hash is of ``lab`` as given, so two files of
    the same name in different folders keep apart."""
    return Path(out) / "sweeps" / f"{name or lab}-{grid_hash(lab, grid)[:12]}"


Status = Literal["ran", "skipped", "failed"]


@dataclass
class SweepState:
    """Where a sweep stands, kept up to date by :func:`run_grid` as points finish, so a caller
    can say exactly what an interrupted sweep left: ``runs`` (finished points, by grid index)
    out of ``total``, their records under ``records`` and the summary so far at ``summary``
    (written after every run; absent while no run has finished in this invocation)."""

    total: int = 0
    records: Path | None = None
    summary: Path | None = None
    runs: dict[int, SweepRun] = field(default_factory=dict)

    def count(self, status: Status) -> int:
        """Finished points with ``status`` (ran, skipped: already recorded, failed)."""
        return sum(1 for r in self.runs.values() if r.status == status)


def _run_entry(point: GridPoint, status: Status, outcome: Mapping[str, Any] | None,
               path: str | None, error: str | None = None,
               record_sha256: str | None = None) -> SweepRun:
    return SweepRun(index=point.index, params=point.params, config_sha256=point.config_sha256,
                    status=status, record=path, record_sha256=record_sha256,
                    error=error, **(outcome or {}))


def _outcome(record: EvidenceRecord) -> dict[str, Any]:
    """The :class:`SweepRun` fields read from a record (plain data): each kind's minimum
    sigma_min, each threshold's first crossing, each kind's sampled and refined minimum."""
    crossings = [FirstCrossing(kind=o.kind, threshold=o.threshold,
                               first_down_elbow_deg=o.first_down_elbow_deg,
                               first_down_tick=o.first_down_tick,
                               first_down_elbow_deg_interpolated=(
                                   o.first_down_elbow_deg_interpolated)).model_dump()
                 for o in record.outcomes]
    return {"min_sigma_min": {s.kind: s.min_sigma_min for s in record.summary},
            "crossings": crossings,
            "minima": {k: m.model_dump() for k, m in _minima(record).items()}}


def _minima(record: EvidenceRecord) -> dict[str, KindMinimum]:
    """Per kind: the record's sampled and refined minimum of sigma_min, rank and unit."""
    from jacolab.record.units import sigma_unit  # the run figures' rule

    out: dict[str, KindMinimum] = {}
    for s in record.summary:
        trace = record.traces.kinds[s.kind]
        ref = s.refined
        out[s.kind] = KindMinimum(
            sigma_min=s.min_sigma_min, elbow_deg=record.traces.elbow_deg[s.min_sigma_min_tick],
            rank=s.min_rank, full_rank=len(trace.sigma[0]),
            refined_sigma_min=ref.sigma_min if ref else None,
            refined_elbow_deg=ref.elbow_deg if ref else None,
            refined_rank=ref.rank if ref else None, sigma_unit=sigma_unit(record, [s.kind]))
    return out


def _skipped_entry(point: GridPoint, out: Path, path: str) -> SweepRun:
    """A resumed point: its outcome read back from the record already on disk."""
    from jacolab.record.io import load_record

    try:
        record = load_record(Path(out) / path)
    except Exception:  # an unreadable record is listed without its outcome
        record = None
    try:
        sha = file_sha256(Path(out) / path)
    except OSError:  # listed without its hash; validate then names it as missing
        sha = None
    return _run_entry(point, "skipped", _outcome(record) if record else None, path,
                      record_sha256=sha)


def run_grid(
    lab: str,
    grid: Mapping[str, Sequence[GridValue]],
    *,
    out: Path,
    workers: int | None = None,
    scheduler: str | Any | None = None,
    progress: Progress | None = None,
    write_artifacts: ArtifactWriter | None = None,
    write_plot: Callable[[SweepSummary, Path], Path] | None = None,
    state: SweepState | None = None,
    submitted: Callable[[], None] | None = None,
) -> tuple[SweepSummary, Path]:
    """Run every point of ``grid`` on lab ``lab``; return the summary and its path.

    ``workers`` local processes (default: the core count) unless ``scheduler`` (a Dask address
    or ``distributed.Client``) is given. ``progress(done, total, entry)`` is called after each
    point (skipped ones first). ``write_artifacts`` writes each record's plots (on the client);
    ``write_plot(summary, path)`` draws the summary plot. ``state``, when given, is kept up to
    date as points finish (what an interrupted sweep reports). ``submitted()`` is called once
    the runs are handed to the workers (not at all when every point is already recorded): the
    moment this process starts waiting, when other work of its own costs no start-up time.
    """
    points = resolve_grid(lab, grid)  # bad input fails before any connection is made
    if isinstance(scheduler, str):  # one client for the whole sweep, so the summary can count
        client = dask_client(scheduler)  # the cluster's workers
        try:
            return _run_points(lab, grid, points, out, workers, client, progress,
                               write_artifacts, write_plot, state, submitted)
        finally:
            client.close()
    return _run_points(lab, grid, points, out, workers, scheduler, progress, write_artifacts,
                       write_plot, state, submitted)


def _run_points(
    lab: str,
    grid: Mapping[str, Sequence[GridValue]],
    points: list[GridPoint],
    out: Path,
    workers: int | None,
    scheduler: Any | None,
    progress: Progress | None,
    write_artifacts: ArtifactWriter | None,
    write_plot: Callable[[SweepSummary, Path], Path] | None,
    state: SweepState | None = None,
    submitted: Callable[[], None] | None = None,
) -> tuple[SweepSummary, Path]:
    started = time.perf_counter()
    created = datetime.now(UTC)
    out = Path(out)
    folder = summary_folder(out, lab, grid, points[0].spec.name if points else None)
    path = folder / SWEEP_FILE
    have = existing_records(out, points[0].spec.name) if points else {}
    state = state if state is not None else SweepState()
    state.total = len(points)
    state.records = out / points[0].spec.name if points else out
    entries = state.runs
    todo: list[GridPoint] = []
    for point in points:
        if point.config_sha256 in have:
            entries[point.index] = _skipped_entry(point, out, have[point.config_sha256])
            if progress:
                progress(len(entries), len(points), entries[point.index])
        else:
            todo.append(point)

    def summary() -> SweepSummary:
        return SweepSummary(
            lab=lab, grid={k: list(v) for k, v in grid.items()},
            grid_sha256=grid_hash(lab, grid), created_at=created,
            engine=engine_name(scheduler), workers=engine_workers(scheduler, workers),
            wall_s=time.perf_counter() - started,
            runs=[entries[i] for i in sorted(entries)],
        )

    work = record_of if write_artifacts is not None else record_json_of
    tasks = run_tasks(work, [p.spec for p in todo], workers=workers, scheduler=scheduler,
                      submitted=submitted)
    try:
        _collect(tasks, todo, entries, out, path, summary, state, progress, len(points),
                 write_artifacts)
    finally:  # an interrupt stops the workers now, not when the generator is collected
        close = getattr(tasks, "close", None)
        if close is not None:
            close()
    final = summary()
    save_summary(final, path)
    if write_plot is not None:
        write_plot(final, folder / PLOT_FILE)
    return final, path


def _collect(tasks: Any, todo: list[GridPoint], entries: dict[int, SweepRun], out: Path,
             path: Path, summary: Callable[[], SweepSummary], state: SweepState,
             progress: Progress | None, total: int,
             write_artifacts: ArtifactWriter | None) -> None:
    """Save each finished point's record and the summary so far, as the tasks complete."""
    for i, result, error in tasks:
        point = todo[i]
        if error is not None or result is None:
            entries[point.index] = _run_entry(point, "failed", None, None, error)
        else:
            entries[point.index] = _saved_entry(point, result, out, write_artifacts)
        save_summary(summary(), path)
        state.summary = path
        if progress:
            progress(len(entries), total, entries[point.index])


def _saved_entry(point: GridPoint, result: RunResult | EvidenceRecord, out: Path,
                 write_artifacts: ArtifactWriter | None) -> SweepRun:
    """Save one finished run (a worker's :class:`RunResult`, or with per-run plots the record
    itself) and return its summary entry, with the SHA-256 of the record.json written."""
    if isinstance(result, RunResult):
        json_path = save_record_json(result.data, out, result.lab, result.record_id,
                                     result.n_ticks)
        sha = file_sha256(json_path)
        if sha != result.sha256:  # what is on disk is not what the worker serialised
            raise OutputError(
                f"{json_path} was written but its SHA-256 {sha} is not that of the record the "
                f"worker sent ({result.sha256}): the disk or the transfer changed it. Check the "
                f"disk, then run `jacolab validate {json_path}` or delete that folder and run "
                "the sweep again (runs already recorded are skipped).")
        outcome = result.outcome
    else:
        json_path = save_record(result, out, write_artifacts)
        sha = file_sha256(json_path)
        outcome = _outcome(result)
    return _run_entry(point, "ran", outcome, str(json_path.relative_to(out)),
                      record_sha256=sha)
