"""The Python API: run a lab (with its plots) and load a record, as ``jacolab run`` does.

::

    import jacolab
    record = jacolab.run_lab("lab-ur5")            # runs, saves records/lab-ur5/<id>/, returns
    record = jacolab.run_lab("lab-ur5", out=None)  # runs, saves nothing
    same = jacolab.load_record("records/lab-ur5/<id>/record.json")
    frame = record.to_dataframe("full")            # pandas, one row per tick (jacolab[data])
    jacolab.export_record(record, "csv", out=Path("ur5.csv"))   # as ``jacolab export``
    jacolab.animate_record("records/lab-ur5/<id>")  # animation.gif beside the record

This module sits above every stage (it joins the runner in :mod:`jacolab.run` with the figures
of :mod:`jacolab.report`); the stages themselves never import it.
"""

from __future__ import annotations

import contextlib
import subprocess
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from jacolab.errors import OutputError, RecordError, SpecError
from jacolab.record.frames import export as export_record
from jacolab.record.frames import to_dataframe
from jacolab.record.io import ArtifactWriter, load_one, load_record
from jacolab.record.models import RECORD_FILE, Artifact, EvidenceRecord
from jacolab.run.lab import DEFAULT_OUT
from jacolab.run.lab import run_lab as _run_lab
from jacolab.run.monitor import Progress, heap_frozen
from jacolab.spec.lab import DEFAULT_MAX_TICKS, LabSpec, ResolvedSpec

if TYPE_CHECKING:
    from jacolab.report.animation import AnimationInfo
    from jacolab.report.plot_worker import PlotWorker

__all__ = ["EvidenceRecord", "LabSpec", "ResolvedSpec", "animate_record", "export_record",
           "load_record", "run_lab", "run_motion", "to_dataframe"]

ANIMATION_FILE = "animation.gif"
"""The animation's name in a record folder (``jacolab run --animate``, ``jacolab animate``)."""


def run_lab(
    lab: str | LabSpec | ResolvedSpec | None = None,
    *,
    out: str | Path | None = DEFAULT_OUT,
    plots: bool = True,
    posture: Sequence[float] | None = None,
    progress: Progress | None = None,
    command: str | None = None,
    servo: Mapping[str, Any] | None = None,
    max_ticks: int = DEFAULT_MAX_TICKS,
    animate: bool = False,
    animation_progress: Progress | None = None,
    parallel_plots: bool = True,
    crosscheck_process: bool = False,
    **overrides: Any,
) -> EvidenceRecord:
    """Run a lab and return its EvidenceRecord; saved under ``out`` unless ``out`` is None.

    ``lab`` is a lab name (see ``jacolab labs``), a :class:`LabSpec` or :class:`ResolvedSpec`
    (a record's ``config``), or None for a custom arm given by ``urdf=``, ``tool_link=``,
    ``elbow_joint=`` overrides. ``overrides`` are LabSpec fields (``thresholds``, ``jacobian``,
    ``elbow_from_deg`` ...); ``servo`` holds ServoSpec fields for a closed-loop lab.
    ``posture`` gives every arm joint's value (rad, chain order) for a custom arm. ``plots``
    writes the PNG figures into the record folder. ``max_ticks`` raises the tick cap
    (:data:`jacolab.spec.lab.DEFAULT_MAX_TICKS`). ``animate`` also writes ``animation.gif``
    (:func:`animate_record`'s defaults) into the record folder, listed among its artifacts;
    ``animation_progress(done, total)`` is called per frame drawn. ``parallel_plots`` draws the
    figures in forked processes that import matplotlib while the lab runs and share the figures
    between two CPUs (Linux with 2 or more CPUs, from the main thread; see
    :mod:`jacolab.report.plot_worker`); the files are the same either way.
    ``crosscheck_process`` prepares the cross-check (Pinocchio's import and model, the seeded
    random postures) and the provenance in a process forked once the arm is loaded, beside the
    measurement, on the same platforms (:mod:`jacolab.run.crosscheck_worker`); the record is
    the same either way. ``jacolab run`` sets it: a fresh process pays those first-use costs
    once, and the worker takes them off its critical path. Its default is off for a caller in
    a long-lived process (a notebook, a test suite), where they are paid already: measured there
    (lab-ur5, no figures, 6 interleaved calls in a process of 0.5 to 1.1 GB) the worker saved
    about 0.01 s of wall time and cost about 0.1 s more CPU per run (the fork, copy-on-write
    pages, the child's cold caches).
    """
    _check_animate(animate, out)
    with heap_frozen(), _plot_worker(plots and out is not None and parallel_plots) as worker:
        writer = _artifact_writer(plots and out is not None, animate, animation_progress, worker)
        return _run_lab(lab, out=out, write_artifacts=writer, posture=posture, progress=progress,
                        command=command, servo=servo, max_ticks=max_ticks,
                        crosscheck_process=crosscheck_process, **overrides)


