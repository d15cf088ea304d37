"""Offscreen rendering on a machine without a GPU, the figures, and their bad input."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from slom_mj.render import read_frames
from slom_mj import render

ENV = dict(os.environ, MUJOCO_GL="egl")


def run_render(*args, env=ENV):
    return subprocess.run([sys.executable, "-m", "slom_mj.render", *args], capture_output=True,
                          text=True, timeout=300, env=env)


@pytest.mark.parametrize("ext", ["mp4", "gif"])
def test_render_short_sequence_offscreen(tmp_path, ext):
    out = tmp_path / f"hops.{ext}"
    r = run_render("--hops", "2", "--size", "160x120", "--fps", "10", "--out", str(out))
    assert r.returncode == 0, r.stderr
    frames = read_frames(str(out))
    # the tool says what it does before it goes quiet for a while: the simulation, then the
    # frames against their total
    assert "render: simulating 2 hops on mujoco" in r.stderr and f"/{frames.shape[0]}" in r.stderr, r.stderr
    duration_s = 2 * 0.66  # two strides of about 0.66 s
    assert abs(frames.shape[0] - duration_s * 10) <= 2
    assert frames.shape[1:] == (120, 160, 3)
    # frames differ over time
    assert np.mean(np.abs(frames[0].astype(int) - frames[len(frames) // 2].astype(int))) > 0.5
    # the hopper is in every frame: the leg's orange and the rotor's red are there
    body = frames[..., 18:, :, :].astype(int)        # below the caption bar
    orange = (body[..., 0] > 150) & (body[..., 1] > 60) & (body[..., 1] < 160) & (body[..., 2] < 90)
    assert np.all(orange.reshape(len(frames), -1).sum(axis=1) > 5)


def test_render_with_controller_and_step(tmp_path):
    out = tmp_path / "lqr.mp4"
    r = run_render("--hops", "2", "--controller", "lqr", "--disturbance", "UAN", "--height", "0.02",
                   "--size", "160x120", "--fps", "8", "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert read_frames(str(out)).shape[0] >= 8


@pytest.mark.parametrize("args, words", [
    (["--out", __file__ + "/x.mp4"], "test_render.py' is a file, not a folder"),
    (["--size", "0x100"], "must be positive"),
    (["--size", "big"], "expected WIDTHxHEIGHT"),
    (["--fps", "-5"], "--fps -5.0: must be a positive number"),
    (["--controller", "pid"], "unknown controller 'pid'"),
])
def test_bad_input_one_line(args, words):
    r = run_render(*args)
    assert r.returncode != 0 and words in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_no_working_gl_backend_is_one_line(tmp_path):
    # a backend name MuJoCo does not know stands for "no working backend"
    env = dict(ENV, MUJOCO_GL="nonexistent")
    r = run_render("--hops", "1", "--size", "80x60", "--out", str(tmp_path / "x.mp4"), env=env)
    assert r.returncode != 0
    assert "Traceback" not in r.stderr and "no working OpenGL backend" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_figures_write_pngs(tmp_path):
    r = subprocess.run([sys.executable, "-m", "slom_mj.figures", "--out", str(tmp_path),
                        "--only", "fixed_point_sequence", "--only", "in_place_energy"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    for name in ("fixed_point_sequence", "in_place_energy"):
        assert (tmp_path / f"{name}.png").read_bytes()[:4] == b"\x89PNG"
    # one progress bar for the stage, on standard error, that ends at 2 of 2 figures
    assert "figures:" in r.stderr and "2/2" in r.stderr, r.stderr
    bad = subprocess.run([sys.executable, "-m", "slom_mj.figures", "--out", __file__ + "/figs"],
                         capture_output=True, text=True)
    assert bad.returncode != 0 and "cannot make the folder (Not a directory)" in bad.stderr


def test_falls_back_to_osmesa_with_a_message(tmp_path):
    env = dict(ENV, __EGL_VENDOR_LIBRARY_FILENAMES=str(tmp_path / "none.json"))  # EGL cannot start
    r = run_render("--hops", "1", "--size", "80x60", "--fps", "5", "--out", str(tmp_path / "x.mp4"), env=env)
    assert r.returncode == 0, r.stderr
    assert "falling back to osmesa" in r.stderr and "(osmesa)" in r.stdout


def test_the_side_camera_keeps_the_ground_still_and_the_path_is_traced():
    """render(camera="side"), the default: one still camera frames the whole run, so the
    ground (a 3 cm step up, its edge a colour boundary) is the same pixels in the first and
    the last frame, where the following camera moves it; the traced path adds red dots; two
    renders side by side make one frame twice as wide; a bad camera is one InputError.  (In
    a process of its own: MUJOCO_GL must be set before MuJoCo is first imported.)"""
    code = """
import json
import numpy as np
from slom_mj import Terrain, build_controller, nominal_fixed_point, run
from slom_mj.errors import InputError
from slom_mj.render import render, side_by_side
rmap, fp = nominal_fixed_point("reference")
res = run(rmap, build_controller("lqr"), fp.x, Terrain("UAN", 0.03), max_hops=3,
          until_converged=False, trajectory=True)
side = render(res, 200, 150, fps=5)
follow = render(res, 200, 150, fps=5, camera="follow")
bare = render(res, 200, 150, fps=5, trace=False)
ground = slice(145, 150)                      # the bottom rows: the ground alone (no shadow)
def red(f):
    f = f[40:].astype(int)
    return int(np.sum((f[..., 0] > 180) & (f[..., 1] < 90) & (f[..., 2] < 80)))
