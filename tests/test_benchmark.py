"""The benchmark harness keeps running: its tiny mode finishes and writes valid JSON.

Its numbers are ratios for people to read (``python benchmarks/run.py``); no test asserts a
time or a ratio.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
HARNESS = ROOT / "benchmarks" / "run.py"


def test_harness_tiny_mode_writes_every_ratio_as_json(tmp_path: Path) -> None:
    out = tmp_path / "bench.json"
    done = subprocess.run([sys.executable, str(HARNESS), "--tiny", "--json", str(out)],
                          capture_output=True, text=True, timeout=300, check=False, cwd=ROOT)
    print(done.stdout, done.stderr)
    assert done.returncode == 0
    result = json.loads(out.read_text(encoding="utf-8"))
    assert set(result["sections"]) == {"tick", "scaling", "sweep", "atlas", "plan", "node"}
    loops = result["sections"]["tick"]["loops"]
    assert "raw PyBullet, SVD with U,V" in loops and "jacolab run_sweep (PyBullet)" in loops
    assert result["ratios"], "the harness reports ratios"
    for ratio in result["ratios"]:
        assert math.isfinite(ratio["value"]), ratio  # tiny timings are noise: no sign, no size
        assert ratio["name"] in done.stdout  # every ratio is printed
