"""Find record files under paths and load them, keeping invalid ones as reports, not crashes.

A folder is searched recursively for ``record.json`` files and for ``*.json`` files inside any
folder named ``golden`` (committed golden references, or records kept there); hidden entries
(e.g. the ``.partial`` staging folders of an interrupted save) are skipped. A file named
explicitly is always taken.
Loading is strict: JSON without NaN/Infinity, migrated to the current schema, validated, and
checked for internal consistency (:mod:`jacolab.record.consistency`). A JSON error names the
field it happened in, so a truncated file says where it was cut. A compact golden reference
(:mod:`jacolab.record.golden`, told apart by its first bytes) is not a record: :func:`load_many`
sets it aside with a note (check it with ``jacolab golden``).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from jacolab.errors import RecordError
from jacolab.record.golden import is_golden_reference
from jacolab.record.io import LoadedRecord, load_one
from jacolab.record.models import RECORD_FILE

GOLDEN_FOLDER = "golden"


@dataclass(frozen=True)
class InvalidRecord:
    """A file that is not a valid record, and the one-paragraph reason (file and field)."""

    path: Path
    message: str


def find_record_files(paths: Iterable[str | Path]) -> tuple[list[Path], list[InvalidRecord]]:
    """Record files named by ``paths`` (files, or folders searched recursively), in order.

    Paths that do not exist are returned as :class:`InvalidRecord` entries.
    """
    found: list[Path] = []
    missing: list[InvalidRecord] = []
    for raw in paths:
        path = Path(raw)
        if path.is_file():
            found.append(path)
        elif path.is_dir():
            found += _search(path)
        else:
            missing.append(InvalidRecord(path, f"{path} does not exist."))
    seen: set[Path] = set()
    unique = []
    for p in found:
        key = p.resolve()
        if key not in seen:
            seen.add(key)
            unique.append(p)
    return unique, missing


def _search(folder: Path) -> list[Path]:
    hits = []
    for p in sorted(folder.rglob("*.json")):
        rel = p.relative_to(folder).parts
        if any(part.startswith(".") for part in rel):
            continue
        if p.name == RECORD_FILE or p.parent.name == GOLDEN_FOLDER:
            hits.append(p)
    return hits


def golden_note(path: Path) -> str:
    """Why a golden reference is not compared as a record, and what checks it."""
    return (f"{path} is a golden reference, not a record: it holds the run's results and its "
            f"traces at a few ticks only; check it against a rerun with `jacolab golden "
            f"{path.stem}` (or `jacolab reproduce {path}`).")


def load_many(
    paths: Sequence[str | Path],
    *,
    consistency: bool = True,
    skipped: list[InvalidRecord] | None = None,
) -> tuple[list[LoadedRecord], list[InvalidRecord]]:
    """Load every record under ``paths``; invalid files are returned, not raised.

    Golden references are not loaded: each is appended to ``skipped`` with :func:`golden_note`
    (or, when ``skipped`` is None, dropped silently).
    """
    files, invalid = find_record_files(paths)
    loaded: list[LoadedRecord] = []
    for path in files:
        if is_golden_reference(path):
            if skipped is not None:
                skipped.append(InvalidRecord(path, golden_note(path)))
            continue
        try:
            loaded.append(load_one(path, consistency=consistency))
        except RecordError as exc:
            invalid.append(InvalidRecord(path, str(exc)))
    return loaded, invalid
