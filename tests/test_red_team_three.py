"""The third red-team pass: every bad input it found refused in one line (the tool's or the
library's), and every case that once lost data or gave a silent wrong answer a test that
fails on the code before the fix.  Files that must survive are made under the test's own
folder (a fifo, a symbolic link), never the real devices."""
import math
import os

import numpy as np
import pytest

from slom_mj import basin, fixedpoint, render
from slom_mj.continuation import __main__ as continuation
from slom_mj.design import __main__ as design
from slom_mj.errors import InputError
from slom_mj.robust import __main__ as robust

REF = ["--engine", "reference", "--resolution", "0.01", "--workers", "1"]
MAP = ["--engine", "reference", "--workers", "1"]      # a map takes no --resolution
DESIGN = ["--maxiter", "1", "--popsize", "2", "--verify", "none", "--workers", "1"]


def call(main, args):
    try:
        return main(list(args))
    except SystemExit as exc:
        return exc.code


def _cli_cases(tmp):
    return [
        # a repeated --set field or engine option: the last one won without a word
        (fixedpoint.main, ["--set", "K_s=1900", "--set", "K_s=2100"], "K_s is set twice; give each parameter once"),
        (basin.main, REF + ["--engine", "mujoco", "--engine-option", "timestep=1e-4", "--engine-option",
                            "timestep=2e-4"], "timestep is given twice; give each option once"),
        # 'all' beside an unknown name swallowed it
        (basin.main, REF + ["--controller", "all", "--controller", "foo"], "unknown controller 'foo'"),
        (basin.main, REF + ["--disturbance", "all", "--disturbance", "XYZ"], "unknown disturbance 'XYZ'"),
        # maps whose cells repeat, or whose stop is dropped
        (basin.main, MAP + ["--map", "0.01:0.01:3", "--map-state", "ldot=0:0:1"],
         "--map '0.01:0.01:3': gives the same value more than once"),
        (basin.main, MAP + ["--map", "0:1e-10:3"], "--map '0:1e-10:3': gives the same value more than once"),
        (basin.main, MAP + ["--map", "0.01:0.02:2", "--map-state", "ldot=0.1:0.1:3"],
         "--map-state '0.1:0.1:3': gives the same value more than once"),
        (basin.main, MAP + ["--map", "0:0.05:1"], "COUNT 1 is one value: give START = STOP"),
        # --map-out names that are not a prefix of two files
        (basin.main, MAP + ["--map", "0.01:0.02:2", "--map-out", "-"], "--map-out '-': the map is two files"),
        (basin.main, MAP + ["--map", "0.01:0.02:2", "--map-out", str(tmp) + "/"], "is a folder: give a name prefix"),
        (basin.main, MAP + ["--map", "0.01:0.02:2", "--map-out", os.devnull], "is not a regular file's name"),
        (basin.main, REF + ["--any-version"], "--any-version reuses the runs of a store written by another "
                                              "version: it needs --out FILE"),
        (continuation.main, ["--range", ""], "--range '': expected LOW:HIGH"),
        (continuation.main, ["--param", "mu"], "mu is inf on this hopper (mu: the no-slip foot)"),
        (robust.main, ["--controller", "lqr", "--noise", "0", "0", "0", "5", "--trials", "2", "--hops", "5"],
         "the fourth (w_r) is noise on the rotor speed, which lqr's plant does not have"),
        # design: options a mode ignores, a base outside its bounds, an infinite base
        (design.main, DESIGN + ["--objective", "spectral-radius", "--controller", "mpc"],
         "--objective spectral-radius (the gait's largest eigenvalue, no basin) does not use --controller"),
        (design.main, DESIGN + ["--objective", "spectral-radius", "--disturbance", "DAN"], "does not use --disturbance"),
        (design.main, DESIGN + ["--objective", "spectral-radius", "--resolution", "0.01"], "does not use --resolution"),
        (design.main, DESIGN + ["--objective", "basin", "--ds", "0.07"], "does not use --ds"),
        (design.main, ["--method", "nelder-mead", "--popsize", "7", "--verify", "none"],
         "--method nelder-mead (popsize is differential evolution's) does not use --popsize"),
        (design.main, DESIGN + ["--vary", "d:0.2:0.3"], "the base hopper's d = 0.1 lies outside 0.2:0.3"),
        (design.main, DESIGN + ["--objective", "spectral-radius", "--vary", "mu:0.5:2"],
         "mu is inf on the base hopper (mu: the no-slip foot)"),
        (design.main, ["--verify", "none", "--verify", "mujoco"], "'none' verifies on no engine, so it stands alone"),
        (render.main, ["--controller", "lqr", "--disturbance", "UAN", "--hops", "1"],
         "--disturbance UAN: give its step height with --height H"),
        (render.main, ["--hops", "1", "--out", "/proc/x.mp4"], "cannot write a file in '/proc'"),
    ]


