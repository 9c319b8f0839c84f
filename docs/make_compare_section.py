# ruff: noqa: E501  (the README text keeps its own line breaks)
"""Regenerate the README's compare section and docs/compare_overlay.png from real commands.

    .venv/bin/python docs/make_compare_section.py

Runs ``jacolab run lab-ur5`` three times into a temporary folder (twice unchanged, once with
``--threshold 0.03 --elbow-from 80``), then pastes the real output of ``jacolab compare`` (Markdown),
``jacolab golden`` and ``jacolab validate`` into README.md, between ``<!-- section: compare -->``
and ``<!-- /section: compare -->`` only. Nothing in the generated blocks is typed by hand.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
JACOLAB = [sys.executable, "-m", "jacolab"]
START, END = "<!-- section: compare -->", "<!-- /section: compare -->"


def run(*args: str, expect: int = 0) -> str:
    """Run ``jacolab ARGS`` and return its stdout; fail unless it exits with ``expect``."""
    env = dict(os.environ, COLUMNS="200")
    done = subprocess.run([*JACOLAB, *args], capture_output=True, text=True, env=env, check=False,
                          cwd=ROOT)
    if done.returncode != expect:
        raise SystemExit(f"jacolab {' '.join(args)} exited {done.returncode}, not {expect}:\n"
                         f"{done.stdout}\n{done.stderr}")
    return done.stdout


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "records"
        a = Path(run("run", "lab-ur5", "--out", str(out), "-q", "--no-plots").strip())
        b = Path(run("run", "lab-ur5", "--out", str(out), "-q", "--no-plots").strip())
        c = Path(run("run", "lab-ur5", "--out", str(out), "-q", "--no-plots", "--threshold", "0.03",
                     "--elbow-from", "80").strip())
        same = run("compare", str(a), str(b), "--format", "markdown", "--only-changed")
        differ = run("compare", str(a), str(c), "--format", "markdown", "--only-changed",
                     expect=1)
        run("compare", str(a), str(c), "--plot", str(ROOT / "docs" / "compare_overlay.png"),
            expect=1)
        short = lambda text: text.replace(str(out) + "/", "records/")  # noqa: E731
        same, differ = short(same), short(differ)
    golden = run("golden").replace(str(ROOT) + "/", "")
    validate = run("validate", "records/golden")
    section = TEMPLATE.format(same=same.strip(), differ=differ.strip(), golden=golden.strip(),
                              validate=validate.strip())
    readme = ROOT / "README.md"
    text = readme.read_text(encoding="utf-8")
    if START not in text or END not in text:
        raise SystemExit("README.md has no compare section markers")
    pattern = re.compile(re.escape(START) + ".*?" + re.escape(END), re.S)
    readme.write_text(pattern.sub(lambda _: f"{START}\n{section}\n{END}", text), encoding="utf-8")
    print(f"README.md compare section rewritten ({len(section)} characters)")


TEMPLATE = """## Comparing, reproducing and validating records

```bash
jacolab compare records/                       # every record below, side by side (report only)
jacolab compare records/lab-ur5/A/record.json records/lab-ur5/B/record.json   # verdict
jacolab compare records/ --baseline <record_id> --rtol 1e-6 --atol 1e-9 --format markdown
jacolab compare records/lab-ur5 --plot overlay.png --only-changed
jacolab reproduce records/golden/lab-ur5.json  # rerun the stored config, compare, verdict
jacolab validate records/                      # schema, consistency and plot hashes of every record
jacolab golden                                 # the CI check: reproduce every golden record
jacolab golden --update                        # regenerate them (on purpose only; see below)
```

### compare

`jacolab compare PATH...` takes record files and folders (searched recursively for `record.json`,
and for `*.json` inside a `golden/` folder). Every record is validated first; an invalid one is
reported by file and field and skipped, and the exit code is then 2 whatever else happened.

The table (rich in a terminal; `--format table|markdown|json`) has one column per record and rows
for the lab, robot, URDF sha256, Jacobian kinds, thresholds, elbow sweep, seed, rate, duration,
versions, then the outcomes: per kind and threshold the elbow angles where sigma_min crossed it
(↓ down, ↑ up), per kind min sigma_min, min w, max kappa (`unbounded` when the rank was lost) and
min rank, latency p50/p95, failure labels, and the scalar verdict fields of any extra section
(`crosscheck.verdict`, `crosscheck.pairs[...].agree`, the `servo` outcome). Marks: `≠` differs
beyond tolerance, `~` differs but informational, `n/c` not comparable (reason listed below the
table). `--only-changed` hides unmarked rows; `--baseline RECORD_ID` (or a unique prefix) compares
every record with that one and adds `(Δ abs, rel)` to numeric cells. `--plot PATH` draws sigma_min
and w against the elbow angle for every record, thresholds dashed, the legend naming each record
by id and by the config fields in which it differs.

**How equivalence is decided.** Each record is flattened into named columns: every leaf of the
JSON, with per-tick lists kept whole (`traces.kinds.full.sigma_min` is one column of 3001 values;
its first index is the tick) and lists of objects named by identity, not position
(`outcomes[full,0.05].first_down_elbow_deg`, `events[position,0.05,down].tick`). Sections added
later (`crosscheck`, `servo`) are compared the same way without compare knowing their shape. Each
column of a record is compared with the same column of the reference (the `--baseline`, or the
first of two records): numbers element-wise with `|x - ref| <= atol + rtol*|ref|`, null (an
unbounded kappa or demand) equal only to null, strings, booleans and shapes exactly; a column
present in one record only differs. Verdict: **equivalent** when no deciding column differs;
otherwise **different**, naming the first differing column in document order (config comes
before traces, so a changed threshold, elbow range, Jacobian kind or robot is named as such) and
the first differing tick of any per-tick column, with the reference's time and elbow angle there.
The max abs and rel error of every per-tick column are printed either way.

