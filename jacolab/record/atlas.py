"""The singularity atlas record (``jacolab atlas``): metrics over a 2-D slice of joint space.

``atlas.json`` (this model, strict JSON) describes the slice and lists the arrays; the arrays
themselves are float32 in ``atlas.npz`` beside it (``numpy.savez``), whose SHA-256 the JSON
states (and the SHA-256 of each figure it lists), so a 512 x 512 atlas is about 5 MB instead of
tens of MB of JSON numbers. Array
``<kind>.<metric>`` has shape ``(n_b, n_a)``: row ``i`` is ``joints[1] = axis_b[i]``, column
``j`` is ``joints[0] = axis_a[j]`` (image order). Loading checks the hash, the names, shapes and
dtypes, so an edited or truncated array file is refused by name.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Callable, Sequence
from datetime import datetime
from pathlib import Path
from typing import Literal

import numpy as np
from numpy.typing import NDArray
from pydantic import Field, ValidationError

from jacolab.base import StrictModel
from jacolab.errors import OutputError, RecordError
from jacolab.files import ARCHIVE_READ_ERRORS, file_sha256
from jacolab.record.models import Provenance
from jacolab.record.staging import drop_marker, write_marker

ATLAS_FILE = "atlas.json"
ARRAYS_FILE = "atlas.npz"


class AtlasAxis(StrictModel):
    """One swept joint: ``n`` values ``linspace(start_rad, stop_rad, n)``, both ends included."""

    joint: str
    start_rad: float
    stop_rad: float
    n: int = Field(ge=2)

    def values(self) -> NDArray[np.float64]:
        """The joint values (rad)."""
        return np.linspace(self.start_rad, self.stop_rad, self.n)


class AtlasArray(StrictModel):
    """One array of ``atlas.npz``, with its range for a quick look."""

    name: str = Field(description="<kind>.<metric>, e.g. full.sigma_min, position.w, full.det.")
    kind: Literal["full", "position"]
    metric: Literal["sigma_min", "w", "det"]
    unit: str
    shape: list[int]
    dtype: Literal["float32"]
    min: float
    max: float


class ZeroSet(StrictModel):
    """A closed-form factor whose zero set is a singular set of the arm, named by kind."""

    kind: str = Field(description="elbow, wrist or shoulder (UR5).")
    formula: str
    drawn: bool = Field(description="True when the factor changes sign inside the slice.")


class AtlasSweepPath(StrictModel):
    """A lab's elbow sweep where it lies in the slice: the elbow is one swept axis, the other
    axis and every held joint at the lab's values (drawn on the figure as an arrow)."""

    lab: str
    elbow_joint: str = Field(description="The lab's elbow joint: axis_a or axis_b.")
    from_deg: float = Field(description="Elbow angle at the sweep's start (deg).")
    to_deg: float = Field(description="Elbow angle at its end (deg).")
    other_joint: str = Field(description="The other swept axis.")
    other_deg: float = Field(description="Its value during the lab's sweep (deg).")


class AtlasRecord(StrictModel):
    """A singularity atlas: sigma_min and w of the full and position Jacobians over a slice."""

    schema_version: Literal[1] = 1
    record_id: str
    created_at: datetime
    robot: str
    urdf_source: str
    urdf_sha256: str
    tool_link: str
    joint_names: list[str]
    posture_rad: list[float] = Field(description="Every arm joint (joint_names order); the two "
                                     "swept joints' entries are replaced by the grid.")
    axis_a: AtlasAxis = Field(description="Columns of every array.")
    axis_b: AtlasAxis = Field(description="Rows of every array.")
    method: str
    point: str
    arrays: list[AtlasArray]
    arrays_file: str = ARRAYS_FILE
    arrays_sha256: str
    closed_form: str | None = Field(description="The closed form whose factors label the zero "
                                    "sets, if the arm has one.")
    zero_sets: list[ZeroSet]
    thresholds: list[float] = Field(
        default_factory=list, description="sigma_min thresholds drawn as contour lines on the "
        "sigma_min maps (task unit/s per rad/s): the lab's (thresholds_source); empty in older "
        "atlases.")
    thresholds_source: str | None = Field(
        None, description="Where the thresholds come from: a lab name, or jacolab's defaults.")
    sweep_path: AtlasSweepPath | None = Field(
        None, description="The lab's elbow sweep as a segment of the slice, when it lies in it "
        "(ROBOT a lab, or a preset with a shipped lab-<preset> of the same posture); else null.")
    wall_s: float = Field(description="Time to compute the arrays (s), chunks and engines "
                          "included, plotting excluded.")
    engine: str
    chunk_points: int
    provenance: Provenance
    artifacts: list[str] = Field(default_factory=list, description="Figures beside the record.")
    artifacts_sha256: dict[str, str] = Field(
        default_factory=dict, description="SHA-256 of each figure's bytes, by file name "
        "(`jacolab validate` recomputes them); empty in older atlases.")


