"""The ``--json`` objects of every command that prints results (one per command).

One JSON object per command, written to stdout as strict JSON (no NaN or Infinity tokens: an
unbounded value is ``null``, as in the record). Every object starts with the same four keys
(:func:`envelope`, applied by the CLI's one ``print_json``): ``"command"`` (the command's
name), ``"json_schema": 2`` (bumped when a field is renamed or removed; new fields may be added
without a bump), ``"version"`` (jacolab's) and ``"exit_code"`` (the process's exit code); then
the results. A command that fails on bad input prints the same four keys and ``"error"`` (the
one-paragraph message also printed on stderr), exit code 2 (:func:`error_summary`). Record
sections appear with the field names and units of the EvidenceRecord (``jacolab schema``);
paths are strings as the command was given them. The schemas are documented in docs/cli.md.
Reads results, computes nothing.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from jacolab.compare.pair import ColumnResult
    from jacolab.record.atlas import AtlasRecord
    from jacolab.record.crosscheck import CrossCheckSection
    from jacolab.record.models import EvidenceRecord
    from jacolab.record.sweep import SweepSummary
    from jacolab.record.validate import ValidationResult
    from jacolab.rerun.golden import GoldenCheck
    from jacolab.rerun.reproduce import Reproduction
    from jacolab.run.check import CheckResult

JSON_SCHEMA = 2
"""Version of the ``--json`` objects (see the module docstring); 2: ``version`` and
``exit_code`` in every object, ``plan`` objects start like the others."""

HEAD_KEYS = ("command", "json_schema", "version", "exit_code")
"""The keys every ``--json`` object starts with, in this order."""

MAX_DIFFERING = 20
"""At most this many differing columns are listed (``n_differing`` counts them all)."""


def dumps(obj: Mapping[str, Any]) -> str:
    """Strict JSON, indented, with a final newline."""
    return json.dumps(obj, indent=2, allow_nan=False) + "\n"


def _head(command: str) -> dict[str, Any]:
    return {"command": command, "json_schema": JSON_SCHEMA}


def envelope(obj: Mapping[str, Any], version: str, exit_code: int) -> dict[str, Any]:
    """``obj`` (a summary of this module, or any results) with the four head keys first:
    ``command``, ``json_schema``, ``version`` (jacolab's, given by the CLI) and ``exit_code``
    (the process's exit code)."""
    if "command" not in obj:
        raise ValueError("a --json object names its command")
    head = {**_head(str(obj["command"])), "version": version, "exit_code": exit_code}
    return {**head, **{k: v for k, v in obj.items() if k not in HEAD_KEYS}}


def error_summary(command: str, message: str, version: str, exit_code: int = 2
                  ) -> dict[str, Any]:
    """The ``--json`` object of a command that failed: the head keys and ``error``, the
    message also printed on stderr."""
    return envelope({"command": command, "error": message}, version, exit_code)


def results(command: str, **fields: Any) -> dict[str, Any]:
    """A ``--json`` object from keyword fields (the commands without a summary here)."""
    out = _head(command)
    out.update(fields)
    return out


def _path(path: Path | None) -> str | None:
    return None if path is None else str(path)


def run_summary(record: EvidenceRecord, saved: Path | None, command: str = "run") -> dict[str, Any]:
    """``jacolab run --json`` (and ``monitor --json``, ``command="monitor"``).

    ``record`` is the record.json path (null with ``--no-save``); ``artifacts`` the files beside
    it; ``outcomes``, ``summary`` and ``failures`` are the record's sections of those names;
    ``crosscheck`` its verdict (null when not run); ``servo`` the closed-loop outcome (null for a
    sweep or a motion).
    """
    from jacolab.record.models import MotionRecord, ServoRecord
    folder = None if saved is None else saved.parent
    out = _head(command)
    out.update({
        "lab": record.lab,
        "record_id": record.record_id,
        "record": _path(saved),
        "artifacts": [] if folder is None else [str(folder / a.path) for a in record.artifacts],
        "n_ticks": len(record.traces.t_s),
        "outcomes": [o.model_dump(mode="json") for o in record.outcomes],
        "summary": [s.model_dump(mode="json") for s in record.summary],
        "failures": [f.model_dump(mode="json") for f in record.failures],
        "crosscheck": None if record.crosscheck is None else record.crosscheck.verdict,
        "servo": (record.servo.outcome.model_dump(mode="json")
                  if isinstance(record, ServoRecord) else None),
    })
    if command == "monitor" and isinstance(record, MotionRecord):
        out["motion"] = {"path": record.motion.path, "format": record.motion.format,
                         "sha256": record.motion.sha256}
    return out


def check_summary(result: CheckResult) -> dict[str, Any]:
    """``jacolab check --json``: the verdict and every method pair (max errors, tolerances)."""
    section: CrossCheckSection = result.section
    out = _head("check")
    out.update({
        "subject": result.subject,
        "note": result.note,
        "agree": result.agree,
        "verdict": section.verdict,
        "point": section.point,
        "seed": section.seed,
        "panel_size": section.panel_size,
        "pairs": [p.model_dump(mode="json", include=_PAIR_FIELDS) for p in section.pairs],
        "diagnoses": list(section.diagnoses),
    })
    return out


_PAIR_FIELDS = {"pair", "quantity", "max_abs_linear", "max_abs_angular", "max_abs_det",
                "tolerance_linear", "tolerance_angular", "tolerance_det", "agree", "diagnosis"}


def validate_summary(
    results: Sequence[ValidationResult], stale: Iterable[Path], clean: bool
) -> dict[str, Any]:
    """``jacolab validate --json``: one entry per file found (its problems, and its notes: what a
    valid file could not prove, such as a summary or atlas without hashes), the counts, and the
    stale staging folders (``removed`` with ``--clean``, else ``stale``)."""
    files = []
    for r in results:
        entry: dict[str, Any] = {"path": str(r.path), "ok": r.ok, "problems": list(r.problems),
                                 "notes": list(r.notes)}
        if r.golden is not None:
            entry.update(kind="golden", lab=r.golden.lab, record_id=None,
                         schema_version=r.golden.record_schema_version)
        elif r.loaded is not None:
            rec = r.loaded.record
            entry.update(kind="record", lab=rec.lab, record_id=rec.record_id,
                         schema_version=rec.schema_version)
        elif r.atlas is not None:
            entry.update(kind="atlas", lab=r.atlas.robot, record_id=r.atlas.record_id,
                         schema_version=r.atlas.schema_version)
        elif r.sweep is not None:
            entry.update(kind="sweep", lab=r.sweep.lab, record_id=None, schema_version=None)
        else:
            entry.update(kind=None, lab=None, record_id=None, schema_version=None)
        files.append(entry)
    folders = [str(p) for p in stale]
    bad = sum(not r.ok for r in results)
    out = _head("validate")
    out.update({
        "valid": len(results) - bad,
        "invalid": bad,
        "files": files,
        "stale": [] if clean else folders,
        "removed": folders if clean else [],
    })
    return out


def _columns(columns: Sequence[ColumnResult]) -> list[dict[str, str]]:
    return [{"path": c.path, "detail": c.detail} for c in columns[:MAX_DIFFERING]]


def reproduce_summary(result: Reproduction) -> dict[str, Any]:
    """``jacolab reproduce --json`` on a record."""
    stored = result.stored.record
    out = _head("reproduce")
    out.update({
        "stored": str(result.stored.path),
        "golden": False,
        "lab": stored.lab,
        "seed": stored.seed,
        "stored_record_id": stored.record_id,
        "new_record_id": result.new.record_id,
        "record": _path(result.saved),
        "equivalent": result.comparison.equivalent,
        "exit_code": result.exit_code,
        "environment": list(result.environment),
        "n_differing": len(result.comparison.differing),
        "differing": _columns(result.comparison.differing),
        "message": None,
    })
    return out


def reproduce_golden_summary(path: Path, check: GoldenCheck) -> dict[str, Any]:
    """``jacolab reproduce GOLDEN.json --json``: the same keys; ``stored_record_id`` is null
    (a golden reference has none) and ``message`` is the golden check's paragraph."""
    pair = check.comparison
    out = _head("reproduce")
    out.update({
        "stored": str(path),
        "golden": True,
        "lab": None if pair is None else pair.golden.lab,
        "seed": None if pair is None else pair.golden.seed,
        "stored_record_id": None,
        "new_record_id": None if pair is None else pair.new.record_id,
        "record": _path(check.saved),
        "equivalent": pair is not None and pair.equivalent,
        "exit_code": check.exit_code,
        "environment": list(check.environment),
        "n_differing": 0 if pair is None else len(pair.differing),
        "differing": [] if pair is None else _columns(pair.differing),
        "message": check.message(),
    })
    return out


def labs_summary(labs: Sequence[tuple[str, Path, str | None, str | None]]) -> dict[str, Any]:
    """``jacolab labs --json``: ``(name, file, description, error)`` per lab; an invalid lab file
    has a null description and its error message."""
    out = _head("labs")
    out["labs"] = [{"name": name, "path": str(path), "description": description, "error": error}
                   for name, path, description, error in labs]
    return out


def golden_summary(checks: Sequence[GoldenCheck], update_hint: str | None) -> dict[str, Any]:
    """``jacolab golden --json``: one entry per golden reference checked (``exit_code`` 0
    equivalent, 1 different, 2 missing or invalid; ``message`` its paragraph), and the command
    that rewrites them when any is not equivalent (else null)."""
    out = _head("golden")
    out.update({
        "update": False,
        "checks": [{
            "path": str(c.path),
            "lab": None if c.comparison is None else c.comparison.golden.lab,
            "equivalent": c.comparison is not None and c.comparison.equivalent,
            "exit_code": c.exit_code,
            "error": c.error,
            "environment": list(c.environment),
            "n_differing": 0 if c.comparison is None else len(c.comparison.differing),
            "differing": [] if c.comparison is None else _columns(c.comparison.differing),
            "message": c.message(),
        } for c in checks],
        "update_command": update_hint,
        "written": [],
    })
    return out


def golden_update_summary(folder: Path, written: Sequence[Path]) -> dict[str, Any]:
    """``jacolab golden --update --json``: the folder and every golden reference written."""
    out = _head("golden")
    out.update({"update": True, "folder": str(folder), "checks": [], "update_command": None,
                "written": [{"path": str(p), "bytes": p.stat().st_size} for p in written]})
    return out


def sweep_summary(summary: SweepSummary, path: Path) -> dict[str, Any]:
    """``jacolab sweep --json``: the sweep summary's counts and runs (as in ``sweep.json``),
    with the paths of the summary and its plot."""
    out = _head("sweep")
    out.update({
        "lab": summary.lab,
        "summary": str(path),
        "plot": str(path.with_name("sweep.png")),
        "grid": summary.grid,
        "counts": dict(summary.counts),
        "engine": summary.engine,
        "workers": summary.workers,
        "wall_s": summary.wall_s,
        "runs": [r.model_dump(mode="json") for r in summary.runs],
    })
    return out


def atlas_summary(record: AtlasRecord, path: Path) -> dict[str, Any]:
    """``jacolab atlas --json``: the atlas record's path and id, its axes, every array's range
    and the closed-form zero sets drawn."""
    out = _head("atlas")
    out.update({
        "robot": record.robot,
        "record_id": record.record_id,
        "record": str(path),
        "plot": str(path.with_name("atlas.png")),
        "axis_a": record.axis_a.model_dump(mode="json"),
        "axis_b": record.axis_b.model_dump(mode="json"),
        "arrays": [a.model_dump(mode="json") for a in record.arrays],
        "zero_sets": [z.kind for z in record.zero_sets if z.drawn],
        "engine": record.engine,
        "wall_s": record.wall_s,
    })
    return out
