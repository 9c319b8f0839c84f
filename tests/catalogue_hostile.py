"""Catalogue rows for the newer surfaces (issue 21): monitor inputs, reproduce and animate of a
record naming paths, ``validate --clean``, sweep grids and atlas chunks. Appended to
:data:`tests.catalogue_cases.CASES` (same :class:`~tests.catalogue_cases.Case` machinery)."""

from __future__ import annotations

import json
import os
import subprocess
from collections.abc import Callable
from pathlib import Path

import numpy as np

from tests.catalogue_cases import (
    ROOT,
    Case,
    chain_urdf,
    copied_record,
    lab_case,
    urdf_case,
    warm_cli,
)

MONITOR = "Monitor inputs, custom records and staging folders (issue 21)"
MOTION = "t,shoulder_joint,elbow_joint\n0,0,0\n0.01,0.1,0.2\n0.02,0.2,0.3\n"


def monitor_file(name: str, write: Callable[[Path], None]) -> Callable[[Path], list[str]]:
    """``jacolab monitor <tmp>/<name> --robot planar --no-save`` after ``write(path)``."""
    def setup(tmp: Path) -> list[str]:
        path = tmp / name
        write(path)
        return ["monitor", str(path), "--robot", "planar", "--no-save"]
    return setup


def _fifo(path: Path) -> None:
    os.mkfifo(path)


def _object_npz(path: Path) -> None:
    q = np.empty((3, 2), dtype=object)
    q[:] = 0.0
    np.savez(path, q=q, joint_names=np.array(["shoulder_joint", "elbow_joint"]),
             t=np.arange(3) * 0.01)


def _complex_npz(path: Path) -> None:
    np.savez(path, q=np.zeros((3, 2)) + 1j, joint_names=np.array(["shoulder_joint", "elbow_joint"]),
             t=np.arange(3) * 0.01)


def _urdf_file_edited(name: Callable[[Path], str], command: str) -> Callable[[Path], list[str]]:
    """A record whose ``robot.urdf_file`` was edited to ``name(tmp)`` (reproduce or animate)."""
    def setup(tmp: Path) -> list[str]:
        folder = copied_record(tmp)
        data = json.loads((folder / "record.json").read_text())
        data["robot"]["urdf_source"] = str(tmp / "gone" / "arm.urdf")
        data["config"]["urdf"] = str(tmp / "gone" / "arm.urdf")
        data["robot"]["urdf_file"] = name(tmp)
        data["robot"]["urdf_copy"] = "urdf/arm.urdf.gz"
        (folder / "record.json").write_text(json.dumps(data))
        return ([command, str(folder), "--no-save"] if command == "reproduce"
                else [command, str(folder), "--out", str(tmp / "x.gif")])
    return setup


def _victim_untouched(tmp: Path) -> None:
    assert not (tmp / "victim.urdf").exists(), "the record's urdf_file was written to"


def _reaped_pid() -> int:
    child = subprocess.Popen(["true"])
    child.wait()
    return child.pid


def _users_partial(tmp: Path) -> list[str]:
    folder = copied_record(tmp)
    mine = folder.parent / ".backup.partial"
    mine.mkdir()
    (mine / "notes.txt").write_text("mine")
    deep = tmp / "records" / "a" / "b" / f".draft.{_reaped_pid()}.partial"
    deep.mkdir(parents=True)
    return ["validate", "--clean", str(tmp / "records")]


def _users_partial_kept(tmp: Path) -> None:
    assert (tmp / "records" / "lab-planar" / ".backup.partial" / "notes.txt").is_file()
    assert list((tmp / "records" / "a" / "b").iterdir()), "a user's folder was removed"


def _no_extracted_copy(tmp: Path) -> None:
    left = list((tmp / "tmpdir").iterdir())
    assert not left, f"left in TMPDIR: {left}"


