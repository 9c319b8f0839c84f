"""Writing and reading EvidenceRecords: atomic save, and the one strict loader.

A record is written to ``<out>/<lab>/<record_id>/record.json`` with its plots beside it. The whole
folder is assembled in a hidden staging folder and renamed into place in one step, so an
interrupted run leaves nothing half-written and an existing record is never overwritten. A
staging folder left by a killed process (SIGKILL) is found by :func:`stale_partials`.

Reading is strict and the same everywhere (the Python API, ``jacolab validate``, ``compare``,
``reproduce``): JSON without NaN/Infinity (a syntax error names the field it happened in, so a
truncated file says where it was cut), migrated to the current schema, validated by pydantic,
and checked for internal consistency (:mod:`jacolab.record.consistency`).

Test hook (off by default): when the environment variable ``JACOLAB_TEST_PAUSE_IN_SAVE`` names a
FIFO, :func:`save_record` opens it for reading and reads it to end of file once the staging
folder holds the artifacts and before ``record.json`` is written. Opening a FIFO blocks until a
writer opens it, so the test that created the FIFO knows, the moment its own ``open(fifo, "wb")``
returns, that the save is inside its staging window, and it stays there until the test closes
its end: signals (SIGINT, SIGTERM, SIGKILL) can be sent at a known step instead of by polling for
the staging folder and racing the save. Unset (the default) the save does not look at it, beyond
one environment lookup. It changes no output and nothing in the record.
"""

from __future__ import annotations

import errno
import json
import os
import re
import select
import shutil
import stat
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pydantic import ValidationError

import jacolab.record.plan  # noqa: F401  (registers the plan record kind)
from jacolab.base import item_words
from jacolab.errors import OutputError, RecordError
from jacolab.files import SAFE_NAME_RULE, is_inside, unsafe_name_reason
from jacolab.processes import signals_held
from jacolab.record.migrations import Migration, migrate, source_version
from jacolab.record.models import (
    RECORD_FILE,
    SCHEMA_VERSION,
    Artifact,
    EvidenceRecord,
    record_model,
)
from jacolab.record.staging import drop_marker, made_by_jacolab, write_marker

ArtifactWriter = Callable[[EvidenceRecord, Path], list[Artifact]]


MAX_RECORD_BYTES = 256 * 1024 * 1024
"""Largest record file read (256 MiB): a bigger file is refused before it is read or parsed."""

MIN_BYTES_PER_VALUE = 4
"""The fewest bytes one traced value takes in a record's JSON (``0.0,``; a measured float is
about 18): what :func:`min_record_bytes` counts, so its estimate never exceeds the real size."""


def min_record_bytes(n_ticks: int, dof: int, kinds: Sequence[str]) -> int:
    """A lower bound on the size of a record of ``n_ticks`` ticks of a ``dof``-joint arm: per
    tick, ``t_s``, ``elbow_deg`` and ``q_rad`` (``dof``), and per Jacobian kind (rows 6 or 3)
    ``sigma`` and ``u_min`` (``min(rows, dof)`` and ``dof``) and six scalars, each at least
    :data:`MIN_BYTES_PER_VALUE` bytes. A run whose bound exceeds :data:`MAX_RECORD_BYTES` would
    write a record the reader refuses: it is refused before it starts
    (:func:`check_record_fits`)."""
    per_kind = sum(min(6 if kind == "full" else 3, dof) + dof + 6 for kind in kinds)
    return n_ticks * (2 + dof + per_kind) * MIN_BYTES_PER_VALUE


def record_too_big(lab: str, size: int, n_ticks: int, *, estimate: bool) -> OutputError:
    """The error for a record larger than the reader accepts (never written: it could not be
    read back), naming its size, the limit and what to change."""
    what = (f"at least {size / 2**20:,.0f} MiB of JSON (estimated before the run" if estimate
            else f"{size / 2**20:,.0f} MiB of JSON (serialized, before it was written")
    return OutputError(
        f"The record of {lab} would be {what}: {n_ticks:,} ticks), above the "
        f"{MAX_RECORD_BYTES // 2**20} MiB that jacolab's record reader accepts, so it could "
        "never be read back; nothing was written. Shorten the run (duration_s), lower the rate "
        "(rate_hz), or monitor one Jacobian kind (jacobian = \"position\" or \"full\").")


