"""``jacolab export``: a record's per-tick traces as CSV or Parquet (thin Typer wrapper).

Registered on :data:`jacolab.cli.app.app` when :mod:`jacolab.cli` is imported. Needs the optional
extra ``jacolab[data]`` (pandas; pyarrow for Parquet). Exit 0 written, 2 bad input.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from jacolab.cli.app import JSON_HELP, app, print_json, user_errors


@app.command("export")
@user_errors
def export_command(
    record: Annotated[Path, typer.Argument(help="A record.json, or its folder.")],
    fmt: Annotated[str, typer.Option("--format", help="csv or parquet (needs pyarrow).")] = "csv",
    kind: Annotated[
        str | None, typer.Option(help="Jacobian kind (full, position); default: every kind of "
                                 "the record, one file each.")
    ] = None,
    out: Annotated[
        Path | None, typer.Option(help="Output file (several kinds: <stem>-<kind><suffix>); "
                                  "default: <lab>-<record_id>-<kind>.<format> here.")
    ] = None,
    columns: Annotated[
        str | None, typer.Option(help="Only these columns, comma-separated, in this order "
                                 "(e.g. t_s,elbow_deg,sigma_min); default: all.")
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help=JSON_HELP)] = False,
) -> None:
    """Write a record's traces as a table: one row per tick, named columns with units.

    The columns are those of `record.to_dataframe(kind)` (docs/api.md). Written atomically,
    never over an existing file; prints each file written, one per line. Needs
    `pip install 'jacolab[data]'`.
    """
    from jacolab.record.frames import export
    from jacolab.record.io import load_record

    loaded = load_record(record)
    picked = None if columns is None else [c.strip() for c in columns.split(",") if c.strip()]
    written = export(loaded, fmt, kind=kind, out=out, columns=picked)
    if as_json:
        from jacolab.report.json_summary import results

        print_json(results("export", record=str(record), lab=loaded.lab,
                           record_id=loaded.record_id, format=fmt,
                           files=[str(p) for p in written]))
    for path in written:
        typer.echo(str(path))
