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
beside it hashing as stated (an older atlas without figure hashes gets a note); a sweep summary
(``sweep.json``, :mod:`jacolab.record.sweep`) when it passes its
schema and every run it lists as recorded has its record file under the sweep's output folder,
hashing as the summary states (an edited run record is named), and valid itself (an older
summary without hashes gets a note in :attr:`ValidationResult.notes`, not a problem).

How: each file type has a :class:`Validator`, a list of small named checks (each takes the
:class:`ValidationResult` being filled and returns the problems it found), run in order by
:func:`validate_file` until one finds a problem (the first check loads the file; what it loaded
is what the later checks read). :data:`VALIDATORS` lists them, the first that claims a path wins.
Owns what "valid" means for every file jacolab writes; may import ``record`` and below.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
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
from jacolab.record.sweep import SWEEP_FILE, SweepRun, SweepSummary, load_summary

VALIDATED_FILES = frozenset({RECORD_FILE, ATLAS_FILE, SWEEP_FILE})
"""The files ``jacolab validate`` looks for in folders (and ``golden/*.json``)."""

MAX_GOLDEN_PROBLEMS = 6
"""At most this many inconsistencies of a golden reference are named (the rest are counted)."""


@dataclass
class ValidationResult:
    """One file: the loaded record (if it validated) and every problem found."""

    path: Path
    loaded: LoadedRecord | None = None
    problems: list[str] = field(default_factory=list)
    golden: GoldenReference | None = None
    atlas: AtlasRecord | None = None
    sweep: SweepSummary | None = None
    notes: list[str] = field(default_factory=list)
    """What was not checked and why, for a file that is still valid (an older sweep summary
    without record hashes)."""
    validated: Mapping[Path, ValidationResult] = field(default_factory=dict, repr=False)
    """Records already validated in the same ``jacolab validate`` (resolved path -> result): a
    sweep summary reuses them for the records it lists instead of validating each again."""

    @property
    def ok(self) -> bool:
        """True when the file holds a valid record with intact artifacts, or a valid golden,
        atlas or sweep summary."""
        found = (self.loaded, self.golden, self.atlas, self.sweep)
        return any(x is not None for x in found) and not self.problems


Check = Callable[[ValidationResult], list[str]]
"""One named check: reads (or loads into) the result, returns the problems it found."""


@dataclass(frozen=True)
class Validator:
    """How one type of file is validated: which paths it claims, and its checks in order."""

    name: str
    claims: Callable[[Path], bool]
    checks: tuple[Check, ...]


# ---- shared ----------------------------------------------------------------------------------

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


def _loaded(result: ValidationResult) -> LoadedRecord:
    """The record a load check put into ``result`` (a later check runs only after one did)."""
    assert result.loaded is not None
    return result.loaded


# ---- records ---------------------------------------------------------------------------------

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


def check_record_loads(result: ValidationResult) -> list[str]:
    """Strict JSON, migrations, schema and consistency (:func:`~jacolab.record.io.load_one`)."""
    try:
        result.loaded = load_one(result.path)
    except RecordError as exc:
        return [str(exc)]
    return []


def check_record_artifacts(result: ValidationResult) -> list[str]:
    """Every artifact listed is inside the record folder and hashes as recorded."""
    return artifact_problems(_loaded(result))


# ---- golden references -------------------------------------------------------------------------

def check_golden_loads(result: ValidationResult) -> list[str]:
    """Strict JSON and the GoldenReference schema (:func:`~jacolab.record.golden.load_golden`)."""
    try:
        result.golden = load_golden(result.path)
    except RecordError as exc:
        return [str(exc)]
    return []


def check_golden_consistent(result: ValidationResult) -> list[str]:
    """Its summary, events and outcomes repeat its samples and whole-run statistics exactly."""
    assert result.golden is not None
    problems = golden_consistency_problems(result.golden)
    if not problems:
        return []
    more = len(problems) - MAX_GOLDEN_PROBLEMS
    return [f"{result.path} is inconsistent (hand-edited?): "
            + "; ".join(problems[:MAX_GOLDEN_PROBLEMS])
            + (f"; and {more} more" if more > 0 else "") + "."]


