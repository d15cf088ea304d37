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


# The unit of every column the tables share (one set of names across the hop table, the
# trajectory table and the fixed-point sweep); a table carries those of its columns in
# df.attrs["units"].  "1": a ratio or a count; "": text or a flag.
UNITS = {
    "hop": "1", "status": "", "phase": "", "reason": "", "t": "s", "ground": "m", "ds": "m", "tau": "N m",
    "theta": "rad", "ldot": "m/s", "thetadot": "rad/s", "w_r": "rad/s",
    "x_b": "m", "y_b": "m", "l": "m", "x_bdot": "m/s", "y_bdot": "m/s",
    "x_foot": "m", "slip": "m", "friction_ratio": "1", "w_r_peak": "rad/s", "s": "1",
    "residual": "1", "height": "m", "resolution": "m",
}
# the basin and survival tables and the run records (`read_runs`): one name per quantity
# across the records, the CSV, Parquet and JSON rows and the printed tables
UNITS.update({
    "controller": "", "disturbance": "", "engine": "", "design": "", "criterion": "", "model": "",
    "gaps": "m", "runs": "1", "strides": "1", "up_step_limit": "m", "thesis": "m", "difference": "m",
    "friction_needed": "1", "total_slip": "m", "chattering": "", "search_limit_reached": "",
    "best_clipped": "", "all_max_hops": "", "no_gait": "", "hops": "1", "max_hops": "1",
    "survived": "", "converged_at": "1", "fail_hop": "1", "first_foot_height": "m", "within_limits": "",
    "w_r_limit_exceeded": "1", "clipped": "", "wall_s": "s", "key": "", "version": "", "params": "",
    "dx0": "", "terrain": "", "sensor": "", "engine_options": "", "sigma": "m", "max_step": "m",
    "noise": "", "delay": "1", "trials": "1", "fraction": "1", "wilson_lo": "1", "wilson_hi": "1",
    "median_hops_to_fall": "1", "reasons": "", "hopper": "",
})
for _name in ("takeoff_before", "takeoff_after", "landing_before", "landing_after"):
    UNITS[f"energy_{_name}"] = "J"
for _name in ("ds", "tau"):
    UNITS[f"{_name}_asked"] = UNITS[_name]
    UNITS[f"{_name}_clipped"] = ""
for _name in ("theta", "ldot", "thetadot", "w_r"):
    UNITS[f"{_name}_estimate"] = UNITS[_name]


def to_frame(columns: dict):
    """Named columns as a DataFrame, the units of those UNITS knows in df.attrs["units"]."""
    df = pandas().DataFrame(columns)
    df.attrs["units"] = {c: UNITS[c] for c in df.columns if c in UNITS}
    return df


def to_dataframe(rows: list[dict]):
    """A pandas DataFrame with one row per dict (columns: the union of their keys, in order),
    the units of the columns it knows in df.attrs["units"]."""
    if not isinstance(rows, (list, tuple)) or not all(isinstance(r, dict) for r in rows):
        from .errors import InputError
        raise InputError(f"rows={rows!r:.80}: expected a list of dicts (one per row)")
    df = pandas().DataFrame.from_records(rows, columns=_columns(rows))
    df.attrs["units"] = {c: UNITS[c] for c in df.columns if c in UNITS}
    return df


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