def check_record_fits(lab: str, n_ticks: int, dof: int, kinds: Sequence[str]) -> None:
    """Refuse, before a run starts, one whose record would surely exceed
    :data:`MAX_RECORD_BYTES` (:func:`min_record_bytes`)."""
    bound = min_record_bytes(n_ticks, dof, kinds)
    if bound > MAX_RECORD_BYTES:
        raise record_too_big(lab, bound, n_ticks, estimate=True)


MAX_JSON_DEPTH = 32
"""Deepest ``[``/``{`` nesting accepted (a record nests about 6 deep); deeper is refused."""

PARTIAL_SUFFIX = ".partial"
"""Staging folders are ``.<record_id>.<pid>.partial`` beside the record folder they become."""

PAUSE_ENV = "JACOLAB_TEST_PAUSE_IN_SAVE"
"""The test hook's environment variable (see the module docstring): a FIFO to wait on mid-save."""

_saved: list[Path] = []


def saved_this_process() -> list[Path]:
    """Every record.json :func:`save_record` has completed in this process (for honest
    interrupt messages: after the final rename the record exists even if a signal follows)."""
    return list(_saved)



def record_dir(out: Path, record: EvidenceRecord) -> Path:
    """``<out>/<lab>/<record_id>``: where :func:`save_record` puts a record.

    Raises :class:`~jacolab.errors.OutputError` when ``lab`` or ``record_id`` is not a safe folder
    name (:data:`~jacolab.files.SAFE_NAME_RULE`), or the folder would resolve outside ``out``.
    """
    return record_folder(out, record.lab, record.record_id)


def record_folder(out: Path, lab: str, record_id: str) -> Path:
    """:func:`record_dir` from the record's ``lab`` and ``record_id`` alone (the same checks)."""
    for what, name in (("lab name", lab), ("record id", record_id)):
        reason = unsafe_name_reason(name)
        if reason is not None:
            raise OutputError(
                f"The {what} {name[:120]!r} cannot be a folder name under {out} ({reason}); "
                f"allowed: {SAFE_NAME_RULE}. Rename the lab (its `name` key or file name)."
            )
    final = Path(out) / lab / record_id
    if not is_inside(out, final.parent) and Path(out, lab).exists():
        raise OutputError(f"{Path(out, lab)} leads outside {out} (a symbolic link?); "
                          "records are only written inside --out.")
    return final


def to_json(record: EvidenceRecord) -> str:
    """Strict, compact JSON of ``record`` (floats in shortest round-trip form)."""
    return record.model_dump_json()


def _write_failed(exc: OSError, out: Path) -> OutputError:
    hint = {
        errno.ENOSPC: "the disk is full; free space or choose another --out",
        errno.EDQUOT: "the disk quota is exceeded; free space or choose another --out",
        errno.ENAMETOOLONG: "a name is too long for the file system; use a shorter --out or "
                            "lab name",
        errno.EACCES: "permission denied; choose a writable folder with --out",
        errno.EROFS: "the file system is read-only; choose a writable folder with --out",
    }.get(exc.errno or 0, "choose a writable folder with --out")
    where = f" ({exc.filename})" if exc.filename else ""
    return OutputError(
        f"Cannot write records under {out}: {exc.strerror or exc}{where}: {hint}. "
        "Nothing was written (the staging folder was removed)."
    )


def stale_partials(folder: Path) -> list[Path]:
    """Staging folders under ``folder`` (searched recursively, links not followed) whose writing
    process no longer runs: leftovers of a killed (SIGKILL) save. A staging folder of a live
    process (another run saving right now) is not stale. Only folders jacolab can prove it made
    count (:func:`jacolab.record.staging.made_by_jacolab`: its marker inside, not a link): a
    user's own ``.backup.partial`` is never listed. Names without a pid (an atlas) count as
    stale."""
    found: list[Path] = []
    folder = Path(folder)
    if not folder.is_dir():
        return found
    for root, dirs, _files in os.walk(folder, followlinks=False):
        for d in list(dirs):
            if d.startswith(".") and d.endswith(PARTIAL_SUFFIX):
                dirs.remove(d)
                if made_by_jacolab(Path(root, d)) and not _pid_alive(d):
                    found.append(Path(root, d))
    return sorted(found)


def _pid_alive(name: str) -> bool:
    parts = name[: -len(PARTIAL_SUFFIX)].rsplit(".", 1)
    if len(parts) != 2 or not parts[1].isdigit():
        return False
    pid = int(parts[1])
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError):
        return True
    return True


