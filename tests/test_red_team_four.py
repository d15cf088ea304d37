"""The fourth red-team pass (766 cases, 89 % clear before these): every bad input it found
answered in one line naming the value and the rule, every silent wrong answer it found
refused or named, and a full disk named with the file it stopped."""
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from slom_mj import basin, fixedpoint, render, report
from slom_mj.design import __main__ as design
from slom_mj.errors import InputError
from slom_mj.robust import __main__ as robust

REF = ["--engine", "reference", "--workers", "1"]
MODELS = Path(__file__).resolve().parent.parent / "models"


def call(main, args):
    try:
        return main(list(args))
    except SystemExit as exc:
        return exc.code


def _edited(tmp: Path, name: str, old: str, new: str, file: str = "slom.xml") -> str:
    """A copy of models/ with one string of `file` replaced; the scene's path."""
    folder = tmp / name
    folder.mkdir()
    for f in ("scene.xml", "slom.xml"):
        text = (MODELS / f).read_text()
        if f == file:
            assert old in text, (f, old)
            text = text.replace(old, new, 1)
        (folder / f).write_text(text)
    return str(folder / "scene.xml")


def _cli_cases(tmp):
    return [
        # --mjcf dropped edits of what the engines simulate (options, margins, solver settings)
        (fixedpoint.main, ["--engine", "mujoco", "--mjcf", _edited(tmp, "ts", 'timestep="0.0005"', 'timestep="0.002"')],
         "option timestep"),
        (fixedpoint.main, ["--engine", "mujoco-contact", "--mjcf",
                           _edited(tmp, "cone", 'cone="elliptic"', 'cone="pyramidal"')], "option cone"),
        (fixedpoint.main, ["--mjcf", _edited(tmp, "integ", 'integrator="implicitfast"', 'integrator="RK4"')],
         "option integrator"),
        (fixedpoint.main, ["--mjcf", _edited(tmp, "margin", 'priority="1"\n              friction="100 0.005 0.0001" margin="1e-6"',
                                             'priority="1"\n              friction="100 0.005 0.0001" margin="0.01"')],
         "geom_margin of 'foot'"),
        (fixedpoint.main, ["--mjcf", _edited(tmp, "solref", 'solref="0.001 1" solimp="0.99 0.999 0.001 0.5 2"/>',
                                             'solref="0.02 1" solimp="0.9 0.95 0.001 0.5 2"/>')],
         "geom_solref of 'terrain'"),
        # options a mode would ignore, and empty names that fell back to a default
        (render.main, ["--hops", "1", "--out", ""], "--out '': give a file name ending in .mp4"),
        (render.main, ["--hops", "1", "--compare", "mujoco"], "--compare mujoco: that is the --engine itself"),
        (basin.main, REF + ["--map", "0:0.01:2", "--map-out", ""], "--map-out '': give a file name prefix"),
        (basin.main, REF + ["--map", "0:0.01:2", "--resolution", "0.01"], "does not use --resolution"),
        (robust.main, ["--controller", "lqr", "--sigma", "0.01", "--trials", "2", "--hops", "3", "--workers", "1",
                       "--any-version"], "--any-version reuses the runs of a store written by another version"),
        (design.main, ["--objective", "spectral-radius", "--vary", "d:0.05:0.3", "--verify", "none", "--workers", "1",
                       "--any-version"], "--any-version reuses the evaluations of a store"),
        (design.main, ["--vary", "torque_profile", "--verify", "none"], "torque_profile is a text field"),
    ]