def run_motion(
    motion: str | Path,
    *,
    out: str | Path | None = DEFAULT_OUT,
    plots: bool = True,
    animate: bool = False,
    animation_progress: Progress | None = None,
    parallel_plots: bool = True,
    **options: Any,
) -> EvidenceRecord:
    """Monitor a recorded joint trajectory (CSV, .npz, .npy, ROS 2 bag) as ``jacolab monitor``.

    ``options`` are those of :func:`jacolab.run.motion_lab.run_motion` (``robot=``, or ``urdf=``,
    ``tool_link=``, ``elbow_joint=``; ``topic=``, ``rate_hz=``, ``name=``, LabSpec fields such as
    ``thresholds=``). ``plots`` writes the PNG figures into the record folder. ``animate`` also
    writes ``animation.gif`` of the motion into it, listed among its artifacts, as
    :func:`run_lab` does (it needs a saved record); ``animation_progress(done, total)`` is
    called per frame drawn; ``parallel_plots`` as in :func:`run_lab`.
    """
    from jacolab.run.motion_lab import run_motion as _run_motion

    _check_animate(animate, out)
    with heap_frozen(), _plot_worker(plots and out is not None and parallel_plots) as worker:
        writer = _artifact_writer(plots and out is not None, animate, animation_progress, worker)
        return _run_motion(motion, out=out, write_artifacts=writer, **options)


def run_plan(robot: str | None = None, *, out: str | Path | None = DEFAULT_OUT,
             plots: bool = True, **options: Any) -> EvidenceRecord:
    """Plan plain and manipulability-aware paths as ``jacolab plan`` (needs ``jacolab[plan]``).

    ``options`` are those of :func:`jacolab.plan.mode.run_plan` (``start=``, ``goal=`` in rad,
    ``seed=``, ``planner=``, ``budget_s=``, ``weight=``, ``urdf=``, ``tool_link=``,
    ``elbow_joint=``, LabSpec fields). ``plots`` writes the PNG figures (``plan_paths.png``
    among them) into the record folder.
    """
    from jacolab.plan.mode import run_plan as _run_plan

    writer = _artifact_writer(plots and out is not None, False, None)
    return _run_plan(robot, out=out, write_artifacts=writer, **options)


def _check_animate(animate: bool, out: str | Path | None) -> None:
    """Refuse ``animate`` without a saved record (``--animate --no-save``, ``out=None``)."""
    if animate and out is None:
        raise SpecError("--animate draws into the saved record's folder, so it needs "
                        "a saved record: drop --no-save (or out=None), or run `jacolab animate "
                        "RECORD` on a saved one.")


@contextlib.contextmanager
def _plot_worker(wanted: bool) -> Iterator[PlotWorker | None]:
    """A :class:`~jacolab.report.plot_worker.PlotWorker` forked now (where it helps), stopped
    on the way out; None when not wanted or not available."""
    if not wanted:
        yield None
        return
    from jacolab.processes import available
    from jacolab.report.plot_worker import PlotWorker

    if not available():
        yield None
        return
    with PlotWorker() as worker:
        yield worker


def _artifact_writer(plots: bool, animate: bool, progress: Progress | None,
                     worker: PlotWorker | None = None) -> ArtifactWriter | None:
    """What a run writes into its record folder: the PNG plots (drawn by ``worker`` when
    given), and the animation if asked."""
    if not (plots or animate):
        return None

    def write(record: EvidenceRecord, folder: Path) -> list[Artifact]:
        from jacolab.files import file_sha256

        if not plots:
            artifacts: list[Artifact] = []
        elif worker is not None:  # matplotlib is imported there, not here
            artifacts = worker.write(record, folder)
        else:
            from jacolab.report.plots import write_plots

            artifacts = write_plots(record, folder)
        if animate:
            from jacolab.report.sweep_axes import sweep_axis

            path = folder / ANIMATION_FILE
            info = _draw(record, folder, path, path, frames=None, fps=None, dpi=None,
                         progress=progress)
            artifacts.append(Artifact(
                name="animation", path=ANIMATION_FILE, sha256=file_sha256(path),
                description=f"the {'motion' if record.kind == 'motion' else 'sweep'} as a GIF: "
                f"arm (forward kinematics of the URDF), tool velocity ellipsoid (1 m/s drawn as "
                f"{info.scale_m:g} m) and sigma_min against "
                f"{'the elbow angle' if sweep_axis(record).elbow else 'time'} with a moving "
                f"cursor; {info.frames} frames at {info.fps:g} fps"))
        return artifacts

    return write


