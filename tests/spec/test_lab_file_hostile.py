"""Lab files refused at the loader itself (issue 21): a FIFO is never opened, a too-deep TOML
is the project's SpecError, an unsafe name is refused where it is taken."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from jacolab.errors import SpecError
from jacolab.spec.lab import build_spec, load_lab_file

ROOT = Path(__file__).resolve().parents[2]


def test_load_lab_file_refuses_a_fifo_without_opening_it(tmp_path: Path) -> None:
    fifo = tmp_path / "lab.toml"
    os.mkfifo(fifo)
    code = ("import sys; from pathlib import Path; from jacolab.spec.lab import load_lab_file\n"
            "from jacolab.errors import SpecError\n"
            "try:\n    load_lab_file(Path(sys.argv[1]))\n"
            "except SpecError as exc:\n    print(exc)")
    proc = subprocess.run([sys.executable, "-c", code, str(fifo)], capture_output=True,
                          text=True, timeout=60, cwd=ROOT)
    assert "is not a regular file" in proc.stdout, proc.stderr


def test_deeply_nested_toml_is_a_spec_error(tmp_path: Path) -> None:
    path = tmp_path / "deep.toml"
    path.write_text("x = " + "[" * 50_000 + "]" * 50_000 + "\n")
    with pytest.raises(SpecError, match="nests arrays or tables too deeply"):
        load_lab_file(path)


@pytest.mark.parametrize("name", ["../x", "/tmp/x", ".hidden", "a/b"])
def test_an_unsafe_name_is_refused_where_it_is_taken(name: str) -> None:
    with pytest.raises(SpecError, match="is not a safe folder name") as caught:
        build_spec({"name": name, "robot": "planar"}, {}, "the command line")
    assert "(from the command line)" in str(caught.value)
