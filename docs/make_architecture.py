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


RENAMES = (
    ("jacolab.compare.reproduce", "jacolab.rerun.reproduce", None,
     "reproducing reruns a lab, so it left compare (which now only compares)"),
    ("jacolab.compare.golden_target", "jacolab.rerun.golden_target", None,
     "where `jacolab golden --update` writes belongs with the update"),
    ("jacolab.compare.golden", "jacolab.rerun.golden", "check_golden",
     "also `check_goldens`, `update_goldens`, `GoldenCheck`, `REFRESH_COMMAND`: they rerun"),
    ("jacolab.compare.reproduce", "jacolab.compare.environment", "environment_differences",
     "also `provenance_differences`, `ENV_FIELDS`: pure, shown beside every verdict"),
    ("jacolab.compare.align", "jacolab.compare.align", "crossing_ticks -> crossing_column_tick",
     "one tick read from a flattened crossing column; `jacolab.run.events.crossing_ticks` "
     "lists the crossings of a trace"),
    ("jacolab.compare.table", "jacolab.compare.table", "Table -> CompareTable",
     "also `Row -> CompareRow`: plain rows of the compare report, not a rich `Table`"),
    ("jacolab.report.compare_render", "jacolab.report.compare_render",
     "fit_table -> fit_compare_layout",
     "chooses a compare `Layout`; `jacolab.report.fit.fit_table` fits any rich table"),
    ("jacolab.report.compare_plot", "jacolab.report.compare_plot",
     "draw_overlay -> draw_compare_overlay",
     "also `plot_overlay -> plot_compare_overlay`: sigma_min and w of compared records"),
    ("jacolab.report.servo_plots", "jacolab.report.servo_plots",
     "draw_overlay -> draw_servo_overlay",
     "also `plot_overlay -> plot_servo_overlay`: closed-loop quantities per controller"),
)
"""Names changed by the seams work: ``(old module, new module, name or "old -> new" or None for
the module itself, why)``. :func:`rename_lines` checks each against the sources."""

CLASHES_KEPT = (
    ("`sweep`", "`jacolab.run.sweep` (the scripted elbow sweep, a lab mode) vs "
     "`jacolab.record.sweep` and `jacolab.scale.sweep` (`jacolab sweep`, a grid of runs)"),
    ("`engines`", "`jacolab.robot.engines` (kinematic engines) vs `jacolab.scale.engines` "
     "(where the work runs: local processes or Dask)"),
    ("`MotionSource`", "`jacolab.record.models.MotionSource` (a record section) vs "
     "`jacolab.run.monitor.MotionSource` (the protocol a source of joint positions follows)"),
    ("`kind`", "a Jacobian kind (`full`, `position`, `record.models.Kind`) vs a file type in "
     "`jacolab validate --json` (`record`, `golden`, `atlas`, `sweep`) vs the record kind "
     "(`sweep`, `motion`, `servo`, `plan`)"),
    ("`stacked_metrics`", "`jacolab.kinematics.metrics` (every metric column) vs "
     "`jacolab.kinematics.batch` (sigma_min, w, det only; used by `jacolab.scale.atlas`)"),
)
"""Names that still mean different things, kept because their modules are being changed
elsewhere: ``(name, where)``."""


def _defines(module: str, name: str) -> bool:
    """True when ``module``'s source defines ``name`` at its top level (read with ast)."""
    path = ROOT.joinpath(*module.split(".")).with_suffix(".py")
    if not path.is_file():
        return False
    for node in ast.parse(path.read_text(encoding="utf-8")).body:
        if isinstance(node, ast.FunctionDef | ast.ClassDef) and node.name == name:
            return True
        targets = node.targets if isinstance(node, ast.Assign) else []
        if any(isinstance(t, ast.Name) and t.id == name for t in targets):
            return True
    return False


def _module_exists(module: str) -> bool:
    path = ROOT.joinpath(*module.split("."))
    return path.with_suffix(".py").is_file() or (path / "__init__.py").is_file()


def rename_lines() -> list[str]:
    """One bullet per rename in :data:`RENAMES`, each checked: the new name exists, the old one
    is gone (a stale entry stops the script)."""
    lines = []
    for old_module, new_module, name, why in RENAMES:
        if name is None:
            ok = _module_exists(new_module) and not _module_exists(old_module)
            what = f"`{old_module}` -> `{new_module}`"
        else:
            old, _, new = name.partition(" -> ")
            new = new or old
            ok = _defines(new_module, new) and not _defines(old_module, old)
            what = f"`{old_module}.{old}` -> `{new_module}.{new}`"
        if not ok:
            raise SystemExit(f"RENAMES entry {what} does not match the sources")
        lines.append(f"- {what}: {why}.")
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
        indirect = " (directly or indirectly)"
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
        "## Names",
        "",
        "Renamed where one word meant two things, or a module held what its package does not "
        "own (no old import path was documented API, so none is kept):",
        "",
        *rename_lines(),
        "",
        "Still meaning different things in different places (their modules are being changed "
        "elsewhere; rename them there):",
        "",
        *[f"- {name}: {where}." for name, where in CLASHES_KEPT],
        "",
    ]
    return "\n".join(lines)


def main(argv: list[str]) -> int:
    from _page import write_or_check  # docs/ is on sys.path when this runs as a script

    return write_or_check(PAGE, render(), argv, "make_architecture.py", ROOT)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
