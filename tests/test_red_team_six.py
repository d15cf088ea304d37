"""What the fifth red-team pass found: model-file edits the tools took without a word (a
body's gravity compensation, a joint's actuator-force limit, the latch's coefficients or
its start, the solver's iterations), a keyframe too short, a hand-made FixedPoint, cache
entries that are a fifo or a link to a device, numba's own settings, a benchmark without
bounds, a link to a model file, a model file's suffix, a ReturnMap given an Inputs, file
tools with standard output closed, a report's empty scheduler address, odd video sizes,
and a forked worker that received SIGTERM before its own handler."""
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from slom_mj.errors import InputError
from test_red_team_five import _models_with

ROOT = Path(__file__).resolve().parent.parent


def _tool(*args, env=None, **kw):
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, timeout=300,
                          env=dict(os.environ, **(env or {})), **kw)


def _one_line(r) -> str:
    lines = r.stderr.strip().splitlines()
    assert r.returncode != 0 and "Traceback" not in r.stderr and len(lines) == 1, r.stderr
    return lines[0]


@pytest.mark.parametrize("old, new, named", [
    ('<body name="torso"', '<body name="torso" gravcomp="0.5"', "body_gravcomp of 'torso'"),
    ('<joint name="rotor" type="hinge" axis="0 -1 0"/>',
     '<joint name="rotor" type="hinge" axis="0 -1 0" actuatorfrclimited="true" actuatorfrcrange="-1 1"/>',
     "jnt_actfrcrange of 'rotor'"),
    ('polycoef="0 0 0 0 0"', 'polycoef="0.05 0 0 0 0"', "eq_data of 'latch'"),
    ('active="true"', 'active="false"', "eq_active0 of 'latch'"),
    ('integrator="implicitfast"', 'integrator="implicitfast" iterations="1" tolerance="0.1"', "option iterations"),
])
def test_an_edit_the_engines_do_not_read_is_refused(tmp_path, old, new, named):
    """Each once ran as the unedited hopper (and, as a MuJoCo engine's model_file, the
    gravity compensation moved the fixed point without a warning)."""
    scene = _models_with(tmp_path, (old, new))
    from slom_mj.mujoco_engine.file_params import params_from_model
    from slom_mj.mujoco_engine.mjcf import ModelError
    with pytest.raises(ModelError, match="differs from the hopper in what the engines do not read") as e:
        params_from_model(scene)
    assert named in str(e.value)
    from slom_mj.mujoco_engine import MuJoCoEngine
    from slom_mj.mujoco_engine.mjcf import ModelWarning
    with pytest.warns(ModelWarning, match=named.split(" of ")[0]):
        MuJoCoEngine(model_file=scene)


def test_a_keyframe_too_short_or_lying_flat_is_named(tmp_path):
    from slom_mj.view import load_keyframe
    gait = '<key name="gait" qpos="0.0124297208613 0.657529848782 1.3992455894 0 0"'
    short = _models_with(tmp_path, (gait, '<key name="gait" qpos="0.0124297208613 0.657529848782"'))
    with pytest.raises(InputError, match="its qpos has 2 numbers where the model has 5"):
        load_keyframe(short, "gait")
    (tmp_path / "m").rename(tmp_path / "short")
    flat = _models_with(tmp_path, (gait, '<key name="gait" qpos="0.0124297208613 0.657529848782 3.5 0 0"'))
    with pytest.raises(InputError, match=r"its pitch 3.5 rad must lie in \(0, pi\)"):
        load_keyframe(flat, "gait")
    model, data = load_keyframe(None, "gait")          # the project's own file opens as before
    assert 0 < data.qpos[2] < np.pi


def test_a_fixed_point_is_checked_where_it_is_made():
    from slom_mj.analysis import FixedPoint
    for kw, words in [(dict(x=[1, 2], u=[0.05], residual=0.0), "FixedPoint x of length 2"),
                      (dict(x=[1, 2, 3], u=[0.05], residual=-1), "FixedPoint residual=-1"),
                      (dict(x=[1, 2, np.nan], u=[0.05], residual=0.0), "FixedPoint x="),
                      (dict(x=[1, 2, 3], u=[], residual=0.0), "FixedPoint u of length 0"),
                      (dict(x=[1, 2, 3], u=[0.05], residual=0.0, evaluations=-2), "evaluations=-2")]:
        with pytest.raises(InputError, match=words):
            FixedPoint(**kw)
    fp = FixedPoint(x=[1.4, 2.9, 0.14], u=[0.05], residual=1e-12, evaluations=3)
    assert fp.x.dtype == float and fp.u.tolist() == [0.05]


@pytest.mark.parametrize("kind", ["fifo", "link to /dev/zero"])
def test_a_cache_entry_that_is_not_a_file_is_computed_anew(tmp_path, monkeypatch, kind):
    """A fifo there hung the tool; a link to /dev/zero read until the memory ran out."""
    from slom_mj import cache
    monkeypatch.setenv("SLOM_MJ_CACHE", str(tmp_path / "c"))
    request = {"what": "a test"}
    cache.store("design", request, {"a": 1.0})
    path = cache._path("design", request)
    assert cache.load("design", request) == {"a": 1.0}
    path.unlink()
    os.mkfifo(path) if kind == "fifo" else path.symlink_to("/dev/zero")
    t = time.monotonic()
    assert cache.load("design", request) is None
    assert time.monotonic() - t < 5
    cache.store("design", request, {"a": 2.0})        # and the next store puts a file there again
    assert path.is_file() and not path.is_symlink() and cache.load("design", request) == {"a": 2.0}


