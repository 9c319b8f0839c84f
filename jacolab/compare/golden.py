"""Golden records: one committed reference record per lab, written by the code, checked by CI.

``records/golden/<lab>.json`` holds the record of ``jacolab run <lab>`` with the lab's TOML
defaults and no plots (plots are artifacts; they never decide equivalence). They are never edited
by hand; :func:`update_goldens` (``jacolab golden --update``) regenerates them, and
:func:`check_goldens` (``jacolab golden``, and ``tests/test_golden.py`` in the normal suite)
reproduces each one and fails on a verdict of "different", naming the column and tick.

Refresh on purpose, after a change that is meant to alter records::

    .venv/bin/jacolab golden --update          # every lab in labs/
    .venv/bin/jacolab golden --update lab-ur5  # one lab
    git diff --stat records/golden/            # review, then commit
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from jacolab._data import golden_dir
from jacolab.compare.pair import Tolerance
from jacolab.compare.reproduce import Reproduction, reproduce
from jacolab.errors import JacolabError
from jacolab.files import atomic_write
from jacolab.record.models import EvidenceRecord

REFRESH_COMMAND = ".venv/bin/jacolab golden --update"
UPDATE_PROVENANCE = "jacolab golden --update"


def golden_json(record: EvidenceRecord) -> str:
    """The record as strict JSON with one value per line (``indent=1``).

    Run records are compact; golden records are committed, so a refresh that changes a few
    fields (a config key, a note, the timestamps) must show as a few changed lines in git, not as
    a rewrite of a multi-megabyte single line.
    """
    return record.model_dump_json(indent=1) + "\n"


def golden_path(lab: str, folder: Path | None = None) -> Path:
    """Where the golden record of ``lab`` lives."""
    return (folder or golden_dir()) / f"{lab}.json"


def update_goldens(labs: Sequence[str] | None = None, folder: Path | None = None) -> list[Path]:
    """Run each lab (default: every lab in ``labs/``) and write its golden record atomically."""
    from jacolab.run.lab import run_lab
    from jacolab.spec.catalog import lab_names

    folder = folder or golden_dir()
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for lab in labs or lab_names():
        record = run_lab(lab, out=None, command=f"{UPDATE_PROVENANCE} {lab}")
        path = golden_path(lab, folder)
        with atomic_write(path) as tmp:
            tmp.write_text(golden_json(record), encoding="utf-8")
        written.append(path)
    return written


@dataclass
class GoldenCheck:
    """The outcome for one golden record: a reproduction, or the error that prevented one."""

    path: Path
    reproduction: Reproduction | None = None
    error: str | None = None

    @property
    def exit_code(self) -> int:
        """0 equivalent, 1 different, 2 missing or invalid golden."""
        return 2 if self.reproduction is None else self.reproduction.exit_code

    def message(self) -> str:
        """One paragraph: what happened, and how to refresh when it is stale."""
        hint = (f" If the change is intended, refresh the golden records with `{REFRESH_COMMAND}` "
                "and commit them.")
        if self.reproduction is None:
            return f"{self.path}: {self.error}{hint}"
        pair = self.reproduction.comparison
        if pair.equivalent:
            max_abs, max_rel = pair.max_errors()
            return (f"{self.path}: reproduced, equivalent within {pair.tol} (max abs "
                    f"{max_abs:.3g}, max rel {max_rel:.3g}).")
        first = pair.first_difference
        tick = pair.first_tick_difference
        where = "" if tick is None or tick.index is None else (
            f"; first differing tick {tick.index[0]} in {tick.path}")
        env = ("; environment differs: " + ", ".join(self.reproduction.environment)
               if self.reproduction.environment else "")
        assert first is not None
        return (f"{self.path}: DIFFERENT from its reproduction ({len(pair.differing)} columns): "
                f"first differing column {first.path}: {first.detail}{where}{env}.{hint}")


def check_golden(path: Path, tol: Tolerance | None = None) -> GoldenCheck:
    """Reproduce one golden record (no save, no plots)."""
    if not path.is_file():
        return GoldenCheck(path, error="no golden record here (missing)")
    try:
        return GoldenCheck(path, reproduce(path, tol=tol, save=False,
                                           command=f"jacolab golden {path.name}"))
    except JacolabError as exc:
        return GoldenCheck(path, error=f"stale or invalid golden record: {exc}")


def check_goldens(
    labs: Sequence[str] | None = None, folder: Path | None = None, tol: Tolerance | None = None
) -> list[GoldenCheck]:
    """Reproduce the golden record of each lab (default: every lab in ``labs/``)."""
    from jacolab.spec.catalog import lab_names

    return [check_golden(golden_path(lab, folder), tol) for lab in labs or lab_names()]
