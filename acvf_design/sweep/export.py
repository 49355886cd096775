"""Exporting a sweep: its stored cases flattened into one row per case, as CSV or Parquet.

Parquet needs ``pyarrow`` (the optional ``parquet`` extra), imported only when a Parquet file is written.
"""

from __future__ import annotations

import csv
import io
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from acvf_design.errors import ConfigError, ParameterError
from acvf_design.fileio import atomic_write_bytes, atomic_write_text
from acvf_design.sweep.plan import plan
from acvf_design.sweep.schema import SweepConfig
from acvf_design.sweep.store import SweepStore

#: File suffixes written as Parquet.
PARQUET_SUFFIXES = (".parquet", ".pq")


def require_parquet() -> None:
    """Check that Parquet can be written (``pyarrow`` is installed), before a run whose export needs it.

    Raises
    ------
    ConfigError
        When ``pyarrow`` is missing.
    """
    import importlib.util

    if importlib.util.find_spec("pyarrow") is None:
        raise ConfigError("a Parquet export needs pyarrow (pip install pyarrow, or the acvf-design[parquet] extra)")


def flatten_row(row: Mapping[str, Any]) -> dict[str, Any]:
    """One stored case as flat columns: key, status, parameters, then results (``metrics.settled_fraction`` ...)."""
    spec = row["spec"]
    flat: dict[str, Any] = {
        "key": row["key"],
        "status": row["status"],
        "error": row["error"],
        "path": spec["path"],
        "law": spec["law"],
        **{name: value for name, value in spec["params"].items()},
        "mu": spec.get("mu"),
        "airspeed": spec["airspeed"],
        "wind_speed": spec["wind_speed"],
        "wind_direction_deg": spec["wind_direction_deg"],
        "initial_conditions": row["label"].get("initial_conditions"),
        "seconds": row["seconds"],
        "worker": row["worker"],
    }
    for group, values in (row["result"] or {}).items():
        for name, value in values.items():
            flat[f"{group}.{name}"] = value
    return flat


def export_rows(rows: Sequence[Mapping[str, Any]], target: str | os.PathLike[str]) -> Path:
    """Write flattened rows to ``target`` (``.csv`` or ``.parquet``) atomically."""
    path = Path(target)
    flat = [flatten_row(r) for r in rows]
    columns: list[str] = []
    for item in flat:
        for name in item:
            if name not in columns:
                columns.append(name)
    suffix = path.suffix.lower()
    if suffix == ".csv":
        buffer = io.StringIO()
        writer = csv.DictWriter(buffer, fieldnames=columns, lineterminator="\n")
        writer.writeheader()
        for item in flat:
            writer.writerow({c: ("" if item.get(c) is None else item.get(c)) for c in columns})
        return atomic_write_text(path, buffer.getvalue())
    if suffix in PARQUET_SUFFIXES:
        require_parquet()
        import pyarrow as pa
        import pyarrow.parquet as pq

        table = pa.Table.from_pylist([{c: item.get(c) for c in columns} for item in flat])
        sink = io.BytesIO()
        pq.write_table(table, sink)
        return atomic_write_bytes(path, sink.getvalue())
    raise ParameterError(f"export file must end in .csv or .parquet, got {path.name!r}")


def export_sweep(cfg: SweepConfig, store: str | os.PathLike[str], target: str | os.PathLike[str]) -> Path:
    """Export the stored cases of ``cfg`` (in plan order) to CSV or Parquet."""
    with SweepStore(store) as db:
        rows = db.rows(c.key for c in plan(cfg))
    return export_rows(rows, target)


__all__ = ["PARQUET_SUFFIXES", "export_rows", "export_sweep", "flatten_row", "require_parquet"]
