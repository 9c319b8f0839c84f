"""Servo runs that several modules here read: made once per test process."""

from __future__ import annotations

import pytest

from jacolab.api import run_lab
from jacolab.record.models import EvidenceRecord

UR5_PINV_DURATION_S = 1.3
"""pinv trips the safety monitor near 1.13 s on lab-ur5-servo and the arm is at rest by 1.3 s."""


@pytest.fixture(scope="session")
def ur5_pinv() -> EvidenceRecord:
    """lab-ur5-servo with pinv and the default stop mode for 1.3 s, not saved (read-only: the
    record is a frozen model, and no test here changes its lists)."""
    return run_lab("lab-ur5-servo", out=None, duration_s=UR5_PINV_DURATION_S,
                   servo={"controller": "pinv"})


@pytest.fixture(scope="session")
def ur5_pinv_per_joint() -> EvidenceRecord:
    """:func:`ur5_pinv` with per-joint braking at the safety stop (read-only, as there)."""
    return run_lab("lab-ur5-servo", out=None, duration_s=UR5_PINV_DURATION_S,
                   servo={"controller": "pinv", "stop": "per-joint"})
