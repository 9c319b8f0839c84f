"""compare is pure: comparing two records never loads the runner or a simulator.

The import-linter contract "compare never imports the runner" (``pyproject.toml``) checks the
static import graph; these tests check what a fresh interpreter actually loads, and that no
module under ``jacolab/compare`` names the runner even in a lazy import.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
COMPARE = ROOT / "jacolab" / "compare"
RUNNER = ("jacolab.run", "jacolab.rerun", "jacolab.robot.kinematic", "jacolab.robot.physics",
          "pybullet", "pinocchio")


def test_importing_compare_loads_no_runner_and_no_simulator() -> None:
    modules = sorted(f"jacolab.compare.{p.stem}" for p in COMPARE.glob("*.py")
                     if p.stem != "__init__")
    code = (f"import sys\nimport {', '.join(modules)}\n"
            f"loaded = [m for m in {RUNNER!r} if any(k == m or k.startswith(m + '.') "
            "for k in sys.modules)]\n"
            "assert not loaded, loaded\n")
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr


def test_the_pair_and_golden_comparisons_import_without_the_simulator() -> None:
    code = ("import jacolab.compare.pair, jacolab.compare.golden, sys; "
            "assert 'pybullet' not in sys.modules and 'jacolab.run' not in sys.modules")
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr


def test_no_compare_module_names_the_runner() -> None:
    """As ``grep -rn "jacolab.run" jacolab/compare``, plus any import of ``jacolab.rerun``."""
    names = re.compile(r"jacolab.run|import jacolab\.rerun|from jacolab\.rerun")
    named = [f"{p.name}:{i}" for p in sorted(COMPARE.glob("*.py"))
             for i, line in enumerate(p.read_text(encoding="utf-8").splitlines(), start=1)
             if names.search(line)]
    assert not named, f"compare names the runner (rerunning belongs in jacolab.rerun): {named}"
