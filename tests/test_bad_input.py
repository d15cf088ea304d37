"""Every bad input gets one clear line that names the value and the rule (exit status 2;
1 where no fixed point exists), never a traceback, a hang or a wrong result.

Each case runs the tool's `main` in this process; `CASES` counts the distinct inputs."""
import json
import math
import os

import numpy as np
import pytest

from slom_mj import basin, fixedpoint, figures, render, report, validate
from slom_mj.analysis import nominal_fixed_point
from slom_mj.linearization import BandError, linearize
from slom_mj.basin import SettingsError, SweepSettings
from slom_mj.controllers import ControllerDesignError, build
from slom_mj.mujoco_engine import MuJoCoEngine
from slom_mj.params import Params
from slom_mj.reference import ReferenceEngine
from slom_mj.terrain import Terrain, TerrainError

REF = ["--engine", "reference"]


def call(main, args):
    try:
        code = main(list(args))
    except SystemExit as exc:
        code = exc.code
    return code


# (tool, arguments, words the one line must contain, exit status)
CASES = [
    # fixedpoint
    (fixedpoint, ["--set", "K_s=abc"], "'abc' is not a number", 2),
    (fixedpoint, ["--set", "bogus=1"], "unknown parameter 'bogus'", 2),
    (fixedpoint, ["--set", "K_s"], "expected NAME=VALUE", 2),
    (fixedpoint, ["--set", "m_l=-1"], "m_l=-1.0 breaks the rule", 2),
    (fixedpoint, ["--set", "d=nan"], "must be finite", 2),
    (fixedpoint, ["--set", "torque_profile=sine"], "torque_profile", 2),
    (fixedpoint, ["--engine", "nope"], "invalid choice: 'nope'", 2),
    (fixedpoint, ["--mjcf", "/nonexistent/scene.xml"], "model file '/nonexistent/scene.xml' does not exist", 2),
    (fixedpoint, ["--mjcf", "README.md"], "model file 'README.md': an MJCF file's name ends in .xml", 2),
    (fixedpoint, ["--ds", "-1e9"], "Delta s=-1000000000.0 m is outside [0, 0.2] m", 2),
    (fixedpoint, ["--ds", "nan"], "Delta s=nan", 2),
    (fixedpoint, ["--ds", "0.2"], "--ds 0.2 m: the linear band 2e-05 m", 2),
    (fixedpoint, ["--ds", "0"], "no fixed point found", 1),
    (fixedpoint, ["--dx", "0", "0", "0"], "state band [0.0, 0.0, 0.0]: each entry must be a finite positive", 2),
    (fixedpoint, ["--dx", "1e-15", "1e-4", "1e-4"], "state band 1e-15 is below", 2),
    (fixedpoint, ["--du", "0"], "input band [0.0]: each entry must be a finite positive number", 2),
    (fixedpoint, ["--du", "1e-15"], "input band 1e-15 is below", 2),
    (fixedpoint, ["--du", "nan"], "input band [nan]: each entry must be a finite positive number", 2),
    (fixedpoint, ["--dx", "0.5", "5", "50"], "state band ldot=5: the stride from ldot +- 5", 2),
    (fixedpoint, ["--du", "0.5"], "--du 0.5 m: the linear band on Delta s must be below half", 2),
    (fixedpoint, ["--engine", "mujoco", "--set", "K_s=1e12"], "K_s=1000000000000.0 breaks the rule", 2),
    (fixedpoint, ["--engine", "mujoco", "--du", "1e-7"], "input band 1e-07 is below what the mujoco", 2),
    # validate
    (validate, ["--set", "K_s=1e12"], "K_s=1000000000000.0 breaks the rule", 2),
    (validate, ["--set", "h=0.6"], "h < L_L", 2),
    # basin
    (basin.main, REF + ["--controller", "pid"], "unknown controller 'pid'", 2),
    (basin.main, REF + ["--disturbance", "UP"], "unknown disturbance 'UP'", 2),
    (basin.main, REF + ["--resolution", "0"], "--resolution 0.0: must be a positive number", 2),
    (basin.main, REF + ["--resolution", "-0.001"], "must be a positive number", 2),
    (basin.main, REF + ["--resolution", "nan"], "must be a positive number", 2),
    (basin.main, REF + ["--resolution", "0.1"], "resolution 0.1 m: must be a number of metres in", 2),
    (basin.main, REF + ["--resolution", "1e-9"], "resolution 1e-09 m: must be a number of metres in", 2),
    (basin.main, REF + ["--max-hops", "0"], "--max-hops 0: must be at least 1", 2),
    (basin.main, REF + ["--workers", "0"], "--workers 0: must be at least 1", 2),
    (basin.main, REF + ["--set", "d=0", "--disturbance", "UAN"], "not controllable", 2),
    (basin.main, REF + ["--map", "0:0.01:2", "--controller", "lqr", "--controller", "pole"],
     "--map draws one controller", 2),
    (basin.main, REF + ["--map", "0:0.01:2", "--disturbance", "UAN", "--engine", "mujoco"],
     "--map draws one controller", 2),
    (basin.main, REF + ["--map", "0:0.01", "--disturbance", "UAN"], "expected START:STOP:COUNT", 2),
    (basin.main, REF + ["--map", "0:0.01:0", "--disturbance", "UAN"], "COUNT must be >= 1", 2),
    (basin.main, REF + ["--map", "-0.05:0:3", "--disturbance", "UAN"], "UAN needs H >= 0", 2),
    (basin.main, REF + ["--map", "0:0.01:2", "--disturbance", "UAN", "--map-state", "phi=0:1:2"],
     "--map-state 'phi=0:1:2'", 2),
    (basin.main, REF + ["--scheduler", "tcp://127.0.0.1:9"], "cannot reach the Dask scheduler", 2),
    # render (fails before any GL work or simulation)
    (render.main, ["--size", "2000x2000"], "at most 1280x960", 2),
    (render.main, ["--size", "0x10"], "must be positive", 2),
    (render.main, ["--size", "big"], "expected WIDTHxHEIGHT", 2),
    (render.main, ["--hops", "0"], "--hops 0: must be at least 1", 2),
    (render.main, ["--fps", "-3"], "--fps -3.0: must be a positive number", 2),
    (render.main, ["--disturbance", "DAN", "--height", "-1e9"], "|H| <= 5", 2),
    (render.main, ["--disturbance", "UAN", "--height", "-0.1"], "UAN needs H >= 0", 2),
    (render.main, ["--controller", "pid"], "unknown controller 'pid'", 2),
    # figures
    (figures.main, ["--only", "nothing"], "invalid choice: 'nothing'", 2),
    # report
    (report, ["--engines", "bullet"], "--engines 'bullet': choose from reference, mujoco", 2),
    (report, ["--engines", ","], "--engines ',': choose from", 2),
    (report, ["--resolution", "0"], "--resolution 0.0: must be a number of metres in [0.0001, 0.04]", 2),
    (report, ["--resolution", "nan"], "must be a number of metres in [0.0001, 0.04]", 2),
    (report, ["--workers", "0"], "--workers 0: must be at least 1", 2),
    (report, ["--out", "/dev/null/x"], "--out '/dev/null/x': cannot make the folder", 2),
    (report, ["--out", ""], "--out '': an empty name names no folder", 2),
    (basin.main, REF + ["--controller", "lqr", "--out", "runs.json"],
     "--out 'runs.json': the store is JSON lines (one record a run), not one JSON document", 2),
]