def _test_pause() -> None:
    """The test hook of the module docstring: wait on the FIFO ``$JACOLAB_TEST_PAUSE_IN_SAVE``
    until its writer closes it (returns at once when the variable is unset)."""
    path = os.environ.get(PAUSE_ENV)
    if not path:
        return
    try:
        mode = os.stat(path).st_mode
    except OSError:
        mode = 0
    if not stat.S_ISFIFO(mode):
        raise OutputError(f"{PAUSE_ENV}={path} is not a FIFO; this variable is a test hook "
                          "that makes a save wait on a FIFO; unset it.")
    with open(path, "rb", buffering=0) as fifo:  # blocks until the test opens its end
        # Wake every 50 ms: a signal the kernel hands to another thread of this process (a pool's
        # management thread) interrupts no read here, but its Python handler runs between waits.
        while True:
            ready, _, _ = select.select([fifo], [], [], 0.05)
            if ready and not fifo.read(4096):
                return


def save_record(
    record: EvidenceRecord, out: Path, write_artifacts: ArtifactWriter | None = None
) -> Path:
    """Write ``record`` (and its artifacts) under ``out`` atomically; return the record.json path
    (:func:`write_record` also returns the record as saved, with its artifacts listed)."""
    return write_record(record, out, write_artifacts)[1]


def write_record(
    record: EvidenceRecord, out: Path, write_artifacts: ArtifactWriter | None = None
) -> tuple[EvidenceRecord, Path]:
    """Write ``record`` (and its artifacts) under ``out`` atomically; return the record as saved
    (``artifacts`` filled in: records are frozen, so it is a new object) and its record.json path.

    The folder is built as ``<out>/<lab>/.<record_id>.<pid>.partial`` and renamed into place only
    when complete; on any error or interrupt (SIGINT, or SIGTERM through the CLI's handler) the
    staging folder is removed. An existing record folder is never replaced. Any OS failure (disk
    full, name too long, permission) is one :class:`~jacolab.errors.OutputError` and leaves
    nothing behind. With ``$JACOLAB_TEST_PAUSE_IN_SAVE`` set (a test hook, see the module
    docstring) it waits on that FIFO after the artifacts, before ``record.json``.
    """
    out = Path(out)
    saved = [record]

    def contents(staging: Path) -> bytes:
        if write_artifacts is not None:
            saved[0] = record.model_copy(
                update={"artifacts": write_artifacts(record, staging)})
        _test_pause()
        text = to_json(saved[0]).encode("utf-8")
        if len(text) > MAX_RECORD_BYTES:  # never write what load_one would refuse to read
            raise record_too_big(record.lab, len(text), len(record.traces.t_s), estimate=False)
        return text

    path = _write_staged(out, record_dir(out, record), contents)
    return saved[0], path  # the record as saved: artifacts listed by contents()


def save_record_json(data: bytes, out: Path, lab: str, record_id: str, n_ticks: int) -> Path:
    """Write a record already serialised by :func:`to_json` (UTF-8 ``data``, e.g. by a sweep
    worker) to ``<out>/<lab>/<record_id>/record.json``, exactly as :func:`save_record` writes
    that record without artifacts: the same staging folder, size limit, fsync, atomic rename,
    never over an existing record, the same errors and test hook. ``data`` is written as it
    is (not parsed): the caller vouches that it is ``to_json`` of a validated record of
    ``n_ticks`` ticks (named in the error for one above :data:`MAX_RECORD_BYTES`)."""
    out = Path(out)

    def contents(staging: Path) -> bytes:
        _test_pause()
        if len(data) > MAX_RECORD_BYTES:
            raise record_too_big(lab, len(data), n_ticks, estimate=False)
        return data

    return _write_staged(out, record_folder(out, lab, record_id), contents)


def _write_staged(out: Path, final: Path, contents: Callable[[Path], bytes]) -> Path:
    """Build ``final`` in a staging folder (``contents(staging)`` writes its artifacts and
    returns the bytes of record.json), rename it into place; on any error remove the staging
    folder (see :func:`write_record`). Returns the record.json path."""
    staging = final.with_name(f".{final.name}.{os.getpid()}{PARTIAL_SUFFIX}")
    try:
        final.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise _write_failed(exc, out) from None
    try:
        # made inside the try whose handler removes it: an interrupt that lands just after the
        # folder is made (even inside mkdir, after the system call) still removes it
        staging.mkdir()
        write_marker(staging)  # proof for `validate --clean` that jacolab made this folder
        text = contents(staging)
        target = staging / RECORD_FILE
        with open(target, "wb") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        if final.exists():
            raise OutputError(f"A record already exists at {final}; records are never replaced.")
        with signals_held():
            drop_marker(staging)  # a finished record folder holds only the record
            os.rename(staging, final)
            _saved.append(final / RECORD_FILE)
    except BaseException as exc:
        if not (isinstance(exc, FileExistsError) and str(exc.filename) == str(staging)):
            with signals_held():  # not when mkdir found the folder there: it is not ours
                shutil.rmtree(staging, ignore_errors=True)
        if isinstance(exc, OSError):
            raise _write_failed(exc, out) from None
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


