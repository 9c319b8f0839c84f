"""Where two runs were computed: the provenance and URDF differences shown beside a verdict.

Owns :data:`ENV_FIELDS` and the ``name: stored -> now`` lines that ``jacolab reproduce``,
``jacolab golden`` and ``jacolab compare`` print. Information only: where a run was computed
never decides a verdict. May import ``record`` and below.
"""

from __future__ import annotations

from jacolab.record.golden import GoldenReference
from jacolab.record.models import EvidenceRecord, Provenance

ENV_FIELDS = ("python", "numpy", "pybullet", "pinocchio", "pydantic", "jacolab", "platform",
              "cpu_model", "cpu_features", "blas", "blas_version", "blas_kernel")
"""The provenance fields that say where a run was computed: compared, shown, never deciding."""


def _shown(value: object) -> str:
    if value is None:
        return "(not recorded)"
    if isinstance(value, list):  # a long list of vector extensions: first..last (count)
        if len(value) > 6:
            return f"{value[0]}..{value[-1]} ({len(value)})"
        return " ".join(map(str, value)) or "(none)"
    return str(value)


def provenance_differences(a: Provenance, b: Provenance) -> list[str]:
    """``name: a -> b`` for each :data:`ENV_FIELDS` entry that differs between two provenances.

    Vector extensions recorded on both sides are shown as what ``b`` adds (``+AVX512F``) and
    lacks (``-AVX2``); a field one side never recorded (a migrated record) shows
    ``(not recorded)``. Information only: where a run was computed never decides a verdict.
    """
    out = []
    for name in ENV_FIELDS:
        x, y = getattr(a, name), getattr(b, name)
        if x == y:
            continue
        if isinstance(x, list) and isinstance(y, list):
            change = [f"+{f}" for f in y if f not in x] + [f"-{f}" for f in x if f not in y]
            out.append(f"{name}: {' '.join(change) or 'same set, other order'}")
        else:
            out.append(f"{name}: {_shown(x)} -> {_shown(y)}")
    return out


def environment_differences(
    stored: EvidenceRecord | GoldenReference, new: EvidenceRecord
) -> list[str]:
    """``name: stored -> now`` for each package version, platform, CPU, BLAS kernel or URDF file
    that changed (``stored``: a record or a golden reference)."""
    out = provenance_differences(stored.provenance, new.provenance)
    if stored.robot.urdf_sha256 != new.robot.urdf_sha256:
        out.append(f"URDF sha256: {stored.robot.urdf_sha256[:12]} -> "
                   f"{new.robot.urdf_sha256[:12]} ({new.robot.urdf_source})")
    return out