Never deciding, always shown: `record_id`, `created_at`, `provenance` (versions, platform, git
commit, command), `latency` and anything named `latency` or `wall_*` (e.g.
`crosscheck.wall_time_s`), the `latency_over_budget` failure label and the budget it depends on,
`failures_note`, `config.description`, and `artifacts` (plot hashes).

**Comparability is checked, not assumed.** Where both records define a metric differently (its
unit or definition text in `metrics.definitions`; the definition of `rank` includes `rank_rtol`),
every column built on that metric (`sigma_min`, `summary[full].min_sigma_min`, ...) is marked
"not comparable" by name instead of being compared; a different `metrics.frame`, `units_note`,
`rank_rule` or row order marks every Jacobian-derived column; columns that a schema migration
rewrote are not comparable between records of different source schema versions. The differing
definition is itself a difference, so the verdict is "different". Records of the same robot
whose URDF sha256 differs are flagged (the model file changed).

More than two records and no `--baseline`: report only (exit 0, or 2 if any record is invalid).

### Exit codes (compare, reproduce, validate, golden)

| code | meaning |
|---|---|
| 0 | equivalent within tolerance (or: report only; all records valid) |
| 1 | different: the first differing column and tick are named |
| 2 | invalid input: a record that is truncated, not strict JSON, fails the schema or its own consistency checks, has a newer/unknown schema version, a missing file, a bad option, or fewer than two records to compare |

### Tolerances, and what was measured

Defaults: `rtol = 1e-9`, `atol = 1e-12`. Measured on this machine (x86_64, Python 3.11, numpy 2,
pybullet 3.2.7): two runs of the same lab and seed are **bit-identical**: max abs and max rel error
0 over every column of every lab (lab-ur5, lab-kuka, lab-panda, lab-planar, and the closed-loop
lab-ur5-servo and lab-panda-servo), per-tick traces included; only the informational columns
differ. Kinematic replay has no randomness and no time dependence, so anything above rounding is a
real change. The tolerance leaves room for BLAS/CPU rounding on another machine: `atol` absorbs
the ~1e-16 noise of singular values that are zero at the straight elbow (sigma_min ~5e-17 there),
`rtol` last-digit differences of the rest. Not measured: reproduction across platforms. The most
sensitive columns there are kappa and u_min just before a rank loss; if another machine differs
only there, loosen `--rtol` and say so.

### reproduce

`jacolab reproduce RECORD` reruns the record's resolved `config` (a complete LabSpec: URDF, tool
link, posture, elbow range, seed; no TOML needed) and compares the new record with the stored one
as the reference, printing the verdict, the largest deviations and the per-tick error table; exit
0 / 1 / 2. Before the verdict it says whether the environment differs (Python, numpy, pybullet,
pydantic, jacolab, platform, URDF sha256). The new record is saved beside the old one (a
`<root>/<lab>/<id>/record.json` reproduces into `<root>`, a golden `<root>/golden/<lab>.json`
into `<root>`, `--out` overrides), never over it; `--no-save` skips saving.

### validate and schema evolution

`jacolab validate PATH...` checks every record found: strict JSON (a truncated file is named with
the field it was cut in, e.g. `traces.kinds.full.sigma_min[1523]`), migration to the current
`schema_version`, the pydantic schema (each bad field named), the record's own consistency (every
per-tick column has one entry per tick; the summary extremes, events and outcomes repeat the trace
values at their ticks; `lab` and `seed` match the config), and its artifacts: a plot edited or
deleted after the run is reported by name. Exit 0 when all are valid, else 2. `compare` and
`reproduce` use the same checks except the artifact hashes (plots never decide equivalence).

`schema_version` is checked on every load. A record newer than this jacolab fails ("newer than
this jacolab reads; upgrade"); an older one is migrated by the registered steps in
`jacolab/migrations.py` (one function per version step, each stating which fields it rewrote), or
fails naming both versions when no step exists. The current version is 1, the first, so no real
older record exists yet: `tests/test_migrations.py` exercises the path with a synthetic version-0
record derived from a current one. When the schema changes, bump `SCHEMA_VERSION`, register the
step, and commit one record of the old version as a test fixture.

### Golden records and the CI check

`records/golden/<lab>.json` holds one record per lab in `labs/`, written by `jacolab golden
--update` (the lab's TOML defaults, no plots; `provenance.command` says so), never edited by hand.
`tests/test_golden.py`, part of the normal suite and so of `.ci/run`, reproduces each of them and
fails on a verdict of 1, naming the first differing column and tick; it also fails when a lab has
no golden record, or a golden no longer validates (the schema changed), with the refresh command in
the message. A test changes one sigma_min value (by 1e-6 relative) in a copy of the UR5 golden and
checks that the reproduction names `traces.kinds.full.sigma_min` and the tick.

Refresh only when a change is meant to alter records, then review and commit:

```bash
.venv/bin/jacolab golden --update            # every lab; or: jacolab golden --update lab-ur5
.venv/bin/jacolab golden                     # check: exit 0
git diff --stat records/golden/
```

### Real output (generated by `docs/make_compare_section.py`)

Two runs of `jacolab run lab-ur5`, then `jacolab compare A B --format markdown --only-changed`
(exit 0):

{same}

The first run against `jacolab run lab-ur5 --threshold 0.03 --elbow-from 80`, same command (exit 1):

{differ}

![sigma_min and w against the elbow angle for both records](docs/compare_overlay.png)

`jacolab golden` (exit 0):

```
{golden}
```

`jacolab validate records/golden` (exit 0):

```
{validate}
```
"""


if __name__ == "__main__":
    main()