@pytest.mark.parametrize("tool, args, words, code", CASES,
                         ids=[f"{t.__name__.split('.')[-1]}:{' '.join(a)}" for t, a, _, _ in CASES])
def test_one_clear_line(tool, args, words, code, capsys):
    main = tool if callable(tool) else tool.main
    assert call(main, args) == code
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert words in err[0] and "Traceback" not in err[0], err[0]


def test_output_paths_are_checked_before_any_work(tmp_path, capsys):
    (tmp_path / "afile").write_text("x")
    folder = tmp_path / "folder"
    folder.mkdir()
    cases = [
        (["--out", str(folder)], "is a folder, not a file"),
        (["--out", str(tmp_path / "afile" / "runs.jsonl")], "afile' is a file, not a folder"),
        (["--out", str(tmp_path / "s.json"), "--map", "0:0.01:2", "--disturbance", "UAN",
          "--map-out", str(tmp_path / "s")], "is the same file as --out"),
        (["--map", "0:0.01:2", "--disturbance", "UAN", "--map-out", str(tmp_path / "afile" / "m")],
         "afile' is a file, not a folder"),
    ]
    for args, words in cases:
        assert call(basin.main, REF + args) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and words in err[0], err
    assert not (tmp_path / "s.json").exists()          # nothing was started, nothing written
    for args, words in [(["--out", str(folder)], "is a folder"),
                        (["--out", str(tmp_path / "afile" / "x.mp4")], "afile' is a file, not a folder")]:
        assert call(render.main, args) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and words in err[0], err
    assert call(figures.main, ["--out", str(tmp_path / "afile")]) == 2
    assert "afile' is a file, not a folder" in capsys.readouterr().err


STORE_ARGS = REF + ["--controller", "lqr", "--disturbance", "UAN", "--resolution", "0.01", "--json",
                    "--workers", "1"]