_STRING = re.compile(r'"(?:[^"\\]|\\.)*"')


_INNERMOST = re.compile(r"\[\]|\{\}")
_BRACKETS_ONLY = {c: None for c in range(128) if chr(c) not in "[]{}"}


def json_too_deep(text: str, limit: int) -> bool:
    """True when JSON ``text`` nests ``[``/``{`` more than ``limit`` levels, found without parsing.

    Strings are dropped, then everything but brackets; each round deletes every innermost
    ``[]``/``{}`` pair, so a document of depth d empties in d rounds. A round that changes
    nothing means unbalanced brackets (a truncated file): left to the parser to describe.
    """
    bare = _STRING.sub("", text).translate(_BRACKETS_ONLY)
    for _ in range(limit):
        if not bare:
            return False
        shorter = _INNERMOST.sub("", bare)  # one pass: exactly one level per round
        if len(shorter) == len(bare):
            return False
        bare = shorter
    return bool(bare) and ("[]" in bare or "{}" in bare)


def load_json(text: str, source: str) -> dict[str, Any]:
    """Parse strict JSON text holding an object, or raise RecordError naming file and field.

    Text nested deeper than :data:`MAX_JSON_DEPTH` is refused before parsing.
    """
    if json_too_deep(text, MAX_JSON_DEPTH):
        raise RecordError(
            f"{source} nests JSON more than {MAX_JSON_DEPTH} levels deep; a record nests about "
            "6 (refused without parsing)."
        )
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
    except RecursionError:
        raise RecordError(f"{source} nests JSON too deeply to parse.") from None
    except ValueError as exc:
        raise RecordError(f"{source} is not valid strict JSON: {exc}.") from None
    if not isinstance(data, dict):
        raise RecordError(f"{source} does not hold a JSON object (got {type(data).__name__}).")
    return data


def describe_validation_error(error: ValidationError, source: str) -> str:
    """One paragraph naming the file and each bad field."""
    parts = []
    for item in error.errors()[:8]:
        parts.append(item_words(item))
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
    _refuse_other_files(data, source)
    version = source_version(data, source)
    data, steps = migrate(data, source, SCHEMA_VERSION)
    try:
        model = record_model(data.get("kind"))
    except ValueError as exc:
        raise RecordError(f"{source} is not a valid EvidenceRecord: field 'kind': {exc}.") \
            from None
    try:
        record = model.model_validate(data)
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


_OTHER_FILES = (
    (("arrays_sha256", "axis_a", "axis_b"), "an atlas record (`jacolab atlas`: sigma_min and w "
     "over a joint slice, no run or traces)", "check it with `jacolab validate`; its figure is "
     "atlas.png beside it"),
    (("grid", "grid_sha256", "runs"), "a sweep summary (`jacolab sweep`: an index of runs, each "
     "its own record)", "give one of the record.json files its runs list, or check it with "
     "`jacolab validate`"),
)
"""Files jacolab writes that are not evidence records, by keys only they have."""


def _refuse_other_files(data: Any, source: str) -> None:
    """An atlas record or sweep summary given where an evidence record is read (reproduce,
    animate, export, compare) is named as what it is, not blamed for missing record fields."""
    if not isinstance(data, dict) or "kind" in data or "traces" in data:
        return
    for keys, what, instead in _OTHER_FILES:
        if all(k in data for k in keys):
            raise RecordError(f"{source} is {what}, not an evidence record (record.json): "
                              f"{instead}.")


def parse_record(text: str, source: str = "record") -> EvidenceRecord:
    """Validate JSON text into an :class:`EvidenceRecord`, with every check of :func:`load_one`."""
    return parse_loaded(text, Path(source)).record


