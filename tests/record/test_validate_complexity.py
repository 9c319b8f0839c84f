"""``jacolab validate`` stays a list of small named checks: no function of it above 10 branches.

Cyclomatic complexity is measured with the standard library :mod:`ast`, as radon and mccabe
count it: 1 per function, +1 per ``if`` (and conditional expression), ``for``, ``while`` and
``except``, +1 per ``and``/``or`` operand after the first, +1 per comprehension ``for`` and per
comprehension ``if``. Nested functions are measured on their own.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
MAX_COMPLEXITY = 10
VALIDATE_MODULES = ("jacolab/record/validate.py", "jacolab/report/validation_lines.py")
VALIDATE_COMMAND = ("jacolab/cli/record_commands.py", "validate_command")

Function = ast.FunctionDef | ast.AsyncFunctionDef
BRANCHES = (ast.If, ast.IfExp, ast.For, ast.AsyncFor, ast.While, ast.ExceptHandler)


def _own_nodes(function: Function) -> list[ast.AST]:
    """The nodes of ``function``'s body, not descending into functions defined inside it."""
    found: list[ast.AST] = []
    todo: list[ast.AST] = list(ast.iter_child_nodes(function))
    while todo:
        node = todo.pop()
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda, ast.ClassDef)):
            continue
        found.append(node)
        todo.extend(ast.iter_child_nodes(node))
    return found


def complexity(function: Function) -> int:
    """1 + the decision points of ``function`` (see the module docstring)."""
    score = 1
    for node in _own_nodes(function):
        if isinstance(node, BRANCHES):
            score += 1
        elif isinstance(node, ast.BoolOp):
            score += len(node.values) - 1
        elif isinstance(node, ast.comprehension):
            score += 1 + len(node.ifs)
    return score


def _functions(path: str) -> dict[str, Function]:
    tree = ast.parse((ROOT / path).read_text(encoding="utf-8"))
    return {node.name: node for node in ast.walk(tree)
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))}


def test_the_counter_counts_what_it_says() -> None:
    source = ("def f(x, ys):\n"
              "    if x and ys or not x:\n"
              "        return [y for y in ys if y if y > 1]\n"
              "    for y in ys:\n"
              "        try:\n"
              "            pass\n"
              "        except ValueError:\n"
              "            pass\n"
              "    while x:\n"
              "        x = 0 if x else 1\n"
              "    def inner():\n"
              "        if x:\n"
              "            pass\n")
    function = ast.parse(source).body[0]
    assert isinstance(function, ast.FunctionDef)
    # 1 + if + and/or (2) + comprehension for + 2 ifs + for + except + while + ternary; not inner
    assert complexity(function) == 11


@pytest.mark.parametrize("path", VALIDATE_MODULES)
def test_every_validate_function_is_small(path: str) -> None:
    scores = {name: complexity(f) for name, f in _functions(path).items()}
    assert scores, path
    big = {name: score for name, score in scores.items() if score > MAX_COMPLEXITY}
    assert not big, f"{path}: split into named checks (complexity above {MAX_COMPLEXITY}): {big}"


def test_the_validate_command_is_argument_plumbing() -> None:
    path, name = VALIDATE_COMMAND
    score = complexity(_functions(path)[name])
    assert score <= MAX_COMPLEXITY, f"{path}:{name} has complexity {score}"
