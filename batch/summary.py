"""The batch summary: one row per input, in input order, as CSV and Parquet (both atomic)."""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..fileio import atomic_path

# column -> type (pyarrow name); order is the file's column order
COLUMNS: dict[str, str] = {
    "index": "int64",
    "input": "string",
    "job_id": "string",
    "status": "string",  # done (ran now), skipped (finished by an earlier batch), failed
    "error": "string",
    "parts": "int64",
    "feasible": "bool_",
    "optimal": "bool_",
    "planner": "string",
    "cost": "float64",
    "direction_changes": "float64",
    "tool_changes": "float64",
    "resource_changes": "float64",
    "assembly_time_s": "float64",
    "levels_before": "int64",
    "levels": "int64",
    "merges": "string",
    "sequence": "string",
    "warnings": "int64",
    "t_load_s": "float64",
    "t_extract_s": "float64",
    "t_tools_s": "float64",
    "t_plan_s": "float64",
    "t_dfa_s": "float64",
    "t_write_s": "float64",
    "t_job_s": "float64",
    "worker": "string",
    "options": "string",
}


def normalise(row: dict[str, Any], columns: Sequence[str]) -> dict[str, Any]:
    """``row`` with exactly ``columns`` (missing ones None)."""
    return {c: row.get(c) for c in columns}


def _cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return str(v)


def write_csv(path: Path, rows: Sequence[dict[str, Any]], columns: Sequence[str]) -> None:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for r in rows:
        w.writerow([_cell(r.get(c)) for c in columns])
    with atomic_path(path) as tmp:
        tmp.write_text(buf.getvalue(), encoding="utf-8")


def write_parquet(path: Path, rows: Sequence[dict[str, Any]], columns: dict[str, str]) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    schema = pa.schema([(c, getattr(pa, t)()) for c, t in columns.items()])
    data = {c: [r.get(c) for r in rows] for c in columns}
    for c, t in columns.items():
        if t == "int64":
            data[c] = [None if v is None else int(v) for v in data[c]]
        elif t == "float64":
            data[c] = [None if v is None else float(v) for v in data[c]]
    table = pa.Table.from_pydict(data, schema=schema)
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)


def write_summary(outdir: Path, rows: Sequence[dict[str, Any]], *, stem: str = "summary",
                  columns: dict[str, str] | None = None) -> tuple[Path, Path]:
    """``outdir/<stem>.csv`` and ``outdir/<stem>.parquet``; returns both paths."""
    columns = columns or COLUMNS
    csv_path, pq_path = outdir / f"{stem}.csv", outdir / f"{stem}.parquet"
    write_csv(csv_path, rows, list(columns))
    write_parquet(pq_path, rows, columns)
    return csv_path, pq_path


def read_summary(path: Path) -> list[dict[str, str]]:
    """The CSV summary as a list of string dicts (tests, tools)."""
    with path.open(encoding="utf-8", newline="") as f:
        return list(csv.DictReader(f))