def test_each_bad_input_of_the_fourth_pass_is_one_clear_line(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for main, args, words in _cli_cases(tmp_path):
        assert call(main, args) == 2, args
        err = [line for line in capsys.readouterr().err.strip().splitlines() if ": error: " in line]
        assert len(err) == 1 and "Traceback" not in err[0], (args, err)
        assert words in err[0], (args, err[0])
    assert not (tmp_path / "out").exists()          # no empty name fell back to the default folder


def test_view_model_takes_no_replay_option_and_no_empty_name():
    from slom_mj import view
    for args, words in ((["--model", "--hops", "3"], "does not use --hops"),
                        (["--model", "--set", "K_s=2500"], "does not use --set"),
                        (["--model", ""], "--model '': give the path of an MJCF file")):
        r = subprocess.run([sys.executable, "-m", "slom_mj.view", *args], capture_output=True, text=True,
                           timeout=300, env=dict(os.environ, DISPLAY=":99999"))
        assert r.returncode == 2 and words in r.stderr, (args, r.stderr)
    assert view.SPEED_RANGE[0] > 0


def _library_cases():
    from slom_mj import Params, branch, linearize, nominal_fixed_point, optimise_design
    from slom_mj.basin.executors import SerialExecutor
    from slom_mj.design import Bound, Evaluator, Objective, parse_vary
    from slom_mj.design.search import config, open_store
    from slom_mj.envs import HopperEnv
    from slom_mj.progress import Progress
    from slom_mj.scene import simulate
    from slom_mj.video import write_video
    from slom_mj.view import view, view_model

    def design_with(bounds, base=None):
        base = base or Params()
        objective = Objective("spectral-radius")
        ev = Evaluator(base, open_store(None, config(objective, bounds, base, "de", 0, 1, 2)), SerialExecutor(),
                       Progress(False))
        return lambda: optimise_design(objective, bounds, base, ev, maxiter=1, popsize=2)
    rmap, fp = nominal_fixed_point("reference")
    run1, _ = simulate(1, None, "UAN", 0.0, Params(), "reference")
    env = HopperEnv("reference")
    env.reset(seed=0)
    return [
        (design_with([Bound("d", 0.3, 0.05, 0.1)]), "the bounds 0.3:0.05 are empty (LOW < HIGH)"),
        (design_with([Bound("d", -1.0, 0.3, 0.1)]), "the corner d=-1 breaks a rule"),
        (design_with([Bound("d", math.nan, 0.3, 0.1)]), "must be finite numbers"),
        (design_with([Bound("d", 0.05, 0.3, 0.1), Bound("d", 0.05, 0.3, 0.1)]), "d is varied twice"),
        (design_with([Bound("d", 0.05, 0.3, 5.0)]), "the nominal 5.0 is not the base hopper's d = 0.1"),
        (design_with([Bound("d", 0.05, 0.3, 0.1)], Params(d=0.5)), "the base hopper's d = 0.5 lies outside"),
        (lambda: parse_vary("K_s", 0.2, Params()), "give a list of NAME or NAME:LOW:HIGH strings"),
        (lambda: branch(lo=0.05, hi=0.06, marks="x"), "marks='x': must be a list of finite numbers"),
        (lambda: branch(lo=0.05, hi=0.06, progress="no"), "branch progress='no': must be True or False"),
        (lambda: render.render(run1, label=123), "label=123: must be text"),
        (lambda: render.render(run1, trace="no"), "render trace='no': must be True or False"),
        (lambda: render.render(run1, first_hop=-5), "first_hop=-5: must be a whole number >= 0"),
        (lambda: view(run1, fps=math.nan, max_frames=2), "fps nan: must be a number of frames a second"),
        (lambda: view(run1, fps=0, max_frames=2), "fps 0: must be a number of frames a second"),
        (lambda: view_model(fps=-30, max_frames=2), "fps -30: must be a number of frames a second"),
        (lambda: write_video("x.mp4", [np.zeros((8, 8, 3), np.uint8)], fps=math.nan),
         "write_video fps nan: must be a number of frames a second"),
        (lambda: write_video("x.mp4", [np.full((8, 8, 3), np.nan)]), "frame 0 holds NaN or infinite values"),
        (lambda: env.step([True]), "HopperEnv.step action=[True]: expected 1 number"),
        (lambda: HopperEnv("reference", init_noise=(1e300, 0, 0)), "init_noise=(1e+300, 0, 0): at most"),
        (lambda: linearize(rmap, fp.x, fp.u, dx=[True, True, True]), "state band [True, True, True]: expected 3 numbers"),
    ]


def test_bad_library_arguments_of_the_fourth_pass_are_named(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for call_, words in _library_cases():
        with pytest.raises(InputError) as exc:
            call_()
        assert words in str(exc.value), (words, str(exc.value))
    assert list(tmp_path.iterdir()) == []


def test_read_runs_reads_what_the_tools_read(tmp_path):
    """A store line the tools skip (not a run record) and a run recorded again are not read
    back as runs; a fifo or a device is refused, not read without end."""
    from slom_mj import read_runs
    store = tmp_path / "runs.jsonl"
    assert call(basin.main, REF + ["--controller", "lqr", "--disturbance", "UAN", "--resolution", "0.01",
                                   "--out", str(store)]) == 0
    lines = store.read_text().splitlines()
    n = len(lines) - 1
    bad = json.loads(lines[2])
    bad.update(survived="yes", hops="many")
    store.write_text("\n".join(lines + [json.dumps(bad), lines[3]]) + "\n")
    runs = read_runs(str(store))
    assert len(runs) == n and all(isinstance(r["survived"], bool) for r in runs)
    assert len({json.dumps(r, sort_keys=True) for r in runs}) == n
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    for path in (fifo, "/dev/zero"):
        with pytest.raises(InputError, match="not a regular file"):
            read_runs(str(path))


def test_a_full_disk_names_the_store_and_what_it_keeps(tmp_path):
    """A write the disk refuses names the store, says its recorded runs are kept, and the
    file closes without a second error (its last line torn, cut off by the next open)."""
    from slom_mj.basin import Store

    class Full:
        def __init__(self, fh):
            self.fh = fh

        def write(self, data):
            raise OSError(28, "No space left on device")

        def __getattr__(self, name):
            return getattr(self.fh, name)
    s = Store(str(tmp_path / "runs.jsonl"), {"x": 1})
    s._fh = Full(s._fh)
    with pytest.raises(OSError) as exc:
        s.add({"key": "k", "survived": True})
    assert exc.value.filename == str(tmp_path / "runs.jsonl") and "keeps the 0 recorded before it" in str(exc.value)
    s.close()


def test_a_continuation_from_outside_its_range_follows_the_range_itself():
    """From a base hopper whose value lies outside --range the branch is followed to the
    range and over it at a start inside's steps: its ends are the range's (it said 'reached
    lam = 2500' for 1999:2001, with 2 points)."""
    from slom_mj import Params, branch
    _, br = branch("reference", "K_s", 1999.0, 2001.0, base=Params(K_s=2500.0))
    assert list(br.ends) == ["reached lam = 1999", "reached lam = 2001"]
    assert len(br.points) > 10 and all(1999 - 1e-9 <= p.lam <= 2001 + 1e-9 for p in br.points)


def test_the_report_names_a_store_of_another_resolution_before_any_work(tmp_path, capsys):
    from slom_mj.basin.runs import SweepSettings
    from slom_mj.basin.store import Store
    Store(str(tmp_path / "basins.jsonl"), SweepSettings(resolution=0.001).config(5, 3)).close()
    assert call(report.main, ["--quick", "--engines", "reference", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "holds in basins.jsonl the basin runs of a report of another configuration" in err
    assert "report: [" not in err            # refused before chapter 2's work


def test_the_second_look_at_the_fourth_pass(tmp_path):
    """What the pass's second look found: numpy's bool as a flag, paths that are not paths,
    a keyframe with a NaN, a mark outside the range, a boolean among an action's numbers, a
    hand-made Linearization, two records of one run that disagree, and standard error
    closed (warnings then went into the JSON on standard output)."""
    from slom_mj import Params, branch, read_runs
    from slom_mj.design import parse_vary
    from slom_mj.envs import HopperEnv
    from slom_mj.errors import check_flag
    from slom_mj.linearization import Linearization
    from slom_mj.view import load_keyframe
    assert check_flag(np.False_, "x") is False and check_flag(np.bool_(True), "x") is True
    for call_, words in ((lambda: load_keyframe(123), "model file 123: give the path of an MJCF file"),
                         (lambda: parse_vary(["d"], 0.2, "x"), "base='x': must be a Params"),
                         (lambda: branch(lo=0.05, hi=0.06, marks=[0.1]), "0.1 lies outside the range 0.05:0.06"),
                         (lambda: Linearization([[1]], [[1]], [1], [1], [1], [1], states=("foo",)), "unknown name 'foo'"),
                         (lambda: Linearization([[1, 2]], [[1]], [1], [1], [1], [1]), "expected A (n, n)")):
        with pytest.raises(InputError, match=None) as exc:
            call_()
        assert words in str(exc.value), (words, str(exc.value))
    nan_key = _edited(tmp_path, "nan", 'qvel="0 0 0 0 0" ctrl="0 0"/>', 'qvel="nan 0 0 0 0" ctrl="0 0"/>')
    with pytest.raises(InputError, match="keyframe 'stand' of scene.xml: its qvel"):
        load_keyframe(nan_key, "stand")
    env = HopperEnv("reference", inputs=("ds", "tau"))
    env.reset(seed=0)
    with pytest.raises(InputError, match="expected 2 numbers"):
        env.step([True, 0.0])
    store = tmp_path / "runs.jsonl"
    assert call(basin.main, REF + ["--controller", "lqr", "--disturbance", "UAN", "--resolution", "0.01",
                                   "--out", str(store)]) == 0
    lines = store.read_text().splitlines()
    other = json.loads(lines[1])
    other["survived"] = not other["survived"]
    from slom_mj.basin.store import SUM, _digest
    other[SUM] = _digest(other)     # a second record with its own good checksum, not a changed line
    store.write_text("\n".join(lines + [json.dumps(other)]) + "\n")
    with pytest.raises(InputError, match="record one run with different outcomes"):
        read_runs(str(store))
    r = subprocess.run(f"{sys.executable} -m slom_mj.basin --engine reference --controller lqr --disturbance UAN "
                       "--resolution 0.01 --workers 1 --json 2>&-", shell=True, capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0 and json.loads(r.stdout)["rows"]
