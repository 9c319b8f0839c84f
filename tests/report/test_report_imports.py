"""The report modules import each other without a cycle, function-level imports included."""

from __future__ import annotations

import ast
from pathlib import Path

import jacolab.report

REPORT = Path(jacolab.report.__file__).parent


def _report_imports(path: Path) -> set[str]:
    """Stems of the ``jacolab.report`` modules ``path`` imports anywhere (module or function)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.module:
            if node.module.startswith("jacolab.report."):
                found.add(node.module.removeprefix("jacolab.report.").split(".")[0])
            elif node.module == "jacolab.report":
                found |= {alias.name for alias in node.names}
    return found


def test_no_import_cycle_among_the_report_modules() -> None:
    graph = {p.stem: _report_imports(p) for p in REPORT.glob("*.py") if p.stem != "__init__"}
    done: set[str] = set()

    def visit(module: str, path: tuple[str, ...]) -> None:
        assert module not in path, "import cycle: " + " -> ".join((*path, module))
        if module in done:
            return
        for imported in sorted(graph.get(module, ())):
            visit(imported, (*path, module))
        done.add(module)

    for module in sorted(graph):
        visit(module, ())
