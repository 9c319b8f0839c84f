"""Catalogue rows for ``compare --numbers-only`` and ``--json`` errors (issue 18, items 9 and
11). Appended to :data:`tests.catalogue_cases.CASES` (same Case machinery)."""

from __future__ import annotations

import shutil
from pathlib import Path

from tests.catalogue_cases import Case, copied_record

TRUTHS = "compare --numbers-only and --json errors"


def three_records(tmp: Path) -> list[str]:
    """Three copies of the base record in their own folders."""
    first = copied_record(tmp)
    others = []
    for name in ("b", "c"):
        dst = tmp / name / first.name
        shutil.copytree(first, dst)
        others.append(str(dst))
    return [str(first), *others]


TRUTHS_CASES = [
    Case(TRUTHS, "numbers-only-no-verdict", "compare A B C --numbers-only (three records, no "
         "--baseline: no verdict to change)", 2, "--numbers-only changes a verdict",
         lambda tmp: ["compare", *three_records(tmp), "--numbers-only"]),
    Case(TRUTHS, "json-and-markdown", "compare --json --format markdown", 2,
         "ask for two outputs", lambda tmp: ["compare", str(copied_record(tmp)), "--json",
                                             "--format", "markdown"]),
    Case(TRUTHS, "json-error-object", "run nope --json: the error is also one JSON object on "
         "stdout", 2, '"exit_code": 2, "error": "Unknown lab', lambda tmp: [
             "run", "nope", "--json"]),
    Case(TRUTHS, "json-usage-error-object", "compare A --rtol abc --json (a parsing error)", 2,
         '"exit_code": 2, "error": "Invalid value for \'--rtol\'', lambda tmp: [
             "compare", str(copied_record(tmp)), "--rtol", "abc", "--json"]),
]
