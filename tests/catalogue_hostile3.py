"""Catalogue rows of the third pass on issue 21: atlases (their hashes, postures, axes and files),
models Pinocchio trusts, records too big to read back, notes for files without hashes, damaged
MCAP chunks, temporary URDF copies under SIGTERM, and other files given where a record is read.
Appended to :data:`tests.catalogue_cases.CASES` (same :class:`~tests.catalogue_cases.Case`)."""

from __future__ import annotations

import atexit
import functools
import json
import shutil
import signal
import struct
import subprocess
import tempfile
import zlib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from jacolab.files import file_sha256
from tests.catalogue_cases import HANG_GUARD_S, Case, _paused_save, chain_urdf
from tests.catalogue_hostile import MOTION, _good_copy_rerun, _sweep

GROUP = "Atlases, record sizes, damaged bags and other files (issue 21, third pass)"
PLANAR_JOINTS = "shoulder_joint,elbow_joint"


# ---- atlases ---------------------------------------------------------------------------------

@functools.cache
def _base_atlas() -> Path:
    """A real 8 x 8 atlas of the planar preset with its figure (made once), to copy and break."""
    from jacolab.report.atlas_plot import plot_atlas
    from jacolab.scale.atlas import run_atlas

    out = Path(tempfile.mkdtemp(prefix="jacolab-catalogue-atlas-"))
    atexit.register(shutil.rmtree, out, ignore_errors=True)  # no leftover in $TMPDIR
    _record, path = run_atlas("planar", PLANAR_JOINTS.split(","), 8, out=out, command="test",
                              write_plot=plot_atlas)
    return path.parent


def _atlas_copy(tmp: Path) -> Path:
    dst = tmp / "records" / "atlas" / "planar" / _base_atlas().name
    shutil.copytree(_base_atlas(), dst)
    return dst


def _edited_atlas(edit: Callable[[Path, dict[str, Any]], None],
                  *extra: str) -> Callable[[Path], list[str]]:
    """``jacolab validate`` of a copy of the atlas after ``edit(folder, atlas_json)``."""
    def setup(tmp: Path) -> list[str]:
        folder = _atlas_copy(tmp)
        data = json.loads((folder / "atlas.json").read_text())
        edit(folder, data)
        (folder / "atlas.json").write_text(json.dumps(data))
        return ["validate", *extra, str(folder / "atlas.json")]
    return setup


def _arrays_rewritten(write: Callable[[Path], None]) -> Callable[[Path, dict[str, Any]], None]:
    """Replace atlas.npz by ``write(path)`` and update the atlas's hash to match it."""
    def edit(folder: Path, data: dict[str, Any]) -> None:
        write(folder / "atlas.npz")
        data["arrays_sha256"] = file_sha256(folder / "atlas.npz")
    return edit


def _nan_arrays(path: Path) -> None:
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    arrays["full.w"][2, 3] = np.nan
    np.savez(path, **arrays)


def _object_arrays(path: Path) -> None:
    np.savez(path, **{"full.sigma_min": np.empty((8, 8), dtype=object)})


def _figure_rewritten(folder: Path, data: dict[str, Any]) -> None:
    (folder / "atlas.png").write_bytes(b"\x89PNG not the figure the atlas drew")


def _figure_hashes_dropped(folder: Path, data: dict[str, Any]) -> None:
    del data["artifacts_sha256"]


def _chain_file(tmp: Path, text: str) -> Path:
    path = tmp / "arm.urdf"
    path.write_text(text, encoding="utf-8")
    return path


def _custom_atlas(text: str, joints: str, *extra: str) -> Callable[[Path], list[str]]:
    def setup(tmp: Path) -> list[str]:
        return ["atlas", "--urdf", str(_chain_file(tmp, text)), "--tool-link", "l3", "--joints",
                joints, "--grid", "4", *extra, "--out", str(tmp / "out")]
    return setup


PRISMATIC_J3 = chain_urdf().replace('<joint name="j3" type="revolute">',
                                    '<joint name="j3" type="prismatic">')


def _planar_urdf(edit: Callable[[str], str]) -> Callable[[Path], Path]:
    """A copy of the planar preset's URDF with ``edit`` applied to its text."""
    def make(tmp: Path) -> Path:
        from jacolab.robot.sources import PRESETS, resolve_urdf

        text = resolve_urdf(PRESETS["planar"].urdf).read_text(encoding="utf-8")
        edited = edit(text)
        assert edited != text
        return _chain_file(tmp, edited)
    return make


