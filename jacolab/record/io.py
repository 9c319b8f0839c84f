"""Writing and reading EvidenceRecords: atomic save, and the one strict loader.

A record is written to ``<out>/<lab>/<record_id>/record.json`` with its plots beside it. The whole
folder is assembled in a hidden staging folder and renamed into place in one step, so an
interrupted run leaves nothing half-written and an existing record is never overwritten.

Reading is strict and the same everywhere (the Python API, ``jacolab validate``, ``compare``,
``reproduce``): JSON without NaN/Infinity (a syntax error names the field it happened in, so a
truncated file says where it was cut), migrated to the current schema, validated by pydantic,
and checked for internal consistency (:mod:`jacolab.record.consistency`).
"""

from __future__ import annotations

import json
import os
import re
import shutil
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from jacolab.errors import OutputError, RecordError
from jacolab.record.migrations import Migration, migrate, source_version
from jacolab.record.models import RECORD_FILE, SCHEMA_VERSION, Artifact, EvidenceRecord

ArtifactWriter = Callable[[EvidenceRecord, Path], list[Artifact]]


def record_dir(out: Path, record: EvidenceRecord) -> Path:
    """``<out>/<lab>/<record_id>``: where :func:`save_record` puts a record."""
    return Path(out) / record.lab / record.record_id


def to_json(record: EvidenceRecord) -> str:
    """Strict, compact JSON of ``record`` (floats in shortest round-trip form)."""
    return record.model_dump_json()


def save_record(
    record: EvidenceRecord, out: Path, write_artifacts: ArtifactWriter | None = None
) -> Path:
    """Write ``record`` (and its artifacts) under ``out`` atomically; return the record.json path.

    The folder is built as ``<out>/<lab>/.<record_id>.partial`` and renamed into place only when
    complete; on any error or interrupt the staging folder is removed. An existing record folder
    is never replaced.
    """
    final = record_dir(out, record)
    staging = final.with_name(f".{record.record_id}.partial")
    try:
        final.parent.mkdir(parents=True, exist_ok=True)
        staging.mkdir()
    except OSError as exc:
        raise OutputError(
            f"Cannot write records under {Path(out)}: {exc.strerror} ({exc.filename}). "
            "Choose a writable folder with --out."
        ) from None
    try:
        if write_artifacts is not None:
            record.artifacts = write_artifacts(record, staging)
        target = staging / RECORD_FILE
        with open(target, "w", encoding="utf-8") as fh:
            fh.write(to_json(record))
            fh.flush()
            os.fsync(fh.fileno())
        if final.exists():
            raise OutputError(f"A record already exists at {final}; records are never replaced.")
        os.rename(staging, final)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    return final / RECORD_FILE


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


def describe_validation_error(error: ValidationError, source: str) -> str:
    """One paragraph naming the file and each bad field."""
    parts = []
    for item in error.errors()[:8]:
        loc = ".".join(str(x) for x in item["loc"]) or "(top level)"
        parts.append(f"field {loc!r}: {item['msg']}")
    more = len(error.errors()) - 8
    tail = f"; and {more} more" if more > 0 else ""
    return f"{source} is not a valid EvidenceRecord: " + "; ".join(parts) + tail + "."


def parse_loaded(text: str, path: Path, *, consistency: bool = True) -> LoadedRecord:
    """Validate record JSON text from ``path`` into a :class:`LoadedRecord`.

    ``consistency=False`` skips only the cross-field checks, for tools that report them
    separately; every public loader keeps them on.
    """
    source = str(path)
    data = load_json(text, source)
    version = source_version(data, source)
    data, steps = migrate(data, source, SCHEMA_VERSION)
    try:
        record = EvidenceRecord.model_validate(data)
    except ValidationError as exc:
        raise RecordError(describe_validation_error(exc, source)) from None
    if consistency:
        from jacolab.record.consistency import consistency_problems

        problems = consistency_problems(record)
        if problems:
            raise RecordError(
                f"{source} is inconsistent (hand-edited?): " + "; ".join(problems[:6])
                + (f"; and {len(problems) - 6} more" if len(problems) > 6 else "") + "."
            )
    return LoadedRecord(path=path, record=record, source_version=version, migrations=steps)


def parse_record(text: str, source: str = "record") -> EvidenceRecord:
    """Validate JSON text into an :class:`EvidenceRecord`, with every check of :func:`load_one`."""
    return parse_loaded(text, Path(source)).record


def read_record_text(path: str | Path) -> tuple[Path, str]:
    """Return ``(file, text)`` of a record file, or of ``record.json`` in a record folder."""
    path = Path(path)
    if path.is_dir():
        path = path / RECORD_FILE
    try:
        return path, path.read_text(encoding="utf-8")
    except OSError as exc:
        raise RecordError(f"Cannot read the record {path}: {exc.strerror}.") from None
    except UnicodeDecodeError as exc:
        raise RecordError(f"{path} is not UTF-8 text: {exc.reason} at byte {exc.start}.") from None


def load_one(path: str | Path, *, consistency: bool = True) -> LoadedRecord:
    """Load one record file (or a record folder holding ``record.json``)."""
    file, text = read_record_text(path)
    return parse_loaded(text, file, consistency=consistency)


def load_record(path: str | Path) -> EvidenceRecord:
    """Load and validate a record file (or a record folder holding ``record.json``).

    The same checks as ``jacolab validate``: strict JSON, schema migration, pydantic validation
    and internal consistency. Raises :class:`~jacolab.errors.RecordError` naming file and field.
    """
    return load_one(path).record
