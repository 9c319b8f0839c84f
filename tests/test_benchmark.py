"""The speed benchmark keeps running (its numbers are ratios for people to read, never asserted)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

BENCH = Path(__file__).resolve().parent.parent / "benchmarks" / "bench_tick.py"


def test_benchmark_reports_ratios_against_its_reference() -> None:
    done = subprocess.run([sys.executable, str(BENCH), "--ticks", "20", "--rounds", "1"],
                          capture_output=True, text=True, timeout=120, check=False)
    print(done.stdout, done.stderr)
    assert done.returncode == 0
    rows = {line.split()[0]: line.split() for line in done.stdout.splitlines()[2:]}
    assert set(rows) == {"bare", "pinocchio", "jacolab"}
    assert rows["bare"][2] == "1.00"  # the reference is measured in the same run
    assert all(float(r[2]) > 0 for r in rows.values())
