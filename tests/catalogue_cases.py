"""The failure catalogue as data: every bad input or fault jacolab is tested against.

Each :class:`Case` is one row of ``docs/failure-catalogue.md`` (written by
``docs/make_catalogue.py``) and one test in ``tests/test_catalogue.py``. A case builds its inputs
in a fresh temporary folder (``setup`` returns the ``jacolab`` arguments), runs them in process
(Typer's CliRunner), in a subprocess (models that once crashed the interpreter, signals, a full
stdout, FIFOs and devices that once hung it), or through a custom ``runner``; the test asserts the
exit code, that the message contains ``message``, that no traceback is shown, and ``after``.

Nothing here is mocked: URDFs are parsed by the real checker and PyBullet, records are real runs
of lab-planar, disk-full is the kernel's ENOSPC from ``/dev/full``, signals are real signals.
"""

from __future__ import annotations

import atexit
import errno
import hashlib
import json
import os
import shlex
import shutil
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, BinaryIO

from jacolab.record.io import PAUSE_ENV
from jacolab.record.staging import MARKER as STAGING_MARKER
from tests import warm
from tests.processes import read_stderr_until

ROOT = Path(__file__).resolve().parent.parent
PYTHON = sys.executable
TINY = ["--duration", "0.05"]
HANG_GUARD_S = 600.0
"""A child still running this long is hung and is killed (a guard, never a timed assertion)."""


@dataclass(frozen=True)
class Case:
    """One catalogue row: what is fed in, the exit code, and a phrase the message must hold."""

    group: str
    id: str
    input: str
    exit: int
    message: str
    setup: Callable[[Path], list[str]] | None = None
    mode: str = "inproc"  # inproc | subprocess | custom (child processes) | api (in process)
    runner: Callable[[Path], tuple[int, str]] | None = None
    after: Callable[[Path], None] | None = None


# ---------------------------------------------------------------- helpers building inputs
def chain_urdf(n: int = 3, *, axis: str = "0 0 1", origin: str = "0.1 0 0", rpy: str = "0 0 0",
               lower: str = "-3", upper: str = "3", kind: str = "revolute",
               dup_joint: bool = False, dup_link: bool = False, extra: str = "",
               limit_extra: str = "") -> str:
    """A planar serial chain base -> l1 -> ... -> ln of ``n`` joints j1..jn (0.1 m apart along x,
    axes along z), whose elbow j2 straightens at 0."""
    links = ['<link name="base"/>'] + [
        f'<link name="l{i}"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" '
        f'iyy="0.01" iyz="0" izz="0.01"/></inertial></link>' for i in range(1, n + 1)]
    if dup_link:
        links.append('<link name="l1"/>')
    joints = []
    for i in range(1, n + 1):
        name = "j1" if dup_joint and i == 2 else f"j{i}"
        parent = "base" if i == 1 else f"l{i - 1}"
        joints.append(
            f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="l{i}"/>'
            f'<origin xyz="{origin}" rpy="{rpy}"/><axis xyz="{axis}"/>'
            f'<limit lower="{lower}" upper="{upper}" effort="10" velocity="2" {limit_extra}/>'
            '</joint>')
    return ('<?xml version="1.0"?>\n<robot name="t">\n' + "\n".join(links) + "\n"
            + "\n".join(joints) + "\n" + extra + "</robot>\n")


def urdf_case(text: str, command: str = "run", tool: str = "l3", elbow: str = "j2"
              ) -> Callable[[Path], list[str]]:
    def setup(tmp: Path) -> list[str]:
        path = tmp / "arm.urdf"
        path.write_text(text, encoding="utf-8")
        if command == "check":
            return ["check", "--urdf", str(path), "--tool-link", tool, "--no-postures"]
        return ["run", "--urdf", str(path), "--tool-link", tool, "--elbow-joint", elbow, *TINY,
                "--no-save"]
    return setup


def lab_case(body: str, *extra: str) -> Callable[[Path], list[str]]:
    """A lab file (planar, tiny) with ``body`` appended, run into ``<tmp>/out``."""
    def setup(tmp: Path) -> list[str]:
        path = tmp / "my-lab.toml"
        path.write_text('robot = "planar"\njacobian = "position"\nduration_s = 0.05\n' + body,
                        encoding="utf-8")
        return ["run", str(path), "--out", str(tmp / "out"), "--no-plots", *extra]
    return setup


def run_case(*args: str) -> Callable[[Path], list[str]]:
    def setup(tmp: Path) -> list[str]:
        return [*args, "--out", str(tmp / "out")] if args and args[0] == "run" else list(args)
    return setup


def nothing_outside(tmp: Path) -> None:
    """Nothing was written beside the inputs: only the lab file and (maybe) ``out``."""
    extra = {p.name for p in tmp.iterdir()} - {"my-lab.toml", "out", "arm.urdf", "records"}
    assert not extra, f"written outside --out: {extra}"
    for escape in ("../../escape", "../../../../x", "/tmp/jacolab-abs"):
        assert not (tmp / "out" / escape).resolve().exists(), f"written to {escape}"
    out = tmp / "out"
    assert not out.exists() or not any(out.rglob("record.json")), "a record was written"


def _empty(folder: Path) -> None:
    assert not any(folder.iterdir()), f"written through a link into {folder}"


def no_partials(tmp: Path) -> None:
    left = [p for p in tmp.rglob("*.partial")]
    assert not left, f"staging folders left: {left}"


_BASE: dict[str, Path] = {}


def base_record() -> Path:
    """A real lab-planar record folder with plots (run once per session), to copy and break."""
    if "dir" not in _BASE:
        import tempfile

        from jacolab.api import run_lab
        from jacolab.record.io import record_dir

        out = Path(tempfile.mkdtemp(prefix="jacolab-catalogue-"))
        atexit.register(shutil.rmtree, out, ignore_errors=True)  # no leftover in $TMPDIR
        record = run_lab("lab-planar", out=out, plots=True, duration_s=0.05)
        _BASE["dir"] = record_dir(out, record)
    return _BASE["dir"]


def copied_record(tmp: Path) -> Path:
    """A fresh copy of the base record folder as ``<tmp>/records/lab-planar/<id>/``."""
    src = base_record()
    dst = tmp / "records" / "lab-planar" / src.name
    shutil.copytree(src, dst)
    return dst


def animate_case(*args: str, existing: str | None = None) -> Callable[[Path], list[str]]:
    """``jacolab animate`` on a copy of the base record; ``existing`` names a file (relative to
    ``tmp``) made first, ``{record}`` in ``args`` is the record folder."""
    def setup(tmp: Path) -> list[str]:
        folder = copied_record(tmp)
        if existing is not None:
            (tmp / existing).write_bytes(b"not to be replaced")
        return ["animate", *(a.format(record=folder, tmp=tmp) for a in args)]
    return setup


def unchanged(name: str) -> Callable[[Path], None]:
    def after(tmp: Path) -> None:
        assert (tmp / name).read_bytes() == b"not to be replaced"
    return after


SHIPPED_SHA = ".shipped-lab-planar.sha256"


def _shipped_planar() -> Path:
    from jacolab._data import golden_dir

    return golden_dir() / "lab-planar.json"


def golden_update_case(clone: bool) -> Callable[[Path], list[str]]:
    """``golden --update lab-planar`` with no --dir, run in ``tmp`` (the test's cwd): a plain
    folder, or a second clone (a jacolab pyproject.toml beside records/golden/). Notes the
    digest of the installed package's golden first, so ``after`` can see it is untouched."""
    def setup(tmp: Path) -> list[str]:
        digest = hashlib.sha256(_shipped_planar().read_bytes()).hexdigest()
        (tmp / SHIPPED_SHA).write_text(digest)
        if clone:
            (tmp / "pyproject.toml").write_text('[project]\nname = "jacolab"\nversion = "0"\n')
            (tmp / "records" / "golden").mkdir(parents=True)
        return ["golden", "--update", "lab-planar"]
    return setup


