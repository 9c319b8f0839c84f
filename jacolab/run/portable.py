"""Portable records of custom arms: the URDF file travels with the record.

A custom arm given as a plain file path (not ``example-robot-data:``, ``pybullet_data:`` or
``generated:``, which every install has) is recorded by its file name and SHA-256, and, when the
file is under :data:`MAX_COPY_BYTES`, by a gzip copy (``urdf/<name>.gz``, byte-stable: no
timestamp) written into the record's folder as an artifact. ``jacolab reproduce`` then uses
:func:`rerun_urdf`: the source path when it exists and holds the recorded bytes, else the
record's copy (unpacked into a private temporary folder removed on every path); a file whose
hash differs from the record's is refused, naming both hashes. The names a record gives
(``urdf_file``, ``urdf_copy``) are input, never a place to write.
Meshes the URDF refers to are not copied (kinematics never needs them).
"""

from __future__ import annotations

import contextlib
import gzip
import hashlib
import tempfile
import zlib
from collections.abc import Iterator
from pathlib import Path

from jacolab.errors import RobotModelError
from jacolab.files import file_sha256, is_inside
from jacolab.record.io import ArtifactWriter
from jacolab.record.models import Artifact, EvidenceRecord
from jacolab.robot.sources import is_file_source

MAX_COPY_BYTES = 1_000_000
COPY_FOLDER = "urdf"


def attach_urdf_copy(
    record: EvidenceRecord, urdf_path: Path, writer: ArtifactWriter | None
) -> ArtifactWriter | None:
    """State the URDF's file name (and copy) in ``record.robot``; return a writer that adds the
    gzip copy as an artifact before ``writer``'s own. A no-op for package sources."""
    if not is_file_source(record.robot.urdf_source):
        return writer
    record.robot.urdf_file = urdf_path.name
    if urdf_path.stat().st_size >= MAX_COPY_BYTES:
        return writer
    relative = f"{COPY_FOLDER}/{urdf_path.name}.gz"
    record.robot.urdf_copy = relative
    data = gzip.compress(urdf_path.read_bytes(), mtime=0)

    def write(rec: EvidenceRecord, folder: Path) -> list[Artifact]:
        target = folder / relative
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_bytes(data)
        copy = Artifact(name="urdf_copy", path=relative, sha256=file_sha256(target),
                        description=f"gzip copy of the URDF {urdf_path.name} "
                        f"(sha256 {rec.robot.urdf_sha256} uncompressed), used by reproduce")
        return [copy, *(writer(rec, folder) if writer is not None else [])]

    return write


MAX_COPY_UNPACKED_BYTES = 64 * MAX_COPY_BYTES
"""Largest URDF a record's gzip copy may unpack to (a bigger one is refused, not unpacked)."""


def _copy_path(record: EvidenceRecord, record_folder: Path) -> Path:
    """The record's URDF copy, checked to be a plain file inside ``record_folder``."""
    robot = record.robot
    name = robot.urdf_file or ""
    if (not name or name in (".", "..") or any(c in name for c in "/\\\0")
            or len(name.encode()) > 255):
        raise RobotModelError(
            f"The record {record.record_id} names robot.urdf_file = {name[:120]!r}, which is not "
            "a plain file name (an absolute path, a '..' or a folder in it); a record states the "
            "URDF's file name only (one name, no '/' or '\\', at most 255 bytes), never a place "
            "to write. The record was edited by hand.")
    copy = record_folder / str(robot.urdf_copy)
    if not is_inside(record_folder, copy):
        raise RobotModelError(
            f"The record {record.record_id} names robot.urdf_copy = {robot.urdf_copy!r}, which "
            f"leads outside its folder {record_folder}; the copy must be "
            f"{COPY_FOLDER}/<file name>.gz inside the record's folder.")
    if not copy.is_file():
        raise RobotModelError(f"The URDF {record.config.urdf or robot.urdf_source} is not on "
                              f"this machine and the record's copy {copy} is missing.")
    return copy


def _unpack(copy: Path) -> bytes:
    """The URDF bytes of a record's gzip copy, or a RobotModelError naming the file."""
    try:
        with gzip.open(copy, "rb") as fh:
            data = fh.read(MAX_COPY_UNPACKED_BYTES + 1)
    except (OSError, EOFError, zlib.error) as exc:
        raise RobotModelError(
            f"The record's URDF copy {copy} is not a readable gzip file ({exc}); it must be the "
            "gzip copy jacolab wrote. Restore the record folder, or put the original URDF back "
            "at its source path.") from None
    if len(data) > MAX_COPY_UNPACKED_BYTES:
        raise RobotModelError(f"The record's URDF copy {copy} unpacks to more than "
                              f"{MAX_COPY_UNPACKED_BYTES} bytes; refused.")
    return data


@contextlib.contextmanager
def rerun_urdf(
    record: EvidenceRecord, record_folder: Path
) -> Iterator[tuple[Path | None, str]]:
    """The URDF file a rerun should load, and a note; ``(None, "")`` for package sources.

    The source path if it exists with the recorded SHA-256; else the record's copy, unpacked into
    a private temporary folder (made by :func:`tempfile.TemporaryDirectory`, mode 0700) that is
    removed when the ``with`` block ends, on every path (an error, Ctrl-C, or SIGTERM through
    the CLI's handler). The record's ``urdf_file`` must be a plain file name and ``urdf_copy``
    must lie inside ``record_folder``: nothing a record names is ever written to. Raises
    RobotModelError naming both hashes when the file found differs from the record's.
    """
    robot = record.robot
    if not is_file_source(robot.urdf_source) or robot.urdf_file is None:
        yield None, ""
        return
    source = Path(record.config.urdf or robot.urdf_source).expanduser()
    if source.is_file():
        found = file_sha256(source)
        if found != robot.urdf_sha256:
            raise RobotModelError(
                f"The URDF {source} differs from the one recorded: its sha256 is {found}, the "
                f"record's is {robot.urdf_sha256}. Restore the original file (or move it away "
                "so the record's own copy is used).")
        yield None, ""
        return
    if robot.urdf_copy is None:
        raise RobotModelError(
            f"The URDF {source} of record {record.record_id} is not on this machine and the "
            f"record holds no copy (the file was over {MAX_COPY_BYTES} bytes); put "
            f"{robot.urdf_file} (sha256 {robot.urdf_sha256}) at that path.")
    copy = _copy_path(record, record_folder)
    data = _unpack(copy)
    found = hashlib.sha256(data).hexdigest()
    if found != robot.urdf_sha256:
        raise RobotModelError(
            f"The record's URDF copy {copy} differs from the URDF recorded: its sha256 is "
            f"{found}, the record's is {robot.urdf_sha256}.")
    with tempfile.TemporaryDirectory(prefix="jacolab-urdf-") as folder:
        target = Path(folder) / Path(robot.urdf_file).name
        with open(target, "xb") as fh:
            fh.write(data)
        yield target, f"URDF: {source} not found; used the record's copy {robot.urdf_copy}"