def test_each_bad_input_of_the_third_pass_is_one_clear_line(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for main, args, words in _cli_cases(tmp_path):
        assert call(main, args) == 2, args
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "Traceback" not in err[0], (args, err)
        assert words in err[0], (args, err[0])
    assert not any(p.name.startswith("-.") or p.name == "-" for p in tmp_path.iterdir())


def _library_cases():
    from slom_mj import (Params, ReturnMap, Terrain, build_controller, fixed_point, fixed_point_sweep,
                         linearize, make_engine, nominal_fixed_point, nondim, run)
    from slom_mj.basin import read_runs
    from slom_mj.closed_loop import Sensor
    from slom_mj.continuation import branch
    from slom_mj.design import optimise
    from slom_mj.outputs import json_text
    from slom_mj.params import parse_set
    from slom_mj.terrain import RoughTerrain, make_terrain
    ref = make_engine("reference")
    rmap, fp = nominal_fixed_point(ref)
    lqr = build_controller("lqr")
    return [
        (lambda: parse_set(["K_s=1000", "K_s=3000"]), "K_s is set twice"),
        (lambda: parse_set(["K_s=1000"], base="x"), "base='x': must be a Params"),
        (lambda: ReturnMap("reference")(fp.x, [0.05]), "engine='reference': must be an engine"),
        (lambda: ReturnMap(ref, ("ds", "ds")), "name each input once"),
        (lambda: rmap(fp.x, "a"), "input vector 'a': expected 1 numbers (ds)"),
        (lambda: fixed_point("rmap", [0.05]), "rmap='rmap': must be a ReturnMap"),
        (lambda: linearize("x", fp.x, fp.u), "rmap='x': must be a ReturnMap"),
        (lambda: fixed_point_sweep("reference", ["a"]), "ds_values: 'a' is not a number of metres"),
        (lambda: nominal_fixed_point(ref, params=Params(K_s=3000)), "an engine brings its own parameters"),
        (lambda: nominal_fixed_point("reference", Params(T_a=0.6)), "the stride fails there (stride failed: foot_hit_ground"),
        (lambda: nominal_fixed_point("reference", ds=0.0), "the stride fails there (stride failed: no_flight"),
        (lambda: make_engine("reference", backend="scipy"), "the back-end is in the name"),
        (lambda: make_engine("mujoco", timeconst=4), "timeconst applies to 'mujoco-contact'"),
        (lambda: make_terrain("rough", sigma="x"), "rough terrain sigma='x': must be a number of metres"),
        (lambda: Terrain("UAN", True), "step height H=True: must be a number of metres"),
        (lambda: Terrain("UDTN", 0.02).landing_height(-1), "landing k=-1: must be a whole number >= 0"),
        (lambda: RoughTerrain(0.01).landing_height(-1), "landing k=-1: must be a whole number >= 0"),
        (lambda: run(rmap, build_controller("wheel-lqr"), fp.x), "controller 'wheel-lqr' drives ('tau',)"),
        (lambda: run(rmap, lqr, [math.nan, 2.9, 0.1], x0=fp.x), "x_bar=[nan, 2.9, 0.1]: every entry must be a finite number"),
        (lambda: run(rmap, lqr, fp.x, sensor="x"), "sensor='x': must be a Sensor"),
        (lambda: run(rmap, lqr, fp.x, sensor=Sensor(noise=(0, 0, 0, 10))), "the plant's state has 3 entries"),
        (lambda: Sensor(noise=0.01), "sensor noise 0.01: give a tuple"),
        (lambda: Sensor(seed=-1), "sensor seed=-1: must be a whole number >= 0"),
        (lambda: Sensor(seed="a"), "sensor seed='a': must be a whole number >= 0"),
        (lambda: branch("reference", "K_s", base="x"), "base='x': must be a Params"),
        (lambda: branch("reference", "K_s", 2500, 1500), "lo, hi=(2500.0, 1500.0): the range is empty: give LOW < HIGH"),
        (lambda: nondim.from_groups([1, 2]), "values=[1, 2]: give a dict of group values"),
        (lambda: optimise("x", [], None, None), "objective='x': must be a design.Objective"),
        (lambda: json_text({1, 2}), "json_text: Object of type set is not JSON serializable"),
        (lambda: json_text(1j), "json_text: Object of type complex is not JSON serializable"),
        (lambda: json_text({float("nan"): 1}), "json_text: the key nan is not a finite number"),
        (lambda: read_runs(5), "read_runs path=5: give the store's file name"),
        (lambda: read_runs("/nonexistent/runs.jsonl"), "read_runs '/nonexistent/runs.jsonl': cannot read it"),
    ]


def test_bad_library_arguments_of_the_third_pass_are_named():
    """Each raises the project's own error (InputError; FixedPointError where no gait exists,
    now with the reason its strides fail) with the value and the rule."""
    from slom_mj import FixedPointError
    for call_, words in _library_cases():
        with pytest.raises((InputError, FixedPointError)) as exc:
            call_()
        assert words in str(exc.value), (words, str(exc.value))


def test_the_environment_refuses_a_start_outside_its_observation_space():
    pytest.importorskip("gymnasium")
    from slom_mj.envs import HopperEnv
    env = HopperEnv()
    with pytest.raises(InputError, match=r"HopperEnv.reset state=\[1.4, 1000000.0, 0.1\]: outside the observation"):
        env.reset(options={"state": [1.4, 1e6, 0.1]})
    with pytest.raises(InputError, match="HopperEnv.reset state='abc': expected 3 numbers"):
        env.reset(options={"state": "abc"})


def test_outputs_never_replace_a_device_a_pipe_or_a_link(tmp_path):
    """replacing() (and write_csv, write_video through it) once renamed its temporary file
    over whatever the path was: a fifo became a regular file, a symbolic link a copy beside
    its stale target.  Now a device, pipe or folder is refused, and a link is written through."""
    from slom_mj.outputs import replacing
    from slom_mj.tables import write_csv
    from slom_mj.video import write_video
    fifo = tmp_path / "fifo.csv"
    os.mkfifo(fifo)
    for path in (str(fifo), str(tmp_path / "dev.csv")):
        if path.endswith("dev.csv"):
            os.symlink(os.devnull, path)       # a link to the device: the device is refused
        with pytest.raises(InputError, match="is not a regular file"):
            write_csv([{"a": 1}], path)
        with pytest.raises(InputError, match="is not a regular file"):
            with replacing(path) as fh:
                fh.write("x")
    assert fifo.is_fifo() and os.path.islink(tmp_path / "dev.csv")
    target, link = tmp_path / "target.csv", tmp_path / "link.csv"
    target.write_text("old")
    link.symlink_to(target)
    write_csv([{"a": 1}], str(link))
    assert link.is_symlink() and target.read_text().splitlines() == ["a", "1"]
    with pytest.raises(InputError, match="is a folder"):
        with replacing(str(tmp_path)) as fh:
            fh.write("x")
    frames = [np.zeros((8, 8, 3), np.uint8)]
    for bad, words in ((str(fifo), "the name must end in"), (str(tmp_path / "v.txt"), "the name must end in"),
                       ("-", "give a file name"), (str(tmp_path / "no" / "v.mp4"), "does not exist")):
        with pytest.raises(InputError, match=words):
            write_video(bad, frames)


def test_a_file_that_begins_like_a_store_header_is_not_overwritten(tmp_path, capsys):
    """A file holding '{' (any prefix of a store's header line) was taken for a torn header
    and overwritten with a new store."""
    f = tmp_path / "mine.jsonl"
    f.write_text("{")
    assert call(basin.main, REF + ["--controller", "lqr", "--disturbance", "UAN", "--out", str(f)]) == 2
    assert "is not a basin record file" in capsys.readouterr().err
    assert f.read_text() == "{"


def test_a_map_counts_each_cell_once_and_view_refuses_no_frames():
    from slom_mj import nominal_fixed_point, open_loop
    from slom_mj.view import view
    rmap, fp = nominal_fixed_point("reference")
    seq = open_loop(rmap, fp.x, fp.u, 1)
    for kw, words in ((dict(max_frames=0), "max_frames=0: must be a whole number >= 1"),
                      (dict(speed=0), "speed=0: must be a number in [0.01, 100]"),
                      (dict(speed=1e-300), "speed=1e-300: must be a number in [0.01, 100]"),
                      (dict(speed=math.nan), "speed=nan: must be a number in [0.01, 100]"),
                      (dict(params="x"), "params='x': must be a Params")):
        with pytest.raises(InputError, match=words.replace("(", r"\(").replace(")", r"\)").replace("[", r"\[")
                           .replace("]", r"\]")):
            view(seq, **kw)