@pytest.mark.parametrize("threads", ["0", "abc", "-3"])
def test_numbas_thread_count_is_checked_in_one_line(threads):
    """numba refused 0 in an import traceback, and took 'abc' with a warning's traceback."""
    r = _tool("-m", "slom_mj.fixedpoint", env={"NUMBA_NUM_THREADS": threads})
    line = _one_line(r)
    assert f"NUMBA_NUM_THREADS={threads!r}: numba's thread count must be a whole number > 0" in line


def _usage_error(r) -> str:
    """A benchmark's refusal: argparse's usage line, then one line naming the value."""
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and "Traceback" not in r.stderr and lines[0].startswith("usage:"), r.stderr
    assert sum(": error: " in line for line in lines) == 1
    return lines[-1]


def test_benchmark_bounds_and_folders_are_named():
    line = _usage_error(_tool(str(ROOT / "benchmarks" / "render_speed.py"), "--frames", "1000000000"))
    assert "'1000000000': must be a whole number from 6 to 10000" in line
    line = _usage_error(_tool(str(ROOT / "benchmarks" / "friction_basins.py"), "--out", ""))
    assert "--out: '': give the output folder's name" in line
    line = _usage_error(_tool(str(ROOT / "benchmarks" / "friction_basins.py"), "--out", str(ROOT / "README.md" / "x")))
    assert "README.md'" in line and "which is not a folder" in line


def test_a_link_to_a_model_file_reads_the_file_and_a_suffix_is_named(tmp_path):
    from slom_mj.mujoco_engine.file_params import params_from_model
    from slom_mj.mujoco_engine.mjcf import ModelError
    from slom_mj.params import Params
    link = tmp_path / "link.xml"
    link.symlink_to(ROOT / "models" / "scene.xml")       # its include (slom.xml) is beside the file
    assert params_from_model(link) == Params()
    for name in ("slom.txt", "SLOM.XML"):       # MuJoCo's reader goes by the suffix, in lower case
        text = tmp_path / name
        text.write_text((ROOT / "models" / "slom.xml").read_text())
        with pytest.raises(ModelError, match=r"an MJCF file's name ends in \.xml, in lower case"):
            params_from_model(text)


def test_a_return_map_takes_an_inputs_that_fits_it():
    from slom_mj import Inputs, ReturnMap, State, make_engine
    rmap = ReturnMap(make_engine("reference"))
    s = State(1.4, 2.9, 0.14)
    assert rmap.stride(s, Inputs(0.05)).state == rmap.stride(s, [0.05]).state
    with pytest.raises(InputError, match="its tau 1.0 is not an input of this map"):
        rmap.stride(s, Inputs(0.05, 1.0))


def test_a_tool_whose_results_are_files_writes_them_with_standard_output_closed(tmp_path):
    out = tmp_path / "f"
    r = _tool("-c", "import os, sys; os.close(1); sys.stdout = None; from slom_mj.figures import run; "
              f"sys.argv = ['x', '--only', 'in_place_energy', '--out', {str(out)!r}]; raise SystemExit(run())",
              env={"MUJOCO_GL": "egl"})
    assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr
    assert (out / "in_place_energy.png").stat().st_size > 1000


def test_the_reports_empty_scheduler_address_is_refused_before_any_work(tmp_path):
    t = time.monotonic()
    line = _one_line(_tool("-m", "slom_mj.report", "--quick", "--scheduler", "", "--out", str(tmp_path / "r")))
    assert "--scheduler '': give the scheduler's address" in line
    assert not (tmp_path / "r").exists() and time.monotonic() - t < 60


@pytest.mark.parametrize("size", ["65x49", "1x1", "8x8"])
def test_a_video_size_players_cannot_show_is_refused(size):
    from slom_mj.cli import CLIError
    from slom_mj.render import parse_size
    with pytest.raises(CLIError, match="must be even and at least 16"):
        parse_size(size)
    assert parse_size("160x120") == (160, 120)


def test_a_worker_forked_before_its_own_handler_ends_quietly_on_sigterm():
    """SIGTERM reached a forked worker while it still had the tool's handler (which turns
    it into Ctrl-C): it printed a traceback.  Now it ends as the signal's default does."""
    code = ("import os, signal, sys, time\n"
            "from slom_mj import program\n"
            "program._MAIN['pid'] = os.getpid(); signal.signal(signal.SIGTERM, program._terminate)\n"
            "pid = os.fork()\n"
            "if pid == 0:\n"
            "    time.sleep(30); os._exit(0)\n"
            "time.sleep(0.5); os.kill(pid, signal.SIGTERM); _, status = os.waitpid(pid, 0)\n"
            "print(os.WIFSIGNALED(status) and os.WTERMSIG(status) == signal.SIGTERM)\n")
    r = _tool("-c", code)
    assert r.stdout.strip() == "True" and "Traceback" not in r.stderr, r.stderr
