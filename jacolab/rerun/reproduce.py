"""``jacolab reproduce``: rerun a record's resolved config and compare the new record with it.

The stored ``config`` is a :class:`~jacolab.spec.lab.ResolvedSpec` (URDF, tool link,
posture, elbow range, seed), so :func:`jacolab.run.lab.run_lab` reruns it without the TOML file;
a plan record is planned again from its ``plan`` section (:func:`jacolab.plan.mode.rerun_plan`).
The new record is compared with the stored one as the reference (:mod:`jacolab.compare.pair`). The
environment it ran in (Python, numpy, pybullet, platform, URDF file) is compared too and reported
before the verdict; it never decides it.

Where the new record is saved (never over the old one): a ``<root>/<lab>/<id>/record.json`` is
reproduced into ``<root>``; a golden ``<root>/golden/<lab>.json`` into ``<root>``; any other file
into its own folder; ``out`` overrides. A compact golden reference is not a record: it is checked
by :func:`jacolab.rerun.golden.check_golden` (``jacolab reproduce GOLDEN.json`` does that).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from jacolab.compare.environment import environment_differences
from jacolab.compare.pair import PairComparison, Tolerance, compare_pair
from jacolab.errors import RecordError
from jacolab.record.discover import GOLDEN_FOLDER
from jacolab.record.golden import is_golden_reference
from jacolab.record.io import ArtifactWriter, LoadedRecord, load_one, write_record
from jacolab.record.models import RECORD_FILE, EvidenceRecord


@dataclass
class Reproduction:
    """The stored record, the rerun, their comparison, and the environment differences."""

    stored: LoadedRecord
    new: EvidenceRecord
    comparison: PairComparison
    environment: list[str]
    saved: Path | None

    @property
    def exit_code(self) -> int:
        """0 equivalent within tolerance, 1 different."""
        return 0 if self.comparison.equivalent else 1


def default_out(path: Path, record: EvidenceRecord | None = None) -> Path:
    """The records root beside ``path`` (see the module docstring)."""
    path = Path(path)
    if (record is not None and path.name == RECORD_FILE
            and path.parent.parent.name == record.lab):
        return path.parent.parent.parent
    if path.parent.name == GOLDEN_FOLDER:
        return path.parent.parent
    return path.parent


def reproduce(
    path: str | Path,
    *,
    tol: Tolerance | None = None,
    save: bool = True,
    out: Path | None = None,
    write_artifacts: ArtifactWriter | None = None,
    command: str | None = None,
) -> Reproduction:
    """Rerun the record at ``path`` with its stored config and seed; compare; maybe save.

    Raises :class:`~jacolab.errors.RecordError` (exit 2) when the stored record is invalid.
    The runner is imported here, not at the top, so an error about the file comes fast.
    """
    from jacolab.robot.sources import is_file_source, resolve_urdf
    from jacolab.run.lab import run_lab
    from jacolab.run.portable import attach_urdf_copy, rerun_urdf

    if is_golden_reference(Path(path)):
        raise RecordError(f"{path} is a compact golden reference, not a record: check it with "
                          "jacolab.rerun.golden.check_golden (`jacolab golden`, or "
                          "`jacolab reproduce` on the command line).")
    stored = load_one(path)
    target = (out or default_out(stored.path, stored.record)) if save else None
    writer = write_artifacts if save else None
    command = command or f"jacolab reproduce {stored.path}"
    # a custom URDF file: the source path if it holds the recorded bytes, else the record's copy
    # (unpacked into a private temporary folder, removed when the rerun ends, on every path)
    with rerun_urdf(stored.record, stored.path.parent) as (urdf, urdf_note):
        rerun = stored.record
        if urdf is not None:
            rerun = rerun.model_copy(update={"config": rerun.config.model_copy(
                update={"urdf": str(urdf)})})
        if rerun.kind == "motion":  # a monitored recording: rerun from its file
            from jacolab.run.motion_lab import rerun_motion

            new = rerun_motion(rerun, out=None, command=command, record_file=stored.path)
        elif rerun.kind == "plan":  # plan again: start, goal and budget from its plan section
            from jacolab.plan.mode import rerun_plan

            new = rerun_plan(rerun, out=None, command=command)
        else:
            new = run_lab(rerun.config, out=None, command=command)
        if urdf is not None:  # the record states the source as given, not the extracted copy
            new = new.model_copy(update={"config": new.config.model_copy(
                update={"urdf": stored.record.config.urdf})})
            new.robot.urdf_source = stored.record.robot.urdf_source
        saved: Path | None = None
        if target is not None:
            used = urdf
            if used is None and is_file_source(new.robot.urdf_source):
                used = resolve_urdf(new.robot.urdf_source)
            if used is not None:
                writer = attach_urdf_copy(new, used, writer)
            new, saved = write_record(new, target, writer)
    comparison = compare_pair(stored, LoadedRecord(path=Path("(rerun)"), record=new),
                              tol or Tolerance())
    if saved is not None:
        comparison.other.path = saved
    environment = environment_differences(stored.record, new)
    if urdf_note:
        environment.append(urdf_note)
    return Reproduction(stored, new, comparison, environment, saved)
