"""Servo runs read by modules in more than one test folder: made once per test process.

A cached function rather than a fixture: a session fixture in ``tests/servo/conftest.py`` is not
seen from ``tests/run/``. The records are frozen models and no test changes their lists.
"""

from __future__ import annotations

import functools

from jacolab.api import run_lab
from jacolab.record.models import EvidenceRecord


@functools.cache
def ur5_shipped_1_6s() -> EvidenceRecord:
    """lab-ur5-servo with its shipped controller (dls-adaptive) for 1.6 s, not saved: the damping
    engages near 1.0 s (tick 1005), after the arm has passed the elbow crossings."""
    return run_lab("lab-ur5-servo", out=None, duration_s=1.6)
