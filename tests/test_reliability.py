"""Reliability: no output replaces what is not a regular file, no silent wrong answer, no
hang, no unbounded request, and every bad input gets one clear line.

Each tool's bad inputs are a table (arguments, a fragment of the one line); the cases
that once lost data or gave a wrong answer are tests of their own, each failing on the
code before the fix.  Files that must survive are made under the test's own folder (a
fifo, a symbolic link to /dev/null), never the real devices."""
import json
import math
import os
import re
import subprocess
import sys
from argparse import Namespace

import numpy as np
import pytest

from slom_mj import basin, fixedpoint, render, validate
from slom_mj.continuation import __main__ as continuation
from slom_mj.basin import Store, SweepSettings
from slom_mj.design import __main__ as design
from slom_mj.errors import InputError
from slom_mj.params import ParameterError, Params
from slom_mj.mujoco_engine import params_from_model
from slom_mj.robust import __main__ as robust

REF = ["--engine", "reference"]
ROBUST = ["--controller", "lqr", "--trials", "2", "--hops", "5", "--sigma", "0.005", "--workers", "1"]


def call(main, args):
    try:
        return main(list(args))
    except SystemExit as exc:
        return exc.code


def one_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert "Traceback" not in err[0]
    return err[0]


def _devnull_link(tmp_path, name="out.csv"):
    """A symbolic link to /dev/null: an output through it must be refused (the old code
    renamed its temporary file over the link, or wrote into the device)."""
    link = tmp_path / name
    link.symlink_to(os.devnull)
    return link


# --- bad inputs, per tool: (main, arguments, fragment of the one line) ------------------------

def _tables(tmp):
    fifo, fifo_png = tmp / "fifo.csv", tmp / "fifo.png"
    os.mkfifo(fifo)
    os.mkfifo(fifo_png)
    (tmp / "folder").mkdir()
    return {
        "robust": (robust.main, [
            (ROBUST + ["--png", str(fifo_png)], "is a named pipe (fifo), not a regular file"),
            (ROBUST + ["--csv", str(fifo)], "is a named pipe (fifo), not a regular file"),
            (ROBUST + ["--png", str(tmp / "survival")], "must end in .png"),
            (ROBUST + ["--csv", str(tmp / "folder")], "is a folder, not a file"),
            (["--trials", "1000000000", "--sigma", "0.01"], "--trials 1000000000: at most 100000"),
            (["--trials", "60000", "--sigma", "0.01", "--sigma", "0.02"], "at most 100000 a study"),
            (["--hops", "1000000000", "--limit-cycle"], "--hops 1000000000: must be a whole number in [1, 10000]"),
            (["--hops", "1000000000"], "--hops 1000000000: at most 10000"),
            (["--set", "m_b=1e300"], "m_b=1e+300 breaks the rule 3e-06 <= m_b <= 3e+06 kg"),
            # options a mode would ignore, repeated options, values that start with '-'
            (["--limit-cycle", "--sigma", "0.02"], "--limit-cycle does not use --sigma: drop it"),
            (["--limit-cycle", "--noise", "0.01", "0", "0"], "--limit-cycle does not use --noise"),
            (["--trials", "2", "--trials", "3"], "--trials is given 2 times: give it once"),
            (["--noise", "-0.01", "0", "0"], "--noise [-0.01, 0.0, 0.0]: up to 4 standard deviations >= 0"),
            (["--sigma", "1e300", "--trials", "2"], "rough terrain sigma=1e+300: must be a number of metres in [0, 1]"),
            (ROBUST + ["--csv", ""], "--csv '': give a file name"),
            (ROBUST + ["--scheduler", ""], "--scheduler '': give the scheduler's address"),
        ]),
        "basin": (basin.main, [
            (REF + ["--csv", str(fifo)], "is a named pipe (fifo), not a regular file"),
            (REF + ["--map", "0:0.05:1000000000", "--map-state", "ldot=0:0:1", "--disturbance", "UAN"],
             "COUNT 1000000000 is over 100000"),
            (REF + ["--map", "0:0.05:1000", "--map-state", "ldot=0:0.1:1000", "--disturbance", "UAN"],
             "1000000 cells, over the 100000 a map holds"),
            (REF + ["--max-hops", "1000000000"], "--max-hops 1000000000: at most 100000"),
            (REF + ["--set", "m_b=1e300"], "m_b=1e+300 breaks the rule"),
            (REF + ["--set", "g=1e300"], "g=1e+300 breaks the rule 9.81e-06 <= g <= 9.81e+06"),
            (REF + ["--csv", ""], "--csv '': give a file name"),
            (REF + ["--parquet", ""], "--parquet '': give a file name"),
            (REF + ["--parquet", str(tmp / "t.csv")], "the file name must end in .parquet"),
            (REF + ["--csv", str(tmp / "t.json")], "the file name must end in .csv"),
            (REF + ["--scheduler", ""], "--scheduler '': give the scheduler's address"),
            (REF + ["--map-state", "theta=0:0.01:2"], "--map-state 'theta=0:0.01:2' draws a basin map: give --map"),
            (REF + ["--map-out", "m"], "--map-out 'm' draws a basin map: give --map"),
            (REF + ["--map", "0:1e300:3", "--map-state", "ldot=0:0:1"], "every step height must be within +-5 m"),
            (REF + ["--resolution", "0.01", "--resolution", "0.02"], "--resolution is given 2 times"),
        ]),
        "fixedpoint": (fixedpoint.main, [
            (["--mjcf", ""], "model file '': give the path of an MJCF file"),
            (["--set", "m_b=1e300"], "m_b=1e+300 breaks the rule"),
            (["--set", "g=1e300"], "g=1e+300 breaks the rule"),
            (["--set", "K_s=1e12"], "K_s=1000000000000.0 breaks the rule 0.002 <= K_s <= 2e+09 N/m"),
            (["--set", "K_s=1e-300"], "K_s=1e-300 breaks the rule"),
            (["--set", "ds_quantum=1"], "ds_quantum <= ds_max"),
            (["--ds", "0.05", "--ds", "0.07"], "--ds is given 2 times: give it once"),
            (["--dx", "nan", "0.1", "0.1"], "state band [nan, 0.1, 0.1]: each entry must be a finite positive number"),
            (["--dx", "inf", "1", "1"], "state band [inf, 1.0, 1.0]: each entry must be a finite positive number"),
            (["--du", "nan"], "input band [nan]: each entry must be a finite positive number"),
            (["--ds", "-1e-3"], "Delta s=-0.001 m is outside [0, 0.2] m"),
        ]),
        "validate": (validate.main, [
            (["--set", "K_s=1e12"], "K_s=1000000000000.0 breaks the rule"),
        ]),
        "continuation": (continuation.main, [
            (["--png", str(tmp / "branch")], "--png '" + str(tmp / "branch") + "': the file name must end in .png"),
            (["--png", str(fifo_png)], "is a named pipe (fifo)"),
            (["--param", "K_s", "--range", "1000:1e300"], "--range 1000:1e+300: the end K_s = 1e+300: parameter K_s=1e+300 breaks the rule"),
            (["--param", "K_s", "--range", "1e12:1e13"], "--range 1e+12:1e+13: the end K_s = 1e+12"),
            (["--ds", "0.07"], "a branch in Delta s (--param ds, the default), whose --range sets Delta s, "
                               "does not use --ds"),
            (["--passive", "--param", "K_s"], "--passive (its own study of the open-loop gait) does not use --param"),
            (["--png", ""], "--png '': give a file name"),
            (["--set", "m_b=1e300"], "m_b=1e+300 breaks the rule"),
        ]),
        "design": (design.main, [
            (["--objective", "spectral-radius", "--objective", "basin"], "--objective is given 2 times"),
            (["--vary", "K_s:1000:1e300", "--verify", "none"], "--vary bounds: the corner K_s=1e+300 breaks a rule"),
            (["--set", "K_s=0.5", "--vary", "K_s:1e-300:1", "--verify", "none"], "--vary bounds: the corner K_s=1e-300 breaks a rule"),
            (["--popsize", "1000000000"], "--popsize 1000000000: a population of 3000000000"),
            (["--maxiter", "1000000", "--popsize", "1000"], "--popsize 1000: a population of 3000"),
            (["--maxiter", "1000000", "--popsize", "100"], "designs, over the 100000 a search scores"),
            (["--out", str(fifo)], "is a named pipe (fifo)"),
        ]),
        "render": (render.main, [   # all refused before any GL work or simulation
            (["--fps", "1e-300"], "--fps 1e-300: must be a number of frames a second in [1, 240]"),
            (["--fps", "1e9"], "--fps 1000000000.0: must be a number of frames a second"),
            (["--out", str(tmp / "r.xyz")], "the file name must end in .mp4 or .gif"),
            (["--hops", "100000"], "--hops 100000: at most 100"),
        ]),
    }


