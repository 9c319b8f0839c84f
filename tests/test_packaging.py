"""jacolab installed from a wheel, outside the checkout, finds and runs its shipped labs."""

from __future__ import annotations

import os
import subprocess
import sys
import sysconfig
import tomllib
import venv
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_every_subpackage_is_listed_for_the_wheel() -> None:
    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"][
        "packages"])
    found = {".".join(p.parent.relative_to(ROOT).parts) for p in (ROOT / "jacolab").rglob(
        "__init__.py")}
    assert found <= listed, f"add to [tool.setuptools] packages: {sorted(found - listed)}"


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A fresh venv holding only the built wheel; the dependencies come from this venv."""
    tmp = tmp_path_factory.mktemp("wheel")
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
         "-w", str(tmp / "dist"), str(ROOT)], check=True, capture_output=True, text=True)
    wheels = list((tmp / "dist").glob("jacolab-*.whl"))
    assert len(wheels) == 1
    env_dir = tmp / "venv"
    venv.create(env_dir, with_pip=False)
    site = Path(sysconfig.get_paths(vars={"base": str(env_dir), "platbase": str(env_dir)})[
        "purelib"])
    # numpy, pybullet, pin ... from the test venv, after the new venv's own packages (addsitedir
    # also runs that folder's .pth files, which is how cmeel puts Pinocchio on the path)
    deps = sysconfig.get_paths()["purelib"]
    (site / "deps.pth").write_text(f"import site; site.addsitedir({deps!r})\n")
    subprocess.run([sys.executable, "-m", "pip", "--python", str(env_dir / "bin" / "python"),
                    "install", "--no-deps", "--no-index", "-q", str(wheels[0])],
                   check=True, capture_output=True, text=True)
    return env_dir


def _jacolab(env_dir: Path, cwd: Path, *args: str) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "JACOLAB_LABS")}
    return subprocess.run([str(env_dir / "bin" / "jacolab"), *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)


def test_the_wheel_lists_and_runs_its_labs_outside_the_checkout(
    installed: Path, tmp_path: Path
) -> None:
    where = _jacolab(installed, tmp_path, "labs")
    assert where.returncode == 0, where.stderr
    shipped = sorted(p.stem for p in (ROOT / "labs").glob("*.toml"))
    for lab in shipped:
        assert lab in where.stdout
    done = _jacolab(installed, tmp_path, "run", "lab-ur5", "--no-plots", "-q")
    assert done.returncode == 0, done.stderr
    record = tmp_path / done.stdout.strip()  # printed relative to the folder it ran in
    assert record.is_file() and record.parent.parent.parent == tmp_path / "records"
    code = ("import jacolab, pathlib; print(pathlib.Path(jacolab.__file__).resolve())")
    module = subprocess.run([str(installed / "bin" / "python"), "-c", code], cwd=tmp_path,
                            capture_output=True, text=True, check=True).stdout.strip()
    assert ROOT not in Path(module).parents, "the run must use the installed wheel"


# Every shipped lab through the installed package's command line, in one interpreter of the
# installed venv (the console script itself is run above and below; one start-up, not eight).
_EVERY_LAB = """
import pathlib, sys
from typer.testing import CliRunner
import jacolab
from jacolab.cli import app
print(pathlib.Path(jacolab.__file__).resolve())
for lab in sys.argv[1:]:
    result = CliRunner().invoke(app, ["run", lab, "--duration", "0.1", "--no-save"])
    if result.exit_code != 0:
        sys.exit(f"{lab}: exit {result.exit_code}: {result.output} {result.exception!r}")
"""


def test_the_wheel_runs_every_shipped_lab_and_a_lab_file_by_path(
    installed: Path, tmp_path: Path
) -> None:
    labs = sorted(p.stem for p in (ROOT / "labs").glob("*.toml"))
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "JACOLAB_LABS")}
    done = subprocess.run([str(installed / "bin" / "python"), "-c", _EVERY_LAB, *labs],
                          cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stdout + done.stderr
    module = Path(done.stdout.splitlines()[0])
    assert ROOT not in module.parents, "the labs must run from the installed wheel"
    mine = tmp_path / "somewhere" / "my-lab.toml"
    mine.parent.mkdir()
    mine.write_text('robot = "planar"\njacobian = "position"\nduration_s = 0.2\n'
                    'thresholds = [0.3]\n', encoding="utf-8")
    done = _jacolab(installed, tmp_path, "run", "./somewhere/my-lab.toml", "--no-plots", "-q")
    assert done.returncode == 0, done.stderr
    assert (tmp_path / done.stdout.strip()).parent.parent.name == "my-lab"