NEGATIVE_MASS = _planar_urdf(lambda t: t.replace('<mass value="1.000000"/>',
                                                 '<mass value="-1.000000"/>', 1))
NEGATIVE_INERTIA = _planar_urdf(lambda t: t.replace('iyy="0.020833"', 'iyy="-0.020833"', 1))


def _pinocchio_run(make: Callable[[Path], Path]) -> Callable[[Path], list[str]]:
    def setup(tmp: Path) -> list[str]:
        return ["run", "--urdf", str(make(tmp)), "--tool-link", "tool", "--elbow-joint",
                "elbow_joint", "--engine", "pinocchio", "--duration", "0.05", "--no-save"]
    return setup


def _pinocchio_atlas(make: Callable[[Path], Path]) -> Callable[[Path], list[str]]:
    def setup(tmp: Path) -> list[str]:
        return ["atlas", "--urdf", str(make(tmp)), "--tool-link", "tool", "--joints",
                PLANAR_JOINTS, "--grid", "4", "--out", str(tmp / "out")]
    return setup


def _no_atlas_written(tmp: Path) -> None:
    written = list((tmp / "out").rglob("*.json")) if (tmp / "out").exists() else []
    assert not written, f"an atlas was written: {written}"


# ---- other surfaces ---------------------------------------------------------------------------

def _nothing_under_out(tmp: Path) -> None:
    assert not (tmp / "out").exists() or not any((tmp / "out").rglob("*")), \
        "something was written under --out"


def _sweep_hashes_dropped(tmp: Path) -> list[str]:
    path, data = _sweep(tmp)
    for run in data["runs"]:
        del run["record_sha256"]
    path.write_text(json.dumps(data))
    folder = _atlas_copy(tmp)
    atlas = json.loads((folder / "atlas.json").read_text())
    del atlas["artifacts_sha256"]
    (folder / "atlas.json").write_text(json.dumps(atlas))
    return ["validate", "--json", str(path), str(folder / "atlas.json")]


