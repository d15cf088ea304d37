"""Rough terrain, survival statistics, digital inputs, sensor noise and delay, and the
receding-horizon controllers."""
import json
import math

import numpy as np
import pytest

from slom_mj.basin.runs import SweepSettings, controller, plant, run_one
from slom_mj.closed_loop import Sensor, clip_inputs, run
from slom_mj.controllers import PLANT_INPUTS, build
from slom_mj.params import Params
from slom_mj.robust import Study, summarise, wilson
from slom_mj.robust.__main__ import main
from slom_mj.terrain import FLAT, RoughTerrain, TerrainError


def _loop(name, terrain, params=Params(), sensor=Sensor(), hops=60, engine="reference"):
    settings = SweepSettings.overriding(params)
    design, rmap = plant(engine, settings.params, PLANT_INPUTS[name])
    ctrl = controller(name, "same", engine, settings.params)
    ctrl.at_setpoint(design.x_bar, design.u_bar)
    return run(rmap, ctrl, design.x_bar, terrain, max_hops=hops, until_converged=False, sensor=sensor)


def test_a_seeded_rough_run_replays_bit_for_bit():
    t = RoughTerrain(0.01, seed=3)
    a, b = _loop("lqr", t), _loop("lqr", RoughTerrain(0.01, seed=3))
    assert a.hops == b.hops > 5
    assert np.array_equal(a.x, b.x) and np.array_equal(a.u, b.u) and np.array_equal(a.ground, b.ground)
    assert np.array_equal(a.ground, t.heights(a.hops))            # the run records its terrain
    assert not np.array_equal(a.ground, _loop("lqr", RoughTerrain(0.01, seed=4)).ground[: a.hops])


def test_rough_terrain_models():
    g = RoughTerrain(0.01, 7).heights(20000)
    assert abs(np.std(g) - 0.01) < 3e-4 and abs(np.mean(g)) < 3e-4       # N(0, sigma^2)
    w = RoughTerrain(0.01, 7, "walk", max_step=0.015).heights(5000)
    steps = np.diff(np.concatenate([[0.0], w]))
    assert np.max(np.abs(steps)) <= 0.015 + 1e-15                       # the cap holds
    assert np.std(w) > 0.05                                              # a walk wanders
    assert np.array_equal(RoughTerrain(0.01, 7).heights(300)[:10], g[:10])   # a prefix is a prefix


def test_sigma_zero_survival_equals_a_plain_closed_loop():
    a, b = _loop("lqr", RoughTerrain(0.0, seed=5)), _loop("lqr", FLAT)
    assert np.array_equal(a.x, b.x) and np.array_equal(a.u, b.u)
    rec = run_one(Study(("lqr",), ("reference",), (0.0,), trials=1, hops=60).spec("lqr", "reference", 0.0, 0))
    assert rec["survived"] and rec["hops"] == 60


def test_quantisation_is_applied_to_every_input():
    p = Params(ds_quantum=0.001, tau_quantum=0.05)
    res = _loop("dual-pole", RoughTerrain(0.005, 1), params=p, hops=40)
    u = res.u
    assert res.hops >= 10
    np.testing.assert_allclose(u[:, 0] / 0.001, np.round(u[:, 0] / 0.001), atol=1e-9)
    np.testing.assert_allclose(u[:, 1] / 0.05, np.round(u[:, 1] / 0.05), atol=1e-9)
    # the grid stays inside the limits
    from slom_mj.analysis import ReturnMap
    from slom_mj.engines import make_engine
    rmap = ReturnMap(make_engine("reference", Params(ds_quantum=0.03)), ("ds",))
    assert clip_inputs(rmap, [0.199])[0][0] == pytest.approx(0.18)       # 0.21 would pass ds_max


def test_noise_and_delay_reach_the_controller():
    a = _loop("lqr", FLAT, sensor=Sensor(noise=(1e-4, 1e-3, 1e-3), seed=2), hops=30)
    b = _loop("lqr", FLAT, sensor=Sensor(noise=(1e-4, 1e-3, 1e-3), seed=2), hops=30)
    c = _loop("lqr", FLAT, hops=30)
    assert np.array_equal(a.u, b.u) and not np.array_equal(a.u, c.u)     # seeded, and felt
    d = _loop("lqr", RoughTerrain(0.002, 1), sensor=Sensor(delay=1), hops=20)
    e = _loop("lqr", RoughTerrain(0.002, 1), hops=20)
    assert d.u[0, 0] == pytest.approx(0.05)                              # hop 0: the nominal input
    assert d.u_cmd[1, 0] == pytest.approx(e.u_cmd[0, 0])                 # computed at 0, applied at 1
    with pytest.raises(ValueError, match="delay"):
        Sensor(delay=2)