# ---- atlases -------------------------------------------------------------------------------------

def check_atlas_loads(result: ValidationResult) -> list[str]:
    """Schema and arrays: hash, names, shapes, dtypes (:func:`~jacolab.record.atlas.load_atlas`)."""
    try:
        result.atlas, _arrays = load_atlas(result.path)
    except OutputError as exc:
        return [str(exc)]
    return []


def check_atlas_figures(result: ValidationResult) -> list[str]:
    """Every figure the atlas lists is beside it and hashes as the atlas states; an older atlas
    without figure hashes gets a note, not a problem."""
    atlas = result.atlas
    assert atlas is not None
    folder = result.path.parent
    problems = [f"{result.path} states a hash for {name!r}, which is not one of the figures it "
                f"lists ({', '.join(atlas.artifacts) or 'none'})"
                for name in atlas.artifacts_sha256 if name not in atlas.artifacts]
    unhashed = 0
    for name in atlas.artifacts:
        problem = _listed_file_problem(folder, name, f"figure {name!r}", "the atlas folder")
        if problem is not None:
            problems.append(problem)
        elif (stated := atlas.artifacts_sha256.get(name)) is None:
            unhashed += 1
        elif (sha := file_sha256(folder / name)) != stated:
            problems.append(f"figure {name!r} ({folder / name}) was modified after the atlas was "
                            f"made: sha256 {sha[:12]}..., stated {stated[:12]}...")
    if unhashed and not problems:
        result.notes.append(
            f"{result.path}: no hashes recorded for {unhashed} listed figure(s) (an atlas written "
            "before atlases hashed their figures), so edits to them cannot be detected; each was "
            "checked to be present. Recompute the atlas to record them.")
    return problems


# ---- sweep summaries -----------------------------------------------------------------------------

def check_sweep_loads(result: ValidationResult) -> list[str]:
    """The sweep summary schema (:func:`~jacolab.record.sweep.load_summary`)."""
    try:
        result.sweep = load_summary(result.path)
    except OutputError as exc:
        return [str(exc)]
    return []


def _sweep_out(result: ValidationResult) -> Path:
    """The sweep's output folder (``<out>/sweeps/<name>/sweep.json``): what ``record`` paths
    are relative to."""
    return result.path.resolve().parent.parent.parent


def _listed_runs(result: ValidationResult) -> list[tuple[SweepRun, Path]]:
    """Every run the summary lists with a record, and that record's path."""
    assert result.sweep is not None
    out = _sweep_out(result)
    return [(run, out / run.record) for run in result.sweep.runs if run.record is not None]


def _run_name(run: SweepRun, target: Path) -> str:
    return f"run {run.index} ({run.status})'s record ({target})"


def check_sweep_records(result: ValidationResult) -> list[str]:
    """The record file of every run listed as recorded (``record`` is relative to the sweep's
    output folder, ``<out>/sweeps/<name>/sweep.json``)."""
    assert result.sweep is not None
    out = _sweep_out(result)
    found = (_listed_file_problem(out, run.record, f"run {run.index} ({run.status})'s record",
                                  "the sweep's output folder")
             for run in result.sweep.runs if run.record is not None)
    return [problem for problem in found if problem is not None]


def check_sweep_hashes(result: ValidationResult) -> list[str]:
    """Every listed record.json still hashes as the summary states (an edited run is named);
    a summary written before hashes were recorded gets a note, not a problem."""
    problems = []
    unhashed = 0
    for run, target in _listed_runs(result):
        if run.record_sha256 is None:
            unhashed += 1
        elif (sha := file_sha256(target)) != run.record_sha256:
            problems.append(f"{_run_name(run, target)} was modified after the sweep: sha256 "
                            f"{sha[:12]}..., listed {run.record_sha256[:12]}...")
    if unhashed:
        result.notes.append(
            f"{result.path}: no hashes recorded for {unhashed} listed record(s) (a summary "
            "written before sweeps hashed their records), so edits to them cannot be detected; "
            "each was still checked to be a valid record. Rerun the sweep to record them.")
    return problems


