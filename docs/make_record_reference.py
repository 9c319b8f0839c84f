# ruff: noqa: E501  (the page text keeps its own line breaks)
"""Generate docs/record.md, the EvidenceRecord reference, from the pydantic schema.

    .venv/bin/python docs/make_record_reference.py          # rewrite docs/record.md
    .venv/bin/python docs/make_record_reference.py --check  # exit 1 if the page is stale

Every model section and field table comes from
``jacolab.record.models.EvidenceRecord.model_json_schema()`` (the schema ``jacolab schema``
prints): field names, types, defaults, constraints and descriptions. The only hand-written parts
are the introduction and ``HOLDS``, a summary of each top-level field the model leaves
undescribed; the script refuses to run when ``HOLDS`` and those fields differ, so it cannot
drift. ``tests/test_docs.py`` checks that the committed page equals the generated one.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import jacolab.record.plan  # noqa: F401  (registers the plan kind, as loading a record does)
from jacolab.record.models import SCHEMA_VERSION, EvidenceRecord

ROOT = Path(__file__).resolve().parent.parent
PAGE = ROOT / "docs" / "record.md"

INTRO = """\
Each run is saved to `records/<lab>/<record_id>/record.json` with its plots beside it.
`jacolab schema` prints the JSON Schema. A record is strict JSON (no `NaN`/`Infinity`: an
unbounded value is `null` and the metric definitions say why), validated by pydantic on load,
and round-trips exactly. The whole folder is built as a hidden `.<record_id>.partial` folder and
renamed into place when complete: an interrupted run (Ctrl-C) leaves nothing, and an existing
record is never overwritten. A test keeps a default lab-ur5 record under 5 MB.
`jacolab.load_record` and `jacolab validate` apply the same checks: strict JSON, migration to
the current schema version, the schema below, and the record's own consistency.
"""

# What each top-level field holds, for the fields whose model gives no description (the schema's
# own description wins; render() checks that HOLDS covers exactly the undescribed fields).
HOLDS: dict[str, str] = {
    "schema_version": "integer; older versions are migrated on load, newer ones refused",
    "seed": "the seed of every random draw",
    "provenance": "jacolab, Python, numpy, pybullet, pydantic versions; platform; git commit and dirty flag of the checkout; the command line",
    "robot": "name, URDF source and SHA-256, tool link, elbow joint, `joint_names`, `lower_rad`/`upper_rad` (rad), `velocity_limit_rad_s` (rad/s), `effort_limit_nm` (N m)",
    "metrics": "point, frame, `row_order` per kind, `column_order`, `rank_rtol`, the mixed-units note, and a definition + unit for every metric",
    "latency": "per-tick diagnostic (set state + Jacobian + SVD metrics) measured with `perf_counter_ns`: p50, p95, max, mean (s), budget (s, one control period), ticks over budget",
    "traces": "per tick: `t_s` (s), `q_rad` (rad, `joint_names` order), `elbow_deg` (deg); per kind: `sigma`, `sigma_min`, `w`, `kappa`, `rank`, `u_min`, `demand_rad_s`, `saturated`",
    "summary": "per kind: min sigma_min, min w, max kappa, min rank (each with its tick), max demand, first over-limit tick; `refined`, the search on the model around the sampled minimum, and `minima`, the same search at every dip below a threshold or towards a rank loss",
    "outcomes": "per kind and threshold: `crossed` / `never_crossed` / `below_from_start`, number of down/up crossings, first downward elbow angle and tick",
    "events": "every downward and upward crossing of a threshold ([labs](labs.md))",
    "ellipses": "linear velocity ellipsoid (semi-axes in m/s per rad/s, world-axis directions) at the healthy and the near-singular tick",
    "failures": "structured labels `{category, code, message, tick, kind}`, category one of perception, state, planning, control, evaluation, each raised by a measurement: `control/rank_deficient`, `control/rank_deficient_between_ticks` (one per refined dip that loses rank), `control/joint_speed_over_limit` (the undamped J^+ demand), `control/latency_over_budget`, `planning/joint_limit_before_straight`, `evaluation/...` (cross-checks)",
    "artifacts": "each plot's relative path and SHA-256",
}


def _cell(text: str) -> str:
    """One Markdown table cell: a single line, with ``|`` escaped."""
    return " ".join(text.split()).replace("|", "\\|")


def _anchor(name: str) -> str:
    return name.lower()


def _type(schema: dict[str, Any]) -> str:
    """A field's type in words, with links to the models it refers to."""
    if "$ref" in schema:
        name = schema["$ref"].rsplit("/", 1)[-1]
        return f"[{name}](#{_anchor(name)})"
    if "anyOf" in schema:
        return " or ".join(_type(option) for option in schema["anyOf"])
    if "allOf" in schema and len(schema["allOf"]) == 1:
        return _type(schema["allOf"][0])
    if "const" in schema:
        return f"`{json.dumps(schema['const'])}`"
    if "enum" in schema:
        return "one of " + ", ".join(f"`{json.dumps(v)}`" for v in schema["enum"])
    kind = schema.get("type")
    if kind == "array":
        if "prefixItems" in schema:
            return "tuple of (" + ", ".join(_type(s) for s in schema["prefixItems"]) + ")"
        items = schema.get("items")
        return f"list of {_type(items)}" if items else "list"
    if kind == "object":
        values = schema.get("additionalProperties")
        if isinstance(values, dict):
            return f"map of string to {_type(values)}"
        return "object"
    if isinstance(kind, list):
        return " or ".join(kind)
    text = str(kind) if kind else "any"
    if "format" in schema:
        text += f" ({schema['format']})"
    return text


