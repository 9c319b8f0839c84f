"""Regenerate the documentation's pasted outputs and figures from real runs (never typed by hand).

Run:  .venv/bin/python docs/make_assets.py

* copies the plots of a fresh ``jacolab run lab-ur5`` into ``docs/`` (the README shows
  ``docs/lab-ur5-sigma_w.png``);
* in every page ``docs/*.md``, replaces each block between ``<!-- begin output: CMD -->`` and
  ``<!-- end output -->`` with the stdout of ``CMD`` run in a wide terminal (today in
  ``labs.md`` and ``crosscheck.md``).
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
JACOLAB = str(Path(sys.executable).with_name("jacolab"))
BLOCK = re.compile(r"(<!-- begin output: (?P<cmd>.+?) -->\n)(?P<body>.*?)(<!-- end output -->)",
                   re.S)


def _run(cmd: str, cwd: Path) -> str:
    args = shlex.split(cmd)
    if args[0] == "jacolab":
        args[0] = JACOLAB
    elif args[0] == "python":
        args[0] = sys.executable
    env = {**os.environ, "COLUMNS": "110", "NO_COLOR": "1", "TERM": "dumb"}
    done = subprocess.run(args, cwd=cwd, capture_output=True, text=True, env=env, check=False)
    lines = [line.rstrip() for line in done.stdout.rstrip().splitlines()]
    return "\n".join(lines) + "\n"


def update_plots(work: Path) -> None:
    out = work / "records"
    subprocess.run([JACOLAB, "run", "lab-ur5", "--out", str(out), "-q"], check=True, cwd=ROOT)
    folder = next(out.rglob("record.json")).parent
    for name in ("sigma_w.png", "full_vs_position.png", "velocity_ellipse.png", "kappa.png"):
        shutil.copyfile(folder / name, ROOT / "docs" / f"lab-ur5-{name}")


def update_pages() -> None:
    def fill(match: re.Match[str]) -> str:
        body = _run(match["cmd"], ROOT)
        return f"{match.group(1)}```text\n$ {match['cmd']}\n{body}```\n{match.group(4)}"

    for page in sorted((ROOT / "docs").glob("*.md")):
        text = page.read_text(encoding="utf-8")
        if BLOCK.search(text):
            page.write_text(BLOCK.sub(fill, text), encoding="utf-8")
            print(f"{page.relative_to(ROOT)}: pasted outputs regenerated")


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        update_plots(Path(tmp))
    update_pages()


if __name__ == "__main__":
    main()
