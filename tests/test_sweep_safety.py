"""Sweeps that never store a wrong answer or lose one: threads, interruptions, torn files,
settings that must reach every record, long runs, and the model file beside the code."""
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from slom_mj.basin import SweepSettings, run_one

ROOT = Path(__file__).resolve().parent.parent


def _outcome(rec: dict) -> tuple:
    """A record without its wall time: what must not depend on how it was computed."""
    return tuple((k, json.dumps(v)) for k, v in sorted(rec.items()) if k not in ("wall_s", "sum"))


def _specs(engine: str):
    s = SweepSettings(resolution=1e-3)
    specs = [s.spec("current-theta", engine, "UAN", H) for H in (0.001, 0.002, 0.003, 0.004)]
    specs += [s.spec("current-theta", engine, "DAN", H) for H in (-0.002, -0.003, -0.004)]
    specs += [s.spec("lqr", engine, "UAN", H) for H in (0.02, 0.04)]
    return specs


@pytest.mark.parametrize("engine", ["reference", "mujoco", "mujoco-contact"])
def test_threads_share_no_engine_or_controller_state(engine):
    """Four threads running the same units of work store exactly what one thread does
    (they once shared one MjData and one observer: wrong basins, or MuJoCo crashing)."""
    specs = _specs(engine)
    serial = [_outcome(run_one(sp)) for sp in specs]
    with ThreadPoolExecutor(4) as pool:
        threaded = list(pool.map(lambda sp: _outcome(run_one(sp)), specs * 3))
    assert threaded == serial * 3


def _cli(*args, **kw):
    return subprocess.run([sys.executable, "-m", "slom_mj.basin", *args], capture_output=True, text=True,
                          timeout=kw.pop("timeout", 600), **kw)


@pytest.mark.parametrize("engine", ["reference", "mujoco"])
def test_dask_worker_with_two_threads_matches_a_serial_run(tmp_path, engine):
    import distributed
    args = ["--engine", engine, "--controller", "current-theta", "--disturbance", "UAN",
            "--disturbance", "DAN", "--resolution", "0.0005", "--json"]
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=True,
                                  dashboard_address=None) as cluster:
        dask = _cli(*args, "--scheduler", cluster.scheduler_address, "--out", str(tmp_path / "dask.jsonl"))
    assert dask.returncode == 0, dask.stderr
    serial = _cli(*args, "--workers", "1", "--out", str(tmp_path / "serial.jsonl"))
    assert serial.returncode == 0, serial.stderr
    rows = [[(r["disturbance"], r["height"], r["gaps"]) for r in json.loads(p.stdout)["rows"]]
            for p in (dask, serial)]
    assert rows[0] == rows[1]

    def records(name):   # a parallel search also runs some heights ahead (speculatively)
        return {r["key"]: _outcome(r) for r in _records(tmp_path / name)}
    dask_recs, serial_recs = records("dask.jsonl"), records("serial.jsonl")
    common = set(dask_recs) & set(serial_recs)
    assert len(common) >= len(serial_recs) - 2
    assert all(dask_recs[k] == serial_recs[k] for k in common)