TOOLS = ["robust", "basin", "fixedpoint", "validate", "continuation", "design", "render"]


@pytest.mark.parametrize("tool", TOOLS)
def test_bad_inputs_of_each_tool_get_one_clear_line(tool, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    main, cases = _tables(tmp_path)[tool]
    for args, words in cases:
        assert call(main, args) == 2, args
        line = one_line(capsys)
        assert words in line, (args, line)
    assert (tmp_path / "fifo.csv").is_fifo() and (tmp_path / "fifo.png").is_fifo()   # never replaced
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fifo.csv", "fifo.png", "folder"]   # nothing written


def test_outputs_through_a_link_to_a_device_are_refused_and_the_link_kept(tmp_path, capsys):
    """The old code renamed the CSV's temporary file over its target (here the link; as
    root on /dev/null itself, the whole machine's /dev/null became a file)."""
    for main, args in [(robust.main, ROBUST + ["--csv"]), (robust.main, ROBUST + ["--png"]),
                       (basin.main, REF + ["--csv"]), (basin.main, REF + ["--out"]),
                       (design.main, ["--out"]), (render.main, ["--out"])]:
        link = _devnull_link(tmp_path, "out.png" if args[-1] == "--png" else "out.mp4" if main is render.main
                             else "out.csv")
        assert call(main, args + [str(link)]) == 2
        assert "is a character device, not a regular file" in one_line(capsys)
        assert link.is_symlink() and os.readlink(link) == os.devnull
        link.unlink()


def test_hard_links_are_one_file(tmp_path, capsys):
    """Two names of one file as --out and --csv: the old check compared resolved paths, so
    the CSV overwrote the store."""
    store = tmp_path / "runs.jsonl"
    store.write_text("")
    os.link(store, tmp_path / "table.csv")
    assert call(robust.main, ROBUST + ["--out", str(store), "--csv", str(tmp_path / "table.csv")]) == 2
    assert "is the same file as" in one_line(capsys)
    assert call(basin.main, REF + ["--out", str(store), "--csv", str(tmp_path / "table.csv")]) == 2
    assert "is the same file as --out" in one_line(capsys)


def test_same_file_check_uses_device_and_inode():
    from slom_mj.cli import CLIError, check_distinct
    import tempfile
    with tempfile.TemporaryDirectory() as d:
        a, b, c = (os.path.join(d, n) for n in "abc")
        open(a, "w").close()
        os.link(a, b)
        os.symlink(a, c)
        for pair in ((a, b), (a, c), (b, c)):
            with pytest.raises(CLIError, match="is the same file as"):
                check_distinct({"--x": pair[0], "--y": pair[1]})
        check_distinct({"--x": a, "--y": os.path.join(d, "new")})


def test_continuation_writes_the_name_given(tmp_path, capsys):
    """`--png NAME` without a suffix once wrote NAME.png; now it is refused, and a .png
    name is written exactly."""
    assert call(continuation.main, ["--png", str(tmp_path / "plain"), "--range", "0.04:0.06"]) == 2
    assert "must end in .png" in one_line(capsys)
    assert not list(tmp_path.iterdir())


def test_csv_to_standard_output_as_dash(tmp_path, capsys, monkeypatch):
    """`--csv -` writes the CSV to standard output (in place of the table) and no file named
    '-'; outputs that cannot stream refuse '-' in one line."""
    monkeypatch.chdir(tmp_path)
    small = REF + ["--controller", "lqr", "--disturbance", "UAN", "--resolution", "0.01", "--workers", "1"]
    for main, args, head in [(basin.main, small, "controller,disturbance,engine,design,height"),
                             (robust.main, ROBUST, "controller,engine,sigma,trials,survived")]:
        assert call(main, args + ["--csv", "-"]) == 0
        out = capsys.readouterr().out.splitlines()
        assert out[0].startswith(head) and len(out) == 2, out
        assert call(main, args + ["--csv", "-", "--json"]) == 2
        assert "--csv - and --json both write standard output" in one_line(capsys)
    for main, args in [(basin.main, small + ["--out", "-"]), (robust.main, ROBUST + ["--png", "-"]),
                       (design.main, ["--out", "-"]), (basin.main, small + ["--parquet", "-"])]:
        assert call(main, args) == 2
        assert "cannot go to standard output" in one_line(capsys)
    assert not list(tmp_path.iterdir())


def test_an_output_is_written_whole_or_not_at_all(tmp_path):
    """A write that fails midway (here an exception in the writer) leaves the old file as it
    was and no temporary file; a complete write replaces it with the mode open() gives."""
    from slom_mj.outputs import replacing
    from slom_mj.tables import write_csv
    target = tmp_path / "table.csv"
    write_csv([{"a": 1, "b": [1, 2]}], str(target))
    old = target.read_text()
    assert old.splitlines() == ["a,b", '1,"[1, 2]"']

    class Boom(Exception):
        pass
    with pytest.raises(Boom):
        with replacing(str(target)) as fh:
            fh.write("half a table")
            raise Boom
    assert target.read_text() == old and sorted(p.name for p in tmp_path.iterdir()) == ["table.csv"]
    with replacing(str(target)) as fh:
        fh.write("new\n")
    assert target.read_text() == "new\n"
    assert oct(target.stat().st_mode & 0o777) == oct(0o666 & ~_umask())


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


# --- silent wrong results -------------------------------------------------------------------

MAP = REF + ["--controller", "lqr", "--disturbance", "UAN", "--map-state", "ldot=0:0:1", "--workers", "1",
             "--json"]


def test_map_cells_carry_the_criterion_verdict(tmp_path, capsys):
    """At 0.044 m the LQR converges with its input clipped: under no-saturation the run
    does not survive, and the map's cell (and its count) said converged."""
    assert call(basin.main, MAP + ["--criterion", "no-saturation", "--map", "0.044:0.044:1",
                                   "--map-out", str(tmp_path / "m")]) == 0
    out = json.loads(capsys.readouterr().out)
    cell = json.loads((tmp_path / "m.json").read_text())["grid"][0][0]
    assert out["survived"] == 0 and not cell["survived"] and cell["status"] == "outside the limits"


def test_map_cells_of_survive_count_the_survivors(tmp_path, capsys):
    """Digital inputs circle the fixed point: under survive a run standing after max_hops
    survives, and the map drew it as failed."""
    assert call(basin.main, MAP + ["--criterion", "survive", "--set", "ds_quantum=0.001", "--max-hops", "30",
                                   "--map", "0.01:0.01:1", "--map-out", str(tmp_path / "m")]) == 0
    out = json.loads(capsys.readouterr().out)
    cell = json.loads((tmp_path / "m.json").read_text())["grid"][0][0]
    assert out["survived"] == 1 and cell["survived"] and cell["status"] in ("survived", "converged")


@pytest.mark.parametrize("repeat", [["--sigma", "0.02", "--sigma", "0.02"],
                                    ["--sigma", "0.02", "--controller", "lqr", "--controller", "lqr"]])
def test_repeated_settings_are_counted_once(repeat, capsys):
    """The same 3 seeded trials, named twice, were counted as 6 (too narrow an interval)."""
    args = ["--trials", "3", "--hops", "5", "--workers", "1", "--json"] + repeat
    assert call(robust.main, args) == 0
    rows = json.loads(capsys.readouterr().out)["rows"]
    assert len(rows) == 1 and rows[0]["trials"] == 3


def test_design_best_lies_within_its_bounds(capsys):
    """The nominal d = 0.1 (outside d:0:0.05) was scored first and reported as the best; a
    base outside the bounds is now refused (its clamped start was reported as the nominal),
    and with the base inside them the best stays inside."""
    args = ["--objective", "spectral-radius", "--maxiter", "1", "--popsize", "2", "--verify", "none",
            "--workers", "1", "--json"]
    assert call(design.main, args + ["--vary", "d:0.0:0.05"]) == 2
    assert "the base hopper's d = 0.1 lies outside 0:0.05" in capsys.readouterr().err
    assert call(design.main, args + ["--set", "d=0.02", "--vary", "d:0.0:0.05"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert 0.0 <= out["best"]["values"]["d"] <= 0.05
    assert out["nominal"]["values"]["d"] == 0.02


def test_render_runs_the_plant_with_its_friction():
    """mu = 0.5: every landing needs |P_x / P_y| = 1.06, so the plant's foot slides at every
    hop (1.8 mm a stride); the render's closed loop once ran on the no-slip map and drew a
    foot that never moved.  The drawn trajectory follows the sliding foot."""
    result, _ = render.simulate(3, "lqr", "UAN", 0.0, Params(mu=0.5))
    assert result.hops == 3 and np.all((np.abs(result.slip) > 1e-3) & (np.abs(result.slip) < 3e-3))
    traj, *_ = render._sequence(result)
    assert traj.t[-1] > 0
    open_loop, _ = render.simulate(2, None, "UAN", 0.0, Params(mu=0.5))
    assert open_loop.strides[0].ok and open_loop.strides[0].slide_time > 0


def test_a_basin_of_zero_says_when_no_gait_exists():
    """mu = 0.01: the foot slides so far at every landing that the undisturbed hop from the
    no-slip design's setpoint tumbles within three hops (and the plant has no fixed point of
    its own), so no step survives, and the basin of 0 says so, with the hopper's friction."""
    from slom_mj.basin.search import explain, search
    settings = SweepSettings(resolution=0.04, params=(("mu", 0.01),))
    row = search([("lqr", "UAN", "reference")], settings)[0]
    row["thesis"] = 0.043
    assert row["height"] == 0 and "tumbled" in row["no_gait"]
    why = explain(row, settings)
    assert why.startswith("no gait at these parameters") and "mu = 0.01" in why


STORE_ARGS = REF + ["--controller", "lqr", "--disturbance", "UAN", "--resolution", "0.01", "--json",
                    "--workers", "1"]


def test_store_refuses_two_lines_for_one_run_that_disagree(tmp_path, capsys):
    out = tmp_path / "runs.jsonl"
    assert call(basin.main, STORE_ARGS + ["--out", str(out)]) == 0
    capsys.readouterr()
    lines = out.read_text().splitlines()
    rec = json.loads(lines[1])
    from slom_mj.basin.store import SUM, _digest

    def signed(r):    # as the tools write it: with the checksum of its content
        body = {k: v for k, v in r.items() if k != SUM}
        return {**body, SUM: _digest(body)}
    same = signed(dict(rec, wall_s=rec["wall_s"] + 1.0))            # a repeat: harmless
    flipped = signed(dict(rec, survived=not rec["survived"]))      # another outcome for one run
    out.write_text("\n".join(lines + [json.dumps(same)]) + "\n")
    assert call(basin.main, STORE_ARGS + ["--out", str(out)]) == 0
    capsys.readouterr()
    before = "\n".join(lines + [json.dumps(same), json.dumps(flipped)]) + "\n"
    out.write_text(before)
    assert call(basin.main, STORE_ARGS + ["--out", str(out)]) == 2
    assert "record one run with different outcomes (survived" in one_line(capsys)
    assert out.read_text() == before                        # left as it was


def test_run_checks_its_numbers():
    from slom_mj.closed_loop import run
    from slom_mj.controllers import build, design_model
    plant, rmap = design_model("reference")
    c = build("lqr", "reference")
    for kw, words in [(dict(tol=math.nan), "tol=nan"), (dict(tol=-1.0), "tol=-1.0"), (dict(tol=math.inf), "tol=inf"),
                      (dict(max_hops=0), "max_hops=0"), (dict(max_hops=-5), "max_hops=-5"),
                      (dict(max_hops=2.5), "max_hops=2.5"), (dict(max_hops=10**9), "max_hops=1000000000")]:
        with pytest.raises(ValueError, match=words):
            run(rmap, c, plant.x_bar, **kw)


def test_render_checks_its_frame_rate():
    for bad in (-5, 0, math.nan, 1e-300, 1e9):
        with pytest.raises(ValueError, match="fps"):
            render.render(None, fps=bad)


# --- hangs ------------------------------------------------------------------------------------

ENGINES4 = ["reference", "reference-scipy", "mujoco", "mujoco-contact"]


@pytest.mark.parametrize("engine", ENGINES4)
def test_states_beyond_the_bounds_are_refused_by_name(engine):
    """A stride from ldot = 1e300 once hung the compiled integrator (and overflowed MuJoCo's
    impact): every engine refuses a start past the stated bounds, naming the field."""
    from slom_mj.engines import make_engine
    from slom_mj.stride import Inputs, State, StateError
    e = make_engine(engine)
    for field, value, words in [("ldot", 1e300, "|ldot| must be at most 100 m/s"),
                                ("thetadot", -1e4, "|thetadot| must be at most 1000 rad/s"),
                                ("w_r", 1e300, "|w_r| must be at most 100000 rad/s"),
                                ("x_foot", 1e7, "|x_foot| must be at most 1e+06 m"),
                                ("y_ground", -1e300, "|y_ground| must be at most 1000 m")]:
        state = dict(theta=1.4, ldot=-1.3, thetadot=0.6)
        state[field] = value
        with pytest.raises(StateError, match=f"state {field}=.*" + words.replace("|", r"\|").replace("+", r"\+")):
            e.stride(State(**state), Inputs(0.05))
    with pytest.raises(StateError, match=r"landing_height=1e\+300 m: \|landing_height\| must be at most"):
        e.stride(State(1.4, -1.3, 0.6), Inputs(0.05), landing_height=1e300)
    if engine != "reference-scipy":
        with pytest.raises(StateError, match=r"flight state y_b'=1e\+300 m/s"):
            e.drop([0.0, 1.0, e.params.L_to - 0.05, 1.6], [0.0, 1e300, 0.0, 0.0])


@pytest.mark.parametrize("engine", ENGINES4)
def test_states_at_the_bounds_end_as_results(engine):
    """Inside the bounds but far from any hop: each stride ends at once as a result (a
    flight too long to integrate, a foot driven into the ground), never a hang or a raise."""
    from slom_mj.engines import make_engine
    from slom_mj.stride import FAILURES, Inputs, State
    e = make_engine(engine)
    for state in (State(1.6, 100.0, 0.0), State(1.6, 1.0, -1000.0), State(1.6, -100.0, 1000.0)):
        r = e.stride(state, Inputs(0.05))
        assert r.status in ("no_progress", "takeoff_into_ground", "no_flight"), (state, r.reason)
        assert r.reason.startswith(FAILURES[r.status])
    r = e.stride(State(1.6, 100.0, 0.0), Inputs(0.05))
    assert r.status == "no_progress" and "the flight would last 18.5 s, beyond the 10 s integrated" in r.reason


def test_gravity_too_weak_for_a_flight_ends_as_no_progress():
    from slom_mj.engines import make_engine
    from slom_mj.stride import Inputs, State
    with pytest.raises(ValueError, match="rtol=1e-300: must be at least"):
        make_engine("reference", rtol=1e-300)
    with pytest.raises(ParameterError, match="g=9.81e-07 breaks the rule"):
        Params(g=9.81e-7)
    for engine in ENGINES4:
        r = make_engine(engine, Params(g=9.81e-6)).stride(State(1.4, 0.5, 0.1), Inputs(0.05))
        assert r.status == "no_progress" and "beyond the 10 s integrated" in r.reason, (engine, r.reason)


def test_the_scipy_path_stops_after_its_evaluation_limit(monkeypatch):
    """solve_ivp has no step limit of its own: the readable path counts the evaluations of
    the equations of motion and ends as no_progress past MAX_EVALUATIONS (here lowered, so
    that a normal stride reaches it) instead of running on; under it, the stride is as
    before."""
    from slom_mj.reference import solver
    from slom_mj.engines import make_engine
    from slom_mj.stride import Inputs, State
    e = make_engine("reference-scipy")
    ok = e.stride(State(1.4, 2.9, 0.15), Inputs(0.05))
    assert ok.ok
    monkeypatch.setattr(solver, "MAX_EVALUATIONS", 50)
    r = e.stride(State(1.4, 2.9, 0.15), Inputs(0.05))
    assert r.status == "no_progress" and "took 50 evaluations of the equations of motion" in r.reason, r.reason
    assert r.reason.split("(")[1].startswith("in ")


def test_the_integrator_stops_where_it_makes_no_progress():
    """The compiled DOP853 ends when its step falls below the smallest step or stops being
    a number (before, a nan step size never ended its loop, without the GIL): the stride
    fails as no_progress.  The engine refuses such settings; here they are forced past
    its checks."""
    from slom_mj.lagrangian import P_K_S
    from slom_mj.reference import ReferenceEngine
    from slom_mj.stride import Inputs, State
    tight = ReferenceEngine()
    tight.rtol = tight.atol = 1e-300          # no step meets it
    broken = ReferenceEngine()
    broken._compiled.P = broken._compiled.P.copy()
    broken._compiled.P[P_K_S] = np.nan                 # the stance's derivatives not a number
    for engine in (tight, broken):
        r = engine.stride(State(1.4, 2.9, 0.15), Inputs(0.05))
        assert r.status == "no_progress" and "its step fell below the smallest step" in r.reason, r.reason


# --- size, workers, streams -------------------------------------------------------------------

def test_workers_beyond_the_cores_are_capped_unless_forced(capsys):
    from slom_mj.cli import workers_from
    cores = os.cpu_count() or 1
    assert workers_from(Namespace(workers=cores + 46, workers_force=False), "tool") == cores
    assert f"is more than the {cores} cores" in one_line(capsys)
    assert workers_from(Namespace(workers=cores + 3, workers_force=True), "tool") == cores + 3
    # forced, still at most 16 a core (100000 once forked past 2,000 processes, silent for a minute)
    from slom_mj.cli import CLIError, WORKERS_PER_CORE_MAX
    assert workers_from(Namespace(workers=WORKERS_PER_CORE_MAX * cores, workers_force=True), "tool") == 16 * cores
    with pytest.raises(CLIError, match=f"--workers 100000: at most {WORKERS_PER_CORE_MAX} per core"):
        workers_from(Namespace(workers=100000, workers_force=True), "tool")
    assert workers_from(Namespace(workers=None, workers_force=False), "tool") == cores
    assert capsys.readouterr().err == ""


def _py(args, **kw):
    env = dict(os.environ, **kw.pop("env", {}))
    return subprocess.run([sys.executable, "-m", *args], capture_output=True, text=True, timeout=300,
                          env=env, **kw)


@pytest.mark.parametrize("tool", ["fixedpoint", "robust"])
def test_unusable_mujoco_gl_is_one_line(tool):
    args = {"fixedpoint": ["slom_mj.fixedpoint", "--engine", "mujoco"],
            "robust": ["slom_mj.robust", "--engine", "mujoco", "--trials", "1", "--hops", "1",
                       "--sigma", "0.005", "--workers", "1"]}[tool]
    r = _py(args, env={"MUJOCO_GL": "bogus"})
    err = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(err) == 1 and "MUJOCO_GL" in err[0] and "set MUJOCO_GL to egl" in err[0], err


def test_closed_or_full_standard_output_is_one_line():
    cmd = [sys.executable, "-m", "slom_mj.fixedpoint"]
    closed = subprocess.run(" ".join(cmd) + " >&-", shell=True, capture_output=True, text=True, timeout=300)
    assert closed.returncode == 2 and closed.stderr.strip().splitlines() == [
        "python -m slom_mj.fixedpoint: error: standard output is closed: the results would be lost "
        "(give it a file or a pipe)"]
    if os.path.exists("/dev/full"):
        with open("/dev/full", "w") as full:
            r = subprocess.run(cmd, stdout=full, stderr=subprocess.PIPE, text=True, timeout=300)
        err = r.stderr.strip().splitlines()
        assert r.returncode == 2 and len(err) == 1 and "cannot write standard output" in err[0], err
        with open("/dev/full", "w") as full:     # --version's line lost: said, not exit 0
            r = subprocess.run(cmd + ["--version"], stdout=full, stderr=subprocess.PIPE, text=True, timeout=300)
        assert r.returncode == 2 and "cannot write standard output" in r.stderr, r.stderr
        # a table printed inside the tool's own error handling (basin's) is named as standard output
        # too, not as a bare "No space left on device"
        with open("/dev/full", "w") as full:
            r = subprocess.run([sys.executable, "-m", "slom_mj.basin", "--engine", "reference", "--controller",
                                "lqr", "--disturbance", "UAN", "--resolution", "0.02", "--workers", "1"],
                               stdout=full, stderr=subprocess.PIPE, text=True, timeout=300)
        err = [line for line in r.stderr.splitlines() if "error" in line]
        assert r.returncode == 2 and err == ["python -m slom_mj.basin: error: cannot write standard output "
                                             "(No space left on device)"], r.stderr


def test_small_inputs_of_the_third_round_are_read_as_meant(tmp_path):
    """A Decimal is a number of the hopper (numbers.Real leaves it out); HopperEnv's inputs as a
    string, once read letter by letter, are refused naming the rule; a basin store named as
    another format is refused before any run."""
    from decimal import Decimal
    assert Params(K_s=Decimal("2500")).K_s == 2500.0
    with pytest.raises(ParameterError, match=r"mu=nan: must be finite \(or inf\)"):
        Params(mu=math.nan)
    from slom_mj.stride import State, StateError, check_stride
    from slom_mj.stride import Inputs
    with pytest.raises(StateError, match=r"foot_vx=10000000000.0 m/s: \|foot_vx\| must be at most 100 m/s"):
        check_stride(Params(), State(1.4, 2.9, 0.15, foot_vx=1e10), Inputs(0.05), 0.0)
    from slom_mj.engines import make_engine
    assert make_engine("mujoco-contact", stance_timestep=Decimal("0.000125")).dev.stance_dt == 1.25e-4
    with pytest.raises(InputError, match="K_s=inf: must be finite"):
        Params(K_s=Decimal("Infinity"))
    pytest.importorskip("gymnasium")
    from slom_mj.envs import HopperEnv
    with pytest.raises(InputError, match=r"HopperEnv inputs='ds': give a tuple of one or two input names"):
        HopperEnv(inputs="ds")
    r = _py(["slom_mj.basin", "--engine", "reference", "--controller", "lqr", "--disturbance", "UAN",
             "--out", str(tmp_path / "runs.csv")])
    assert r.returncode == 2 and r.stderr.strip().splitlines() == [
        f"python -m slom_mj.basin: error: --out {str(tmp_path / 'runs.csv')!r}: the store is JSON lines (one "
        "record a run), not CSV; name it FILE.jsonl (--json prints the table itself as JSON)"]
    assert not (tmp_path / "runs.csv").exists()


def test_view_without_a_display_raises(monkeypatch):
    """`view()` once ended the interpreter (a notebook's kernel) where no window opens."""
    from slom_mj import view
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(view.DisplayError, match="no display for the viewer"):
        view.view(None)
    monkeypatch.setenv("DISPLAY", ":987")          # a display nobody serves
    with pytest.raises(view.DisplayError, match="no window opens on the display ':987'"):
        view.check_display()


def test_an_internal_value_error_is_a_traceback_not_a_user_error(monkeypatch):
    """Only the project's own errors are the user's: a ValueError from inside (a numpy
    shape mismatch, a bug) goes through a tool as its traceback, not as "error: ..."."""
    from slom_mj import cli
    from slom_mj.errors import InputError

    def broken(*args, **kwargs):
        return np.zeros(3) @ np.zeros(4)          # ValueError: matmul shapes
    monkeypatch.setattr(fixedpoint, "report", broken)
    with pytest.raises(ValueError, match="matmul"):
        fixedpoint.main(["--engine", "reference"])
    with pytest.raises(SystemExit) as exc, cli.user_errors("tool"):
        raise InputError("x=1: must be 2")
    assert exc.value.code == 2
    for kind in ("ParameterError", "StateError", "TerrainError", "BandError", "SettingsError"):
        assert issubclass(_find(kind), InputError), kind


def _find(kind):
    import importlib
    for mod in ("slom_mj.params", "slom_mj.stride", "slom_mj.terrain", "slom_mj.analysis", "slom_mj.linearization",
                "slom_mj.basin.runs"):
        cls = getattr(importlib.import_module(mod), kind, None)
        if cls is not None:
            return cls
    raise AssertionError(kind)


@pytest.mark.parametrize("tool", ["basin", "fixedpoint", "robust", "validate", "continuation", "design",
                                  "figures", "report", "render", "view"])
def test_every_tool_says_its_version(tool, capsys):
    import importlib
    from slom_mj import __version__
    mod = importlib.import_module({"basin": "slom_mj.basin.cli", "robust": "slom_mj.robust.__main__",
                                   "continuation": "slom_mj.continuation.__main__",
                                   "design": "slom_mj.design.__main__", "report": "slom_mj.report.build"}
                                  .get(tool, f"slom_mj.{tool}"))
    assert call(mod.main, ["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"python -m slom_mj.{tool} (slom_mj {__version__})"


@pytest.mark.parametrize("tool", ["basin", "fixedpoint", "robust", "validate", "continuation", "design",
                                  "figures", "report", "render", "view"])
def test_every_tool_has_help_for_every_option(tool, capsys):
    """--help works and every option says what it does (argparse prints an option with no
    help as its name alone); the tools that take --controller list the registered names,
    and --list-controllers describes them."""
    import argparse
    import importlib
    from slom_mj.controllers import REGISTRY
    mod = importlib.import_module({"basin": "slom_mj.basin.cli", "robust": "slom_mj.robust.__main__",
                                   "continuation": "slom_mj.continuation.__main__",
                                   "design": "slom_mj.design.__main__", "report": "slom_mj.report.build"}
                                  .get(tool, f"slom_mj.{tool}"))
    assert call(mod.main, ["--help"]) == 0
    captured = []
    real = argparse.ArgumentParser.parse_args

    def spy(self, *a, **k):
        captured.append(self)
        return real(self, *a, **k)
    argparse.ArgumentParser.parse_args = spy
    try:
        call(mod.main, ["--help"])
    finally:
        argparse.ArgumentParser.parse_args = real
    parser = captured[0]
    silent = [a.option_strings[0] for a in parser._actions if a.option_strings and not a.help]
    assert not silent, f"{tool}: options without help: {silent}"
    controller = [a for a in parser._actions if "--controller" in a.option_strings]
    if controller:
        assert all(name in controller[0].help for name in REGISTRY)
        capsys.readouterr()
        assert call(mod.main, ["--list-controllers"]) == 0
        listed = capsys.readouterr().out.splitlines()
        assert [line.split()[0] for line in listed] == list(REGISTRY)


def _library_cases():
    """(call, fragment of the InputError's message): bad arguments to the library that once
    raised a Python error from inside (AttributeError, TypeError), were accepted (a wrong
    answer) or named a symptom."""
    from slom_mj import closed_loop, to_dataframe, video
    from slom_mj.analysis import fixed_point, nominal_fixed_point
    from slom_mj.linearization import fixed_point_sweep, linearize
    from slom_mj.controllers import build
    from slom_mj.engines import make_engine
    from slom_mj.params import parse_set
    from slom_mj.stride import Inputs, State
    from slom_mj.terrain import RoughTerrain, make_terrain
    from slom_mj.reference import ReferenceEngine
    R, FP = nominal_fixed_point("reference")
    x = State(1.39925, 2.91929, 0.14549)
    return [
        (lambda: parse_set([None]), "--set None: expected a 'NAME=VALUE' string"),
        (lambda: parse_set("K_s=1"), "expected a list of 'NAME=VALUE' strings, not one string"),
        (lambda: make_engine("reference", params="x"), "params='x': must be a Params"),
        (lambda: make_engine("mujoco", timestep="0.001"), "timestep='0.001' s: must be a number of seconds in"),
        (lambda: make_engine("mujoco", timestep=1e300), "timestep=1e+300 s: must be a number of seconds in [1e-05, 0.002]"),
        (lambda: make_engine("reference").stride(x, None), "inputs=None: must be an Inputs"),
        (lambda: make_engine("reference").stride(x, 0.05), "inputs=0.05: must be an Inputs"),
        (lambda: make_engine("reference").stride((1.4, 2.9, 0.1), Inputs(0.05)), "must be a State"),
        (lambda: nominal_fixed_point("reference", params="x"), "params='x': must be a Params"),
        (lambda: nominal_fixed_point("reference", ds=math.nan), "Delta s=nan: must be a finite number"),
        (lambda: nominal_fixed_point("reference", ds=1e300), "Delta s=1e+300 m is outside [0, 0.2] m"),
        (lambda: nominal_fixed_point("reference", x0=[math.nan] * 3), "x0=[nan, nan, nan]: every entry must be"),
        (lambda: nominal_fixed_point("reference", x0=[1.4]), "x0 of length 1: expected 3 numbers"),
        (lambda: fixed_point_sweep("reference", 0.05), "ds_values=0.05: give a list of Delta s values"),
        (lambda: fixed_point(R, [0.05], tol=math.nan), "fixed_point tol=nan: must be a number in [1e-15, 1)"),
        (lambda: fixed_point(R, [0.05], tol=0), "fixed_point tol=0: must be a number in [1e-15, 1)"),
        (lambda: fixed_point(R, [math.nan]), "u=[nan]: every entry must be a finite number"),
        (lambda: fixed_point(R, [0.05], tol=1e-320), "fixed_point tol=1e-320: must be a number in [1e-15, 1)"),
        (lambda: fixed_point(R, "0.05"), "u='0.05': expected 1 number"),
        (lambda: make_engine("reference", timestep=1e-3), "the reference engine takes rtol, atol, method"),
        (lambda: make_engine("mujoco", stance="contact"), "make_engine('mujoco', stance=...): the mujoco engine takes"),
        (lambda: make_engine("reference", natural_takeoff="no"), "natural_takeoff='no': must be True or False"),
        (lambda: make_engine("reference").stride(x, Inputs(0.05), 0.0, "no"), "stride trajectory='no': must be True"),
        (lambda: make_engine("reference").stride(x, Inputs(0.05, True)), "tau=True: must be a finite number"),
        (lambda: make_engine("reference").drop([0, 1, 0.6, 1.4], [0] * 4, math.nan), "landing_height=nan: must be a finite"),
        (lambda: make_engine("reference").drop("abcd", [0] * 4), "flight state q='abcd': expected 4 numbers"),
        (lambda: State.from_vector([1.4, 2.9, 0.1, 3.0], w_r=5.0), "the vector's fourth entry is w_r; give it once"),
        (lambda: nominal_fixed_point(None), "engine=None: must be an engine or an engine's name"),
        (lambda: nominal_fixed_point("reference", inputs=None), "inputs None: give a tuple of input names"),
        (lambda: fixed_point_sweep("reference", None), "ds_values=None: give a list of Delta s values"),
        (lambda: fixed_point_sweep("reference", {0.05: 1}), "ds_values={0.05: 1}: give a list of Delta s values"),
        (lambda: linearize(R, FP.x, FP.u, dx={}), "state band {}: expected 3 numbers"),
        (lambda: closed_loop.run(R, [[3.0, 0.0, 1.5]], "x"), "x_bar='x': expected 3 or 4 numbers"),
        (lambda: closed_loop.run(R, build("lqr"), FP.x, until_converged="no"), "run until_converged='no': must be True"),
        (lambda: params_from_model(123), "params_from_model path=123: must be the path of an MJCF file"),
        (lambda: fixed_point(R, None), "u=None: expected 1 number"),
        (lambda: linearize(R, None, FP.u), "x=None: expected 3 numbers"),
        (lambda: make_engine("reference").drop(None, [0] * 4), "flight state q=None: expected 4 numbers"),
        (lambda: params_from_model(None, strict="no"), "params_from_model strict='no': must be True or False"),
        (lambda: make_terrain("rough", sigma=0.01, max_step=True), "max_step=True: must be a number of metres > 0"),
        (lambda: linearize(R, [1.4, 2.9], FP.u), "x of length 2: expected 3 numbers"),
        (lambda: linearize(R, [math.nan] * 3, FP.u), "x=[nan, nan, nan]: every entry must be"),
        (lambda: linearize(R, FP.x, FP.u, dx=[math.nan] * 3), "each entry must be a finite positive number"),
        (lambda: closed_loop.run(R, build("lqr"), FP.x, terrain="UAN"), "terrain='UAN': must be a Terrain"),
        (lambda: closed_loop.run(R, None, FP.x), "controller=None: must be a controller"),
        (lambda: closed_loop.run(R, np.eye(3), FP.x), "gain matrix of shape (3, 3): expected (1, 3) finite"),
        (lambda: closed_loop.run(R, [[1.0, math.nan, 0.0]], FP.x), "gain matrix of shape (1, 3): expected (1, 3) finite"),
        (lambda: closed_loop.run(R, [["a", 1, 2]], FP.x), "a gain matrix must hold numbers"),
        (lambda: closed_loop.run(R, "lqr", FP.x), "or a gain matrix K of shape (inputs, states)"),
        (lambda: closed_loop.run(R, [[3.0, -0.05, 1.5]], FP.x + [1e-3, 0, 0]),
         "not a fixed point of the map at u_bar=[0.05]: max|P(x_bar, u_bar) - x_bar| = "),
        (lambda: closed_loop.run(R, [[3.0, -0.05, 1.5]], [1.4, 0.5, 0.1]), "(the stride from it fails: foot_hit_ground)"),
        (lambda: closed_loop.open_loop(R, FP.x, [0.05], hops=1.5), "hops=1.5: must be a whole number"),
        (lambda: closed_loop.open_loop(R, FP.x, [0.05], hops=-1), "hops=-1: must be a whole number"),
        (lambda: build("lqr", params="x"), "params='x': must be a Params"),
        (lambda: to_dataframe(None), "rows=None: expected a list of dicts"),
        (lambda: to_dataframe([1, 2]), "rows=[1, 2]: expected a list of dicts"),
        (lambda: video.write_video("never.mp4", []), "no frames to write"),
        (lambda: video.show(None), "show: frames=None: expected a list or array of images"),
        (lambda: video.show([]), "show: no frames to show"),
        (lambda: params_from_model(None, base=3), "base=3: must be a Params"),
        (lambda: params_from_model(None, base="<mujoco/>"), "base='<mujoco/>': must be a Params"),
        (lambda: params_from_model(None, base={"K_s": 1}), "base={'K_s': 1}: must be a Params"),
        (lambda: ReferenceEngine(method="bogus"), "method='bogus': choose one of solve_ivp's methods"),
        (lambda: State(True, 2.9, 0.1), "state theta=True: must be a finite number"),
        (lambda: State.from_vector(None), "state vector None: expected 3 or 4 numbers"),
        (lambda: make_terrain("rough", sigma=1e300), "rough terrain sigma=1e+300: must be a number of metres in [0, 1]"),
        (lambda: Params(g=np.int64(0)), "g=np.int64(0) breaks the rule g > 0"),
        (lambda: Params(m_b=np.float32("inf")), "m_b=np.float32(inf): must be finite"),
        (lambda: Params(ds_quantum=1e-320), "ds_quantum=1e-320 breaks the rule ds_quantum = 0 or ds_quantum >= 1e-09"),
        (lambda: Params(tau_quantum=1e-12), "tau_quantum=1e-12 breaks the rule tau_quantum = 0 or"),
        (lambda: RoughTerrain(0.01).heights(10 ** 9), "heights(n=1000000000): n must be a whole number in [0, 10000000]"),
    ]


def test_bad_library_arguments_are_named():
    from slom_mj.errors import InputError
    for call_, words in _library_cases():
        with pytest.raises(InputError) as exc:
            call_()
        assert words in str(exc.value), (words, str(exc.value))
    assert Params(K_s=np.int64(2000)).K_s == 2000.0      # numpy numbers are numbers
    from slom_mj.engines import make_engine
    assert make_engine("reference", rtol=np.float32(1e-8)).rtol == np.float32(1e-8)   # refused before
    from slom_mj.terrain import RoughTerrain
    assert RoughTerrain(0.01, seed=np.int64(3)) == RoughTerrain(0.01, seed=3)    # numpy's integers too


def test_second_red_team_findings(tmp_path, capsys):
    """What the second red-team pass found: each a clear line or error now."""
    from slom_mj import warm
    from slom_mj.errors import InputError
    from slom_mj.outputs import json_text, replacing
    from slom_mj.report import build as report
    assert call(render.main, ["--gif", "--out", str(tmp_path / "x.mp4")]) == 2
    assert "--out" in one_line(capsys) and not list(tmp_path.iterdir())
    assert call(design.main, ["--seed", "-1", "--verify", "none"]) == 2
    assert "--seed -1: must be a whole number in [0, 2**32 - 1]" in one_line(capsys)
    for engines, words in (("reference,reference", "name each engine once"),
                           ("reference,", "choose from reference")):
        assert call(report.main, ["--quick", "--engines", engines, "--out", str(tmp_path / "r")]) == 2
        assert words in one_line(capsys)
    assert call(warm.main, ["--bogus"]) == 2
    assert "unrecognized arguments: --bogus" in one_line(capsys)
    for args, words in (((str(tmp_path / "no" / "x.txt"),), "does not exist"), (("",), "give a file name"),
                        ((str(tmp_path / "r.txt"), "r"), "mode='r'")):
        with pytest.raises(InputError, match=words):
            with replacing(*args) as fh:
                fh.write("x")
    loop = []
    loop.append(loop)
    with pytest.raises(InputError, match="contains itself"):
        json_text(loop)
    assert not list(tmp_path.iterdir())


def test_a_tools_quick_exit_keeps_its_output_its_exit_handlers_and_its_status(tmp_path):
    """`program.exit_program` skips the interpreter's teardown, not the exit: what is still
    buffered on standard output and error is written, the exit handlers run (a temporary
    folder's clean-up among them), the status is the tool's; with a second thread still
    running it exits as the interpreter does, after the thread."""
    code = (
        "import atexit, sys, tempfile, threading, time\n"
        "from slom_mj.program import exit_program\n"
        "tmp = tempfile.TemporaryDirectory(dir=sys.argv[1])\n"
        "atexit.register(lambda: print('handler ran', file=sys.stderr))\n"
        "if sys.argv[2] == 'thread':\n"
        "    threading.Thread(target=lambda: (time.sleep(0.2), print('thread done'))).start()\n"
        "print('x' * 100000, end='')\n"
        "exit_program(3)\n")
    for mode in ("alone", "thread"):
        r = subprocess.run([sys.executable, "-c", code, str(tmp_path), mode], capture_output=True, text=True,
                           timeout=60)
        assert r.returncode == 3, r.stderr
        assert r.stdout.startswith("x" * 100000) and r.stderr.strip() == "handler ran"
        assert r.stdout.endswith("thread done\n") == (mode == "thread")
        assert list(tmp_path.iterdir()) == []       # TemporaryDirectory's clean-up ran
    # a tool run as `python -m` ends through it: its JSON whole, its status 0
    r = subprocess.run([sys.executable, "-m", "slom_mj.fixedpoint", "--engine", "reference", "--json"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and json.loads(r.stdout)["engine"] == "reference", r.stderr


@pytest.mark.parametrize("tool", ("report", "figures"))
def test_a_folder_output_named_dash_is_refused(tool, tmp_path, monkeypatch, capsys):
    """--out - names standard output for a file tool; the report and the figures write a
    folder of files, so '-' is refused in one line (before, a folder named '-' was made)."""
    import importlib
    main = importlib.import_module(f"slom_mj.{tool}").main
    monkeypatch.chdir(tmp_path)
    assert call(main, ["--out", "-"]) == 2
    assert "'-' (standard output) cannot hold it" in one_line(capsys)
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("tool", ("slom_mj.basin.cli", "slom_mj.robust.__main__"))
def test_workers_beside_a_scheduler_are_refused_not_dropped(tool, capsys):
    """Under --scheduler the cluster's workers run the jobs: a --workers beside it was
    dropped without a word (robust even warned about the local cores); now one line."""
    import importlib
    main = importlib.import_module(tool).main
    assert call(main, ["--scheduler", "tcp://127.0.0.1:1", "--workers", "4"]) == 2
    assert "--workers 4: with --scheduler the cluster's workers run the jobs" in one_line(capsys)


def test_a_model_file_or_include_that_is_not_a_file_is_named(tmp_path):
    """A folder, a fifo or a device as the model file, or named by its <include>: one line
    naming what it is (before: "does not exist", "Empty file", or a parser blocked on the
    fifo until Ctrl-C)."""
    from slom_mj.mujoco_engine.mjcf import ModelError, load_spec
    from slom_mj.models import __file__ as models_init
    from pathlib import Path
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    scene = (Path(models_init).parent / "scene.xml").read_text()
    for target, kind in ((tmp_path, "is a folder"), (fifo, "is a fifo"), (Path("/dev/null"), "is a device")):
        with pytest.raises(ModelError, match=f"'{target}' {kind}, not an MJCF file"):
            load_spec(target)
        included = tmp_path / "scene.xml"
        included.write_text(scene.replace('file="slom.xml"', f'file="{target}"'))
        with pytest.raises(ModelError, match=f"its <include file='{target}'>: model file '{target}' {kind}"):
            load_spec(included)


def test_a_mujoco_gl_that_mujoco_refuses_is_a_render_error_in_the_library():
    """render.render with MUJOCO_GL=bogus: MuJoCo's own import refuses it with a RuntimeError;
    the library says so as a RenderError that names what to set."""
    code = ("from slom_mj import nominal_fixed_point, render\n"
            "rm, fp = nominal_fixed_point('reference')\n"
            "try:\n    render.render([rm.stride(fp.x, fp.u, trajectory=True)], 64, 48)\n"
            "except render.RenderError as exc:\n    print('RenderError:', exc)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                       env=dict(os.environ, MUJOCO_GL="bogus"))
    assert r.stdout.startswith("RenderError: invalid value for environment variable MUJOCO_GL: bogus: set "
                               "MUJOCO_GL to egl or osmesa"), (r.stdout, r.stderr)


@pytest.mark.parametrize("stderr", ("closed", "full"))
@pytest.mark.parametrize("tool", ("basin", "robust"))
def test_a_closed_or_full_standard_error_does_not_end_the_job(tool, stderr, tmp_path):
    """The progress bar writes on standard error; closed (2>&-) or full (2>/dev/full), its
    first write once ended basin and robust after their first run, with no table.  Now the
    bar falls silent and the job prints its table on standard output."""
    if stderr == "full" and not os.path.exists("/dev/full"):
        pytest.skip("no /dev/full on this system")
    args = {"basin": ["slom_mj.basin", "--controller", "lqr", "--disturbance", "UAN", "--resolution", "0.01"],
            "robust": ["slom_mj.robust", "--trials", "3", "--hops", "5", "--sigma", "0.005", "--workers", "1"]}[tool]
    cmd = " ".join([sys.executable, "-m", *args, "--out", str(tmp_path / "store.jsonl")])
    cmd += " 2>&-" if stderr == "closed" else " 2>/dev/full"
    r = subprocess.run(cmd, shell=True, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r
    table = r.stdout.splitlines()
    assert any(line.startswith("lqr") for line in table), r.stdout
    assert table[0].startswith("Basins of attraction" if tool == "basin" else "Survival over rough terrain"), r.stdout


UNREAD_EDITS = {   # an edit of models/slom.xml the engines do not read, and the field it is named by
    "tilted gravity": ('gravity="0 0 -9.81"', 'gravity="0.5 0 -9.81"', "option gravity"),
    "joint damping": ('stiffness="2000" springref="0.002"', 'stiffness="2000" springref="0.002" damping="3"',
                      "dof_damping of 'leg'"),
    "the leg's range": ('range="-0.3 0"', 'range="-0.15 0"', "jnt_range of 'leg'"),
    "an asymmetric wheel range": ('ctrlrange="-4 4"', 'ctrlrange="-3 4"', "actuator_ctrlrange of 'wheel_motor'"),
    "the foot's friction": ('friction="100 0.005 0.0001" margin="1e-6" rgba',
                            'friction="0.5 0.005 0.0001" margin="1e-6" rgba', "geom_friction of 'foot'"),
    "a rotated leg": ('<body name="leg" pos="-0.65 0 -0.1">', '<body name="leg" pos="-0.65 0 -0.1" euler="0 0.1 0">',
                      "body_quat of 'leg'"),
    "an offset torso CG": ('<inertial pos="0 0 0" mass="2.5"', '<inertial pos="0.02 0 0" mass="2.5"',
                           "body_ipos of 'torso'"),
    "fullinertia": ('mass="2.5" diaginertia="0.8 0.8 0.8"', 'mass="2.5" fullinertia="0.8 0.8 0.8 0 0 0"',
                    "body 'torso' gives its inertia as fullinertia"),
    "inertiafromgeom": ('inertiafromgeom="false"', 'inertiafromgeom="true"', "does not compile as a whole"),
    "a moved rotor": ('<body name="rotor" pos="0 0 0">', '<body name="rotor" pos="0.01 0 0">', "body_pos of 'rotor'"),
    "a placed torso": ('<body name="torso">', '<body name="torso" pos="0 0 0.5">',
                       "not in the engines' frame: body 'torso' has pos 0 0 0.5"),
    "a tilted torso": ('<body name="torso">', '<body name="torso" euler="0 0.7 0">', "body 'torso' is rotated"),
    "a joint ref": ('<joint name="pitch" type="hinge" axis="0 -1 0"/>',
                    '<joint name="pitch" type="hinge" axis="0 -1 0" ref="1.4"/>', "joint 'pitch' has ref 1.4"),
}


@pytest.mark.parametrize("edit", sorted(UNREAD_EDITS))
def test_a_model_edit_the_engines_do_not_read_is_refused(edit, tmp_path):
    """--mjcf and params_from_model dropped every edit they did not read, each output
    byte-identical to the default's (fullinertia read as I_b = 0): such a file is refused,
    naming what differs.  An edit of a number that is read, or of a colour, is taken."""
    import shutil
    from slom_mj.mujoco_engine.mjcf import ModelError, model_path
    folder = tmp_path / "models"
    shutil.copytree(model_path().parent, folder)
    text = (folder / "slom.xml").read_text()
    old, new, named = UNREAD_EDITS[edit]
    assert old in text
    (folder / "slom.xml").write_text(text.replace(old, new, 1))
    with pytest.raises(ModelError, match=re.escape(named)):
        params_from_model(folder / "scene.xml")
    (folder / "slom.xml").write_text(text.replace('stiffness="2000"', 'stiffness="2500"', 1)
                                     .replace('rgba="0.15 0.35 0.75 1"', 'rgba="0.9 0.35 0.75 1"', 1))
    assert params_from_model(folder / "scene.xml") == Params(K_s=2500.0)


def test_a_model_edit_is_only_named_where_the_file_is_also_an_engines_model(tmp_path):
    """strict=False (a file that is also MuJoCoEngine's model_file) names the unread edits in
    a ModelWarning and reads the rest."""
    import shutil
    from slom_mj.mujoco_engine.mjcf import ModelWarning, model_path
    folder = tmp_path / "models"
    shutil.copytree(model_path().parent, folder)
    text = (folder / "slom.xml").read_text()
    (folder / "slom.xml").write_text(text.replace('stiffness="2000" springref="0.002"',
                                                  'stiffness="2500" springref="0.002" damping="3"', 1))
    with pytest.warns(ModelWarning, match="dof_damping of 'leg'"):
        assert params_from_model(folder / "scene.xml", strict=False) == Params(K_s=2500.0)


def test_view_refuses_a_speed_that_would_hold_endless_frames(capsys):
    """--speed 1e-300 asked for 1e302 frames and ended in a traceback."""
    from slom_mj import view
    assert call(view.main, ["--speed", "1e-300"]) == 2
    assert "--speed 1e-300: must be a number in [0.01, 100]" in one_line(capsys)


def test_a_ctrl_c_while_a_tool_imports_ends_it_in_one_line():
    """A Ctrl-C while `python -m slom_mj.TOOL` is still importing its modules ended in a
    traceback: slom_mj, imported first as a tool's package, holds the interrupt until the
    tool's entry puts Python's own handler back.  Here the interrupt arrives at that moment,
    by construction (the process signals itself right after `import slom_mj`)."""
    code = ("import sys, os, signal, time\nsys.argv[0] = '-m'\nimport slom_mj\n"
            "os.kill(os.getpid(), signal.SIGINT)\ntime.sleep(30)\nprint('not interrupted')\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 130 and r.stderr == "interrupted\n" and not r.stdout, r
    # a library user's process keeps Python's own KeyboardInterrupt
    lib = subprocess.run([sys.executable, "-c", code.replace("sys.argv[0] = '-m'\n", "")],
                         capture_output=True, text=True, timeout=120)
    assert lib.returncode != 130 and "KeyboardInterrupt" in lib.stderr


def test_a_folder_output_that_is_a_file_or_fifo_is_named(tmp_path, capsys):
    """The report's and the figures' --out on a fifo read 'cannot make the folder (File
    exists)': it names what is there instead."""
    from slom_mj import figures
    fifo = tmp_path / "ff"
    os.mkfifo(fifo)
    plain = tmp_path / "r1.mp4"
    plain.write_text("")
    for out, kind in ((fifo, "is a named pipe (fifo), not a folder"), (plain, "is a file, not a folder")):
        assert call(figures.main, ["--out", str(out)]) == 2
        assert kind in one_line(capsys)


def test_a_malformed_model_is_named_in_one_line(tmp_path):
    """MuJoCo's parser message spans lines; the error joins it into one."""
    from slom_mj.mujoco_engine.mjcf import ModelError, load_spec
    bad = tmp_path / "scene.xml"
    bad.write_text("<mujoco>\n  <worldbody>\n    <body>\n  </worldbody>\n</mujoco>\n")
    with pytest.raises(ModelError) as exc:
        load_spec(bad)
    assert "is malformed" in str(exc.value) and "\n" not in str(exc.value)


def test_a_record_changed_by_hand_is_run_again_not_trusted(tmp_path, capsys):
    """Its checksum no longer matches its content: the store skips it, says so, and the run
    is made again (a flipped verdict once changed the basin row without a word)."""
    out = tmp_path / "runs.jsonl"
    assert call(basin.main, STORE_ARGS + ["--out", str(out)]) == 0
    first = json.loads(capsys.readouterr().out)["rows"]
    lines = out.read_text().splitlines()
    survivors = [i for i, line in enumerate(lines[1:], start=1) if json.loads(line)["survived"]]
    i = survivors[-1]
    lines[i] = lines[i].replace('"survived": true', '"survived": false')
    out.write_text("\n".join(lines) + "\n")
    from slom_mj.basin.store import read_runs
    assert len(read_runs(str(out))) == len(lines) - 2          # read_runs leaves it out too
    assert call(basin.main, STORE_ARGS + ["--out", str(out)]) == 0
    captured = capsys.readouterr()
    assert "skipped 1 record(s) whose checksum does not match" in captured.err and "1 run(s) made again" in captured.err
    strip = lambda rows: [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]
    assert strip(json.loads(captured.out)["rows"]) == strip(first)
    # once the run is made again, a later line holds it: nothing more is run
    assert call(basin.main, STORE_ARGS + ["--out", str(out)]) == 0
    assert "a later line records each of them again" in capsys.readouterr().err
    # a record of this version without its checksum is not one either (its sum removed, its verdict flipped)
    lines = out.read_text().splitlines()
    i = next(i for i, line in enumerate(lines[1:], start=1) if json.loads(line)["survived"])
    rec = json.loads(lines[i])
    del rec["sum"]
    rec["survived"] = False
    lines[i] = json.dumps(rec)
    out.write_text("\n".join(lines) + "\n")
    assert call(basin.main, STORE_ARGS + ["--out", str(out)]) == 0
    captured = capsys.readouterr()
    assert "skipped 2 record(s) whose checksum does not match" in captured.err
    got = strip(json.loads(captured.out)["rows"])
    assert got == strip(first), [(k, a[k], b.get(k)) for a, b in zip(strip(first), got) for k in a if a[k] != b.get(k)]