def _kind_of(mode: int) -> str:
    for test, name in ((stat.S_ISFIFO, "a FIFO (named pipe)"), (stat.S_ISCHR, "a character device"),
                       (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket"),
                       (stat.S_ISDIR, "a folder")):
        if test(mode):
            return name
    return "not a regular file"


def _lab_name_hint(path: Path) -> str:
    """When ``path`` is a missing bare name that names a lab: say a record is wanted, and name
    the newest record of that lab under ``records/`` here (or how to make one)."""
    from jacolab.spec.catalog import lab_names

    name = str(path)
    if path.exists() or path.parent != Path(".") or name not in lab_names():
        return ""
    mine = sorted((Path("records") / name).glob(f"*/{RECORD_FILE}"), key=lambda p: p.parent.name)
    where = (f"the newest here is {mine[-1].parent}" if mine else
             f"none is under records/ here: make one with `jacolab run {name}`")
    return (f" {name!r} is a lab name, not a record: give one of its records (a record.json or "
            f"its folder, records/{name}/<record id>); {where}.")


def _not_a_record_folder(folder: Path) -> str:
    """Why ``folder`` is not one record: what it holds instead, and which record to give."""
    inside = sorted(p.parent for p in folder.rglob(RECORD_FILE)
                    if not any(part.startswith(".") for part in p.relative_to(folder).parts))
    if not inside:
        return (f"{folder} is a folder without a {RECORD_FILE} in it or below it: give one "
                f"record, its folder (records/<lab>/<record_id>) or its {RECORD_FILE}.")
    newest = max(inside, key=lambda p: p.name)  # record ids start with their UTC time
    return (f"{folder} is not a record folder (no {RECORD_FILE} in it); it holds "
            f"{len(inside)} record(s) below it: give one of them, its folder or its "
            f"{RECORD_FILE}, e.g. the newest, {newest}.")


def read_record_text(path: str | Path) -> tuple[Path, str]:
    """Return ``(file, text)`` of a record file, or of ``record.json`` in a record folder.

    Only regular files are read (a FIFO or ``/dev/zero`` is refused without blocking or reading),
    and only up to :data:`MAX_RECORD_BYTES`.
    """
    path = Path(path)
    if path.is_dir():
        folder, path = path, path / RECORD_FILE
        if not path.exists():
            raise RecordError(_not_a_record_folder(folder))
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        raise RecordError(f"Cannot read the record {path}: {exc.strerror}."
                          + _lab_name_hint(path)) from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise RecordError(f"{path} is {_kind_of(info.st_mode)}, not a record file; "
                              "refused without reading it.")
        if info.st_size > MAX_RECORD_BYTES:
            raise RecordError(f"{path} is {info.st_size / 2**20:.0f} MiB; records are at most "
                              f"{MAX_RECORD_BYTES // 2**20} MiB (refused without reading it).")
        with os.fdopen(fd, "rb", closefd=True) as fh:
            fd = -1
            raw = fh.read(MAX_RECORD_BYTES + 1)
    except OSError as exc:
        raise RecordError(f"Cannot read the record {path}: {exc.strerror}.") from None
    finally:
        if fd >= 0:
            os.close(fd)
    if len(raw) > MAX_RECORD_BYTES:
        raise RecordError(f"{path} grew past {MAX_RECORD_BYTES // 2**20} MiB while being read.")
    try:
        return path, raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise RecordError(f"{path} is not UTF-8 text: {exc.reason} at byte {exc.start}.") from None


def load_one(path: str | Path, *, consistency: bool = True) -> LoadedRecord:
    """Load one record file (or a record folder holding ``record.json``)."""
    file, text = read_record_text(path)
    return parse_loaded(text, file, consistency=consistency)


def load_record(path: str | Path) -> EvidenceRecord:
    """Load and validate a record file (or a record folder holding ``record.json``).

    The same checks as ``jacolab validate``: strict JSON, schema migration, pydantic validation
    and internal consistency. Raises :class:`~jacolab.errors.RecordError` naming file and field;
    a golden reference is refused as one (it is not a record: ``jacolab export`` of it would
    otherwise blame a missing field).
    """
    from jacolab.record.golden import is_golden_reference  # golden imports this module

    if is_golden_reference(Path(path)):
        stem = Path(path).stem
        raise RecordError(
            f"{path} is a golden reference, not an evidence record: it stores the run's results "
            "and its traces at a few ticks only, so it cannot be loaded or exported as a record. "
            f"Check it against a rerun with `jacolab golden {stem}`, or export a full record of "
            f"the lab (`jacolab run {stem}` writes one).")
    return load_one(path).record