def shipped_golden_untouched(wrote_clone: bool) -> Callable[[Path], None]:
    def after(tmp: Path) -> None:
        digest = hashlib.sha256(_shipped_planar().read_bytes()).hexdigest()
        assert digest == (tmp / SHIPPED_SHA).read_text(), "the installed golden was rewritten"
        written = (tmp / "records" / "golden" / "lab-planar.json").is_file()
        assert written == wrote_clone, f"records/golden/lab-planar.json written: {written}"
    return after


def edited(edit: Callable[[dict[str, Any]], None]) -> Callable[[Path], list[str]]:
    """validate a copy of the base record whose JSON was edited by ``edit``."""
    def setup(tmp: Path) -> list[str]:
        folder = copied_record(tmp)
        data = json.loads((folder / "record.json").read_text())
        edit(data)
        (folder / "record.json").write_text(json.dumps(data))
        return ["validate", str(folder / "record.json")]
    return setup


def text_record(make: Callable[[str], str | bytes]) -> Callable[[Path], list[str]]:
    """validate a copy of the base record whose text was replaced by ``make(text)``."""
    def setup(tmp: Path) -> list[str]:
        folder = copied_record(tmp)
        target = folder / "record.json"
        new = make(target.read_text())
        if isinstance(new, bytes):
            target.write_bytes(new)
        else:
            target.write_text(new)
        return ["validate", str(target)]
    return setup


def _sha(path: str | Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def artifact_escape(kind: str) -> Callable[[Path], list[str]]:
    def setup(tmp: Path) -> list[str]:
        folder = copied_record(tmp)
        secret = tmp / "secret.txt"
        secret.write_text("top secret\n")
        data = json.loads((folder / "record.json").read_text())
        art = data["artifacts"][0]
        if kind == "dotdot":
            art["path"], art["sha256"] = "../../../secret.txt", _sha(secret)
        elif kind == "absolute":
            art["path"], art["sha256"] = "/etc/passwd", _sha("/etc/passwd")
        else:  # a link inside the folder pointing out of it
            (folder / art["path"]).unlink()
            (folder / art["path"]).symlink_to(secret)
            art["sha256"] = _sha(secret)
        (folder / "record.json").write_text(json.dumps(data))
        return ["validate", str(folder)]
    return setup


def named(lab: str | None = None, record_id: str | None = None, config_name: str | None = None
          ) -> Callable[[dict[str, Any]], None]:
    def edit(data: dict[str, Any]) -> None:
        if lab is not None:
            data["lab"] = lab
        if record_id is not None:
            data["record_id"] = record_id
        if config_name is not None:
            data["config"]["name"] = config_name
    return edit


def reproduce_crafted(tmp: Path) -> list[str]:
    folder = copied_record(tmp)
    data = json.loads((folder / "record.json").read_text())
    data["lab"] = data["config"]["name"] = "../../../../x"
    (folder / "record.json").write_text(json.dumps(data))
    return ["reproduce", str(folder / "record.json"), "--out", str(tmp / "out")]


def tree(build: Callable[[Path], None], command: str = "validate") -> Callable[[Path], list[str]]:
    """``jacolab validate <tmp>/tree`` after ``build(tree)`` made links, FIFOs, ..."""
    def setup(tmp: Path) -> list[str]:
        root = tmp / "tree"
        root.mkdir()
        build(root)
        return [command, str(root)]
    return setup


def _link_out(root: Path) -> None:
    outside = copied_record(root.parent)
    (root / "x").mkdir()
    (root / "x" / "record.json").symlink_to(outside / "record.json")


def _dir_loop(root: Path) -> None:
    shutil.copytree(base_record(), root / "lab-planar" / "r1")
    (root / "lab-planar" / "loop").symlink_to(root)


def _file_loop(root: Path) -> None:
    (root / "r").mkdir()
    (root / "r" / "record.json").symlink_to(root / "r" / "record.json")


def _fifo(root: Path) -> None:
    (root / "r").mkdir()
    os.mkfifo(root / "r" / "record.json")


def _dev_zero_link(root: Path) -> None:
    (root / "r").mkdir()
    (root / "r" / "record.json").symlink_to("/dev/zero")


def fifo_named(tmp: Path) -> list[str]:
    os.mkfifo(tmp / "record.json")
    return ["validate", str(tmp / "record.json")]


def huge_record(tmp: Path) -> list[str]:
    path = tmp / "r" / "record.json"
    path.parent.mkdir()
    with open(path, "wb") as fh:  # sparse: no disk space used
        fh.truncate(257 * 2**20)
    return ["validate", str(path)]


def deep_record(tmp: Path) -> list[str]:
    path = tmp / "record.json"
    path.write_text('{"a": ' + "[" * 100_000 + "]" * 100_000 + "}")
    return ["validate", str(path)]


def labs_dir_link_out(tmp: Path) -> list[str]:
    outside = tmp / "outside.toml"
    outside.write_text('robot = "planar"\nduration_s = 0.05\n')
    labs = tmp / "labs"
    labs.mkdir()
    (labs / "evil.toml").symlink_to(outside)
    os.environ["JACOLAB_LABS"] = str(labs)
    return ["run", "evil", "--no-save"]


# ---------------------------------------------------------------- custom runners
def _popen(args: list[str], cwd: Path, extra_env: dict[str, str] | None = None, **kw: Any
           ) -> subprocess.Popen[bytes]:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "COLUMNS": "200", **(extra_env or {})}
    env.pop("JACOLAB_LABS", None)
    return subprocess.Popen([PYTHON, "-m", "jacolab", *args], cwd=cwd, env=env, **kw)


def warm_cli(args: list[str], cwd: Path, extra_env: dict[str, str] | None = None
             ) -> tuple[int, str]:
    """``python -m jacolab ARGS`` in a warm child (:mod:`tests.warm`: its own process, cwd,
    environment and fds 0-2, without the interpreter start): for the cases whose process
    boundary is not what is tested (a signal or import-time behaviour is, and stays cold)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), "COLUMNS": "200", **(extra_env or {})}
    env.pop("JACOLAB_LABS", None)
    proc = warm.run(args, cwd=cwd, env=env, timeout=HANG_GUARD_S)
    return proc.returncode, (proc.stdout + proc.stderr).decode(errors="replace")


def signal_mid_run(sig: int) -> Callable[[Path], tuple[int, str]]:
    """A long lab-ur5 run, signalled once its progress bar shows it ticking (rich draws the bar
    on a pipe when TTY_COMPATIBLE=1 and TTY_INTERACTIVE=1). No race: the bar is drawn after the
    CLI's signal handlers are installed, at the 100th tick, with 249 900 ticks (250 s at
    1 kHz) still to run, so however slow the machine the signal lands mid-run; no sleep."""
    def runner(tmp: Path) -> tuple[int, str]:
        proc = _popen(["run", "lab-ur5", "--duration", "250", "--out", str(tmp / "out")], tmp,
                      stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                      extra_env={"TTY_COMPATIBLE": "1", "TTY_INTERACTIVE": "1"})
        seen = read_stderr_until(proc, b"ticking")
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=HANG_GUARD_S)
        assert not list((tmp / "out").rglob("record.json")), "the run was not interrupted"
        return proc.returncode, (seen + err + out).decode(errors="replace")
    return runner


SIGNAL_AT_IMPORT = """
import builtins, os, signal, sys
real_import = builtins.__import__
def importing(name, *args, **kwargs):
    if name == "jacolab.cli":
        builtins.__import__ = real_import
        os.kill(os.getpid(), signal.{sig})
    return real_import(name, *args, **kwargs)