def save_atlas(record: AtlasRecord, arrays: dict[str, NDArray[np.float32]], out: Path,
               figures: Sequence[tuple[str, Callable[[Path], object]]] = ()) -> Path:
    """Write ``atlas.json`` + ``atlas.npz`` into ``<out>/<record_id>/`` atomically (a staging
    folder renamed into place; an existing folder is never replaced); return the JSON path.

    ``figures`` are ``(file name, writer(path))`` pairs drawn into the staging folder.
    """
    final = Path(out) / record.record_id
    staging = final.with_name(f".{record.record_id}.partial")
    if final.exists():
        raise OutputError(f"{final} already exists; an atlas record is never overwritten.")
    made = False
    try:
        staging.mkdir(parents=True)
        made = True  # only a folder made here is removed below, never one found there
        write_marker(staging)
        with open(staging / ARRAYS_FILE, "wb") as fh:
            np.savez(fh, **arrays)  # type: ignore[arg-type]  # numpy's stub mistypes **kwds
        record.arrays_sha256 = file_sha256(staging / ARRAYS_FILE)
        for name, writer in figures:
            writer(staging / name)
            record.artifacts.append(name)
            record.artifacts_sha256[name] = file_sha256(staging / name)
        text = AtlasRecord.model_validate(record.model_dump()).model_dump_json(indent=1)
        (staging / ATLAS_FILE).write_text(text + "\n", encoding="utf-8")
        drop_marker(staging)
        os.replace(staging, final)
    except OSError as exc:
        raise OutputError(f"Cannot write the atlas under {out}: {exc.strerror}.") from None
    finally:
        if made:
            shutil.rmtree(staging, ignore_errors=True)
    return final / ATLAS_FILE


def load_atlas(path: Path) -> tuple[AtlasRecord, dict[str, NDArray[np.float32]]]:
    """Read an atlas record and its arrays; refuse a hash, name, shape or dtype mismatch."""
    from jacolab.record.io import load_json, read_record_text

    path = Path(path)
    try:
        _file, text = read_record_text(path)
        record = AtlasRecord.model_validate(load_json(text, str(path)))
    except (RecordError, ValidationError) as exc:
        raise OutputError(f"{path} is not a valid atlas record: {exc}") from None
    name = record.arrays_file
    if name in ("", ".", "..") or Path(name).name != name or "\\" in name:
        raise OutputError(f"{path}: arrays_file = {name!r} is not a plain file name beside the "
                          f"atlas (e.g. {ARRAYS_FILE!r}); refused (not read).")
    npz = path.with_name(name)
    if not npz.is_file() or file_sha256(npz) != record.arrays_sha256:
        raise OutputError(f"{npz} is missing or its SHA-256 is not the one {path} states; the "
                          "arrays were changed after the atlas was made.")
    with open(npz, "rb") as fh:
        magic = fh.read(4)
    if magic != b"PK\x03\x04":
        raise OutputError(f"{npz} is not a zip archive (an .npz is one: it starts {magic!r}, "
                          "not b'PK\\x03\\x04'); refused without being loaded.")
    try:
        with np.load(npz, allow_pickle=False) as data:
            arrays = {key: data[key] for key in data.files}
    except ARCHIVE_READ_ERRORS as exc:
        raise OutputError(f"{npz} is not an .npz archive of float32 arrays ({exc}); object "
                          "arrays and pickles are refused without being loaded.") from None
    listed = {a.name: a for a in record.arrays}
    if set(listed) != set(arrays):
        raise OutputError(f"{npz} holds {sorted(arrays)}, {path} lists {sorted(listed)}.")
    grid = [record.axis_b.n, record.axis_a.n]
    for key, entry in listed.items():
        a = arrays[key]
        if list(a.shape) != entry.shape or str(a.dtype) != entry.dtype:
            raise OutputError(f"{npz}: array {key} is {a.dtype} {a.shape}, not {entry.dtype} "
                              f"{tuple(entry.shape)}.")
        if entry.shape != grid:
            raise OutputError(f"{path}: array {key} has shape {tuple(entry.shape)}, but the axes "
                              f"give {tuple(grid)} (axis_b {record.axis_b.joint} n = "
                              f"{record.axis_b.n} rows, axis_a {record.axis_a.joint} n = "
                              f"{record.axis_a.n} columns).")
        if not np.isfinite(a).all():
            raise OutputError(f"{npz}: array {key} holds {int((~np.isfinite(a)).sum())} NaN or "
                              "infinite value(s); an atlas's metrics are finite everywhere.")
        if (float(a.min()), float(a.max())) != (entry.min, entry.max):
            raise OutputError(f"{npz}: array {key} ranges over [{float(a.min()):g}, "
                              f"{float(a.max()):g}], but {path} states [{entry.min:g}, "
                              f"{entry.max:g}].")
    return record, arrays