def _urdf_copy_not_gzip(tmp: Path) -> list[str]:
    args = _urdf_file_edited(lambda t: "arm.urdf", "animate")(tmp)
    folder = Path(args[1])
    (folder / "urdf").mkdir()
    (folder / "urdf" / "arm.urdf.gz").write_text("<robot/>")
    return args


def _with_private_tmpdir(setup: Callable[[Path], list[str]]
                         ) -> Callable[[Path], tuple[int, str]]:
    """Run ``python -m jacolab`` (a warm child) on ``setup``'s arguments in a child whose $TMPDIR is
    ``<tmp>/tmpdir``, so ``after`` can see what it left there."""
    def runner(tmp: Path) -> tuple[int, str]:
        args = setup(tmp)
        (tmp / "tmpdir").mkdir()
        # a warm child: it picks its temporary folder from this environment's TMPDIR
        return warm_cli(args, tmp, extra_env={"TMPDIR": str(tmp / "tmpdir")})
    return runner


def _good_copy_rerun(tmp: Path) -> list[str]:
    """A real custom-arm record (a 3-joint chain) whose URDF is gone: reproduce uses its copy."""
    from jacolab.api import run_lab

    urdf = tmp / "arm.urdf"
    urdf.write_text(chain_urdf(), encoding="utf-8")
    run_lab(None, out=tmp / "records", urdf=str(urdf), tool_link="l3", elbow_joint="j2",
            duration_s=0.05, plots=False)
    urdf.unlink()
    [record] = (tmp / "records").rglob("record.json")
    return ["reproduce", str(record), "--no-save"]


def _sweep(tmp: Path) -> tuple[Path, dict]:
    """A one-run sweep of lab-planar under ``<tmp>/out``: its summary path and parsed JSON."""
    from jacolab.scale.sweep import run_grid

    _summary, path = run_grid("lab-planar", {"duration_s": [0.05]}, out=tmp / "out", workers=1)
    return path, json.loads(path.read_text())


def _sweep_record_edited(tmp: Path) -> list[str]:
    path, data = _sweep(tmp)
    record = tmp / "out" / data["runs"][0]["record"]
    record.write_text(json.dumps(json.loads(record.read_text())))  # same content, new bytes
    return ["validate", str(path)]


def _sweep_lists_invalid(tmp: Path) -> list[str]:
    from jacolab.files import file_sha256

    path, data = _sweep(tmp)
    record = tmp / "out" / data["runs"][0]["record"]
    edited = json.loads(record.read_text())
    del edited["summary"]
    record.write_text(json.dumps(edited))
    data["runs"][0]["record_sha256"] = file_sha256(record)  # the summary agrees: still invalid
    path.write_text(json.dumps(data))
    return ["validate", str(path)]


def _sweep_without_hashes(tmp: Path) -> list[str]:
    path, data = _sweep(tmp)
    for run in data["runs"]:
        del run["record_sha256"]
    path.write_text(json.dumps(data))
    return ["validate", str(path)]


def _nothing_outside(tmp: Path) -> None:
    written = [p for p in tmp.rglob("*") if p.name.startswith("x")]
    assert not written, f"written outside --out: {written}"


def _sweep_evil_name(tmp: Path) -> list[str]:
    (tmp / "evil.toml").write_text('name = "../../x"\nrobot = "planar"\nduration_s = 0.05\n')
    return ["sweep", "./evil.toml", "--grid", "seed=0:2", "--out", str(tmp / "out" / "a" / "b")]


def _golden_copy(tmp: Path) -> list[str]:
    golden = tmp / "golden" / "lab-planar.json"
    golden.parent.mkdir()
    golden.write_bytes((ROOT / "records" / "golden" / "lab-planar.json").read_bytes())
    return ["export", str(golden), "--out", str(tmp / "x.csv")]


DEEP_TOML = "x = " + "[" * 100_000 + "]" * 100_000 + "\n"
MIMIC_ELBOW = chain_urdf().replace('<joint name="j2" type="revolute">',
                                   '<joint name="j2" type="revolute"><mimic joint="j1"/>')


