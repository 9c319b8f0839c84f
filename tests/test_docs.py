"""The docs/ pages cannot drift: generated pages equal their generators, pasted pages their scripts.

``docs/record.md`` and ``docs/architecture.md`` are pure functions of the code (the pydantic
schema; the import-linter layers and package docstrings), so the committed page must equal a
fresh rendering. ``docs/compare.md`` and ``docs/servo.md`` hold real outputs pasted by scripts
that take minutes; here only their hand-written text is checked against the script's template,
with the pasted values left free. ``mkdocs build --strict`` itself runs in the test command.
"""

from __future__ import annotations

import ast
import importlib.util
import re
import string
from pathlib import Path
from types import ModuleType

import yaml

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"


def _script(name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(name, DOCS / f"{name}.py")
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _constant(script: str, name: str) -> str:
    """A module-level string constant of a docs/ script, read without running the script."""
    tree = ast.parse((DOCS / script).read_text(encoding="utf-8"))
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(
                isinstance(t, ast.Name) and t.id == name for t in node.targets):
            value = ast.literal_eval(node.value)
            assert isinstance(value, str)
            return value
    raise AssertionError(f"{script} defines no {name}")


def _template_regex(template: str) -> re.Pattern[str]:
    """``template`` (str.format syntax) with every replacement field matching any text."""
    parts = []
    for literal, field, _spec, _conv in string.Formatter().parse(template):
        parts.append(re.escape(literal))
        if field is not None:
            parts.append("(.*?)")
    return re.compile("".join(parts), re.S)


def test_record_reference_is_generated_from_the_schema() -> None:
    page = (DOCS / "record.md").read_text(encoding="utf-8")
    assert page == _script("make_record_reference").render(), (
        "docs/record.md is stale: run python docs/make_record_reference.py")


def test_record_reference_names_every_model_and_top_level_field() -> None:
    from jacolab.record.models import EvidenceRecord

    schema = EvidenceRecord.model_json_schema()
    page = (DOCS / "record.md").read_text(encoding="utf-8")
    for model in ["EvidenceRecord", *schema["$defs"]]:
        assert f"\n## {model}\n" in page or f"\n### {model}\n" in page, model
    for field in schema["properties"]:
        assert f"| `{field}` |" in page, field


def test_architecture_page_is_generated_from_the_layers() -> None:
    page = (DOCS / "architecture.md").read_text(encoding="utf-8")
    assert page == _script("make_architecture").render(), (
        "docs/architecture.md is stale: run python docs/make_architecture.py")


def test_every_package_and_top_module_is_in_a_layer() -> None:
    layers = _script("make_architecture").contracts()[0]["layers"]
    named = {m.strip() for layer in layers for m in layer.split("|")}
    package = ROOT / "jacolab"
    found = {f"jacolab.{p.parent.name}" for p in package.glob("*/__init__.py")}
    found |= {f"jacolab.{p.stem}" for p in package.glob("*.py")
              if p.stem not in {"__init__", "__main__"}}
    assert found - named == set(), "modules outside every layer of the import-linter contract"
    assert named - found == set(), "layers that name no module"


def test_compare_page_is_its_script_template_with_pasted_output() -> None:
    page = (DOCS / "compare.md").read_text(encoding="utf-8")
    header = _constant("make_compare_section.py", "HEADER")
    template = _constant("make_compare_section.py", "TEMPLATE")
    assert page.startswith(header)
    assert _template_regex(template).fullmatch(page[len(header):]), (
        "docs/compare.md differs from make_compare_section.py's TEMPLATE: edit the script")


def test_servo_page_is_its_script_template_with_measured_values() -> None:
    page = (DOCS / "servo.md").read_text(encoding="utf-8")
    header = _constant("make_servo_section.py", "HEADER")
    template = _constant("make_servo_section.py", "TEMPLATE")
    assert page.startswith(header)
    assert _template_regex(template).fullmatch(page[len(header):]), (
        "docs/servo.md differs from make_servo_section.py's TEMPLATE: edit the script")


def test_pasted_output_blocks_are_closed_and_show_their_command() -> None:
    block = re.compile(
        r"<!-- begin output: (.+?) -->\n```text\n\$ (.+?)\n.*?```\n<!-- end output -->", re.S)
    found = 0
    for page in sorted(DOCS.glob("*.md")):
        text = page.read_text(encoding="utf-8")
        assert text.count("<!-- begin output:") == text.count("<!-- end output -->"), page.name
        for command, shown in block.findall(text):
            assert command == shown, f"{page.name}: block of {command!r} shows {shown!r}"
            found += 1
    assert found, "no pasted output block in docs/ (docs/make_assets.py fills them)"


def test_every_page_is_in_the_nav_and_every_nav_entry_exists() -> None:
    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text(encoding="utf-8"))
    nav = {page for entry in config["nav"] for page in entry.values()}
    pages = {p.name for p in DOCS.glob("*.md")}
    assert nav == pages
    handler = config["plugins"][1]["mkdocstrings"]["handlers"]["python"]
    assert handler["paths"] == ["."], "mkdocstrings must import jacolab from the checkout"


def test_paths_named_in_the_docs_exist() -> None:
    texts = [ROOT / "README.md", *sorted(DOCS.glob("*.md"))]
    pattern = re.compile(r"`((?:jacolab|tests|docs|benchmarks|labs)/[\w/.-]+\.(?:py|toml|png))`")
    checked = 0
    for path in texts:
        for name in pattern.findall(path.read_text(encoding="utf-8")):
            assert (ROOT / name).exists(), f"{path.name} names {name}, which does not exist"
            checked += 1
    assert checked