def _sigint_default() -> None:
    """In the child before it runs: SIGINT to its default, which Python turns into Ctrl-C
    (a suite started in the background by a shell inherits SIGINT ignored)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _wait_for(cond, what: str, timeout: float = 300.0) -> None:
    """Wait on a condition (a file written, a store grown), not on a clock."""
    deadline = time.time() + timeout
    while not cond():
        assert time.time() < deadline, f"gave up waiting for {what}"
        time.sleep(0.05)


def test_lost_dask_scheduler_is_one_line_and_the_store_resumes(tmp_path):
    """The scheduler killed mid-sweep: one line (no traceback, not the client's reconnection
    log), every finished run kept, and the resume gives the serial sweep's rows."""
    sched_file = tmp_path / "scheduler.json"
    procs = [subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--port", "0",
                               "--no-dashboard", "--scheduler-file", str(sched_file)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        _wait_for(lambda: sched_file.exists() and "address" in sched_file.read_text(), "the scheduler")
        address = json.loads(sched_file.read_text())["address"]
        procs.append(subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", address,
                                       "--nthreads", "1", "--no-dashboard"],
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        out = tmp_path / "runs.jsonl"
        args = ["--engine", "reference", "--controller", "lqr", "--resolution", "0.0005", "--json"]
        sweep = subprocess.Popen([sys.executable, "-m", "slom_mj.basin", *args, "--scheduler", address,
                                  "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        _wait_for(lambda: out.exists() and len(out.read_text().splitlines()) >= 4, "four records")
        procs[0].kill()
        _, err = sweep.communicate(timeout=300)
    finally:
        for p in procs:
            p.kill()
            p.wait()
    assert sweep.returncode == 2, err
    assert "Traceback" not in err and "ERROR" not in err, err
    assert err.strip().splitlines()[-1].startswith(
        "python -m slom_mj.basin: error: lost the Dask scheduler at"), err
    kept = _records(out)
    assert len(kept) >= 3
    resumed = _cli(*args, "--workers", "1", "--out", str(out))
    serial = _cli(*args, "--workers", "1", "--out", str(tmp_path / "serial.jsonl"))
    assert resumed.returncode == serial.returncode == 0, resumed.stderr + serial.stderr
    rows = [[(r["disturbance"], r["height"], r["gaps"]) for r in json.loads(p.stdout)["rows"]]
            for p in (resumed, serial)]   # (the run counts differ: the store holds speculative runs)
    assert rows[0] == rows[1]
    kept_out = {r["key"]: _outcome(r) for r in kept}
    serial_out = {r["key"]: _outcome(r) for r in _records(tmp_path / "serial.jsonl")}
    common = set(kept_out) & set(serial_out)
    assert len(common) >= 2 and all(kept_out[k] == serial_out[k] for k in common)


SMALL = ["--engine", "reference", "--controller", "lqr", "--disturbance", "UAN", "--resolution", "0.004",
         "--workers", "1", "--json"]


def _records(path: Path) -> list[dict]:
    """The file's records, each checked against its checksum (every one written carries
    it) and returned without it."""
    from slom_mj.basin.store import SUM, _checked
    lines = path.read_text().splitlines()
    recs = [json.loads(line) for line in lines[1:]]
    assert all(SUM in r and _checked(r) is not None for r in recs)
    return [_checked(r) for r in recs]


def test_interrupted_serial_map_keeps_every_finished_run(tmp_path):
    out = tmp_path / "map.jsonl"
    # 2000 runs, minutes of work: the interrupt, sent once four are stored, always finds the
    # map running (with 60, a busy machine once let it finish before the signal came)
    args = ["--engine", "reference", "--map", "0:0.03:40", "--map-state", "theta=-0.01:0.01:50",
            "--disturbance", "UAN", "--workers", "1", "--out", str(out), "--map-out", str(tmp_path / "m")]
    proc = subprocess.Popen([sys.executable, "-m", "slom_mj.basin", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, preexec_fn=_sigint_default)
    _wait_for(lambda: out.exists() and len(out.read_text().splitlines()) >= 4, "four records")
    assert proc.poll() is None, "the map finished before the interrupt: make it larger"
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130
    assert "Traceback" not in err and "interrupted;" in err, err
    done = _records(out)
    assert len(done) >= 3
    assert f"{len(done)} runs recorded" in err or f"{len(done) - 1} runs recorded" in err


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP], ids=["SIGTERM", "SIGHUP"])
def test_sigterm_is_an_interruption_and_leaves_no_worker(tmp_path, sig):
    """... and so is SIGHUP (the terminal closed), which once ended the sweep without a word
    (the child starts with SIGHUP at its default, as under a terminal: a test run under nohup
    would hand it on ignored, and the tool keeps an ignored SIGHUP ignored)."""
    out = tmp_path / "runs.jsonl"
    args = ["--engine", "reference", "--controller", "lqr", "--resolution", "0.002", "--workers", "2",
            "--out", str(out), "--json"]
    proc = subprocess.Popen([sys.executable, "-m", "slom_mj.basin", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGHUP, signal.SIG_DFL))
    _wait_for(lambda: out.exists() and len(out.read_text().splitlines()) >= 3, "three records")
    assert proc.poll() is None, "the sweep finished before the signal: make it larger"
    children = _children(proc.pid)
    assert children, "the pool should have workers"
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130 and "interrupted;" in err and "Traceback" not in err, err
    _wait_gone(children)


def test_sigkill_of_the_sweep_leaves_no_worker(tmp_path):
    out = tmp_path / "runs.jsonl"
    proc = subprocess.Popen([sys.executable, "-m", "slom_mj.basin", "--engine", "reference", "--resolution",
                             "0.002", "--workers", "2", "--out", str(out)], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    _wait_for(lambda: out.exists() and len(out.read_text().splitlines()) >= 3, "three records")
    assert proc.poll() is None, "the sweep finished before the signal: make it larger"
    children = _children(proc.pid)
    assert children
    proc.kill()
    proc.wait()
    # the store is free at once, its workers still going or not (they let go of the lock
    # they inherited when they started): another sweep opens it (and, being of another
    # configuration, is refused for that, not for a lock)
    other = _cli("--engine", "reference", "--resolution", "0.004", "--out", str(out))
    assert "different configuration" in other.stderr and "locked" not in other.stderr, other.stderr
    _wait_gone(children)


def _children(pid: int) -> list[int]:
    found = []
    for task in Path(f"/proc/{pid}/task").iterdir():
        found += [int(c) for c in (task / "children").read_text().split()]
    return found


def _wait_gone(pids, timeout=20.0):
    deadline = time.time() + timeout
    alive = list(pids)
    while alive and time.time() < deadline:
        alive = [p for p in alive if Path(f"/proc/{p}").exists()
                 and "Z" not in Path(f"/proc/{p}/stat").read_text().split()[2]]
        time.sleep(0.1)
    assert not alive, f"workers still running: {alive}"


def test_torn_last_line_is_cut_and_the_run_redone(tmp_path):
    out = tmp_path / "runs.jsonl"
    whole = _cli(*SMALL, "--out", str(out))
    assert whole.returncode == 0, whole.stderr
    full = out.read_text()
    lines = full.splitlines(keepends=True)
    torn = "".join(lines[:-1]) + lines[-1][: len(lines[-1]) // 2]   # killed in mid-write
    out.write_text(torn)
    again = _cli(*SMALL, "--out", str(out))
    assert again.returncode == 0, again.stderr
    assert "cut off a torn last line" in again.stderr
    assert out.read_text().splitlines()[:-1] == full.splitlines()[:-1]   # nothing else touched
    redone = [_outcome(r) for r in _records(out)]         # every line a record: no garbage
    assert redone == [_outcome(json.loads(line)) for line in full.splitlines()[1:]]
    assert json.loads(again.stdout)["rows"] == json.loads(whole.stdout)["rows"]


def _wait_for_lines(proc, path: Path, lines: int) -> None:
    """Until `path` holds `lines` complete lines, or the process has ended: a condition,
    not a clock, so a loaded machine only makes the wait longer."""
    while proc.poll() is None:
        if path.exists() and path.read_bytes().count(b"\n") >= lines:
            return
        time.sleep(0.01)


def _answer(proc) -> list[dict]:
    """A sweep's rows without the counts of the runs and strides it spent on them."""
    return [{k: v for k, v in row.items() if k not in ("runs", "strides")}
            for row in json.loads(proc.stdout)["rows"]]


def test_kills_at_random_points_never_lose_or_repeat_a_record(tmp_path):
    """Fault injection: 12 seeded trials, each killed (SIGKILL) once its store has grown to
    a drawn number of records (none to all but one) and then resumed; every fourth trial
    is also torn at a random byte of its last line, as a kill in mid-write leaves it.
    Every resume keeps every complete record the killed sweep wrote, adds no garbage line
    and no key twice, records for each run what an uninterrupted sweep records, and ends
    with its table.  (A resume may skip a speculative height the uninterrupted sweep ran
    past its stop: the rows, not the set or the count of the runs, are the answer.)"""
    reference = tmp_path / "reference.jsonl"
    whole = _cli(*SMALL, "--out", str(reference))
    assert whole.returncode == 0
    expected = {r["key"]: _outcome(r) for r in _records(reference)}
    header = reference.read_text().splitlines()[0]
    rng = random.Random(20261213)
    torn_trials = 0
    for trial in range(12):
        out = tmp_path / f"trial{trial}.jsonl"
        torn = trial % 4 == 0
        # the kill lands after this many records (at least one where the trial tears it)
        records = rng.randrange(1 if torn else 0, len(expected))
        proc = subprocess.Popen([sys.executable, "-m", "slom_mj.basin", *SMALL, "--out", str(out)],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        _wait_for_lines(proc, out, 1 + records)
        proc.kill()
        proc.wait()
        data = out.read_bytes()
        if torn:
            cut = data.rstrip(b"\n").rfind(b"\n") + 1
            assert cut < len(data) - 1, "the store has a record line to tear"
            data = data[: rng.randrange(cut + 1, len(data) - 1)]
            out.write_bytes(data)
            torn_trials += 1
        kept = [json.loads(line)["key"] for line in data.split(b"\n")[1:-1]]   # complete lines
        resumed = _cli(*SMALL, "--out", str(out))
        assert resumed.returncode == 0, resumed.stderr
        text = out.read_text()
        assert text.endswith("\n") and text.splitlines()[0] == header
        recs = _records(out)                              # every line parses: no garbage
        keys = [r["key"] for r in recs]
        assert len(keys) == len(set(keys)), f"trial {trial}: a key was computed twice"
        assert set(kept) <= set(keys), f"trial {trial}: a record was lost"
        assert all(expected.get(r["key"]) == _outcome(r) for r in recs), f"trial {trial}"
        assert _answer(resumed) == _answer(whole), f"trial {trial}"
    assert torn_trials >= 1


def test_map_records_carry_the_mode_and_the_cells_the_criterion(tmp_path):
    """A no-saturation map's runs are converge runs (the mode is in each record's spec; the
    limits are a verdict over the record), and its cells judge them by the criterion."""
    out = tmp_path / "map.jsonl"
    r = _cli("--engine", "reference", "--map", "0.02:0.05:2", "--map-state", "theta=0:0:1", "--disturbance",
             "UAN", "--criterion", "no-saturation", "--workers", "1", "--out", str(out),
             "--map-out", str(tmp_path / "m"), "--json")
    assert r.returncode == 0, r.stderr
    recs = _records(out)
    assert recs and all(rec["spec"]["criterion"] == "converge" for rec in recs)
    data = json.loads((tmp_path / "m.json").read_text())
    assert data["criterion"] == "no-saturation"
    # at 0.05 m the LQR's input clips (Table 3.3: 0.043): not surviving under this criterion
    top = next(rec for rec in recs if rec["spec"]["height"] == 0.05)
    assert top["clipped"] > 0 and not top["within_limits"]
    cell = next(c for row in data["grid"] for c in row if c["height"] == 0.05)
    assert not cell["survived"]
    assert cell["status"] == ("outside the limits" if top["survived"] else top["status"])


def test_map_with_a_wheel_controller(tmp_path):
    r = _cli("--engine", "reference", "--controller", "wheel-lqr", "--map", "0:0.1:2", "--map-state",
             "ldot=-0.1:0.1:2", "--disturbance", "UAN", "--workers", "1", "--map-out", str(tmp_path / "w"),
             "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["cells"] == 4


def test_mujoco_run_far_from_the_origin_lands_on_ground():
    """The terrain box is 100 m long; it follows the hopper, so a stride 60 m out (beyond
    hop 224 of the nominal gait) is the stride at the origin, shifted."""
    from slom_mj import nominal_fixed_point
    from slom_mj.stride import State
    rmap, fp = nominal_fixed_point("mujoco")
    near = rmap.stride(fp.x, fp.u)
    far = rmap.stride(State.from_vector(fp.x, x_foot=60.0), fp.u)
    assert near.ok and far.ok, far.reason
    np.testing.assert_allclose(far.state.x, near.state.x, atol=1e-8)
    assert far.state.x_foot - 60.0 == pytest.approx(near.state.x_foot, abs=1e-9)


def test_model_file_is_the_one_beside_the_code(tmp_path):
    """With another checkout first on PYTHONPATH, its own models/slom.xml is loaded, not
    the installed checkout's."""
    other = tmp_path / "other"
    other.mkdir()
    for name in ("slom_mj", "controllers", "models"):
        shutil.copytree(ROOT / name, other / name, symlinks=True,
                        ignore=shutil.ignore_patterns("__pycache__"))
    code = ("from slom_mj.mujoco_engine import model_path; import slom_mj.controllers as c; "
            "print(model_path()); print(c.__file__)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                       env=dict(os.environ, PYTHONPATH=str(other)), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    model, ctrl = r.stdout.split()
    assert model.startswith(str(other)) and ctrl.startswith(str(other))


def test_an_interrupted_report_says_what_it_kept(tmp_path):
    """Ctrl-C in the report's basin stage: status 130, one line naming the stores its runs
    are kept in (the same command goes on from them), and the store holds them."""
    out = tmp_path / "report"
    proc = subprocess.Popen([sys.executable, "-m", "slom_mj.report", "--quick", "--out", str(out), "--workers", "1"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=_sigint_default)
    store = out / "basins.jsonl"
    _wait_for(lambda: store.exists() and len(store.read_text().splitlines()) >= 3, "two basin records")
    assert proc.poll() is None, "the report finished before the interrupt"
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130 and "Traceback" not in err, err
    lines = [x for x in err.replace("\r", "\n").splitlines() if x.startswith("report: interrupted")]
    assert len(lines) == 1, err
    line = lines[0]
    assert line.startswith("report: interrupted after") and f"kept in {store}" in line
    assert "the same command goes on from them" in line and len(_records(store)) >= 2
