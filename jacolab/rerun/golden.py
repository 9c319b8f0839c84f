"""Rerunning golden references: ``jacolab golden`` checks them, ``--update`` rewrites them.

:func:`check_golden` (``jacolab golden``, ``jacolab reproduce GOLDEN.json`` and
``tests/compare/test_golden.py``) reruns a golden's stored spec and hands the new record to
:func:`jacolab.compare.golden.compare_golden`; :func:`update_goldens` runs each lab and writes its
golden view (:func:`jacolab.compare.golden.golden_from_record`). Goldens are never edited by
hand. Refresh on purpose, after a change that is meant to alter records::

    .venv/bin/jacolab golden --update          # every lab in labs/
    .venv/bin/jacolab golden --update lab-ur5  # one lab
    git diff --stat records/golden/            # review, then commit

Owns the rerun and the outcome it reports (:class:`GoldenCheck`). May import ``compare``,
``run``, ``record``, ``spec`` and below; the runner is imported inside the functions that run,
so a missing or invalid golden is reported without loading the simulator.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from jacolab.compare.environment import environment_differences
from jacolab.compare.golden import (
    GoldenComparison,
    compare_golden,
    golden_from_record,
    golden_path,
    write_golden,
)
from jacolab.compare.pair import Tolerance
from jacolab.errors import JacolabError, SpecError
from jacolab.record.golden import load_golden
from jacolab.record.io import ArtifactWriter, record_dir
from jacolab.record.models import RECORD_FILE, EvidenceRecord
from jacolab.rerun.golden_target import update_command, update_folder
from jacolab.spec.catalog import lab_names

REFRESH_COMMAND = "jacolab golden --update"
"""The start of every update command a check prints (:func:`update_command` gives the rest)."""
UPDATE_PROVENANCE = "jacolab golden --update"
"""The command a refreshed golden's provenance names (followed by the lab)."""


@dataclass
class GoldenCheck:
    """The outcome for one golden reference: a comparison, or the error that prevented one."""

    path: Path
    comparison: GoldenComparison | None = None
    error: str | None = None
    environment: tuple[str, ...] = ()
    saved: Path | None = None
    update_command: str = REFRESH_COMMAND
    """The exact command that rewrites this golden (set by :func:`check_goldens`)."""

    @property
    def exit_code(self) -> int:
        """0 equivalent, 1 different, 2 missing or invalid golden."""
        if self.comparison is None:
            return 2
        return 0 if self.comparison.equivalent else 1

    def message(self) -> str:
        """One paragraph: what happened, and how to refresh when it is stale."""
        hint = (f" If the change is intended, refresh the golden references with "
                f"`{self.update_command}` and commit them.")
        if self.comparison is None:
            error = str(self.error).rstrip(".")
            return f"{self.path}: {error}.{hint}"
        pair = self.comparison
        g = pair.golden
        if pair.equivalent:
            max_abs, _ = pair.max_errors()
            exact = ("whole trace bit-identical" if pair.bit_exact else
                     "whole trace not bit-identical, within tolerance where stored")
            close = pair.closest_call()
            nearest = ("" if close is None else
                       f"; largest difference {close.excess:.2g} of its allowance, in "
                       f"{close.path} ({close.tclass or 'uniform'})")
            return (f"{self.path}: reproduced, equivalent by tolerance class (tight {pair.tol}) "
                    f"at {len(g.ticks)} of {g.n_ticks} ticks and on the whole-run summary, "
                    f"events and outcomes (max abs {max_abs:.3g}{nearest}; {exact}).")
        first = pair.first_difference
        assert first is not None
        tick = pair.first_tick_difference
        where = "" if tick is None else f"; first differing tick {tick[1]} in {tick[0].path}"
        env = ("; environment differs: " + ", ".join(self.environment)
               if self.environment else "")
        klass = f" [{first.tclass}]" if first.tclass else ""
        return (f"{self.path}: DIFFERENT from its reproduction ({len(pair.differing)} columns): "
                f"first differing column {first.path}{klass}: {first.detail}{where}{env}.{hint}")


def check_golden(
    path: Path,
    tol: Tolerance | None = None,
    *,
    out: Path | None = None,
    write_artifacts: ArtifactWriter | None = None,
    command: str | None = None,
    record: EvidenceRecord | None = None,
) -> GoldenCheck:
    """Rerun one golden reference's spec and compare (no save unless ``out`` is given).

    ``record`` skips the rerun and compares that record instead (a test that already ran it).
    """
    from jacolab.run.lab import run_lab

    path = Path(path)
    if not path.exists():
        return GoldenCheck(path, error="no golden reference here (missing)")
    try:
        golden = load_golden(path)
    except JacolabError as exc:
        return GoldenCheck(path, error=f"stale or invalid golden reference: {exc}")
    if record is None:
        try:
            record = run_lab(golden.config, out=out, write_artifacts=write_artifacts,
                             command=command or f"jacolab golden {path.name}")
        except JacolabError as exc:
            return GoldenCheck(path, error=f"its stored spec no longer runs: {exc}")
    saved = None if out is None else record_dir(out, record) / RECORD_FILE
    return GoldenCheck(path, compare_golden(golden, record, tol),
                       environment=tuple(environment_differences(golden, record)), saved=saved)


def check_goldens(
    labs: Sequence[str] | None = None, folder: Path | None = None, tol: Tolerance | None = None
) -> list[GoldenCheck]:
    """Check the golden reference of each lab (default: every lab in ``labs/``).

    A name that is neither a shipped lab nor has a golden file in ``folder`` is a SpecError
    naming the valid labs, not a "missing golden" to refresh.
    """
    known = lab_names()
    for lab in labs or ():
        if lab not in known and not golden_path(lab, folder).exists():
            raise SpecError(f"Unknown lab {lab!r}: golden references are kept for the shipped "
                            f"labs ({', '.join(known)}).")
    checks = [check_golden(golden_path(lab, folder), tol) for lab in labs or known]
    for check in checks:
        check.update_command = update_command([check.path.stem], folder)
    return checks


def update_goldens(labs: Sequence[str] | None = None, folder: Path | None = None) -> list[Path]:
    """Run each lab (default: every lab in ``labs/``) and write its golden reference atomically.

    ``folder`` default: the ``records/golden`` of the jacolab checkout in the current directory;
    never the goldens of the installed package (:func:`~jacolab.rerun.golden_target.
    update_folder` raises an OutputError, exit 2, naming the folder it would have written).
    """
    from jacolab.run.lab import run_lab

    folder = update_folder(folder)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for lab in labs or lab_names():
        path = golden_path(lab, folder)  # a plain name, checked before anything runs
        record = run_lab(lab, out=None, command=f"{UPDATE_PROVENANCE} {lab}")
        written.append(write_golden(golden_from_record(record), path))
    return written


__all__ = ["REFRESH_COMMAND", "GoldenCheck", "check_golden", "check_goldens", "update_goldens"]