@pytest.mark.parametrize("content, words", [
    (b"\x89PNG\r\n\x1a\n\x00\x00binary", "is not a basin record file"),
    (b"42\n", "is not a basin record file"),
    (b"[1, 2]\n", "is not a basin record file"),
    (b'{"basin_config": {"resolution": 0.5}}\n', "holds runs of a different configuration"),
])
def test_store_that_is_not_ours_is_refused_and_kept(tmp_path, capsys, content, words):
    out = tmp_path / "runs.jsonl"
    out.write_bytes(content)
    assert call(basin.main, STORE_ARGS + ["--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and words in err[0], err
    assert out.read_bytes() == content


def test_store_lines_that_are_not_records_are_skipped_with_a_warning(tmp_path, capsys):
    out = tmp_path / "runs.jsonl"
    assert call(basin.main, STORE_ARGS + ["--out", str(out)]) == 0
    first = json.loads(capsys.readouterr().out)["rows"]
    with open(out, "a") as fh:
        fh.write('42\n[1, 2]\n{"no": "key"}\n{"key": 5, "survived": true}\n')
    assert call(basin.main, STORE_ARGS + ["--out", str(out)]) == 0
    cap = capsys.readouterr()
    assert "skipped 4 line(s) that are not run records" in cap.err
    assert json.loads(cap.out)["rows"] == first


def test_store_of_another_version_is_refused_unless_asked(tmp_path, capsys):
    out = tmp_path / "runs.jsonl"
    assert call(basin.main, STORE_ARGS + ["--out", str(out)]) == 0
    capsys.readouterr()
    lines = out.read_text().splitlines()
    head = json.loads(lines[0])
    head["version"] = "0.0.1"
    out.write_text("\n".join([json.dumps(head)] + lines[1:]) + "\n")
    assert call(basin.main, STORE_ARGS + ["--out", str(out)]) == 2
    assert "written by slom_mj 0.0.1" in capsys.readouterr().err
    assert call(basin.main, STORE_ARGS + ["--out", str(out), "--any-version"]) == 0


def test_a_store_of_slom_mj_0_3_is_refused_and_kept(tmp_path, capsys):
    """slom_mj 0.3 kept one store per criterion (its header names the criterion) and wrote
    the verdict as `converged`; this version shares a store between the converge and
    no-saturation sweeps (the header names the runs' mode) and writes `survived` and
    `within_limits`.  An old store is another configuration: refused, with or without
    --any-version, and left as it is (its runs are not read under a meaning they lack)."""
    out = tmp_path / "runs.jsonl"
    assert call(basin.main, STORE_ARGS + ["--out", str(out)]) == 0
    capsys.readouterr()
    lines = out.read_text().splitlines()
    head = json.loads(lines[0])
    cfg = {("criterion" if k == "runs" else k): v for k, v in head["basin_config"].items()}
    old = [json.dumps(dict(basin_config=cfg, version="0.3.0"))]
    for line in lines[1:]:
        rec = dict(json.loads(line), version="0.3.0")
        rec["converged"] = rec.pop("survived")
        rec.pop("within_limits")
        old.append(json.dumps(rec))
    out.write_text("\n".join(old) + "\n")
    before = out.read_bytes()
    for extra in ([], ["--any-version"]):
        assert call(basin.main, STORE_ARGS + ["--out", str(out)] + extra) == 2
        assert "holds runs of a different configuration" in capsys.readouterr().err
    assert out.read_bytes() == before


def test_a_store_in_use_is_refused(tmp_path, capsys):
    out = tmp_path / "runs.jsonl"
    cfg = SweepSettings(resolution=0.01).config(5, 3)
    with basin.Store(str(out), cfg):
        with pytest.raises(Exception, match="is in use by another sweep"):
            basin.Store(str(out), cfg)
    basin.Store(str(out), cfg).close()   # free again once the first is closed


# --- the library ---------------------------------------------------------------------------

def test_engine_options_are_checked():
    for bad in (math.nan, 0.0, -1e-10, 2.0):
        with pytest.raises(ValueError, match="rtol"):
            ReferenceEngine(rtol=bad)
    with pytest.raises(ValueError, match="atol"):
        ReferenceEngine(atol=math.inf)
    for bad in (1.0, 0.0, -2.0, math.nan, math.inf, True):
        with pytest.raises(ValueError, match=r"timeconst=.*: must be a number of timesteps in \[2, 50\]"):
            MuJoCoEngine(stance="contact", timeconst=bad)
    for bad in (1e-6, 3e-3, math.nan, "0.001", True):
        with pytest.raises(ValueError, match=r"timestep=.* s: must be a number of seconds in \[1e-05, 0.002\]"):
            MuJoCoEngine(timestep=bad)


def test_sweep_settings_are_checked():
    for kw, words in [(dict(resolution=0.1), "resolution 0.1"), (dict(resolution=1e-9), "resolution 1e-09"),
                      (dict(max_hops=0), "max_hops 0"), (dict(design="nope"), "design 'nope'"),
                      (dict(criterion="maybe"), "criterion 'maybe'")]:
        with pytest.raises(SettingsError, match=words):
            SweepSettings(**kw)


def test_tiny_bands_are_refused_on_both_engines():
    for engine in ("reference", "mujoco"):
        rmap, fp = nominal_fixed_point(engine)
        with pytest.raises(BandError, match="below what the"):
            linearize(rmap, fp.x, fp.u, dx=1e-15)
        with pytest.raises(BandError, match="below what the"):
            linearize(rmap, fp.x, fp.u, du=1e-15)


def test_uncontrollable_hopper_has_no_controller_on_either_engine():
    """d = 0: the offset that couples the leg to theta is gone.  MuJoCo's noise gives the
    controllability matrix singular values 15.9, 6.5e-14, 1.4e-14; the rank is 1."""
    for engine in ("reference", "mujoco"):
        rmap, fp = nominal_fixed_point(engine, Params(d=0.0))
        lin = linearize(rmap, fp.x, fp.u)
        assert lin.controllability_rank == 1
        with pytest.raises(ControllerDesignError, match="not controllable"):
            build("lqr", engine, Params(d=0.0))


def test_unstable_designed_closed_loop_is_an_error():
    from slom_mj import thesis
    from slom_mj.controllers import Design
    from slom_mj.controllers.linear import StateFeedback
    d = Design(thesis.LINEAR_A, thesis.LINEAR_B, thesis.LINEAR_X, [0.05])
    with pytest.raises(ControllerDesignError, match="closed loop is unstable"):
        StateFeedback(d, np.zeros((1, 3)), name="open-loop").require_stable()


def test_terrain_rules():
    for kind, H, words in [("UAN", -0.01, "UAN needs H >= 0"), ("DAN", 0.01, "DAN needs H <= 0"),
                           ("DAN", -1e9, "|H| <= 5"), ("UAN", math.nan, "must be a number"),
                           ("UP", 0.0, "unknown disturbance 'UP'")]:
        with pytest.raises(TerrainError, match=words):
            Terrain(kind, H)


def test_broken_pipe_ends_quietly(tmp_path):
    import subprocess
    import sys
    r = subprocess.run(f"{sys.executable} -m slom_mj.fixedpoint | head -c 10", shell=True,
                       capture_output=True, text=True, timeout=120, env=dict(os.environ))
    assert r.returncode == 0 and "Traceback" not in r.stderr and "BrokenPipe" not in r.stderr, r.stderr



def test_a_scan_that_starts_past_the_search_limit_ends():
    """A coarse step beyond the search limit (here 0.5 m up) ends the scan at once: no spin."""
    from slom_mj.basin.cell import Cell
    cell = Cell(("lqr", "UAN", "reference"), 1, 0.5, 0.1, 1)
    asked = []
    while not cell.done:                  # no coarse height: only the fine ones below it,
        [H] = cell.wanted()               # outermost first, one at a time
        asked.append(H)
        cell.record(H, dict(survived=H < 0.25, status="converged" if H < 0.25 else "fell", hops=1))
    assert cell.stopped and cell.limit_reached and asked == [0.4, 0.3, 0.2]
    assert cell.row() == (0.2, [])


def test_render_scene_with_a_landing_behind_the_last_one():
    """A falling hopper lands behind its previous foothold: the steps are still drawn."""
    from slom_mj.render import scene_spec
    spec = scene_spec(Params(), ground=[0.06, 0.06, 0.06], feet=[0.0, 0.4, 0.1, -0.2])
    spec.compile()   # every step geom has a positive size


def test_closed_loop_can_run_past_convergence():
    """--hops with a controller renders that many hops: the loop goes on after converging."""
    from slom_mj.closed_loop import run
    from slom_mj.controllers import design_model
    plant, rmap = design_model("reference")
    c = build("lqr", "reference")
    short = run(rmap, c, plant.x_bar, Terrain("UAN", 0.01), max_hops=40)
    long = run(rmap, build("lqr", "reference"), plant.x_bar, Terrain("UAN", 0.01), max_hops=40,
               until_converged=False)
    assert short.converged and short.hops == short.converged_at < 40
    assert long.hops == 40 and long.converged_at == short.converged_at and long.status == "converged"
