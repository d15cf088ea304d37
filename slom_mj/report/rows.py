"""The report's data: a Table of rows (the thesis's number, every column's value, the
difference, the tolerance and the status) and a Section of tables and figures."""
from __future__ import annotations

import dataclasses

PASS, KNOWN_, FAIL = "PASS", "KNOWN", "FAIL"
PRINTED = "printed (A, B)"          # the column of designs computed from the thesis's own model


@dataclasses.dataclass
class Table:
    caption: str
    columns: list[str]               # "engine" columns, in order
    rows: list[dict] = dataclasses.field(default_factory=list)
    note: str = ""

    def add(self, item: str, expected, values: dict, tols: dict, known: dict | None = None) -> None:
        """One row: `values` and `tols` by column; `known` by column: the KNOWN reason
        (a key of tolerances.KNOWN) that applies where the value is out of tolerance."""
        known = known or {}
        row = dict(item=item, thesis=_num(expected), cells={})
        for col in self.columns:
            if col not in values:
                continue
            if values[col] is None:    # the column has no value: a failure to compute it
                row["cells"][col] = dict(value=None, difference=None, tol=None, known=None, status=FAIL)
                continue
            v, tol = _num(values[col]), tols.get(col)
            cell = dict(value=v, difference=None if expected is None else v - _num(expected),
                        tol=None if tol is None else float(tol.bound(expected)), known=None)
            if expected is None or tol is None:
                cell["status"] = "-"
            elif tol.ok(v, expected):
                cell["status"] = PASS
            elif known.get(col):
                cell["status"], cell["known"] = KNOWN_, known[col]
            else:
                cell["status"] = FAIL
            row["cells"][col] = cell
        self.rows.append(row)


@dataclasses.dataclass
class Section:
    anchor: str
    title: str
    tables: list[Table] = dataclasses.field(default_factory=list)
    figures: list[tuple[str, str]] = dataclasses.field(default_factory=list)   # (file, caption)
    text: str = ""


def _num(v):
    return None if v is None else float(v)