builtins.__import__ = importing
sys.argv = ["jacolab", *sys.argv[1:]]
from jacolab.__main__ import main
main()
"""


def signal_while_starting(sig: int) -> Callable[[Path], tuple[int, str]]:
    """``jacolab run lab-ur5`` signalled while the entry point imports the command line
    (``jacolab.cli``: Typer, rich and every command). No race: the child signals itself exactly
    when :func:`jacolab.__main__.main` starts that import, through an import hook set before
    ``main`` runs; nothing else is changed."""
    def runner(tmp: Path) -> tuple[int, str]:
        code = SIGNAL_AT_IMPORT.replace("{sig}", signal.Signals(sig).name)
        env = {**os.environ, "PYTHONPATH": str(ROOT), "COLUMNS": "200"}
        env.pop("JACOLAB_LABS", None)
        done = subprocess.run([PYTHON, "-c", code, "run", "lab-ur5", "--out", str(tmp / "out")],
                              cwd=tmp, env=env, capture_output=True, timeout=HANG_GUARD_S)
        assert not (tmp / "out").exists(), "the run started"
        return done.returncode, (done.stderr + done.stdout).decode(errors="replace")
    return runner


def _partials(out: Path) -> list[Path]:
    return list(out.glob("*/.*.partial"))


def _paused_save(args: list[str], tmp: Path, env: dict[str, str] | None = None, **kw: Any
                 ) -> tuple[subprocess.Popen[bytes], BinaryIO | None]:
    """Start ``jacolab args`` with the save's test hook on (``JACOLAB_TEST_PAUSE_IN_SAVE``, see
    :mod:`jacolab.record.io`) and return once the save waits inside its staging window, with the
    plots written and record.json not yet: the returned write end of the FIFO, held open, keeps
    it waiting there for as long as the test likes. ``None`` instead when the process ended
    before reaching the hook (a watcher opens the FIFO's other end then, so nothing hangs; it
    kills a child that is still running after :data:`HANG_GUARD_S`).

    Why a hook and not polling for the ``.partial`` folder: polling races the save (under load
    the window can be missed, or the signal can land just after the folder appears or after the
    rename), so the case tested was a matter of luck; a lab big enough to widen the window only
    makes the race rarer, and retrying until it lands hides the failures the case is there to
    find. The hook is off by default, changes nothing else, and the save it pauses is the real
    one: the signal then lands at a known step, every time."""
    fifo = tmp / "pause-in-save.fifo"
    os.mkfifo(fifo)
    proc = _popen(args, tmp, extra_env={PAUSE_ENV: str(fifo), **(env or {})}, **kw)

    def unblock_if_dead() -> None:
        try:
            proc.wait(timeout=HANG_GUARD_S)
        except subprocess.TimeoutExpired:  # hung before the hook: a guard, not an assertion
            proc.kill()
            proc.wait()
        os.close(os.open(fifo, os.O_RDONLY | os.O_NONBLOCK))

    threading.Thread(target=unblock_if_dead, daemon=True).start()
    writer = open(fifo, "wb")  # noqa: SIM115 - held open on purpose; returns at the rendezvous
    if proc.poll() is not None:
        writer.close()
        return proc, None
    return proc, writer


def signal_during_save(sig: int) -> Callable[[Path], tuple[int, str]]:
    """A lab-planar run with plots, signalled while its save waits in the staging folder (plots
    written, record.json not yet; :func:`_paused_save`). The message must tell the truth:
    nothing was written, and no staging folder is left (``after``)."""
    def runner(tmp: Path) -> tuple[int, str]:
        out = tmp / "out"
        proc, writer = _paused_save(["run", "lab-planar", *TINY, "--out", str(out)], tmp,
                                    stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        staged = [sorted(f.name for f in p.iterdir() if f.name != STAGING_MARKER)
                  for p in _partials(out)]  # while paused; jacolab's marker aside
        if writer is not None:
            proc.send_signal(sig)
        so, se = proc.communicate(timeout=HANG_GUARD_S)
        if writer is not None:
            writer.close()
        text = (so + se).decode(errors="replace")
        assert writer is not None, f"the run ended before its save reached the pause: {text}"
        assert len(staged) == 1 and staged[0] and all(n.endswith(".png") for n in staged[0]), \
            f"the pause is not in one staging folder holding the plots alone: {staged}"
        assert not list(out.rglob("record.json")), f"a record was written: {text}"
        assert "nothing was written" in text, text
        return proc.returncode, text
    return runner


SWEEP = ["sweep", "lab-planar", "--grid", "duration_s=0.05", "--grid", "seed=0:3",
         "--workers", "1", "--out", "out"]


def signal_during_sweep(sig: int) -> Callable[[Path], tuple[int, str]]:
    """A 3-run sweep signalled while its second record's save waits in the staging folder (the
    save's FIFO hook, :func:`_paused_save`: the first save is let through, the second held), so
    exactly one run has finished, every time. The message must say so, where it is, and give
    the command that resumes; that command, run again, skips the recorded run (``after``)."""
    def runner(tmp: Path) -> tuple[int, str]:
        proc, writer = _paused_save(SWEEP, tmp, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        second = None
        if writer is not None:
            writer.close()  # the first save goes on and completes
            fifo = tmp / "pause-in-save.fifo"
            while not list((tmp / "out").rglob("record.json")) and proc.poll() is None:
                time.sleep(0.01)  # the first save has closed the FIFO once its record is in place
            while second is None and proc.poll() is None:  # the second save reaches the hook
                try:
                    second = os.open(fifo, os.O_WRONLY | os.O_NONBLOCK)
                except OSError as exc:
                    if exc.errno != errno.ENXIO:
                        raise
                    time.sleep(0.01)
            if second is not None:
                proc.send_signal(sig)
        so, se = proc.communicate(timeout=HANG_GUARD_S)
        if second is not None:
            os.close(second)
        text = (so + se).decode(errors="replace")
        assert second is not None, f"the sweep ended before its second save: {text}"
        records = list((tmp / "out").rglob("record.json"))
        assert len(records) == 1, f"{len(records)} records written, not 1: {text}"
        assert f"Records: {Path('out') / 'lab-planar'}/" in text, text
        assert "Summary so far: out/sweeps/lab-planar-" in text, text
        resume = text.split("Resume with: ", 1)[1].splitlines()[0]
        assert resume == shlex.join(["jacolab", *SWEEP]), resume
        code2, text2 = warm_cli(shlex.split(resume)[1:], tmp)  # a plain rerun: warm
        assert code2 == 0 and "2 ran, 1 already recorded, 0 failed" in text2, text2
        return proc.returncode, text
    return runner


def pause_hook_not_a_fifo(tmp: Path) -> tuple[int, str]:
    """The save's test hook set to a regular file: refused inside the staging window, which is
    then removed (``after``)."""
    (tmp / "not-a-fifo").write_text("")
    return warm_cli(["run", "lab-planar", *TINY, "--no-plots", "--out", str(tmp / "out")], tmp,
                    extra_env={PAUSE_ENV: str(tmp / "not-a-fifo")})


def _killed_save(out: Path, tmp: Path) -> None:
    """SIGKILL a run while its save waits in the staging folder (:func:`_paused_save`): a real
    stale .partial, holding the plots."""
    proc, writer = _paused_save(["run", "lab-planar", *TINY, "--out", str(out)], tmp,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    if writer is not None:
        proc.kill()
    proc.wait(timeout=HANG_GUARD_S)
    if writer is not None:
        writer.close()
    assert writer is not None, "the run ended before its save reached the pause"
    assert proc.returncode == -signal.SIGKILL


_STALE_LOCK = threading.Lock()


def stale_template() -> Path:
    """A records folder holding one valid record and the staging folder of a save killed with
    SIGKILL (made once, really killed; each case copies it)."""
    with _STALE_LOCK:
        if "stale" not in _BASE:
            import tempfile

            root = Path(tempfile.mkdtemp(prefix="jacolab-stale-"))
            atexit.register(shutil.rmtree, root, ignore_errors=True)  # no leftover in $TMPDIR
            out = root / "out"
            shutil.copytree(base_record(), out / "lab-planar" / base_record().name)
            _killed_save(out, root)
            _BASE["stale"] = out
    return _BASE["stale"]


def sigkill_then(*args: str) -> Callable[[Path], tuple[int, str]]:
    def runner(tmp: Path) -> tuple[int, str]:
        out = tmp / "out"
        shutil.copytree(stale_template(), out, symlinks=True)
        assert _partials(out), "no stale staging folder to test with"
        return warm_cli([a.replace("{out}", str(out)) for a in args], tmp)  # the kill was cold
    return runner


def stdout_full(*args: str) -> Callable[[Path], tuple[int, str]]:
    """``jacolab ARGS > /dev/full`` (a warm child whose fd 1 is the device): stderr's text."""
    def runner(tmp: Path) -> tuple[int, str]:
        argv = [a.replace("{tmp}", str(tmp)) for a in args]
        env = {**os.environ, "PYTHONPATH": str(ROOT), "COLUMNS": "200"}
        env.pop("JACOLAB_LABS", None)
        proc = warm.run(argv, cwd=tmp, env=env, timeout=HANG_GUARD_S, stdout="/dev/full")
        return proc.returncode, proc.stderr.decode(errors="replace")
    return runner


