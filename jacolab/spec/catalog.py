"""Where lab files are found: the labs shipped in the package, plus folders the user adds.

Shipped labs are the ``labs/`` folder of the source tree, installed as the package data
``jacolab._labs`` and read through :mod:`importlib.resources`, so a wheel finds them as an
editable checkout does. Extra folders come from ``--labs-dir`` (passed as ``extra``) and from the
``JACOLAB_LABS`` environment variable (folders separated by ``os.pathsep``); they **add** labs to
the shipped ones, and a name defined twice is an error naming both files. Only regular files
inside each folder count: a symbolic link leading out of the folder, a link loop or a FIFO is
skipped (never opened).
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path

from jacolab._data import shipped_labs_dir
from jacolab.errors import SpecError, UnknownLabError
from jacolab.files import is_inside

ENV_VAR = "JACOLAB_LABS"


def _extra_dirs(extra: Iterable[str | Path]) -> list[Path]:
    env = [d for d in os.environ.get(ENV_VAR, "").split(os.pathsep) if d]
    return [Path(d) for d in (*extra, *env)]


def lab_files(extra: Iterable[str | Path] = ()) -> dict[str, Path]:
    """Every known lab name and its TOML file: shipped labs, then ``extra`` and ``$JACOLAB_LABS``.

    Raises :class:`~jacolab.errors.SpecError` when an extra folder does not exist, or when two
    files define the same lab name.
    """
    found: dict[str, Path] = {}
    folders = [shipped_labs_dir(), *_extra_dirs(extra)]
    for folder in folders:
        if not folder.is_dir():
            raise SpecError(
                f"The labs folder {folder} (from --labs-dir or ${ENV_VAR}) is not a folder; give "
                "an existing folder of lab .toml files."
            )
        for path in sorted(folder.glob("*.toml")):
            if not path.is_file() or not is_inside(folder, path):
                continue  # FIFOs, devices, link loops and links leading outside the folder
            if path.stem in found and found[path.stem].resolve() != path.resolve():
                raise SpecError(
                    f"Two lab files define the lab {path.stem!r}: {found[path.stem]} and {path}. "
                    "Rename one of them (the lab name is the file name without .toml)."
                )
            found[path.stem] = path
    return found


def lab_names(extra: Iterable[str | Path] = ()) -> list[str]:
    """Names of every known lab, sorted."""
    return sorted(lab_files(extra))


def is_lab_path(name: str) -> bool:
    """True when ``name`` names a file rather than a lab (it ends in .toml or has a folder)."""
    return name.endswith(".toml") or os.sep in name or "/" in name


def find_lab(name: str, extra: Iterable[str | Path] = ()) -> Path:
    """The TOML file of lab ``name``, or of the path ``name`` (``./my-lab.toml``)."""
    if is_lab_path(name):
        path = Path(name)
        if path.exists() and not path.is_file():
            raise SpecError(f"The lab file {name} is not a regular file (a folder, FIFO or "
                            "device); give the path of a .toml file.")
        if not path.is_file():
            raise SpecError(f"The lab file {name} does not exist; give the path of a .toml file "
                            "or a lab name (`jacolab labs` lists them).")
        return path
    files = lab_files(extra)
    if name not in files:
        raise UnknownLabError(name, files)
    return files[name]
