"""python -m slom_mj.basin: output, resumption after a kill, Dask, bad input."""
import hashlib
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from slom_mj import basin

SMALL = ["--engine", "reference", "--controller", "lqr", "--resolution", "0.004"]


def run_cli(*args, timeout=600):
    return subprocess.run([sys.executable, "-m", "slom_mj.basin", *args], capture_output=True,
                          text=True, timeout=timeout)


def test_json_rows(capsys):
    assert basin.main(SMALL + ["--disturbance", "UAN", "--disturbance", "DAN", "--json", "--workers", "1"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["rows"]) == 2
    for r in out["rows"]:
        assert set(r) >= {"controller", "disturbance", "engine", "height", "thesis", "hops", "gaps"}
        assert r["engine"] == "reference" and r["controller"] == "lqr"
    uan = next(r for r in out["rows"] if r["disturbance"] == "UAN")
    assert uan["thesis"] == 0.043 and 0.03 < uan["height"] < 0.06 and uan["hops"] > 0


def _rows(path_or_stdout):
    return sorted((r["disturbance"], r["height"], tuple(r["gaps"])) for r in json.loads(path_or_stdout)["rows"])


def test_kill_midway_and_resume(tmp_path):
    out = tmp_path / "runs.jsonl"
    args = SMALL + ["--workers", "1", "--out", str(out), "--json"]
    proc = subprocess.Popen([sys.executable, "-m", "slom_mj.basin", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 300
    while time.time() < deadline:
        if out.exists() and len(out.read_text().splitlines()) >= 8:
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    raw = out.read_text()
    before = raw.splitlines() if raw.endswith("\n") else raw.splitlines()[:-1]   # a torn line is cut
    keys_before = [json.loads(line)["key"] for line in before[1:]]
    assert len(keys_before) >= 7
    resumed = run_cli(*args)
    assert resumed.returncode == 0, resumed.stderr
    after = out.read_text().splitlines()
    assert after[: len(before)] == before             # nothing recorded was lost or rewritten
    keys_after = [json.loads(line)["key"] for line in after[1:]]
    assert len(keys_after) == len(set(keys_after))    # nothing recorded was recomputed
    fresh = run_cli(*SMALL, "--workers", "2", "--json")
    assert fresh.returncode == 0
    assert _rows(resumed.stdout) == _rows(fresh.stdout)


def test_dask_local_cluster_matches_process_pool():
    import distributed
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        dask_run = run_cli(*SMALL, "--disturbance", "UAN", "--disturbance", "DUTN", "--scheduler",
                           cluster.scheduler_address, "--json")
    assert dask_run.returncode == 0, dask_run.stderr
    pool = run_cli(*SMALL, "--disturbance", "UAN", "--disturbance", "DUTN", "--workers", "2", "--json")
    assert _rows(dask_run.stdout) == _rows(pool.stdout)


@pytest.mark.parametrize("args, words", [
    (["--controller", "pid"], "unknown controller 'pid'"),
    (["--disturbance", "UP"], "unknown disturbance 'UP'"),
    (["--resolution", "0"], "--resolution 0.0: must be a positive number"),
    (["--resolution", "-0.001"], "must be a positive number"),
    (["--scheduler", "tcp://127.0.0.1:9"], "cannot reach the Dask scheduler"),
])
def test_bad_input_is_one_clear_line(args, words):
    r = run_cli("--engine", "reference", *args, timeout=120)
    assert r.returncode != 0
    assert words in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_out_file_of_another_configuration_is_refused_and_kept(tmp_path):
    out = tmp_path / "runs.jsonl"
    first = run_cli(*SMALL, "--disturbance", "UDTN", "--workers", "1", "--out", str(out), "--json")
    assert first.returncode == 0
    digest = hashlib.sha256(out.read_bytes()).hexdigest()
    other = run_cli("--engine", "reference", "--resolution", "0.002", "--disturbance", "UDTN",
                    "--out", str(out))
    assert other.returncode != 0 and "different configuration" in other.stderr
    # the message names the field that differs, with both values, and not the ones that agree
    assert "resolution: stored 0.004, asked 0.002" in other.stderr and "max_hops" not in other.stderr
    assert hashlib.sha256(out.read_bytes()).hexdigest() == digest


def test_basin_map_writes_data_and_png(tmp_path):
    prefix = tmp_path / "map"
    r = run_cli("--engine", "reference", "--map", "0:0.04:3", "--map-state", "theta=-0.01:0.01:3",
                "--map-out", str(prefix), "--workers", "2", "--json")
    assert r.returncode == 0, r.stderr
    data = json.loads((tmp_path / "map.json").read_text())
    assert len(data["grid"]) == 3 and len(data["grid"][0]) == 3
    assert data["grid"][0][1]["status"] == "converged"   # H = 0, no deviation
    assert (tmp_path / "map.png").read_bytes()[:4] == b"\x89PNG"
    # the same map as an xarray Dataset: the grid's cells on the coordinates height and theta
    from slom_mj.basin import map_dataset
    ds = map_dataset(data["grid"], "theta")
    assert ds["survived"].dims == ("height", "theta") and ds["survived"].shape == (3, 3)
    assert list(ds["height"].values) == [c[0]["height"] for c in data["grid"]] and ds["height"].attrs["units"] == "m"
    assert bool(ds["survived"].sel(height=0.0, theta=0.0)) and str(ds["status"].sel(height=0.0, theta=0.0).values) == "converged"
    assert ds["theta"].attrs["units"] == "rad"


def test_lqr_basins_agree_between_engines():
    """The main job's claim: the classical LQR's largest steps on the MuJoCo and reference
    engines within 5 mm of each other for every disturbance."""
    from slom_mj.basin import SweepSettings, search
    cells = [("lqr", d, e) for e in ("reference", "mujoco") for d in ("UAN", "DAN", "UDTN", "DUTN")]
    rows = search(cells, SweepSettings(resolution=1e-3))
    got = {(r["engine"], r["disturbance"]): r["height"] for r in rows}
    for d in ("UAN", "DAN", "UDTN", "DUTN"):
        assert abs(got[("mujoco", d)] - got[("reference", d)]) <= 5e-3 + 1e-12, d


@pytest.mark.slow
def test_wheel_lqr_basin_table_4_3():
    """Long (minutes; run with: pytest -m slow).  The chapter 4 LQR on the reference engine
    reaches at least Table 4.3's UAN 0.29 m, up to where the foot stands at the end of
    flight phase 2 (0.345 m here: a higher step is hit before the latch engages), and at
    least its DAN -0.44 m."""
    from slom_mj.basin import SweepSettings, search
    rows = search([("wheel-lqr", d, "reference") for d in ("UAN", "DAN")], SweepSettings(resolution=5e-3))
    got = {r["disturbance"]: r["height"] for r in rows}
    assert 0.29 <= got["UAN"] <= 0.345
    assert got["DAN"] <= -0.44


def test_one_store_serves_converge_and_no_saturation(tmp_path, capsys):
    """A run is the same under converge and no-saturation (the criterion is a verdict over
    its record): a no-saturation sweep on the store a converge sweep filled runs only the
    heights the converge search did not, and gives the rows of a no-saturation sweep alone.
    The LQR in a pit clips its input near the edge (DUTN -0.085 m under converge, -0.065 m
    under no-saturation), so the two criteria differ."""
    cells = ["--engine", "reference", "--controller", "lqr", "--disturbance", "DUTN",
             "--resolution", "0.01", "--json", "--workers", "1"]
    alone, shared = tmp_path / "alone.jsonl", tmp_path / "shared.jsonl"
    strip = lambda out: [{k: v for k, v in r.items() if k != "wall_s"} for r in json.loads(out)["rows"]]
    assert basin.main(cells + ["--criterion", "no-saturation", "--out", str(alone)]) == 0
    rows_alone = strip(capsys.readouterr().out)
    assert basin.main(cells + ["--criterion", "converge", "--out", str(shared)]) == 0
    rows_converge = strip(capsys.readouterr().out)
    n_converge = len(shared.read_text().splitlines())
    assert basin.main(cells + ["--criterion", "no-saturation", "--out", str(shared)]) == 0
    rows_shared = strip(capsys.readouterr().out)
    assert rows_shared == rows_alone and rows_converge != rows_alone
    n_alone, n_shared = len(alone.read_text().splitlines()), len(shared.read_text().splitlines())
    assert n_shared - n_converge < n_alone - 1      # the shared sweep ran fewer than it needs alone
    heads = [json.loads(p.read_text().splitlines()[0]) for p in (alone, shared)]
    assert heads[0] == heads[1] and heads[0]["basin_config"]["runs"] == "converge"


def test_the_readmes_sample_is_what_the_main_job_prints():
    """The README's sample table is the main job's output (`python -m slom_mj.basin` on its
    default): its header and each row it shows, but for the runs column, which counts the
    closed loops a row's search ran and varies by one or two with how the two workers' runs
    interleave.  The printed columns are named as in the records and the CSV."""
    readme = (Path(__file__).resolve().parent.parent / "README.md").read_text()
    sample = readme.split("```\ncontroller", 1)[1].split("```", 1)[0]
    sample = ("controller" + sample).splitlines()
    r = subprocess.run([sys.executable, "-m", "slom_mj.basin"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    printed = r.stdout.splitlines()
    header = sample[0]
    assert header in printed
    for name in ("disturbance", "difference", "friction_needed"):
        assert f" {name} " in header
    runs = slice(header.index(" runs") - 1, header.index(" runs") + 5)     # the column's cells

    def masked(line):
        return line[:runs.start] + " " * (runs.stop - runs.start) + line[runs.stop:]
    rows = [line for line in sample[1:] if line.strip() and line != "..."]
    assert len(rows) >= 4
    shown = {masked(line) for line in printed}
    for line in rows:
        assert masked(line) in shown, line
