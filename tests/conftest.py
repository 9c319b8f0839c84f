"""Shared fixtures: loaded arms for every preset, and a temporary records folder."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from hypothesis import settings

from jacolab.robot.kinematic import KinematicArm
from jacolab.robot.sources import PRESETS, resolve_urdf

PRESET_NAMES = sorted(PRESETS)

# Hypothesis fails an example that takes longer than its deadline (200 ms by default): a timed
# assertion, which a busy CI machine trips. No deadline anywhere; ``@settings`` on a test still
# sets its example count.
settings.register_profile("jacolab", deadline=None)
settings.load_profile("jacolab")


@pytest.fixture(scope="session", params=PRESET_NAMES)
def preset_arm(request: pytest.FixtureRequest) -> Iterator[tuple[str, KinematicArm]]:
    """(preset name, KinematicArm) for each preset robot, loaded once per session."""
    preset = PRESETS[request.param]
    arm = KinematicArm(resolve_urdf(preset.urdf), preset.tool_link)
    yield request.param, arm
    arm.close()


@pytest.fixture
def records_dir(tmp_path: Path) -> Path:
    """An empty folder for records."""
    out = tmp_path / "records"
    out.mkdir()
    return out


@pytest.fixture(scope="session")
def ur5_record():
    """A default lab-ur5 run, not saved (shared by the read-only tests)."""
    from jacolab.api import run_lab

    return run_lab("lab-ur5", out=None)


@pytest.fixture(scope="session")
def ur5_servo_record():
    """A default lab-ur5-servo run, not saved (shared by the read-only tests)."""
    from jacolab.api import run_lab

    return run_lab("lab-ur5-servo", out=None)


SHARED_RUNS = {"lab-ur5": "ur5_record", "lab-ur5-servo": "ur5_servo_record"}
"""Lab -> the session fixture holding its default run (``out=None``), for tests parametrized by
lab that only read the record: ``request.getfixturevalue(SHARED_RUNS[lab])``."""


FIRST = ("tests/test_catalogue.py", "tests/test_packaging.py")
"""Modules run first. Under pytest-xdist (``--dist worksteal``, pyproject.toml) each worker starts
on a contiguous part of the collection and an idle worker steals tests from the *end* of another's
queue, so a module at the front is never split between workers: the catalogue's child processes
(all started at once by its module fixture) and the packaging tests' wheel are made once."""


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    def rank(item: pytest.Item) -> int:
        path = item.nodeid.split("::")[0]
        return FIRST.index(path) if path in FIRST else len(FIRST)

    items.sort(key=rank)  # stable: the order within each module, and of the rest, is kept
