"""Results as tables: rows (dicts of plain values) to pandas, CSV and Parquet.

pandas and pyarrow are the optional extra ``slom_mj[data]``; CSV needs neither."""
from __future__ import annotations

import csv
import json


def _plain(v):
    """A cell value CSV and Parquet can hold: lists and dicts as JSON text."""
    return json.dumps(v) if isinstance(v, (list, tuple, dict)) else v


def pandas():
    """The pandas module, or an ImportError naming the extra that brings it."""
    try:
        import pandas as pd
    except ImportError:  # pragma: no cover - the optional extra
        raise ImportError("tables as data need pandas: pip install 'slom_mj[data]'") from None
    return pd


def to_dataframe(rows: list[dict]):
    """A pandas DataFrame with one row per dict (columns: the union of their keys, in order)."""
    if not isinstance(rows, (list, tuple)) or not all(isinstance(r, dict) for r in rows):
        from .errors import InputError
        raise InputError(f"rows={rows!r:.80}: expected a list of dicts (one per row)")
    return pandas().DataFrame.from_records(rows, columns=_columns(rows))


def _columns(rows: list[dict]) -> list[str]:
    cols: dict[str, None] = {}
    for r in rows:
        cols.update(dict.fromkeys(r))
    return list(cols)


def write_csv(rows: list[dict], path: str, columns: list[str] | None = None) -> None:
    """Rows as CSV (lists and dicts as JSON text), written whole or not at all; ``-`` is
    standard output.  `columns`: these, in this order (default: every key of the rows)."""
    from .outputs import replacing
    with replacing(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=columns or _columns(rows), extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: _plain(v) for k, v in r.items()})


def write_parquet(rows: list[dict], path: str) -> None:
    """Rows as Parquet (needs pandas and pyarrow; lists and dicts as JSON text)."""
    import importlib.util
    if importlib.util.find_spec("pyarrow") is None:  # pragma: no cover - the optional extra
        raise ImportError("Parquet needs pyarrow: pip install 'slom_mj[data]'")
    from .outputs import replacing
    with replacing(path, "wb") as fh:
        to_dataframe([{k: _plain(v) for k, v in r.items()} for r in rows]).to_parquet(fh, index=False)