both = side_by_side(side, follow[:3])
try:
    render(res, 200, 150, fps=5, camera="top")
    bad = None
except InputError as exc:
    bad = str(exc)
print(json.dumps(dict(side_still=bool(np.array_equal(side[0][ground], side[-1][ground])),
                      follow_still=bool(np.array_equal(follow[0][ground], follow[-1][ground])),
                      red_traced=red(side[-1]), red_bare=red(bare[-1]), n=len(side), n_both=len(both),
                      shape=list(both[0].shape), bad=bad)))
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, env=ENV)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert out["side_still"] and not out["follow_still"]
    assert out["red_traced"] > out["red_bare"] + 20      # the dots of three hops' path
    assert out["n_both"] == out["n"] and out["shape"] == [150, 400, 3]
    assert out["bad"] == "camera='top': choose one of side, follow"


def test_compare_draws_two_engines_side_by_side(tmp_path):
    out = tmp_path / "pair.gif"
    r = run_render("--hops", "1", "--controller", "lqr", "--compare", "reference", "--size", "240x120",
                   "--fps", "5", "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert read_frames(str(out)).shape[1:] == (120, 240, 3)


def test_a_fall_is_named_for_every_run_drawn():
    """The tool says when a run falls: a closed loop, an open loop (before, only a closed
    loop was named) and the --compare engine's run alike."""
    from slom_mj.closed_loop import OpenLoopResult
    from slom_mj.render import fall_of
    from slom_mj.stride import failure
    fell = failure("fell", 0.3, "tumbled in flight phase 2")
    ok = type("Ok", (), {"ok": True})()
    assert fall_of(OpenLoopResult([ok, ok, fell], [0.0, 0.0, 0.0])) == \
        "at hop 2 (fell: the hopper fell over (theta left (0, pi)) (tumbled in flight phase 2))"
    assert fall_of(OpenLoopResult([ok], [0.0])) == "" and fall_of(None) == ""
    closed = type("Run", (), {"status": "fell", "fail_hop": 4, "reason": "step_too_high: ..."})()
    assert fall_of(closed) == "at hop 4 (step_too_high: ...)"


@pytest.mark.parametrize("suffix", (".mp4", ".gif", ".mov", ".mkv", ".webm"))
def test_every_video_suffix_the_tools_accept_is_written_and_read_back(suffix, tmp_path):
    """Each name the render tool accepts is a video ffmpeg writes (WebM needed its own codec:
    it was accepted, and failed after the whole render) and read_frames decodes."""
    from slom_mj.video import VIDEO_SUFFIXES, write_video
    assert suffix in VIDEO_SUFFIXES
    frames = np.zeros((4, 48, 64, 3), np.uint8)
    frames[:, 10:20, 10:30] = (200, 120, 40)
    path = tmp_path / f"v{suffix}"
    write_video(str(path), frames, 10.0)
    back = read_frames(str(path))
    assert back.shape == frames.shape and np.abs(back[:, 15, 20].astype(int) - (200, 120, 40)).max() < 40
    umask = os.umask(0o022)
    os.umask(umask)
    assert (path.stat().st_mode & 0o777) == 0o666 & ~umask      # as every other output (it was 0600)


@pytest.mark.parametrize("mu", (0.6, 0.8))
def test_the_render_runs_the_loop_the_basin_tool_runs(mu):
    """On the compliant engine with a finite mu the render regulated about the no-slip gait
    (never converging, or drawing a fall the basin's loop does not have); it now runs the
    basin tool's plant, setpoint and controller: the same hop of convergence or of the fall."""
    from slom_mj.basin import SweepSettings, run_one
    from slom_mj.params import Params
    from slom_mj.scene import simulate
    p = Params(mu=mu)
    res, _ = simulate(30, "lqr", "UAN", 0.02, p, "mujoco-contact")
    rec = run_one(SweepSettings.overriding(p).spec("lqr", "mujoco-contact", "UAN", 0.02))
    assert (res.converged_at, res.fail_hop) == (rec["converged_at"], rec["fail_hop"]), (res.reason, rec["reason"])
    assert rec["converged_at"] is not None or rec["fail_hop"] is not None


def test_the_caption_shows_the_runs_state_not_a_trajectory_sample():
    """Each hop's caption reads x(k) as the run reports it (`ClosedLoopResult.x`): on the
    MuJoCo engine the trajectory's last sample before a take-off is a step's, off from
    the stride's own standard position by up to millimetres a second in ldot."""
    from slom_mj import Terrain, build_controller, nominal_fixed_point, run
    rmap, fp = nominal_fixed_point("mujoco")
    res = run(rmap, build_controller("lqr", "mujoco"), fp.x, Terrain("UAN", 0.02), max_hops=4,
              trajectory=True, until_converged=False)
    traj, hop, _, _, states = render._sequence(res)
    assert len(states) == res.hops + 1
    for k in range(res.hops + 1):
        np.testing.assert_array_equal(states[k], res.x[k][:3])
    starts = np.searchsorted(hop, np.arange(1, res.hops))
    sampled = np.array([[traj.q[s - 1, 3], traj.qd[s - 1, 2], traj.qd[s - 1, 3]] for s in starts])
    assert np.max(np.abs(sampled - res.x[1:res.hops])) > 1e-4     # what the caption used to read
