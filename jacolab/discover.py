"""Find record files under paths and load them, keeping invalid ones as reports, not crashes.

A folder is searched recursively for ``record.json`` files and for ``*.json`` files inside any
folder named ``golden`` (committed reference records); hidden entries (e.g. the ``.partial``
staging folders of an interrupted save) are skipped. A file named explicitly is always taken.
Loading is strict: JSON without NaN/Infinity, migrated to the current schema, validated, and
checked for internal consistency (:mod:`jacolab.consistency`). A JSON error names the field it
happened in, so a truncated file says where it was cut.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from jacolab.errors import RecordError
from jacolab.migrations import Migration, migrate, source_version
from jacolab.record import (
    RECORD_FILE,
    SCHEMA_VERSION,
    EvidenceRecord,
    describe_validation_error,
    read_record_text,
)

GOLDEN_FOLDER = "golden"


@dataclass
class LoadedRecord:
    """A valid record, the file it came from, and the schema version it was written with."""

    path: Path
    record: EvidenceRecord
    source_version: int = SCHEMA_VERSION
    migrations: list[Migration] = field(default_factory=list)

    @property
    def record_id(self) -> str:
        """The record's id (what ``--baseline`` takes)."""
        return self.record.record_id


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


def _reject_constant(name: str) -> Any:
    raise ValueError(f"non-standard JSON constant {name} (strict JSON has no NaN or Infinity)")


_TOKEN = re.compile(r'"(?:[^"\\]|\\.)*"|[{}\[\]:,]')


def json_path_at(text: str, pos: int) -> str:
    """The dotted field path (``traces.kinds.full.sigma_min[1523]``) open at offset ``pos``."""
    stack: list[list[Any]] = []  # entries: ["obj", key] or ["arr", index]
    last_string: str | None = None
    for match in _TOKEN.finditer(text, 0, pos):
        tok = match.group()
        if tok == "{":
            stack.append(["obj", None])
        elif tok == "[":
            stack.append(["arr", 0])
        elif tok in "}]":
            if stack:
                stack.pop()
        elif tok == ":":
            if stack and stack[-1][0] == "obj":
                stack[-1][1] = last_string
        elif tok == ",":
            if stack and stack[-1][0] == "arr":
                stack[-1][1] += 1
        else:
            last_string = tok[1:-1]
    parts = ""
    for kind, value in stack:
        if kind == "obj" and value is not None:
            parts += f".{value}" if parts else str(value)
        elif kind == "arr":
            parts += f"[{value}]"
    return parts or "(top level)"


def load_json(text: str, source: str) -> dict[str, Any]:
    """Parse strict JSON text holding an object, or raise RecordError naming file and field."""
    try:
        data = json.loads(text, parse_constant=_reject_constant)
    except json.JSONDecodeError as exc:
        where = json_path_at(text, exc.pos)
        cut = ("; the file does not end with '}': truncated?" if not text.rstrip().endswith("}")
               else "")
        raise RecordError(
            f"{source} is not valid JSON: {exc.msg} at line {exc.lineno} column {exc.colno}, "
            f"in field {where!r}{cut}."
        ) from None
    except ValueError as exc:
        raise RecordError(f"{source} is not valid strict JSON: {exc}.") from None
    if not isinstance(data, dict):
        raise RecordError(f"{source} does not hold a JSON object (got {type(data).__name__}).")
    return data


def parse_loaded(text: str, path: Path, *, consistency: bool = True) -> LoadedRecord:
    """Validate record JSON text from ``path`` into a :class:`LoadedRecord`."""
    source = str(path)
    data = load_json(text, source)
    version = source_version(data, source)
    data, steps = migrate(data, source, SCHEMA_VERSION)
    try:
        record = EvidenceRecord.model_validate(data)
    except ValidationError as exc:
        raise RecordError(describe_validation_error(exc, source)) from None
    if consistency:
        from jacolab.consistency import consistency_problems

        problems = consistency_problems(record)
        if problems:
            raise RecordError(
                f"{source} is inconsistent (hand-edited?): " + "; ".join(problems[:6])
                + (f"; and {len(problems) - 6} more" if len(problems) > 6 else "") + "."
            )
    return LoadedRecord(path=path, record=record, source_version=version, migrations=steps)


def load_one(path: str | Path, *, consistency: bool = True) -> LoadedRecord:
    """Load one record file (or a record folder holding ``record.json``)."""
    file, text = read_record_text(path)
    return parse_loaded(text, file, consistency=consistency)


def load_many(
    paths: Sequence[str | Path], *, consistency: bool = True
) -> tuple[list[LoadedRecord], list[InvalidRecord]]:
    """Load every record under ``paths``; invalid files are returned, not raised."""
    files, invalid = find_record_files(paths)
    loaded: list[LoadedRecord] = []
    for path in files:
        try:
            loaded.append(load_one(path, consistency=consistency))
        except RecordError as exc:
            invalid.append(InvalidRecord(path, str(exc)))
    return loaded, invalid
