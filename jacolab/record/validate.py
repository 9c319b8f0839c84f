"""``jacolab validate``: every record found is checked against the schema and its artifacts.

A record is valid when it parses as strict JSON, migrates to the current schema version, passes
the pydantic schema and the consistency checks (:mod:`jacolab.record.consistency`), and every
artifact it lists (a plot) exists inside the record folder with the SHA-256 the record states: a
plot edited or deleted after the run is reported by name, and an artifact path leading outside
the record folder (``../../secret.txt``, ``/etc/passwd``) is refused without reading it. A compact
golden reference (:mod:`jacolab.record.golden`) is validated as a
:class:`~jacolab.record.golden.GoldenReference` (strict JSON, schema, ticks and sample lengths
consistent) and by :mod:`jacolab.record.golden_consistency` (its summary, events and outcomes
repeat its stored samples and whole-run statistics exactly); whether it still reproduces is
``jacolab golden``'s job. An atlas record
(``atlas.json``, :mod:`jacolab.record.atlas`) is valid when it passes its schema and its arrays
file hashes as stated, with the names, shapes and dtypes it lists, and every figure it lists is
beside it; a sweep summary (``sweep.json``, :mod:`jacolab.record.sweep`) when it passes its
schema and every run it lists as recorded has its record file under the sweep's output folder.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from jacolab.errors import OutputError, RecordError
from jacolab.files import file_sha256, is_inside
from jacolab.record.atlas import ATLAS_FILE, AtlasRecord, load_atlas
from jacolab.record.discover import find_record_files
from jacolab.record.golden import GoldenReference, is_golden_reference, load_golden
from jacolab.record.golden_consistency import golden_consistency_problems
from jacolab.record.io import LoadedRecord, load_one, stale_partials
from jacolab.record.models import RECORD_FILE
from jacolab.record.sweep import SWEEP_FILE, SweepSummary, load_summary

VALIDATED_FILES = frozenset({RECORD_FILE, ATLAS_FILE, SWEEP_FILE})
"""The files ``jacolab validate`` looks for in folders (and ``golden/*.json``)."""


@dataclass
class ValidationResult:
    """One file: the loaded record (if it validated) and every problem found."""

    path: Path
    loaded: LoadedRecord | None = None
    problems: list[str] = field(default_factory=list)
    golden: GoldenReference | None = None
    atlas: AtlasRecord | None = None
    sweep: SweepSummary | None = None

    @property
    def ok(self) -> bool:
        """True when the file holds a valid record with intact artifacts, or a valid golden,
        atlas or sweep summary."""
        found = (self.loaded, self.golden, self.atlas, self.sweep)
        return any(x is not None for x in found) and not self.problems


def _listed_file_problem(folder: Path, listed: str, what: str, where: str) -> str | None:
    """Why the file a record lists (``listed``, relative to ``folder``) is unusable, or None:
    a path leading outside ``folder`` (absolute, or through ``..``) is refused without being
    read; a missing file is named. ``what`` names the entry, ``where`` the folder, in words."""
    target = folder / listed
    if Path(listed).is_absolute() or not is_inside(folder, target):
        return (f"{what} has the path {listed!r}, which leads outside {where} {folder}; "
                "refused (not read, not hashed)")
    if not target.is_file():
        return f"{what} ({target}) is missing"
    return None


def artifact_problems(loaded: LoadedRecord) -> list[str]:
    """Artifacts of ``loaded`` that are missing, or whose bytes no longer hash as recorded."""
    folder = loaded.path.parent
    problems = []
    for a in loaded.record.artifacts:
        target = folder / a.path
        problem = _listed_file_problem(folder, a.path, f"artifact {a.name!r}", "the record folder")
        if problem is not None:
            problems.append(problem + (": deleted or moved after the run"
                                       if problem.endswith("missing") else ""))
        elif (sha := file_sha256(target)) != a.sha256:
            problems.append(f"artifact {a.name!r} ({target}) was modified after the run: "
                            f"sha256 {sha[:12]}..., recorded {a.sha256[:12]}...")
    return problems


def validate_atlas(path: Path) -> ValidationResult:
    """An atlas record: schema, arrays (hash, names, shapes, dtypes), listed figures present."""
    result = ValidationResult(path)
    try:
        result.atlas, _arrays = load_atlas(path)
    except OutputError as exc:
        result.problems.append(str(exc))
        return result
    for name in result.atlas.artifacts:
        problem = _listed_file_problem(path.parent, name, f"figure {name!r}", "the atlas folder")
        if problem is not None:
            result.problems.append(problem)
    return result


def validate_sweep(path: Path) -> ValidationResult:
    """A sweep summary: schema, and the record file of every run it lists as recorded
    (``record`` is relative to the sweep's output folder, ``<out>/sweeps/<name>/sweep.json``)."""
    result = ValidationResult(path)
    try:
        result.sweep = load_summary(path)
    except OutputError as exc:
        result.problems.append(str(exc))
        return result
    out = path.resolve().parent.parent.parent
    for run in result.sweep.runs:
        if run.record is not None:
            problem = _listed_file_problem(out, run.record, f"run {run.index} ({run.status})'s "
                                           "record", "the sweep's output folder")
            if problem is not None:
                result.problems.append(problem)
    return result


def validate_file(path: Path) -> ValidationResult:
    """Validate one record, golden reference, atlas record or sweep summary."""
    if path.name == ATLAS_FILE:
        return validate_atlas(path)
    if path.name == SWEEP_FILE:
        return validate_sweep(path)
    result = ValidationResult(path)
    if is_golden_reference(path):
        try:
            result.golden = load_golden(path)
        except RecordError as exc:
            result.problems.append(str(exc))
            return result
        problems = golden_consistency_problems(result.golden)
        if problems:
            result.problems.append(
                f"{path} is inconsistent (hand-edited?): " + "; ".join(problems[:6])
                + (f"; and {len(problems) - 6} more" if len(problems) > 6 else "") + ".")
        return result
    try:
        result.loaded = load_one(path)
    except RecordError as exc:
        result.problems.append(str(exc))
        return result
    result.problems += artifact_problems(result.loaded)
    return result


def validate_paths(paths: Sequence[str | Path]) -> list[ValidationResult]:
    """Validate every record file under ``paths`` (files or folders, searched recursively)."""
    files, missing = find_record_files(paths, names=VALIDATED_FILES)
    results = [ValidationResult(m.path, None, [m.message]) for m in missing]
    results += [validate_file(p) for p in files]
    if not files and not missing:
        shown = ", ".join(str(p) for p in paths)
        results.append(ValidationResult(Path(shown), None, [
            f"No record files under {shown} (looked for record.json, atlas.json, sweep.json and "
            "golden/*.json)."]))
    return results


def stale_staging(paths: Sequence[str | Path]) -> list[Path]:
    """Staging folders (``.<id>.<pid>.partial``) under the folders in ``paths`` whose process is
    gone: what a killed (SIGKILL) save leaves. ``jacolab validate --clean`` removes them."""
    found: list[Path] = []
    for raw in paths:
        found += stale_partials(Path(raw))
    return found