def api_save_enospc(where: str) -> Callable[[Path], tuple[int, str]]:
    """save_record whose record.json (or plot) is the kernel's /dev/full: a real ENOSPC."""
    def runner(tmp: Path) -> tuple[int, str]:
        from jacolab.errors import JacolabError
        from jacolab.record.io import load_record, save_record
        from jacolab.record.models import RECORD_FILE

        record = load_record(base_record())

        def writer(rec: Any, folder: Path) -> list[Any]:
            if where == "record":
                (folder / RECORD_FILE).symlink_to("/dev/full")
                return []
            with open("/dev/full", "wb") as fh:
                fh.write(b"x" * 2**16)
                fh.flush()
            return []

        try:
            save_record(record, tmp / "out", writer)
        except JacolabError as exc:
            return exc.exit_code, str(exc)
        return 0, "saved"
    return runner


def interrupt_after_rename(tmp: Path) -> tuple[int, str]:
    """The interrupt message after the final rename names the record, which is complete."""
    import contextlib
    import io

    from jacolab.cli.app import Terminated, interrupt_exit
    from jacolab.record.io import load_record, save_record

    loaded = load_record(base_record())
    record = loaded.model_copy(update={"record_id": loaded.record_id[:-6] + "abcdef"})
    saved = save_record(record, tmp / "out")
    buf = io.StringIO()
    with contextlib.redirect_stderr(buf):
        code = interrupt_exit(Terminated())
    text = buf.getvalue()
    assert str(saved) in text and load_record(saved) == record
    return code, text


# ---------------------------------------------------------------- the catalogue
CONTAIN = "Path escapes and containment"
ROBOT = "Robot models checked before PyBullet sees them"
SIGNAL = "Signals, disks and staging folders"
COMPARE = "Compare, reproduce and golden flags"
RECORD = "Corrupt and hand-edited records"
SPEC = "Lab files and run flags"
ANIMATE = "Animation flags"
EXPORT = "Records as data (export)"

SAFE = "not a safe folder name"
BOMB = ('<?xml version="1.0"?>\n<!DOCTYPE r [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;'
        '&a;&a;&a;&a;&a;&a;"><!ENTITY c "&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;">]>\n'
        '<robot name="&c;"><link name="base"/></robot>\n')
XXE = ('<?xml version="1.0"?>\n<!DOCTYPE r [<!ENTITY x SYSTEM "file:///etc/passwd">]>\n'
       '<robot name="&x;"><link name="base"/></robot>\n')

