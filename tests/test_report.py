"""python -m slom_mj.report --quick: the page parses, its rows are the report's, and headless
Chromium draws it with its tables (a screenshot that is not blank and shows the status
colours, and the DOM it builds holds every row)."""
from __future__ import annotations

import html.parser
import json
import shutil
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from slom_mj.tolerances import KNOWN, TOL, Tol, basin_known, basin_tol


class _Rows(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.rows = self.tables = 0
        self.ids = set()

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        self.rows += tag == "tr" and a.get("class") == "row"
        self.tables += tag == "table"
        if "id" in a:
            self.ids.add(a["id"])


@pytest.fixture(scope="module")
def quick_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    r = subprocess.run([sys.executable, "-m", "slom_mj.report", "--quick", "--out", str(out), "--workers", "2"],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    # it says each stage as it starts (it printed nothing for minutes)
    stages = [line for line in r.stderr.splitlines() if line.startswith("report: [")]
    assert [s.split("] ")[1].split(" ")[0] for s in stages] == ["chapter", "basin", "figures", "the", "finite",
                                                                "a"], stages
    return out, r.stdout, json.loads((out / "report.json").read_text(), parse_constant=_not_json)


def _not_json(word):
    raise ValueError(f"report.json holds {word}, which is not JSON")


def _counts(report):
    rows = sum(len(t["rows"]) for s in report["sections"] for t in s["tables"])
    tables = sum(len(s["tables"]) for s in report["sections"])
    return rows, tables


def test_quick_report_page_and_summary(quick_report):
    out, stdout, report = quick_report
    rows, tables = _counts(report)
    p = _Rows()
    p.feed((out / "index.html").read_text())
    assert (p.rows, p.tables) == (rows, tables) and rows > 100
    # every KNOWN cell links to a section that exists, and the summary line counts the cells
    known = {c["known"] for s in report["sections"] for t in s["tables"] for r in t["rows"]
             for c in r["cells"].values() if c["status"] == "KNOWN"}
    assert known and all(f"known-{k}" in p.ids for k in known)
    for col, c in report["summary"].items():
        assert f"{col}: {c['PASS']} PASS, {c['KNOWN']} KNOWN, {c['FAIL']} FAIL" in stdout
    assert (out / "report.md").read_text().count("\n| ") >= rows
    assert report["meta"]["render"] == "render.png" and (out / "render.png").stat().st_size > 10_000
    # where the time went: every stage's wall time, summing to the whole, and the basin runs'
    # cost per engine, which counts every run of the store and every hop of the rows
    meta = report["meta"]
    assert list(meta["stages_s"]) == ["designs", "basins", "figures", "compliant", "friction", "render"]
    assert sum(meta["stages_s"].values()) == pytest.approx(meta["wall_s"], abs=1e-6)
    cost = meta["basin_cost"]
    assert set(cost) == set(meta["engines"]) and all(c["worker_s"] > 0 for c in cost.values())
    store = {r["key"]: r for r in map(json.loads, (out / "basins.jsonl").read_text().splitlines()[1:])}
    assert sum(c["runs"] for c in cost.values()) == len(store)      # from an empty store: all made now
    assert sum(c["hops"] for c in cost.values()) == sum(r["hops"] for r in store.values())
    assert all(c["reused"] == 0 for c in cost.values())
    # the reference engine's Table 2.3 and (2.20) pass (the tests assert the same tolerances)
    ch2 = report["sections"][0]["tables"]
    assert all(r["cells"]["reference"]["status"] == "PASS" for t in ch2[:3] for r in t["rows"])
    # the third engine: a column of its own in every engine table, and Table 2.3 passes at its tolerance
    assert report["meta"]["engines"] == ["reference", "mujoco", "mujoco-contact"]
    assert all(r["cells"]["mujoco-contact"]["status"] == "PASS" for r in ch2[0]["rows"])
    compliant = next(s for s in report["sections"] if s["anchor"] == "compliant")
    both, conv, fbasins, gait = compliant["tables"]
    assert len(both["rows"]) > 50 and all(
        r["cells"]["difference"]["value"] == pytest.approx(r["cells"]["mujoco-contact"]["value"]
                                                           - r["cells"]["mujoco"]["value"]) for r in both["rows"])
    order = {r["item"]: r["cells"] for r in conv["rows"] if r["item"].endswith("fitted order")}
    (cells,) = order.values()
    assert cells["mujoco"]["value"] > 1.8 and 0.9 <= cells["mujoco-contact"]["value"] < 1.5
    assert (out / compliant["figures"][0][0]).stat().st_size > 10_000
    # finite friction (quick: lqr against UAN at mu = 0.6, and the slipping gait at 0.6): every
    # engine's basin beside the reference's with the difference; the two rigid engines' stick-slip
    # gaits within 1e-7 of each other, the compliant's slip per stride within 3 % of the reference's
    (row,) = fbasins["rows"]
    cells = row["cells"]
    assert row["item"] == "mu = 0.6: lqr, UAN" and cells["reference"]["value"] > 0
    for e in ("mujoco", "mujoco-contact"):
        assert cells[f"{e} - reference"]["value"] == pytest.approx(cells[e]["value"] - cells["reference"]["value"])
    (g,) = gait["rows"]
    assert g["cells"]["|x - x_reference|, mujoco"]["value"] < 1e-7
    slip = {e: g["cells"][f"slip per stride, {e}"]["value"] for e in report["meta"]["engines"]}
    assert slip["mujoco-contact"] == pytest.approx(slip["reference"], rel=0.03) and slip["reference"] > 5e-4


def criterion_twins(report) -> list[tuple[str, str, str]]:
    """(item, column, the no-saturation twin's status) of every converge basin cell that is
    KNOWN for the `criterion` reason."""
    tables = {t["caption"]: t for s in report["sections"] for t in s["tables"]}
    out = []
    for caption, t in tables.items():
        if "criterion converge" not in caption:
            continue
        twin = {r["item"]: r for r in tables[caption.replace("criterion converge", "criterion no-saturation")]["rows"]}
        for r in t["rows"]:
            for col, cell in r["cells"].items():
                if cell["known"] == "criterion":
                    out.append((r["item"], col, twin[r["item"]]["cells"][col]["status"]))
    return out


def test_every_criterion_known_has_a_no_saturation_twin_that_is_not_a_fail(quick_report):
    twins = criterion_twins(quick_report[2])
    assert twins                                   # the LQR's DAN and DUTN, at least
    assert all(status in ("PASS", "KNOWN") for _, _, status in twins), twins


def test_chromium_draws_the_tables(quick_report, tmp_path):
    out, _, report = quick_report
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    assert chromium, "setup.sh installs Debian's chromium"
    url = (out / "index.html").as_uri()
    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars"]
    dom = subprocess.run([chromium, *flags, "--dump-dom", url], capture_output=True, text=True, timeout=120).stdout
    p = _Rows()
    p.feed(dom)
    assert p.rows == _counts(report)[0]
    shot = tmp_path / "shot.png"
    subprocess.run([chromium, *flags, "--window-size=1280,2400", f"--screenshot={shot}", url],
                   capture_output=True, timeout=120, check=True)
    img = np.asarray(Image.open(shot).convert("RGB")).astype(int)
    assert img.std() > 20                                     # not blank
    green = np.all(np.abs(img - [0xdf, 0xf3, 0xdf]) <= 2, axis=2)
    assert green.sum() > 2000                                 # PASS cells of the tables are drawn


def test_tolerance_rules():
    t = Tol(rel=1e-2, abs=1e-3)
    assert t.ok(1.005, 1.0) and not t.ok(1.02, 1.0) and t.ok(0.0009, 0.0) and not t.ok(0.002, 0.0)
    assert basin_tol(0.043, 0.001).abs == pytest.approx(0.002)      # 3 decimals printed
    assert basin_tol(0.3, 0.001).abs == pytest.approx(0.011)        # printed 0.30
    row = dict(height=0.344, up_step_limit=0.3449, all_max_hops=False, best_clipped=False)
    assert basin_known(row, 0.33, "converge", 0.001) == "up_step_limit"
    assert basin_known(row, 0.29, "converge", 0.001) is None          # the thesis is below its limit
    assert basin_known(dict(row, best_clipped=True), 0.29, "converge", 0.001, dict(row, height=0.29)) == "criterion"
    assert basin_known(dict(row, best_clipped=True), 0.29, "converge", 0.001, dict(row, height=0.25)) is None
    assert basin_known(dict(row, best_clipped=True), 0.29, "no-saturation", 0.001) is None
    assert set(KNOWN) >= {"criterion", "gamma", "square_wave", "non_unique", "chattering", "up_step_limit"}
    assert all(tol.why for per in TOL.values() for tol in per.values())


def test_a_second_run_reuses_the_basin_store(quick_report):
    out, _, first = quick_report
    stores = sorted(out.glob("basins*.jsonl"))
    # one store for both criteria's runs, and one for the finite-friction basins (quick: mu = 0.6)
    assert [p.name for p in stores] == ["basins-mu-0.6.jsonl", "basins.jsonl"]
    before = [len(p.read_text().splitlines()) for p in stores]
    r = subprocess.run([sys.executable, "-m", "slom_mj.report", "--quick", "--out", str(out), "--workers", "1"],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    assert [len(p.read_text().splitlines()) for p in stores] == before      # no basin run again
    again = json.loads((out / "report.json").read_text())
    assert again["summary"] == first["summary"]
    # its cost: no run made now, every run read from the store, and the page says so
    cost = again["meta"]["basin_cost"]
    assert all(c["runs"] == c["hops"] == 0 and c["worker_s"] == 0.0 for c in cost.values())
    assert sum(c["reused"] for c in cost.values()) == sum(c["runs"] for c in first["meta"]["basin_cost"].values())
    assert "0 runs, 0 hops, 0 worker-seconds, and" in (out / "report.md").read_text()


def test_the_page_heads_only_what_it_has():
    """The summary and the headings agree: an unexplained group is headed only where this
    report has FAIL cells of its rows (and lists only those, with engine and criterion), a
    FAIL no group covers is listed as such, and only the KNOWN reasons used are explained;
    the compliant section names each basin table's criterion (its rows repeat per criterion)."""
    from slom_mj.report.build import known_used, open_groups
    from slom_mj.report.compliant import table_label
    from slom_mj.report.page import _where
    from slom_mj.report.rows import Section, Table
    from slom_mj.tolerances import basin_tol

    def sections(uan: float, dutn_known: bool):
        t = Table("Tables 4.3-4.4: chapter 4's basins, criterion no-saturation (largest surviving step H, m)",
                  ["reference", "mujoco"])
        t.add("wheel-lqr, UAN", 0.29, {"reference": uan, "mujoco": 0.29}, {e: basin_tol(0.29, 0.001) for e in t.columns})
        t.add("lqr, DUTN", -0.065, {"reference": -0.085}, {"reference": basin_tol(-0.065, 0.001)},
              {"reference": "criterion" if dutn_known else None})
        return [Section("ch4", "Chapter 4", [t])]

    clean = sections(0.29, True)
    assert open_groups(clean) == {} and known_used(clean) == {"criterion"}
    one = open_groups(sections(0.306, True))
    assert list(one) == ["ch4_ch5_up_steps"] and one["ch4_ch5_up_steps"]["rows"] == ["wheel-lqr, UAN"]
    assert _where(one["ch4_ch5_up_steps"]) == "wheel-lqr, UAN (no-saturation: reference)"
    stray = open_groups(sections(0.29, False))
    assert list(stray) == ["ungrouped"] and stray["ungrouped"]["rows"] == ["lqr, DUTN"]
    assert table_label("Tables 3.2-3.4: chapter 3's basins, criterion converge (largest surviving step H, m)") == \
        "Tables 3.2-3.4, criterion converge"
    assert table_label("Table 2.3: fixed points (theta rad)") == "Table 2.3"


def test_the_help_says_what_the_report_is_and_how_long_it_takes(capsys):
    from slom_mj.report.build import main
    with pytest.raises(SystemExit):
        main(["--help"])
    text = capsys.readouterr().out
    assert "Every table of the thesis this project reproduces" in text and "How long:" in text
    assert "page.py" not in text and "its sections (chapters.py" not in text      # not the module's layout


def test_the_quick_report_on_a_dask_cluster_has_the_process_pools_rows(quick_report, tmp_path):
    """--scheduler spreads the report's basin runs over a Dask cluster (two workers on a
    LocalCluster): the same summary and every row of every table as the process pool."""
    import distributed
    _, _, pool = quick_report
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        r = subprocess.run([sys.executable, "-m", "slom_mj.report", "--quick", "--out", str(tmp_path),
                            "--scheduler", cluster.scheduler_address], capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-2000:]
    dask = json.loads((tmp_path / "report.json").read_text())
    assert dask["meta"]["scheduler"] == cluster.scheduler_address
    assert dask["summary"] == pool["summary"]

    def rows(report):
        return [(s["title"], t["caption"], r["item"], r["thesis"],
                 {c: (v["value"], v["status"]) for c, v in r["cells"].items()})
                for s in report["sections"] for t in s["tables"] for r in t["rows"]]
    assert rows(dask) == rows(pool)