@pytest.mark.parametrize("name, inputs", [("mpc", 1), ("wheel-mpc", 1), ("dual-mpc", 2)])
def test_the_constrained_law_never_leaves_its_box(name, inputs):
    ctrl = build(name, "reference")
    p = Params()
    lo = np.array([0.0 if n == "ds" else -p.tau_max for n in PLANT_INPUTS[name]])
    hi = np.array([p.ds_max if n == "ds" else p.tau_max for n in PLANT_INPUTS[name]])
    rng = np.random.default_rng(0)
    scale = np.array([0.05, 1.0, 0.3, 20.0])[: ctrl.x_bar.size]
    for _ in range(200):
        u = ctrl(ctrl.x_bar + scale * rng.standard_normal(ctrl.x_bar.size), 0)
        assert u.shape == (inputs,) and np.all(u >= lo - 1e-12) and np.all(u <= hi + 1e-12), u


@pytest.mark.parametrize("name, lqr", [("mpc", "lqr"), ("wheel-mpc", "wheel-lqr")])
def test_unconstrained_it_is_the_lqr(name, lqr):
    a, b = build(name, "reference"), build(lqr, "reference")
    rng = np.random.default_rng(1)
    for _ in range(20):
        x = a.x_bar + 1e-4 * rng.standard_normal(a.x_bar.size)
        np.testing.assert_allclose(a(x, 0), b(x, 0), rtol=1e-9, atol=1e-12)


def test_wilson_interval():
    lo, hi = wilson(0, 200)
    # closed forms: k = 0 gives [0, z^2 / (n + z^2)]; k = n / 2 is symmetric about 1/2
    assert lo == pytest.approx(0.0, abs=1e-15) and hi == pytest.approx(1.959964 ** 2 / (200 + 1.959964 ** 2), rel=1e-6)
    lo, hi = wilson(100, 200)
    assert lo == pytest.approx(0.4314, abs=1e-4) and hi == pytest.approx(0.5686, abs=1e-4)
    assert wilson(200, 200)[1] == 1.0


def test_survival_cli_resumes_and_writes_everything(tmp_path, capsys):
    out, csv_, png = tmp_path / "s.jsonl", tmp_path / "s.csv", tmp_path / "s.png"
    args = ["--controller", "lqr", "--sigma", "0.004", "--sigma", "0.012", "--trials", "6", "--hops", "40",
            "--workers", "1", "--out", str(out), "--csv", str(csv_), "--png", str(png), "--json"]
    assert main(args) == 0
    first = json.loads(capsys.readouterr().out)
    assert first["ran"] == 12 and len(first["rows"]) == 2
    assert main(args) == 0
    again = json.loads(capsys.readouterr().out)
    assert again["ran"] == 0 and again["rows"] == first["rows"]
    assert csv_.read_text().startswith("controller,engine,sigma") and png.stat().st_size > 5000
    row = first["rows"][0]
    assert row["trials"] == 6 and row["wilson_lo"] <= row["fraction"] <= row["wilson_hi"]


@pytest.mark.parametrize("args, words", [
    (["--sigma", "-0.01"], "sigma=-0.01"),
    (["--trials", "0"], "--trials 0"),
    (["--model", "nope"], "--model 'nope'"),
    (["--delay", "2"], "--delay 2"),
    (["--noise", "-1"], "--noise"),
    (["--controller", "nope"], "--controller 'nope'"),
])
def test_bad_input_is_one_line(args, words, one_line_error):
    one_line_error(main, args + ["--workers", "1"], words)


def test_terrain_rules():
    with pytest.raises(TerrainError, match="sigma"):
        RoughTerrain(-1.0)
    with pytest.raises(TerrainError, match="model"):
        RoughTerrain(0.01, model="nope")
    assert math.isinf(RoughTerrain(0.01).last_disturbed_hop) or RoughTerrain(0.01).last_disturbed_hop > 1e8


def _cli(*args):
    import subprocess
    import sys
    return subprocess.run([sys.executable, "-m", "slom_mj.robust", *args], capture_output=True, text=True,
                          timeout=600)


def test_dask_and_the_process_pool_give_the_same_statistics():
    import distributed
    small = ["--controller", "lqr", "--sigma", "0.008", "--trials", "8", "--hops", "30", "--json"]
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        dask_run = _cli(*small, "--scheduler", cluster.scheduler_address)
    assert dask_run.returncode == 0, dask_run.stderr
    pool = _cli(*small, "--workers", "2")
    assert pool.returncode == 0, pool.stderr
    assert json.loads(dask_run.stdout)["rows"] == json.loads(pool.stdout)["rows"]
