"""run_lab: a lab name or spec -> its lab mode -> EvidenceRecord (-> saved with plots).

Which mode runs is the spec's ``mode`` (``sweep`` or ``servo``); every mode runs through the one
:func:`jacolab.run.modes.execute`. The public :func:`jacolab.run_lab` (:mod:`jacolab.api`) adds
the plots; this layer never imports matplotlib::

    from jacolab.run.lab import run_lab
    record = run_lab("lab-ur5", thresholds=[0.05, 0.02], out=None)  # out=None: no save
    record.outcomes[0].first_down_elbow_deg
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from jacolab.errors import SpecError
from jacolab.files import SAFE_NAME_RULE, unsafe_name_reason
from jacolab.record.io import ArtifactWriter
from jacolab.record.models import EvidenceRecord
from jacolab.run.modes import execute
from jacolab.run.monitor import Progress
from jacolab.spec.lab import (
    DEFAULT_MAX_TICKS,
    LabSpec,
    ResolvedSpec,
    SpecBase,
    build_spec,
    custom_spec,
    load_lab,
)

DEFAULT_OUT = Path("records")


def run_lab(
    lab: str | LabSpec | ResolvedSpec | None = None,
    *,
    out: str | Path | None = DEFAULT_OUT,
    write_artifacts: ArtifactWriter | None = None,
    posture: Sequence[float] | None = None,
    progress: Progress | None = None,
    command: str | None = None,
    servo: Mapping[str, Any] | None = None,
    max_ticks: int = DEFAULT_MAX_TICKS,
    crosscheck_process: bool = False,
    **overrides: Any,
) -> EvidenceRecord:
    """Run a lab and return its EvidenceRecord; saved under ``out`` unless ``out`` is None.

    ``lab`` is a lab name (``labs/<name>.toml``), a :class:`LabSpec`, a :class:`ResolvedSpec`
    (a record's ``config``: ``jacolab reproduce``), or None for a custom arm given by ``urdf=``,
    ``tool_link=``, ``elbow_joint=`` overrides. ``overrides`` are LabSpec fields (``thresholds``,
    ``jacobian``, ``elbow_from_deg`` ...); ``servo`` are ServoSpec overrides (servo labs only).
    ``posture`` gives every arm joint's value (rad, chain order) for a custom arm. ``max_ticks``
    caps the tick count before anything is allocated (see
    :data:`jacolab.spec.lab.DEFAULT_MAX_TICKS`). ``write_artifacts`` writes files (the plots)
    into the record folder before it is renamed into place. ``crosscheck_process`` prepares
    the cross-check and the provenance in a forked process beside the measurement
    (:mod:`jacolab.run.crosscheck_worker`; the same record).
    """
    spec = _initial_spec(lab, overrides, max_ticks)
    mode = "servo" if servo else spec.mode
    return execute(mode, spec, options={"servo": servo} if servo else {}, out=out,
                   write_artifacts=write_artifacts, posture=posture, progress=progress,
                   command=command or _api_command(lab, overrides),
                   crosscheck_process=crosscheck_process)


def _initial_spec(
    lab: str | SpecBase | None, overrides: Mapping[str, Any], max_ticks: int
) -> LabSpec:
    if isinstance(lab, SpecBase):
        spec = build_spec(lab.model_dump(exclude_unset=False), overrides, f"lab {lab.name}",
                          max_ticks=max_ticks)
    elif lab is None:
        spec = custom_spec(overrides, max_ticks=max_ticks)
    else:
        spec = load_lab(lab, overrides, max_ticks=max_ticks)
    reason = unsafe_name_reason(spec.name)
    if reason is not None:  # the name becomes <out>/<name>/: refuse it before running
        raise SpecError(f"The lab name {spec.name[:120]!r} is not a safe folder name ({reason}); "
                        f"allowed: {SAFE_NAME_RULE}. Records go to <out>/<name>/, so fix the "
                        "lab's `name` key (or its file name).")
    return spec


def _api_command(lab: str | SpecBase | None, overrides: Mapping[str, Any]) -> str:
    name = lab.name if isinstance(lab, SpecBase) else lab
    args = ", ".join([repr(name)] + [f"{k}={v!r}" for k, v in overrides.items() if v is not None])
    return f"jacolab.run_lab({args})"