def check_sweep_listed_valid(result: ValidationResult) -> list[str]:
    """Every listed record is itself a valid record (schema, consistency, artifacts)."""
    problems = []
    for run, target in _listed_runs(result):
        listed = result.validated.get(target.resolve())
        if listed is None:
            listed = run_checks(ValidationResult(target), RECORD_CHECKS)
        if listed.problems:
            problems.append(f"{_run_name(run, target)} is not a valid record: "
                            + "; ".join(listed.problems))
    return problems


# ---- the driver ------------------------------------------------------------------------------

RECORD_CHECKS: tuple[Check, ...] = (check_record_loads, check_record_artifacts)
ATLAS_CHECKS: tuple[Check, ...] = (check_atlas_loads, check_atlas_figures)
SWEEP_CHECKS: tuple[Check, ...] = (check_sweep_loads, check_sweep_records, check_sweep_hashes,
                                   check_sweep_listed_valid)

VALIDATORS: tuple[Validator, ...] = (
    Validator("atlas", lambda path: path.name == ATLAS_FILE, ATLAS_CHECKS),
    Validator("sweep", lambda path: path.name == SWEEP_FILE, SWEEP_CHECKS),
    Validator("golden", is_golden_reference, (check_golden_loads, check_golden_consistent)),
    Validator("record", lambda path: True, RECORD_CHECKS),
)
"""Every file type ``jacolab validate`` knows, in the order they claim a path (record last)."""


def validator_for(path: Path) -> Validator:
    """The first of :data:`VALIDATORS` that claims ``path`` (a record when no other does)."""
    return next(v for v in VALIDATORS if v.claims(path))


def run_checks(result: ValidationResult, checks: Sequence[Check]) -> ValidationResult:
    """Run ``checks`` in order on ``result``, stopping after the first that finds a problem."""
    for check in checks:
        result.problems += check(result)
        if result.problems:
            break
    return result


def validate_file(path: Path) -> ValidationResult:
    """Validate one record, golden reference, atlas record or sweep summary."""
    return run_checks(ValidationResult(path), validator_for(path).checks)


def validate_atlas(path: Path) -> ValidationResult:
    """An atlas record: schema, arrays (hash, names, shapes, dtypes), listed figures present."""
    return run_checks(ValidationResult(path), ATLAS_CHECKS)


def validate_sweep(path: Path) -> ValidationResult:
    """A sweep summary: schema; every run it lists as recorded has its record file, hashing as
    listed, and that record is valid."""
    return run_checks(ValidationResult(path), SWEEP_CHECKS)


def validate_paths(paths: Sequence[str | Path]) -> list[ValidationResult]:
    """Validate every record file under ``paths`` (files or folders, searched recursively)."""
    files, missing = find_record_files(paths, names=VALIDATED_FILES)
    results = [ValidationResult(m.path, None, [m.message]) for m in missing]
    kinds = {p: validator_for(p) for p in files}
    records: dict[Path, ValidationResult] = {}  # the records, validated once
    by_file: dict[Path, ValidationResult] = {}
    for p in sorted(files, key=lambda f: kinds[f].name == "sweep"):  # sweeps last: they reuse
        by_file[p] = run_checks(ValidationResult(p, validated=records), kinds[p].checks)
        if kinds[p].name == "record":
            records[p.resolve()] = by_file[p]
    results += [by_file[p] for p in files]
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


def clean_staging(folders: Sequence[Path]) -> dict[Path, str]:
    """Remove the stale staging folders jacolab can prove it made (``jacolab validate
    --clean``, :func:`jacolab.record.staging.remove_staging`); ``{folder: why}`` of those kept."""
    from jacolab.record.staging import remove_staging

    kept = {}
    for folder in folders:
        why = remove_staging(folder)
        if why is not None:
            kept[folder] = why
    return kept


def validation_exit_code(results: Sequence[ValidationResult], stale: Sequence[Path],
                         cleaned: bool, kept: Mapping[Path, str] | None = None) -> int:
    """``jacolab validate``'s exit code: 0 when every file is valid and no stale staging folder
    is left (``cleaned``: they were removed, none ``kept``), else 2."""
    return 2 if any(not r.ok for r in results) or (stale and not cleaned) or kept else 0
