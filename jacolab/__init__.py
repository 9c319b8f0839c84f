"""jacolab: Jacobian singularity labs on real arm models, saved as reproducible evidence.

The Python API::

    import jacolab
    record = jacolab.run_lab("lab-ur5")            # runs, saves records/lab-ur5/<id>/, returns
    same = jacolab.load_record("records/lab-ur5/<id>/record.json")
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"
__all__ = ["EvidenceRecord", "LabSpec", "load_record", "run_lab"]

if TYPE_CHECKING:
    from jacolab.lab import run_lab
    from jacolab.record import EvidenceRecord, load_record
    from jacolab.spec import LabSpec


def __getattr__(name: str) -> Any:
    """Import the API lazily, so ``import jacolab`` (and ``jacolab --help``) stays instant."""
    if name == "run_lab":
        from jacolab.lab import run_lab

        return run_lab
    if name in ("EvidenceRecord", "load_record"):
        from jacolab import record

        return getattr(record, name)
    if name == "LabSpec":
        from jacolab.spec import LabSpec

        return LabSpec
    raise AttributeError(f"module 'jacolab' has no attribute {name!r}")