def _constraints(schema: dict[str, Any]) -> str:
    bounds = [("exclusiveMinimum", ">"), ("minimum", ">="), ("exclusiveMaximum", "<"),
              ("maximum", "<="), ("minItems", "at least items:"), ("maxItems", "at most items:")]
    found = [f"{sign} {schema[key]}" for key, sign in bounds if key in schema]
    for option in schema.get("anyOf", []):
        found += [f"{sign} {option[key]}" for key, sign in bounds if key in option]
    return ", ".join(found)


def _model(name: str, schema: dict[str, Any], level: str = "###",
           holds: dict[str, str] | None = None) -> str:
    lines = [f"{level} {name}", ""]
    if schema.get("description"):
        lines += [schema["description"].strip(), ""]
    properties: dict[str, dict[str, Any]] = schema.get("properties", {})
    if not properties:
        return "\n".join(lines)
    required = set(schema.get("required", []))
    lines += ["| field | type | default | description |", "| --- | --- | --- | --- |"]
    for field, prop in properties.items():
        default = "required" if field in required else (
            f"`{json.dumps(prop['default'])}`" if "default" in prop else "optional")
        kind = _type(prop)
        limits = _constraints(prop)
        if limits:
            kind += f" ({limits})"
        description = prop.get("description", "")
        if holds and not description:
            description = holds[field]
        lines.append(f"| `{field}` | {_cell(kind)} | {_cell(default)} | {_cell(description)} |")
    if schema.get("additionalProperties") is not False:
        lines += ["", "Unknown fields are not rejected in this model."]
    return "\n".join(lines).rstrip() + "\n"


def render() -> str:
    """The whole page, as a string (a pure function of the schema and this script)."""
    schema = EvidenceRecord.model_json_schema()
    bare = {name for name, prop in schema["properties"].items() if not prop.get("description")}
    if bare != set(HOLDS):
        missing, stale = sorted(bare - set(HOLDS)), sorted(set(HOLDS) - bare)
        raise SystemExit(f"HOLDS is out of date: add {missing} (no description in the schema), "
                         f"remove {stale} (described in the schema, or gone)")
    defs: dict[str, dict[str, Any]] = schema.get("$defs", {})
    models = [_model(n, defs[n]) for n in sorted(defs)]
    return "\n".join([
        "<!-- Generated by docs/make_record_reference.py from the pydantic schema: "
        "edit jacolab/record/models.py or the script, not this page. -->",
        "# The EvidenceRecord",
        "",
        INTRO,
        f"Current `schema_version`: **{SCHEMA_VERSION}**. Every model below forbids unknown "
        "fields unless it says otherwise.",
        "",
        _model("EvidenceRecord", schema, level="##", holds=HOLDS),
        "## Record kinds",
        "",
        "Each record is one of these models, chosen by its `kind` (a pydantic discriminated "
        "union; `jacolab schema` prints it as `oneOf`). A loaded record is frozen: assigning a "
        "field raises.",
        "",
        *_kind_rows(),
        "",
        "## The models it refers to",
        "",
        "Every model that `EvidenceRecord.model_json_schema()` defines, in alphabetical order.",
        "",
        "\n".join(models),
    ]).rstrip() + "\n"


def _kind_rows() -> list[str]:
    """One bullet per record kind: its model and the sections it requires or forbids."""
    from jacolab.record.models import RECORD_KINDS, EvidenceRecord

    rows = []
    for kind, model in RECORD_KINDS.items():
        fixed = []
        for name in ("servo", "motion"):
            info = model.model_fields[name]
            base = EvidenceRecord.model_fields[name]
            if info.annotation is type(None):
                fixed.append(f"no `{name}`")
            elif info.is_required() and not base.is_required():
                fixed.append(f"`{name}` required")
        doc = (model.__doc__ or "").strip().splitlines()[0]
        rows.append(f"- `{kind}`: `{model.__name__}`, {doc} ({', '.join(fixed)})")
    return rows


def main(argv: list[str]) -> int:
    from _page import write_or_check  # docs/ is on sys.path when this runs as a script

    return write_or_check(PAGE, render(), argv, "make_record_reference.py", ROOT)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
