"""``jacolab validate``: every record found is checked against the schema and its artifacts.

A record is valid when it parses as strict JSON, migrates to the current schema version, passes
the pydantic schema and the consistency checks (:mod:`jacolab.record.consistency`), and every
artifact it lists (a plot) exists inside the record folder with the SHA-256 the record states: a
plot edited or deleted after the run is reported by name, and an artifact path leading outside
the record folder (``../../secret.txt``, ``/etc/passwd``) is refused without reading it. A compact
golden reference (:mod:`jacolab.record.golden`) is validated as a
:class:`~jacolab.record.golden.GoldenReference` (strict JSON, schema, ticks and sample lengths
consistent); whether it still reproduces is ``jacolab golden``'s job.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from jacolab.errors import RecordError
from jacolab.files import file_sha256, is_inside
from jacolab.record.discover import find_record_files
from jacolab.record.golden import GoldenReference, is_golden_reference, load_golden
from jacolab.record.io import LoadedRecord, load_one, stale_partials


@dataclass
class ValidationResult:
    """One file: the loaded record (if it validated) and every problem found."""

    path: Path
    loaded: LoadedRecord | None = None
    problems: list[str] = field(default_factory=list)
    golden: GoldenReference | None = None

    @property
    def ok(self) -> bool:
        """True when the file holds a valid record with intact artifacts, or a valid golden."""
        return (self.loaded is not None or self.golden is not None) and not self.problems


def artifact_problems(loaded: LoadedRecord) -> list[str]:
    """Artifacts of ``loaded`` that are missing, or whose bytes no longer hash as recorded."""
    folder = loaded.path.parent
    problems = []
    for a in loaded.record.artifacts:
        target = folder / a.path
        if Path(a.path).is_absolute() or not is_inside(folder, target):
            problems.append(f"artifact {a.name!r} has the path {a.path!r}, which leads outside "
                            f"the record folder {folder}; refused (not read, not hashed)")
        elif not target.is_file():
            problems.append(f"artifact {a.name!r} ({target}) is missing: deleted or moved "
                            "after the run")
        elif (sha := file_sha256(target)) != a.sha256:
            problems.append(f"artifact {a.name!r} ({target}) was modified after the run: "
                            f"sha256 {sha[:12]}..., recorded {a.sha256[:12]}...")
    return problems


def validate_file(path: Path) -> ValidationResult:
    """Validate one record file."""
    result = ValidationResult(path)
    if is_golden_reference(path):
        try:
            result.golden = load_golden(path)
        except RecordError as exc:
            result.problems.append(str(exc))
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
    files, missing = find_record_files(paths)
    results = [ValidationResult(m.path, None, [m.message]) for m in missing]
    results += [validate_file(p) for p in files]
    if not files and not missing:
        shown = ", ".join(str(p) for p in paths)
        results.append(ValidationResult(Path(shown), None, [
            f"No record files under {shown} (looked for record.json and golden/*.json)."]))
    return results


def stale_staging(paths: Sequence[str | Path]) -> list[Path]:
    """Staging folders (``.<id>.<pid>.partial``) under the folders in ``paths`` whose process is
    gone: what a killed (SIGKILL) save leaves. ``jacolab validate --clean`` removes them."""
    found: list[Path] = []
    for raw in paths:
        found += stale_partials(Path(raw))
    return found
