"""Generate docs/architecture.md, the layer diagram, from the import-linter contracts.

    .venv/bin/python docs/make_architecture.py          # rewrite docs/architecture.md
    .venv/bin/python docs/make_architecture.py --check  # exit 1 if the page is stale

The layers and the forbidden imports come from ``[tool.importlinter]`` in ``pyproject.toml``
(what ``lint-imports`` enforces); what each package owns is the first paragraph of its
``__init__`` (or module) docstring, read with :mod:`ast` without importing anything; the module
list is the package's folder. Nothing on the page is typed by hand, so it cannot drift from the
code; ``tests/test_docs.py`` checks that the committed page equals the generated one.
"""

from __future__ import annotations

import ast
import sys
import tomllib
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
PAGE = ROOT / "docs" / "architecture.md"


def _source(module: str) -> Path:
    """The file that holds ``module``'s docstring: a package's ``__init__.py`` or a module."""
    path = ROOT.joinpath(*module.split("."))
    package = path / "__init__.py"
    if package.is_file():
        return package
    single = path.with_suffix(".py")
    if single.is_file():
        return single
    raise SystemExit(f"{module} (named in pyproject.toml's import-linter layers) has no source")


def owns(module: str) -> str:
    """The first paragraph of the module's docstring, on one line."""
    doc = ast.get_docstring(ast.parse(_source(module).read_text(encoding="utf-8"))) or ""
    first = doc.strip().split("\n\n", 1)[0]
    return " ".join(first.split()) or "(no docstring)"


def modules(module: str) -> list[str]:
    """The modules of a package (file stems, ``__init__`` left out); none for a single module."""
    source = _source(module)
    if source.name != "__init__.py":
        return []
    return sorted(p.stem for p in source.parent.glob("*.py") if p.stem != "__init__")


SEAMS = (
    ("lab mode", "jacolab.run.modes", "MODES"),
    ("record kind", "jacolab.record.models", "RECORD_KINDS"),
    ("kinematic engine", "jacolab.robot.engines", "ENGINES"),
    ("plant", "jacolab.robot.plant", "PLANTS"),
    ("tolerance class", "jacolab.record.columns", "ToleranceClass"),
)
"""Where a new kind of lab plugs in: ``(seam, module, its registry table or None)``."""


def _registered(module: str, table: str) -> list[str]:
    """The names a registry holds once the package is imported (lab modes register themselves
    when their modules load; the tolerance classes are an enum)."""
    import importlib

    import jacolab.plan.mode  # noqa: F401  (the plan mode and record kind, above run)
    import jacolab.record.plan  # noqa: F401

    if module == "jacolab.run.modes":
        from jacolab.run.modes import MODES, _register_shipped

        _register_shipped()
        return sorted(MODES)
    value = getattr(importlib.import_module(module), table)
    return [m.value for m in value] if isinstance(value, type) else list(value)


def registry_names(module: str, table: str) -> list[str]:
    """The string keys of the dict literal assigned to ``table`` in ``module`` (read with ast)."""
    tree = ast.parse(_source(module).read_text(encoding="utf-8"))
    for node in tree.body:
        target = node.target if isinstance(node, ast.AnnAssign) else (
            node.targets[0] if isinstance(node, ast.Assign) else None)
        if isinstance(target, ast.Name) and target.id == table:
            value = node.value
            if isinstance(value, ast.Dict):
                return [k.value for k in value.keys if isinstance(k, ast.Constant)]
    raise SystemExit(f"{module} has no dict literal {table}")


def seam_lines() -> list[str]:
    """One bullet per seam: its module, what the module docstring says, its registered names."""
    lines = []
    for seam, module, table in SEAMS:
        entries = ""
        if table is not None:
            names = ", ".join(f"`{n}`" for n in _registered(module, table))
            entries = f" Registered in `{table}`: {names}."
        lines.append(f"- **{seam}** (`{module}`): {_cell(owns(module))}{entries}")
    return lines


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def contracts() -> list[dict[str, Any]]:
    data = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    found: list[dict[str, Any]] = data["tool"]["importlinter"]["contracts"]
    return found


def render() -> str:
    """The whole page, as a string (a pure function of pyproject.toml and the package sources)."""
    every = contracts()
    layered = [c for c in every if c["type"] == "layers"]
    if len(layered) != 1:
        raise SystemExit(f"expected one layers contract in pyproject.toml, found {len(layered)}")
    layers = [[m.strip() for m in layer.split("|")] for layer in layered[0]["layers"]]
    diagram = []
    for i, layer in enumerate(layers):
        diagram.append("   ".join(layer))
        if i < len(layers) - 1:
            diagram.append("    v")
    rows = ["| layer | module | owns | modules |", "| --- | --- | --- | --- |"]
    for i, layer in enumerate(layers, start=1):
        for module in layer:
            names = ", ".join(modules(module)) or "-"
            rows.append(f"| {i} | `{module}` | {_cell(owns(module))} | {names} |")
    forbidden = []
    for c in every:
        if c["type"] != "forbidden":
            continue
        sources = ", ".join(f"`{m}`" for m in c["source_modules"])
        banned = ", ".join(f"`{m}`" for m in c["forbidden_modules"])
        indirect = ""
        if c.get("allow_indirect_imports"):
            indirect = " (directly; indirect imports allowed)"
        forbidden += [f"- **{c['name']}**: {sources} never import {banned}{indirect}."]
    lines = [
        "<!-- Generated by docs/make_architecture.py from pyproject.toml and the package "
        "docstrings: edit those, not this page. -->",
        "# Architecture",
        "",
        "jacolab is split into packages by stage. A module may import only from the layers "
        f"below its own: the contract **{layered[0]['name']}** in `pyproject.toml`, enforced by "
        "`lint-imports` in the test command. Modules on one line of the diagram are independent "
        "of each other; an arrow points from a layer to the next one below it.",
        "",
        "```text",
        *diagram,
        "```",
        "",
        *rows,
        "",
        "## Forbidden imports",
        "",
        *forbidden,
        "",
        "## Seams",
        "",
        "Where the next kind of lab plugs in: a new lab mode, record kind, engine or plant is "
        "one new module plus one registry entry. `jacolab.run.modes.execute` runs every mode: "
        "it resolves the URDF, opens the arm model, calls the mode's `measure`, assembles the "
        "record (of the mode's kind) and saves it; `tests/run/test_lab_modes.py` adds a toy "
        "mode from a test module alone. Every compared value belongs to one tolerance class "
        "(`jacolab.record.columns`, see [reproducibility](reproducibility.md)).",
        "",
        "```text",
        "LabSpec --> execute(mode) --+-- resolve URDF --> open_model(engine) --> arm",
        "                            |                        ENGINES: pybullet | pinocchio",
        "                            +-- MODES[mode].measure(session) --> Measured",
        "                            |      sweep  : scripted elbow sweep --+",
        "                            |      motion : recorded trajectory  --+-- run_sweep/monitor",
        "                            |      servo  : open_plant(PLANTS) ----+   (the one loop)",
        "                            +-- assemble_record(kind) --> RECORD_KINDS[kind] (frozen)",
        "                            +-- write_record (atomic) --> records/<lab>/<id>/record.json",
        "",
        "records --> compare (by ToleranceClass: record/columns.py) --> verdict",
        "```",
        "",
        *seam_lines(),
        "",
    ]
    return "\n".join(lines)


def main(argv: list[str]) -> int:
    from _page import write_or_check  # docs/ is on sys.path when this runs as a script

    return write_or_check(PAGE, render(), argv, "make_architecture.py", ROOT)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
