"""One vocabulary: every table, CSV, JSON record and row the tools write names each quantity
one way (the hop table's hop, not k; height, not H; disturbance, difference, friction_needed,
not dist, diff, mu or friction_peak), and every column of every DataFrame carries its unit."""
import csv
import json
import subprocess
import sys

import pytest

from slom_mj import read_runs, to_dataframe
from slom_mj.tables import UNITS

# the other names one quantity went by, each against the one kept
RETIRED = {"k": "hop", "H": "height", "dist": "disturbance", "diff": "difference",
           "friction_peak": "friction_needed", "slip_mm": "total_slip"}


def _keys(obj, out):
    if isinstance(obj, dict):
        for k, v in obj.items():
            out.add(k)
            _keys(v, out)
    elif isinstance(obj, list):
        for v in obj:
            _keys(v, out)
    return out


def _tool(*args, timeout=600):
    r = subprocess.run([sys.executable, "-m", *args], capture_output=True, text=True, timeout=timeout)
    assert r.returncode == 0, r.stderr[-2000:]
    return r.stdout


def _quick_report(tmp):
    """The quick report's record, cut to its structure (its names)."""
    out = tmp / "report"
    _tool("slom_mj.report", "--quick", "--engines", "reference", "--out", str(out), "--workers", "1")
    return json.loads((out / "report.json").read_text())


@pytest.fixture(scope="module")
def outputs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("vocabulary")
    out = {"fixedpoint --json": json.loads(_tool("slom_mj.fixedpoint", "--json"))}
    out["basin --json"] = json.loads(_tool(
        "slom_mj.basin", "--engine", "reference", "--controller", "lqr", "--disturbance", "UAN",
        "--resolution", "0.01", "--json", "--out", str(tmp / "b.jsonl"), "--csv", str(tmp / "b.csv")))
    out["robust --json"] = json.loads(_tool(
        "slom_mj.robust", "--engine", "reference", "--controller", "lqr", "--sigma", "0.01", "--trials", "2",
        "--hops", "6", "--json", "--out", str(tmp / "r.jsonl"), "--csv", str(tmp / "r.csv")))
    out["continuation --json"] = json.loads(_tool("slom_mj.continuation", "--param", "K_s", "--range",
                                                  "1900:2000", "--json"))
    out["design --json"] = json.loads(_tool("slom_mj.design", "--objective", "spectral-radius", "--vary", "d:0.05:0.3",
                                            "--verify", "none", "--maxiter", "1", "--popsize", "2", "--workers", "1",
                                            "--json"))
    out["report.json (quick)"] = _quick_report(tmp)
    for name in ("b", "r"):
        out[f"{name}.jsonl records"] = read_runs(str(tmp / f"{name}.jsonl"))
        with open(tmp / f"{name}.csv") as fh:
            out[f"{name}.csv header"] = {k: None for k in next(csv.reader(fh))}
    return out


def test_no_output_uses_a_retired_name(outputs):
    found = {where: sorted(_keys(obj, set()) & set(RETIRED)) for where, obj in outputs.items()}
    assert all(not names for names in found.values()), found


def test_every_column_of_the_tables_has_a_unit(outputs):
    """The basin and survival tables, as rows and as their run records, and the CSVs' columns:
    each column is in the one vocabulary with its unit (df.attrs["units"])."""
    for where in ("b.jsonl records", "r.jsonl records"):
        df = to_dataframe(outputs[where])
        assert set(df.columns) == set(df.attrs["units"]), (where, set(df.columns) - set(df.attrs["units"]))
    for where in ("basin --json", "robust --json"):
        df = to_dataframe(outputs[where]["rows"])
        assert set(df.columns) == set(df.attrs["units"]), (where, set(df.columns) - set(df.attrs["units"]))
    for where in ("b.csv header", "r.csv header"):
        assert set(outputs[where]) <= set(UNITS), (where, set(outputs[where]) - set(UNITS))


def test_the_vocabulary_keeps_one_name_per_quantity():
    assert not set(RETIRED) & set(UNITS)
    assert UNITS["height"] == "m" and UNITS["total_slip"] == "m" and UNITS["friction_needed"] == "1"