HOSTILE: list[Case] = [
    # escape
    Case(MONITOR, "reproduce-urdf-file-absolute",
         "reproduce a record whose `robot.urdf_file` is an absolute path", 2,
         "is not a plain file name",
         _urdf_file_edited(lambda t: str(t / "victim.urdf"), "reproduce"),
         after=_victim_untouched),
    Case(MONITOR, "animate-urdf-file-dotdot",
         "animate a record whose `robot.urdf_file` is `../../victim.urdf`", 2,
         "is not a plain file name",
         _urdf_file_edited(lambda t: "../../victim.urdf", "animate"), after=_victim_untouched),
    # misleading + leftover
    Case(MONITOR, "animate-urdf-copy-not-gzip",
         "animate a record whose URDF copy is not gzip (nothing left in $TMPDIR)", 2,
         "is not a readable gzip file", mode="custom",
         runner=_with_private_tmpdir(_urdf_copy_not_gzip), after=_no_extracted_copy),
    Case(MONITOR, "reproduce-copy-removed",
         "reproduce a custom arm whose URDF is gone (from the record's copy; nothing left in "
         "$TMPDIR)", 0, "used the record's copy", mode="custom",
         runner=_with_private_tmpdir(_good_copy_rerun), after=_no_extracted_copy),
    Case(MONITOR, "monitor-name-dotdot", "monitor m.csv --name ../x", 2,
         "is not a safe folder name", lambda tmp: (
             (tmp / "m.csv").write_text(MOTION),
             ["monitor", str(tmp / "m.csv"), "--robot", "planar", "--name", "../x", "--out",
              str(tmp / "out")])[1], after=_nothing_outside),
    Case(MONITOR, "sweep-lab-name-dotdot", "sweep a lab file whose `name` is `../../x` (its "
         "summary folder would leave --out)", 2, "sweep summaries to <out>/sweeps/",
         _sweep_evil_name, after=_nothing_outside),
    # data lost
    Case(MONITOR, "clean-users-partial",
         "validate --clean beside a user's `.backup.partial` and a deep `.draft.<pid>.partial`",
         0, "1 valid, 0 invalid", _users_partial, after=_users_partial_kept),
    # hang
    Case(MONITOR, "monitor-fifo", "monitor a FIFO named motion.csv", 2,
         "is a FIFO (named pipe), not a regular file", monitor_file("motion.csv", _fifo),
         mode="subprocess"),
    Case(MONITOR, "sweep-million-runs", "sweep lab-planar --grid seed=0:1000000", 2,
         "--max-runs 1000000", lambda tmp: ["sweep", "lab-planar", "--grid", "seed=0:1000000",
                                            "--out", str(tmp / "out")]),
    # traceback
    Case(MONITOR, "lab-file-deep-arrays", "a lab file with an array nested 100 000 levels deep",
         2, "nests arrays or tables too deeply", lab_case(DEEP_TOML)),
    Case(MONITOR, "sweep-fifo-lab-file", "sweep ./lab.toml where lab.toml is a FIFO", 2,
         "is not a regular file", lambda tmp: (os.mkfifo(tmp / "lab.toml"),
                                               ["sweep", "./lab.toml", "--grid", "seed=0:2",
                                                "--out", str(tmp / "out")])[1],
         mode="subprocess"),
    Case(MONITOR, "monitor-object-npz", "an .npz whose q is an object array", 2,
         "refused", monitor_file("m.npz", _object_npz)),
    Case(MONITOR, "monitor-npz-not-zip", "an .npz that is not a zip archive", 2,
         "is not a zip archive", monitor_file("m.npz", lambda p: p.write_text(MOTION))),
    Case(MONITOR, "monitor-utf16-bom", "a UTF-16 CSV with a byte-order mark", 2,
         "encoding problem", monitor_file("m.csv", lambda p: p.write_bytes(
             MOTION.encode("utf-16")))),
    Case(MONITOR, "monitor-huge-field", "a CSV with a 200 000-character field", 2,
         "cannot be split into rows", monitor_file("m.csv", lambda p: p.write_text(
             't,shoulder_joint,elbow_joint\n0,"' + "1" * 200_000 + '",0\n'))),
    Case(MONITOR, "monitor-time-overflow", "times -1e308 and 1e308", 2,
         "overflows once the times are shifted", monitor_file("m.csv", lambda p: p.write_text(
             "t,shoulder_joint,elbow_joint\n-1e308,0,0\n1e308,0,0\n"))),
    # misleading
    Case(MONITOR, "export-golden", "export a golden reference (records/golden/lab-planar.json)",
         2, "is a golden reference, not an evidence record", _golden_copy),
    Case(MONITOR, "monitor-utf16-no-bom", "a UTF-16 CSV without a byte-order mark", 2,
         "without a byte-order mark", monitor_file("m.csv", lambda p: p.write_bytes(
             MOTION.encode("utf-16-le")))),
    # wrong
    Case(MONITOR, "monitor-joint-1e300", "a sample with a joint at 1e300 rad", 2,
         "has elbow_joint = 1e+300, which is not a physical joint position",
         monitor_file("m.csv", lambda p: p.write_text(
             "t,shoulder_joint,elbow_joint\n0,0,0\n0.01,0,1e300\n0.02,0,0\n"))),
    Case(MONITOR, "monitor-degrees", "a CSV in degrees (shoulder 90, elbow 150) without "
         "--degrees", 2, "looks like it holds degrees, not radians",
         monitor_file("m.csv", lambda p: p.write_text(
             "t,shoulder_joint,elbow_joint\n0,0,0\n0.01,45,100\n0.02,90,150\n"))),
    Case(MONITOR, "monitor-times-collapse", "times near 1e16 s (2 s apart in a double)", 2,
         "resolves only 2 s", monitor_file("m.csv", lambda p: p.write_text(
             "t,shoulder_joint,elbow_joint\n1e16,0,0\n10000000000000002,0,0\n10000000000000004,0,0\n"))),
    # silent accept
    Case(MONITOR, "mimic-elbow", "a URDF whose elbow j2 is `<mimic joint=\"j1\"/>`", 2,
         "is a mimic joint", urdf_case(MIMIC_ELBOW)),
    Case(MONITOR, "monitor-complex-npz", "an .npz whose q holds complex numbers", 2,
         "q holds complex numbers", monitor_file("m.npz", _complex_npz)),
    Case(MONITOR, "monitor-parquet-as-csv", "Parquet bytes under a .csv name", 2,
         "holds a Parquet file", monitor_file("m.csv", lambda p: p.write_bytes(
             b"PAR1" + b"\0" * 40 + b"PAR1"))),
    Case(MONITOR, "sweep-run-record-edited", "a sweep summary whose listed record.json was "
         "rewritten after the sweep", 2, "was modified after the sweep", _sweep_record_edited),
    Case(MONITOR, "sweep-lists-invalid-record", "a sweep summary listing an invalid record "
         "(its hash updated to match)", 2, "is not a valid record", _sweep_lists_invalid),
    Case(MONITOR, "sweep-summary-without-hashes", "an older sweep summary without record "
         "hashes", 0, "no hashes recorded for 1 listed record(s)", _sweep_without_hashes),
    Case(MONITOR, "sweep-empty-grid", "sweep lab-planar --grid seed=,", 2, "lists no values",
         lambda tmp: ["sweep", "lab-planar", "--grid", "seed=,", "--out", str(tmp / "out")]),
    Case(MONITOR, "atlas-negative-chunk", "atlas planar --chunk -5", 2,
         "--chunk -5 is not allowed", lambda tmp: ["atlas", "planar", "--joints",
                                                   "shoulder_joint,elbow_joint",
                                                   "--grid", "8", "--chunk", "-5", "--out",
                                                   str(tmp / "out")]),
]