def _damaged_mcap_chunk(tmp: Path) -> list[str]:
    """A ROS 2 bag (MCAP, written by rosbags) whose chunk states its CRC-32 (rosbags writes 0:
    none), then four bytes inside the chunk's records flipped: the CRC no longer matches."""
    from tests.run.test_motion import write_bag

    t = np.arange(30) * 0.01
    q = np.column_stack([np.linspace(0, 0.5, 30), np.linspace(0.3, 1.2, 30)])
    folder = write_bag(tmp / "bag", t, q, ["shoulder_joint", "elbow_joint"], storage="mcap")
    [mcap] = folder.glob("*.mcap")
    data = bytearray(mcap.read_bytes())
    pos = 8  # after the magic: records are opcode (1 byte), length (u64), body
    while data[pos] != 0x06:  # the chunk record
        pos += 9 + struct.unpack_from("<Q", data, pos + 1)[0]
    body = pos + 9  # start, end (u64 each), uncompressed size (u64), CRC (u32), compression
    compression = struct.unpack_from("<I", data, body + 28)[0]
    size_at = body + 32 + compression
    records = size_at + 8
    length = struct.unpack_from("<Q", data, size_at)[0]
    struct.pack_into("<I", data, body + 24, zlib.crc32(bytes(data[records:records + length])))
    for i in range(4):
        data[records + length // 2 + i] ^= 0xFF
    mcap.write_bytes(bytes(data))
    return ["monitor", str(folder), "--robot", "planar", "--no-save"]


def _sigterm_while_copy_extracted(tmp: Path) -> tuple[int, str]:
    """``jacolab reproduce`` of a custom arm whose URDF is gone (so the record's copy is unpacked
    into $TMPDIR), SIGTERM'd while its save waits in the staging folder (the save's FIFO hook):
    the copy exists at that moment, and nothing may be left in $TMPDIR afterwards."""
    args = _good_copy_rerun(tmp)
    args = [a for a in args if a != "--no-save"] + ["--out", str(tmp / "rerun")]
    tmpdir = tmp / "tmpdir"
    tmpdir.mkdir()
    proc, writer = _paused_save(args, tmp, env={"TMPDIR": str(tmpdir)},
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    held = sorted(p.name for p in tmpdir.iterdir())
    if writer is not None:
        proc.send_signal(signal.SIGTERM)
    so, se = proc.communicate(timeout=HANG_GUARD_S)
    if writer is not None:
        writer.close()
    text = (so + se).decode(errors="replace")
    assert writer is not None, f"the rerun ended before its save reached the pause: {text}"
    assert any(n.startswith("jacolab-urdf-") for n in held), \
        f"no URDF copy in $TMPDIR while paused: {held}"
    return proc.returncode, text


def _tmpdir_empty(tmp: Path) -> None:
    left = list((tmp / "tmpdir").iterdir())
    assert not left, f"left in TMPDIR: {left}"


def _other_file(kind: str, command: str) -> Callable[[Path], list[str]]:
    """``command`` (animate, reproduce, export) given an atlas record or a sweep summary."""
    def setup(tmp: Path) -> list[str]:
        path = _atlas_copy(tmp) / "atlas.json" if kind == "atlas" else _sweep(tmp)[0]
        if command == "reproduce":
            return ["reproduce", str(path), "--no-save"]
        return [command, str(path), "--out", str(tmp / ("x.gif" if command == "animate"
                                                         else "x.csv"))]
    return setup


HOSTILE3: list[Case] = [
    # atlas hashes (item 1)
    Case(GROUP, "atlas-figure-edited", "an atlas whose atlas.png was rewritten after it was made",
         2, "was modified after the atlas was made", _edited_atlas(_figure_rewritten)),
    Case(GROUP, "atlas-without-figure-hashes", "an older atlas without figure hashes", 0,
         "no hashes recorded for 1 listed figure(s)", _edited_atlas(_figure_hashes_dropped)),
    # posture and axes (items 2, 3)
    Case(GROUP, "atlas-posture-outside-limits", "atlas --posture 0,0,5 of an arm whose j3 is "
         "limited to [-3, 3] rad", 2, "holds j3 of custom-arm at 5 rad, outside its URDF limits "
         "[-3, 3] rad", _custom_atlas(chain_urdf(), "j1,j2", "--posture", "0,0,5"),
         after=_no_atlas_written),
    Case(GROUP, "atlas-prismatic-axis", "atlas --joints j2,j3 where j3 is prismatic", 2,
         "'j3' of custom-arm is a prismatic joint", _custom_atlas(PRISMATIC_J3, "j2,j3"),
         after=_no_atlas_written),
    Case(GROUP, "atlas-rank-deficient-slice", "atlas of a planar chain (its position Jacobian "
         "has rank 2 everywhere: sigma_min = 0 over the whole slice)", 0, "position.sigma_min "
         "min 0 max 0", _custom_atlas(chain_urdf(), "j1,j2")),
    Case(GROUP, "atlas-negative-workers", "atlas planar --workers -3", 2,
         "--workers -3: give at least 1 worker process",
         lambda tmp: ["atlas", "planar", "--joints", PLANAR_JOINTS, "--grid", "4", "--workers",
                      "-3", "--out", str(tmp / "out")]),
    # models Pinocchio trusts (item 4)
    Case(GROUP, "pinocchio-negative-mass", "run --engine pinocchio of the planar preset's URDF "
         "with a link mass of -1 kg", 2, "<inertial> mass value = -1 kg",
         _pinocchio_run(NEGATIVE_MASS)),
    Case(GROUP, "pinocchio-atlas-negative-mass", "atlas (Pinocchio) of the same URDF", 2,
         "<inertial> mass value = -1 kg", _pinocchio_atlas(NEGATIVE_MASS),
         after=_no_atlas_written),
    Case(GROUP, "pinocchio-negative-inertia", "run --engine pinocchio of the planar URDF with "
         "iyy < 0", 2, "inertia iyy = -0.020833 kg m^2", _pinocchio_run(NEGATIVE_INERTIA)),
    # a record the reader could not read back (item 5)
    Case(GROUP, "record-too-big-to-read", "run lab-planar --duration 10000 --max-ticks "
         "100000000 (10 million ticks: a record over 256 MiB)", 2,
         "above the 256 MiB that jacolab's record reader accepts",
         lambda tmp: ["run", "lab-planar", "--duration", "10000", "--max-ticks", "100000000",
                      "--no-plots", "--out", str(tmp / "out")], after=_nothing_under_out),
    # notes (item 6)
    Case(GROUP, "validate-json-no-hashes", "validate --json of a sweep summary and an atlas "
         "written without hashes (each file's notes say so)", 0,
         "no hashes recorded for 1 listed figure(s)", _sweep_hashes_dropped),
    # damaged MCAP (item 8)
    Case(GROUP, "monitor-mcap-crc-mismatch", "a ROS 2 MCAP bag whose chunk CRC no longer "
         "matches (4 bytes flipped inside the chunk)", 2, "is damaged: reading stopped after 0 "
         "message(s) (ReaderError: Chunk checksum mismatch.)", _damaged_mcap_chunk),
    # temporary files under a signal (item 9)
    Case(GROUP, "reproduce-sigterm-urdf-copy", "SIGTERM to reproduce while the record's URDF "
         "copy is unpacked in $TMPDIR (its save paused)", 143, "Terminated", mode="custom",
         runner=_sigterm_while_copy_extracted, after=_tmpdir_empty),
    # the fresh catalogue's misses
    Case(GROUP, "atlas-arrays-file-escape", "an atlas whose arrays_file is "
         "`../../../x.npz`", 2, "is not a plain file name beside the atlas",
         _edited_atlas(lambda f, d: d.update(arrays_file="../../../x.npz"))),
    Case(GROUP, "atlas-arrays-file-absolute", "an atlas whose arrays_file is `/etc/passwd`", 2,
         "is not a plain file name beside the atlas",
         _edited_atlas(lambda f, d: d.update(arrays_file="/etc/passwd"))),
    Case(GROUP, "atlas-npz-object", "an atlas.npz holding an object array (hash updated)", 2,
         "object arrays and pickles are refused", _edited_atlas(_arrays_rewritten(
             _object_arrays))),
    Case(GROUP, "atlas-npz-not-zip", "an atlas.npz that is text (hash updated)", 2,
         "is not a zip archive", _edited_atlas(_arrays_rewritten(
             lambda p: p.write_text("hello")))),
    Case(GROUP, "atlas-npz-nan", "an atlas.npz with a NaN in full.w (hash updated)", 2,
         "array full.w holds 1 NaN or infinite value(s)", _edited_atlas(_arrays_rewritten(
             _nan_arrays))),
    Case(GROUP, "atlas-axis-n-edited", "an atlas whose axis_a.n was edited to 10^12", 2,
         "but the axes give (8, 1000000000000)",
         _edited_atlas(lambda f, d: d["axis_a"].update(n=10**12))),
    Case(GROUP, "animate-atlas", "animate an atlas.json", 2, "is an atlas record",
         _other_file("atlas", "animate")),
    Case(GROUP, "reproduce-atlas", "reproduce an atlas.json", 2, "is an atlas record",
         _other_file("atlas", "reproduce")),
    Case(GROUP, "export-atlas", "export an atlas.json", 2, "is an atlas record",
         _other_file("atlas", "export")),
    Case(GROUP, "animate-sweep", "animate a sweep.json", 2, "is a sweep summary",
         _other_file("sweep", "animate")),
    Case(GROUP, "reproduce-sweep", "reproduce a sweep.json", 2, "is a sweep summary",
         _other_file("sweep", "reproduce")),
    Case(GROUP, "export-sweep", "export a sweep.json", 2, "is a sweep summary",
         _other_file("sweep", "export")),
    Case(GROUP, "sweep-grid-value-origin", "sweep lab-planar --grid duration_s=-1,0.05 (the "
         "message blamed --duration)", 2, "from --grid duration_s at grid point duration_s=-1",
         lambda tmp: ["sweep", "lab-planar", "--grid", "duration_s=-1,0.05", "--out",
                      str(tmp / "out")]),
    Case(GROUP, "monitor-topic-on-csv", "monitor m.csv --topic /arm/joint_states (a bag option "
         "on a CSV was silently ignored)", 2, "applies to ROS 2 bags only",
         lambda tmp: ((tmp / "m.csv").write_text(MOTION),
                      ["monitor", str(tmp / "m.csv"), "--robot", "planar", "--topic",
                       "/arm/joint_states", "--no-save"])[1]),
]