def _draw(record: EvidenceRecord, folder: Path | None, path: Path, writer_path: Path, *,
          frames: int | None, fps: float | None, dpi: int | None,
          progress: Progress | None) -> AnimationInfo:
    """Replay ``record`` on its URDF (robot layer, via :mod:`jacolab.run.replay`) and draw it
    (:mod:`jacolab.report.animation`) into ``writer_path``, in ``path``'s format."""
    from jacolab.report.animation import (
        DEFAULT_DPI,
        DEFAULT_FPS,
        DEFAULT_FRAMES,
        check_rendering,
        draw_animation,
    )
    from jacolab.run.replay import frame_ticks, replay_record

    fps = DEFAULT_FPS if fps is None else fps
    dpi = DEFAULT_DPI if dpi is None else dpi
    check_rendering(fps, dpi)
    ticks = frame_ticks(len(record.traces.t_s), DEFAULT_FRAMES if frames is None else frames)
    replay = replay_record(record, ticks, folder)
    return draw_animation(record, replay, path, fps=fps, dpi=dpi, progress=progress,
                          writer_path=writer_path)


def animate_record(
    record: str | Path | EvidenceRecord,
    out: str | Path | None = None,
    *,
    frames: int | None = None,
    fps: float | None = None,
    dpi: int | None = None,
    overwrite: bool = False,
    progress: Progress | None = None,
) -> AnimationInfo:
    """Write the animation of a record's sweep and return what each frame showed.

    ``record`` is a record file or folder (loaded with every check of :func:`load_record`), or
    an :class:`EvidenceRecord` in memory (then ``out`` is required, and a custom URDF must be on
    this machine). ``out`` ends in ``.gif`` (Pillow) or ``.mp4`` (ffmpeg, ``jacolab[animate]``);
    default ``animation.gif`` in the record's folder. An existing file is replaced only with
    ``overwrite``, and never when it is one of the record's listed artifacts. ``frames``
    (default 60, at least 2) are spread evenly over the ticks; ``fps`` (default 20: a 3 s sweep
    of 60 frames plays in real time); ``dpi`` (default 80: 800 x 368 px). The file is written
    atomically (a temporary sibling renamed into place). ``progress(done, total)`` per frame.
    See :mod:`jacolab.report.animation` for what is drawn.
    """
    from jacolab.files import atomic_write
    from jacolab.record.golden import is_golden_reference
    from jacolab.report.animation import check_animation_target
    from jacolab.run.replay import MIN_FRAMES

    if frames is not None and frames < MIN_FRAMES:
        raise SpecError(f"--frames {frames}: an animation needs at least {MIN_FRAMES} frames "
                        "(the first and the last tick of the sweep).")
    folder: Path | None = None
    if isinstance(record, EvidenceRecord):
        if out is None:
            raise OutputError("animate_record(record, out): a record held in memory has no "
                              "folder to write into; give out= (a .gif or .mp4 file name).")
        loaded = record
    else:
        source = Path(record)
        if source.is_file() and is_golden_reference(source):
            raise RecordError(f"{source} is a compact golden reference: it keeps a few ticks, "
                              "not the trajectory, so there is no sweep to animate. Animate a "
                              "full record (`jacolab run LAB` saves one).")
        found = load_one(source)
        loaded, folder = found.record, found.path.parent
    target = Path(out) if out is not None else (folder or Path.cwd()) / ANIMATION_FILE
    protected = tuple(folder / a.path for a in loaded.artifacts) if folder is not None else ()
    if folder is not None:
        protected += (folder / RECORD_FILE,)
    target = check_animation_target(target, overwrite=overwrite, protected=protected)
    try:
        with atomic_write(target, keep_suffix=True) as tmp:
            info = _draw(loaded, folder, target, tmp, frames=frames, fps=fps, dpi=dpi,
                         progress=progress)
    except OSError as exc:
        raise OutputError(f"Cannot write the animation {target}: {exc.strerror or exc}.") \
            from None
    except subprocess.CalledProcessError as exc:
        said = (exc.stderr or b"").decode(errors="replace").strip().splitlines()[-1:]
        raise OutputError(f"ffmpeg could not write {target} (exit {exc.returncode}"
                          + (f": {said[0]}" if said else "") + "); nothing was written.") \
            from None
    return info