CASES: list[Case] = [
    # --- path escapes and containment
    Case(CONTAIN, "lab-name-dotdot", 'lab file `name = "../../escape"`', 2, SAFE,
         lab_case('name = "../../escape"\n'), after=nothing_outside),
    Case(CONTAIN, "lab-name-absolute", 'lab file `name = "/tmp/jacolab-abs"`', 2, SAFE,
         lab_case('name = "/tmp/jacolab-abs"\n'), after=nothing_outside),
    Case(CONTAIN, "lab-name-hidden", 'lab file `name = ".hidden"`', 2, "starts with '.'",
         lab_case('name = ".hidden"\n'), after=nothing_outside),
    Case(CONTAIN, "lab-name-space", 'lab file `name = "my lab"`', 2, "contains ' '",
         lab_case('name = "my lab"\n'), after=nothing_outside),
    Case(CONTAIN, "lab-name-too-long", "lab file `name` of 300 characters", 2,
         "300 characters long", lab_case(f'name = "{"a" * 300}"\n'), after=nothing_outside),
    Case(CONTAIN, "lab-name-backslash", 'lab file `name = "a\\\\b"`', 2, SAFE,
         lab_case('name = "a\\\\b"\n'), after=nothing_outside),
    Case(CONTAIN, "record-lab-escape", 'record with `lab = "../../../../x"` (validate)', 2, SAFE,
         edited(named(lab="../../../../x", config_name="../../../../x"))),
    Case(CONTAIN, "record-id-escape", 'record with `record_id = "../../x"` (validate)', 2, SAFE,
         edited(named(record_id="../../x"))),
    Case(CONTAIN, "record-id-absolute", 'record with `record_id = "/tmp/x"` (validate)', 2, SAFE,
         edited(named(record_id="/tmp/x"))),
    Case(CONTAIN, "reproduce-crafted-lab", 'reproduce a record whose `lab` is "../../../../x"',
         2, SAFE, reproduce_crafted, after=nothing_outside),
    Case(CONTAIN, "artifact-dotdot", "artifact path `../../../secret.txt` with the right sha256",
         2, "leads outside the record folder", artifact_escape("dotdot")),
    Case(CONTAIN, "artifact-absolute", "artifact path `/etc/passwd` with its sha256", 2,
         "leads outside the record folder", artifact_escape("absolute")),
    Case(CONTAIN, "artifact-symlink-out", "artifact that is a symbolic link to a file outside",
         2, "leads outside the record folder", artifact_escape("link")),
    Case(CONTAIN, "record-link-out-of-tree", "record.json linking to a record outside the "
         "searched folder", 2, "leading outside", tree(_link_out)),
    Case(CONTAIN, "folder-link-loop", "a folder link pointing back up the searched tree", 2,
         "not followed", tree(_dir_loop)),
    Case(CONTAIN, "file-link-loop", "record.json that is a link to itself", 2,
         "link loop", tree(_file_loop)),
    Case(CONTAIN, "fifo-in-tree", "a FIFO named record.json under a searched folder", 2,
         "FIFO", tree(_fifo), mode="subprocess"),
    Case(CONTAIN, "fifo-compare", "compare a folder holding a FIFO named record.json", 2,
         "FIFO", tree(_fifo, "compare"), mode="subprocess"),
    Case(CONTAIN, "fifo-named", "validate a FIFO given by name", 2, "FIFO", fifo_named,
         mode="subprocess"),
    Case(CONTAIN, "dev-zero-named", "validate /dev/zero", 2, "a device",
         lambda tmp: ["validate", "/dev/zero"], mode="subprocess"),
    Case(CONTAIN, "dev-zero-link", "record.json linking to /dev/zero", 2, "leading outside",
         tree(_dev_zero_link), mode="subprocess"),
    Case(CONTAIN, "fifo-lab-file", "run ./lab.toml where lab.toml is a FIFO", 2,
         "is not a regular file", lambda tmp: (os.mkfifo(tmp / "lab.toml"),
                                               ["run", "./lab.toml", "--no-save"])[1],
         mode="subprocess"),
    Case(CONTAIN, "out-lab-link-out", "--out whose lab folder is a link to a folder outside", 2,
         "leads outside", lambda tmp: ((tmp / "elsewhere").mkdir(), (tmp / "out").mkdir(),
                                       (tmp / "out" / "lab-planar").symlink_to(tmp / "elsewhere"),
                                       ["run", "lab-planar", *TINY, "--no-plots", "--out",
                                        str(tmp / "out")])[-1],
         after=lambda tmp: _empty(tmp / "elsewhere")),
    Case(CONTAIN, "huge-record", "a 257 MiB record.json (sparse)", 2, "at most 256 MiB",
         huge_record),
    Case(CONTAIN, "deep-json", "JSON nested 100 000 levels deep", 2, "levels deep",
         deep_record),
    Case(CONTAIN, "labs-dir-link-out", "--labs-dir lab file that links outside the folder", 2,
         "Unknown lab 'evil'", labs_dir_link_out),
    # --- robot models
    Case(ROBOT, "dup-joint-run", "URDF with two joints named j1 (run)", 2,
         "same joint name more than once: 'j1'", urdf_case(chain_urdf(dup_joint=True)),
         mode="subprocess"),
    Case(ROBOT, "dup-joint-check", "URDF with two joints named j1 (check)", 2,
         "same joint name more than once: 'j1'",
         urdf_case(chain_urdf(dup_joint=True), "check"), mode="subprocess"),
    Case(ROBOT, "dup-link-run", "URDF with two links named l1", 2,
         "same link name more than once: 'l1'", urdf_case(chain_urdf(dup_link=True)),
         mode="subprocess"),
    Case(ROBOT, "zero-axis-run", 'joint axis `xyz="0 0 0"` (run)', 2, "joint 'j1' (line",
         urdf_case(chain_urdf(axis="0 0 0")), mode="subprocess"),
    Case(ROBOT, "zero-axis-check", 'joint axis `xyz="0 0 0"` (check)', 2, "has a zero axis",
         urdf_case(chain_urdf(axis="0 0 0"), "check"), mode="subprocess"),
    Case(ROBOT, "nan-origin-run", 'joint origin `xyz="0 nan 0.1"` (run)', 2,
         "joint 'j1' origin xyz = '0 nan 0.1'", urdf_case(chain_urdf(origin="0 nan 0.1")),
         mode="subprocess"),
    Case(ROBOT, "inf-rpy-check", 'joint origin `rpy="0 0 inf"` (check)', 2,
         "origin rpy = '0 0 inf'", urdf_case(chain_urdf(rpy="0 0 inf"), "check"),
         mode="subprocess"),
    Case(ROBOT, "nan-axis", 'joint axis `xyz="nan 0 1"`', 2, "axis xyz = 'nan 0 1'",
         urdf_case(chain_urdf(axis="nan 0 1"))),
    Case(ROBOT, "short-origin", 'joint origin `xyz="0.1 0"` (two numbers)', 2,
         "is not three finite numbers", urdf_case(chain_urdf(origin="0.1 0"))),
    Case(ROBOT, "lower-above-upper-run", "revolute limits lower 1 > upper -1 (run)", 2,
         "lower = 1 rad > upper = -1 rad", urdf_case(chain_urdf(lower="1", upper="-1")),
         mode="subprocess"),
    Case(ROBOT, "lower-above-upper-prismatic", "prismatic limits lower 0.5 > upper 0.1", 2,
         "lower = 0.5 m > upper = 0.1 m",
         urdf_case(chain_urdf(kind="prismatic", lower="0.5", upper="0.1"))),
    Case(ROBOT, "nan-limit", 'limit `lower="nan"`', 2, "limit lower = 'nan'",
         urdf_case(chain_urdf(lower="nan"))),
    Case(ROBOT, "negative-velocity-limit", 'limit `velocity="-2"` (an extra attribute)', 2,
         "is negative", urdf_case(chain_urdf().replace('velocity="2"', 'velocity="-2"'))),
    Case(ROBOT, "chain-300-run", "a 300-joint serial chain (run)", 2,
         "has 300 joints; at most 127", urdf_case(chain_urdf(300), tool="l300"),
         mode="subprocess"),
    Case(ROBOT, "chain-300-check", "a 300-joint serial chain (check)", 2,
         "has 300 joints; at most 127", urdf_case(chain_urdf(300), "check", tool="l300"),
         mode="subprocess"),
    Case(ROBOT, "one-joint-run", "a one-joint arm (run)", 2, "has 1 movable joint(s) (j1)",
         urdf_case(chain_urdf(1), tool="l1", elbow="j1"), mode="subprocess"),
    Case(ROBOT, "one-joint-check", "a one-joint arm (check)", 2, "has 1 movable joint(s) (j1)",
         urdf_case(chain_urdf(1), "check", tool="l1"), mode="subprocess"),
    Case(ROBOT, "unknown-parent", "joint whose parent link does not exist", 2,
         "names the parent link 'ghost'",
         urdf_case(chain_urdf().replace('<parent link="l1"/>', '<parent link="ghost"/>'))),
    Case(ROBOT, "two-parents", "a link that is the child of two joints", 2,
         "is the child of two joints", urdf_case(chain_urdf(extra=(
             '<joint name="jx" type="fixed"><parent link="base"/><child link="l2"/></joint>\n')))),
    Case(ROBOT, "xml-bomb", "URDF with nested entities (billion laughs)", 2,
         "document type declaration", urdf_case(BOMB)),
    Case(ROBOT, "external-entity", "URDF with an external entity (file:///etc/passwd)", 2,
         "document type declaration", urdf_case(XXE)),
    Case(ROBOT, "not-xml", "URDF that is not XML", 2, "could not parse",
         urdf_case("this is not xml")),
    Case(ROBOT, "root-not-robot", "URDF whose root element is <model>", 2,
         "<model> as its root element", urdf_case('<model name="x"/>')),
    Case(ROBOT, "empty-robot", "URDF `<robot/>` with no links", 2, "has no <link>",
         urdf_case('<robot name="x"/>')),
    Case(ROBOT, "missing-urdf", "--urdf of a file that does not exist", 2, "does not exist",
         lambda tmp: ["run", "--urdf", str(tmp / "nope.urdf"), "--tool-link", "l3",
                      "--elbow-joint", "j2", "--no-save"]),
    Case(ROBOT, "lab-urdf-nul", 'lab file `urdf = "\\u0000"` (a NUL character)', 2,
         "holds a NUL character", lab_case('urdf = "\\u0000"\n')),
    Case(ROBOT, "fifo-urdf", "--urdf naming a FIFO", 2, "not a regular file",
         lambda tmp: (os.mkfifo(tmp / "arm.urdf"), ["run", "--urdf", str(tmp / "arm.urdf"),
                      "--tool-link", "l3", "--elbow-joint", "j2", "--no-save"])[1],
         mode="subprocess"),
    Case(ROBOT, "unknown-tool-link", "--tool-link that is not in the URDF", 2,
         "Valid link names", urdf_case(chain_urdf(), tool="nope")),
    Case(ROBOT, "unknown-elbow-joint", "--elbow-joint that is not on the arm chain", 2,
         "Valid joint names: j1, j2, j3", urdf_case(chain_urdf(), elbow="nope")),
    Case(ROBOT, "missing-mesh", "URDF whose visual mesh file is missing (kinematics need no "
         "mesh: loaded without its geometry, runs, and says so)", 0,
         "loaded without its visual and collision geometry", urdf_case(chain_urdf().replace(
             '<link name="l1">', '<link name="l1"><visual><geometry><mesh '
             'filename="missing.stl"/></geometry></visual>'))),
    Case(ROBOT, "good-urdf-runs", "a valid 3-joint chain (control row: it runs)", 0,
         "Record not saved", urdf_case(chain_urdf())),
    # --- signals, disks, staging folders
    Case(SIGNAL, "sigterm-mid-run", "SIGTERM during a 250 s lab-ur5 run", 143,
         "Terminated (SIGTERM): nothing was written", mode="custom",
         runner=signal_mid_run(signal.SIGTERM), after=no_partials),
    Case(SIGNAL, "sigint-mid-run", "SIGINT (Ctrl-C) during a 250 s lab-ur5 run", 130,
         "Interrupted: nothing was written", mode="custom",
         runner=signal_mid_run(signal.SIGINT), after=no_partials),
    Case(SIGNAL, "sigint-while-starting", "SIGINT (Ctrl-C) while `jacolab run` is still "
         "importing its command line", 130, "Interrupted while starting: nothing was written",
         mode="custom", runner=signal_while_starting(signal.SIGINT)),
    Case(SIGNAL, "sigterm-while-starting", "SIGTERM while `jacolab run` is still importing its "
         "command line", 143, "Terminated (SIGTERM) while starting: nothing was written",
         mode="custom", runner=signal_while_starting(signal.SIGTERM)),
    Case(SIGNAL, "sigterm-during-save", "SIGTERM while the save waits in its staging folder "
         "(plots written, record.json not yet: the JACOLAB_TEST_PAUSE_IN_SAVE hook)", 143,
         "Terminated (SIGTERM): nothing was written", mode="custom",
         runner=signal_during_save(signal.SIGTERM), after=no_partials),
    Case(SIGNAL, "sigint-during-save", "SIGINT while the save waits in its staging folder "
         "(the same hook)", 130, "Interrupted: nothing was written", mode="custom",
         runner=signal_during_save(signal.SIGINT), after=no_partials),
    Case(SIGNAL, "sigterm-mid-sweep", "SIGTERM during a 3-run `jacolab sweep`, while its "
         "second record is being saved (the same hook)", 143,
         "1 of 3 runs of the sweep finished", mode="custom",
         runner=signal_during_sweep(signal.SIGTERM), after=no_partials),
    Case(SIGNAL, "sigint-mid-sweep", "SIGINT (Ctrl-C) during a 3-run `jacolab sweep` (the same "
         "hook); the printed command resumes it, skipping the recorded run", 130,
         "Resume with: jacolab sweep lab-planar", mode="custom",
         runner=signal_during_sweep(signal.SIGINT), after=no_partials),
    Case(SIGNAL, "sigkill-stale-validate", "SIGKILL while the save waits in its staging "
         "folder (the same hook), then `validate`", 2,
         "STALE", mode="custom", runner=sigkill_then("validate", "{out}")),
    Case(SIGNAL, "sigkill-validate-clean", "SIGKILL during the save, then `validate --clean`",
         0, "REMOVED", mode="custom",
         runner=sigkill_then("validate", "--clean", "{out}"),
         after=no_partials),
    Case(SIGNAL, "sigkill-next-run", "SIGKILL during the save, then a run into the same --out",
         0, "stale staging folder(s) of killed runs", mode="custom",
         runner=sigkill_then("run", "lab-planar", *TINY, "--no-plots", "--out", "{out}")),
    Case(SIGNAL, "pause-hook-not-a-fifo", "the save's test hook JACOLAB_TEST_PAUSE_IN_SAVE "
         "naming a regular file", 2, "is not a FIFO", mode="custom",
         runner=pause_hook_not_a_fifo, after=no_partials),
    Case(SIGNAL, "interrupt-after-rename", "an interrupt arriving after the final rename", 143,
         "after the record was saved", mode="api", runner=interrupt_after_rename),
    Case(SIGNAL, "stdout-full-schema", "`jacolab schema > /dev/full`", 2,
         "No space left on device", mode="custom", runner=stdout_full("schema")),
    Case(SIGNAL, "stdout-full-labs", "`jacolab labs > /dev/full`", 2, "No space left on device",
         mode="custom", runner=stdout_full("labs")),
    Case(SIGNAL, "stdout-full-run", "`jacolab run lab-planar -q > /dev/full`", 2,
         "No space left on device", mode="custom",
         runner=stdout_full("run", "lab-planar", *TINY, "-q", "--no-plots", "--out",
                            "{tmp}/out")),
    Case(SIGNAL, "enospc-record-json", "disk full writing record.json (ENOSPC from /dev/full)",
         2, "the disk is full", mode="api", runner=api_save_enospc("record"),
         after=no_partials),
    Case(SIGNAL, "enospc-plot", "disk full writing a plot (ENOSPC from /dev/full)", 2,
         "the disk is full", mode="api", runner=api_save_enospc("plot"), after=no_partials),
    Case(SIGNAL, "out-name-too-long", "--out with a 300-character folder name", 2,
         "File name too long", lambda tmp: ["run", "lab-planar", *TINY, "--no-plots", "--out",
                                            str(tmp / ("d" * 300))]),
    Case(SIGNAL, "lab-path-too-long", "run ./<300 characters>.toml", 2, "File name too long",
         lambda tmp: ["run", "./" + "a" * 300 + ".toml"]),
    Case(SIGNAL, "validate-path-too-long", "validate a path with a 300-character name", 2,
         "File name too long", lambda tmp: ["validate", str(tmp / ("r" * 300))]),
    Case(SIGNAL, "urdf-path-too-long", "--urdf with a 300-character file name", 2,
         "File name too long", lambda tmp: ["run", "--urdf", "u" * 300 + ".urdf", "--tool-link",
                                            "a", "--elbow-joint", "b", "--no-save"]),
    Case(SIGNAL, "out-is-file", "--out naming a file", 2, "is a file, not a folder",
         lambda tmp: ((tmp / "f").write_text("x"), ["run", "lab-planar", *TINY, "--out",
                                                     str(tmp / "f")])[1]),
    Case(SIGNAL, "out-under-file", "--out inside a file (f/records)", 2, "Not a directory",
         lambda tmp: ((tmp / "f").write_text("x"), ["run", "lab-planar", *TINY, "--no-plots",
                                                     "--out", str(tmp / "f" / "records")])[1],
         after=no_partials),
    Case(SIGNAL, "out-read-only", "--out under /sys (read-only, permission denied)", 2,
         "Cannot write records under /sys", lambda tmp: ["run", "lab-planar", *TINY,
                                                         "--no-plots", "--out", "/sys/jacolab"]),
    # --- compare / reproduce / golden
    Case(COMPARE, "atol-inf", "compare --atol inf", 2, "--atol inf is not allowed",
         lambda tmp: ["compare", str(copied_record(tmp)), "--atol", "inf"]),
    Case(COMPARE, "rtol-nan", "compare --rtol nan", 2, "--rtol nan is not allowed",
         lambda tmp: ["compare", str(copied_record(tmp)), "--rtol", "nan"]),
    Case(COMPARE, "atol-negative", "compare --atol -1", 2, "--atol -1 is not allowed",
         lambda tmp: ["compare", str(copied_record(tmp)), "--atol", "-1"]),
    Case(COMPARE, "rtol-huge", "compare --rtol 1e308", 2, "<= 1 (100 %)",
         lambda tmp: ["compare", str(copied_record(tmp)), "--rtol", "1e308"]),
    Case(COMPARE, "reproduce-atol-inf", "reproduce --atol inf", 2, "--atol inf is not allowed",
         lambda tmp: ["reproduce", str(copied_record(tmp)), "--atol", "inf", "--no-save"]),
    Case(COMPARE, "golden-rtol-nan", "golden --rtol nan", 2, "--rtol nan is not allowed",
         lambda tmp: ["golden", "lab-planar", "--rtol", "nan"]),
    Case(COMPARE, "golden-update-outside-checkout",
         "golden --update lab-planar, no --dir, in a folder that is not a jacolab checkout", 2,
         "Not writing golden references", golden_update_case(clone=False),
         after=shipped_golden_untouched(wrote_clone=False)),
    Case(COMPARE, "golden-update-second-clone",
         "golden --update lab-planar, no --dir, from a second clone (not the checkout jacolab "
         "is installed from): writes that clone's records/golden, installed goldens untouched",
         0, "Writing golden references to", golden_update_case(clone=True),
         after=shipped_golden_untouched(wrote_clone=True)),
    Case(COMPARE, "plot-read-only", "compare --plot /sys/x.png (unwritable)", 2,
         "Cannot write the plot /sys/x.png",
         lambda tmp: ["compare", str(copied_record(tmp)), "--plot", "/sys/x.png"]),
    Case(COMPARE, "plot-folder", "compare --plot naming a folder", 2, "(it is a folder)",
         lambda tmp: ["compare", str(copied_record(tmp)), "--plot", str(tmp)]),
    Case(COMPARE, "plot-bad-suffix", "compare --plot x.xyz", 2, "(got .xyz)",
         lambda tmp: ["compare", str(copied_record(tmp)), "--plot", str(tmp / "x.xyz")]),
    Case(COMPARE, "plot-device", "compare --plot /dev/full", 2, "give a file name ending in",
         lambda tmp: ["compare", str(copied_record(tmp)), "--plot", "/dev/full"]),
    Case(COMPARE, "plot-under-file", "compare --plot f/x.png where f is a file", 2,
         "Cannot write the plot", lambda tmp: ((tmp / "f").write_text("x"), [
             "compare", str(copied_record(tmp)), "--plot", str(tmp / "f" / "x.png")])[1]),
    Case(COMPARE, "format-bad", "compare --format xml", 2, "is not one of table, markdown, json",
         lambda tmp: ["compare", str(copied_record(tmp)), "--format", "xml"]),
    Case(COMPARE, "baseline-unknown", "compare --baseline nope", 2, "matches no record",
         lambda tmp: ["compare", str(copied_record(tmp)), "--baseline", "nope"]),
    Case(COMPARE, "one-record", "compare a single record", 2, "Nothing to compare",
         lambda tmp: ["compare", str(copied_record(tmp))]),
    Case(COMPARE, "reproduce-missing", "reproduce a file that does not exist", 2,
         "Cannot read the record", lambda tmp: ["reproduce", str(tmp / "nope.json")]),
    # --- corrupt records (behaviour kept from before)
    Case(RECORD, "truncated", "record.json cut in half", 2, "truncated?",
         text_record(lambda t: t[: len(t) // 2])),
    Case(RECORD, "nan-token", "a NaN token in a trace", 2, "NaN",
         text_record(lambda t: t.replace('"sigma_min":[', '"sigma_min":[NaN,', 1))),
    Case(RECORD, "infinity-token", "an Infinity token", 2, "Infinity",
         text_record(lambda t: t.replace('"seed":0', '"seed":Infinity', 1))),
    Case(RECORD, "future-schema", "schema_version 99", 2, "99",
         edited(lambda d: d.update(schema_version=99))),
    Case(RECORD, "top-level-list", "a JSON list instead of an object", 2,
         "does not hold a JSON object", text_record(lambda t: "[1, 2]")),
    Case(RECORD, "empty-file", "an empty record.json", 2, "is not valid JSON",
         text_record(lambda t: "")),
    Case(RECORD, "not-utf8", "bytes that are not UTF-8", 2, "is not UTF-8",
         text_record(lambda t: b"\xff\xfe{}")),
    Case(RECORD, "missing-field", "record without `summary`", 2, "summary is required but missing",
         edited(lambda d: d.pop("summary"))),
    Case(RECORD, "extra-field", "record with an unknown top-level key", 2,
         "surprise is not a known key",
         edited(lambda d: d.update(surprise=1))),
    Case(RECORD, "wrong-type", '`seed = "zero"`', 2, "seed must be a whole number",
         edited(lambda d: d.update(seed="zero"))),
    # + 0.01, not x 10: at the planar arm's rank loss min_sigma_min is exactly 0 on some BLAS
    # kernels (1e-17 on others), and 10 x 0 is no edit
    Case(RECORD, "edited-summary", "summary min_sigma_min edited by hand (+ 0.01)", 2,
         "inconsistent",
         edited(lambda d: d["summary"][0].update(min_sigma_min=d["summary"][0]
                                                  ["min_sigma_min"] + 0.01))),
    Case(RECORD, "tampered-plot", "a plot edited after the run", 2, "was modified after the run",
         lambda tmp: (lambda f: ((f / json.loads((f / "record.json").read_text())["artifacts"][0]
                                  ["path"]).write_bytes(b"edited"), ["validate", str(f)])[1])(
             copied_record(tmp))),
    Case(RECORD, "deleted-plot", "a plot deleted after the run", 2, "is missing",
         lambda tmp: (lambda f: ((f / json.loads((f / "record.json").read_text())["artifacts"][0]
                                  ["path"]).unlink(), ["validate", str(f)])[1])(
             copied_record(tmp))),
    Case(RECORD, "missing-path", "validate a path that does not exist", 2, "does not exist",
         lambda tmp: ["validate", str(tmp / "nope")]),
    Case(RECORD, "empty-folder", "validate an empty folder", 2, "No record files",
         lambda tmp: ["validate", str(tmp)]),
    Case(RECORD, "valid-record", "an intact record (control row)", 0, "1 valid, 0 invalid",
         lambda tmp: ["validate", str(copied_record(tmp))]),
    # --- lab files and run flags (behaviour kept from before)
    Case(SPEC, "unknown-lab", "run lab-nope", 2, "Unknown lab 'lab-nope'",
         run_case("run", "lab-nope")),
    Case(SPEC, "jacobian-bad", "--jacobian sideways", 2, "jacobian",
         run_case("run", "lab-planar", "--jacobian", "sideways", *TINY)),
    Case(SPEC, "profile-bad", "--profile quadratic", 2, "profile",
         run_case("run", "lab-planar", "--profile", "quadratic", *TINY)),
    Case(SPEC, "threshold-negative", "--threshold -1", 2, "threshold",
         run_case("run", "lab-planar", "--threshold", "-1", *TINY)),
    Case(SPEC, "threshold-nan", "--threshold nan", 2, "threshold",
         run_case("run", "lab-planar", "--threshold", "nan", *TINY)),
    Case(SPEC, "duration-zero", "--duration 0", 2, "duration",
         run_case("run", "lab-planar", "--duration", "0")),
    Case(SPEC, "duration-negative", "--duration -1", 2, "duration",
         run_case("run", "lab-planar", "--duration", "-1")),
    Case(SPEC, "rate-nan", "--rate nan", 2, "rate",
         run_case("run", "lab-planar", "--rate", "nan", *TINY)),
    Case(SPEC, "rate-not-a-number", "--rate fast", 2, "Invalid value for '--rate'",
         run_case("run", "lab-planar", "--rate", "fast")),
    Case(SPEC, "elbow-to-bad", "--elbow-to sideways", 2, "neither an angle",
         run_case("run", "lab-planar", "--elbow-to", "sideways", *TINY)),
    Case(SPEC, "posture-text", "--posture a,b", 2, "is not a comma-separated list",
         run_case("run", "lab-planar", "--posture", "a,b", *TINY)),
    Case(SPEC, "posture-nan", "--posture nan,0", 2, "must hold finite numbers",
         run_case("run", "lab-planar", "--posture", "nan,0", *TINY)),
    Case(SPEC, "controller-bad", "--controller magic on a servo lab", 2,
         "'magic' is not one of 'pinv'",
         run_case("run", "lab-ur5-servo", "--controller", "magic", *TINY)),
    Case(SPEC, "perturb-bad", "--perturb wobble=1 on a servo lab", 2, "wobble",
         run_case("run", "lab-ur5-servo", "--perturb", "wobble=1", *TINY)),
    Case(SPEC, "check-unknown-robot", "check r2d2", 2, "Unknown robot 'r2d2'",
         run_case("check", "r2d2")),
    Case(SPEC, "check-mistake-bad", "check planar --mistake sloppy", 2, "sloppy",
         run_case("check", "planar", "--mistake", "sloppy")),
    Case(SPEC, "lab-bad-toml", "lab file that is not TOML", 2, "is not valid TOML",
         lab_case("this is = = not toml\n")),
    Case(SPEC, "lab-unknown-key", "lab file with an unknown key `speed = 3`", 2, "speed",
         lab_case("speed = 3\n")),
    Case(SPEC, "lab-limits-uncited", "lab file with `velocity_limits_deg_s` and no "
         "`velocity_limits_source`", 2, "needs velocity_limits_source",
         lab_case("velocity_limits_deg_s = [100.0, 100.0]\n")),
    Case(SPEC, "lab-limits-count", "lab file with 3 velocity limits for a 2-joint arm", 2,
         "has 3 values but the arm has 2 joints",
         lab_case('velocity_limits_deg_s = [100.0, 100.0, 100.0]\nvelocity_limits_source = '
                  '"a data sheet"\n')),
    Case(SPEC, "lab-limits-zero", "lab file with a velocity limit of 0 deg/s", 2,
         "must be > 0, got 0",
         lab_case('velocity_limits_deg_s = [100.0, 0.0]\nvelocity_limits_source = "x"\n')),
    Case(SPEC, "lab-limits-inf", "lab file with a velocity limit of inf deg/s", 2,
         "finite number",
         lab_case('velocity_limits_deg_s = [100.0, inf]\nvelocity_limits_source = "x"\n')),
    Case(SPEC, "lab-missing-file", "run ./missing.toml", 2, "does not exist",
         run_case("run", "./missing-lab.toml")),
    Case(SPEC, "labs-dir-missing", "JACOLAB_LABS naming a missing folder", 2, "is not a folder",
         lambda tmp: (os.environ.__setitem__("JACOLAB_LABS", str(tmp / "nope")),
                      ["run", "lab-planar", "--no-save"])[1]),
    Case(SPEC, "no-lab-no-urdf", "run with neither a lab nor --urdf", 2, "Name a lab",
         run_case("run")),
    Case(SPEC, "unknown-flag", "run lab-planar --speed 3", 2, "No such option",
         run_case("run", "lab-planar", "--speed", "3")),
    Case(SPEC, "run-animate-no-save", "run lab-planar --animate --no-save", 2,
         "needs a saved record", run_case("run", "lab-planar", "--animate", "--no-save")),
    Case(ANIMATE, "animate-missing-record", "animate missing/record.json", 2,
         "Cannot read the record", run_case("animate", "missing/record.json")),
    Case(ANIMATE, "animate-golden", "animate records/golden/lab-planar.json", 2,
         "compact golden reference",
         run_case("animate", str(ROOT / "records" / "golden" / "lab-planar.json"))),
    Case(ANIMATE, "animate-unknown-format", "animate RECORD --out sweep.avi", 2,
         "unknown animation format '.avi'", animate_case("{record}", "--out", "{tmp}/x.avi")),
    Case(ANIMATE, "animate-one-frame", "animate RECORD --frames 1", 2, "at least 2 frames",
         animate_case("{record}", "--frames", "1")),
    Case(ANIMATE, "animate-bad-fps", "animate RECORD --fps 0", 2, "--fps 0 is not allowed",
         animate_case("{record}", "--fps", "0", "--out", "{tmp}/x.gif")),
    Case(ANIMATE, "animate-existing", "animate RECORD --out an existing file", 2,
         "not overwritten unless asked",
         animate_case("{record}", "--out", "{tmp}/old.gif", existing="old.gif"),
         after=unchanged("old.gif")),
    Case(ANIMATE, "animate-out-folder", "animate RECORD --out the record's folder", 2,
         "is a folder", animate_case("{record}", "--out", "{record}")),
    # --- records as data (jacolab export)
    Case(EXPORT, "export-format-bad", "export --format xlsx", 2, "is not one of csv, parquet",
         lambda tmp: ["export", str(copied_record(tmp)), "--format", "xlsx"]),
    Case(EXPORT, "export-column-unknown", "export --columns t_s,sigma_max (no such column)", 2,
         "'sigma_max' is not a column of record", lambda tmp: [
             "export", str(copied_record(tmp)), "--columns", "t_s,sigma_max"]),
    Case(EXPORT, "export-column-valid-listed", "export --columns nope: the valid columns are "
         "listed", 2, "its columns are: tick, t_s, elbow_deg, q_", lambda tmp: [
             "export", str(copied_record(tmp)), "--columns", "nope"]),
    Case(EXPORT, "export-kind-missing", "export --kind full of a position-only record", 2,
         "its kinds are: position", lambda tmp: ["export", str(copied_record(tmp)), "--kind",
                                                 "full"]),
    Case(EXPORT, "export-exists", "export over an existing file", 2,
         "never overwrites a file", lambda tmp: ((tmp / "t.csv").write_text("x"), [
             "export", str(copied_record(tmp)), "--out", str(tmp / "t.csv")])[1]),
    Case(EXPORT, "export-no-folder", "export --out into a folder that does not exist", 2,
         "does not exist", lambda tmp: ["export", str(copied_record(tmp)), "--out",
                                        str(tmp / "nowhere" / "t.csv")]),
]


def case_ids() -> list[str]:
    return [c.id for c in CASES]


from tests.catalogue_hostile import HOSTILE  # noqa: E402  (its cases build on the helpers above)

CASES += HOSTILE
from tests.catalogue_plan import PLAN_CASES  # noqa: E402  (same reason)

CASES += PLAN_CASES
from tests.catalogue_node import NODE_CASES  # noqa: E402  (same reason)

CASES += NODE_CASES
from tests.catalogue_cli import TRUTHS_CASES  # noqa: E402  (same reason)

CASES += TRUTHS_CASES
from tests.catalogue_hostile3 import HOSTILE3  # noqa: E402  (same reason)

CASES += HOSTILE3
