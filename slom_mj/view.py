"""python -m slom_mj.view: replay a hop sequence in MuJoCo's interactive viewer.

    python -m slom_mj.view [--hops 6] [--controller NAME --disturbance UAN --height 0.03]
                           [--speed 1.0] [--frames N]
    python -m slom_mj.view --model [FILE] [--keyframe gait|stand] [--speed 1.0] [--frames N]

The sequence is simulated first (on the MuJoCo engine, as `slom_mj.render` does), then
played back in `mujoco.viewer.launch_passive`, looping until the window is closed, or for
--frames frames.  With --model the viewer opens the MJCF file itself (default
models/scene.xml, as plain MuJoCo loads it: no parameter written into it) at a keyframe and
MuJoCo steps it live: from "gait" it flies as the engines' flight phase 1 does, and, with
nothing controlling it, lands and falls.  Needs a display (on a machine without one:
`xvfb-run -a`); MUJOCO_GL is set to glfw unless given.

From Python, `view(result)` replays a ClosedLoopResult, an OpenLoopResult, a list of
StrideResults or a Trajectory, and `view_model(path, keyframe)` steps a model file.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time

import numpy as np

from .cli import CLIError, Parser, entry, negative_values, not_with, user_errors
from .errors import InputError
from .params import Params, check_params
from .program import exit_program
from .progress import stage
from .render import _sequence, add_sequence_arguments, check_sequence_arguments, scene_spec, simulate


class DisplayError(RuntimeError):
    """No display the viewer can open a window on."""


DISPLAY_PROBE_S = 30.0   # how long a display may take to accept a window, s

_PROBE = """
import sys, warnings
warnings.simplefilter("ignore")
import glfw
if not glfw.init():
    sys.exit(3)
glfw.window_hint(glfw.VISIBLE, glfw.FALSE)
w = glfw.create_window(16, 16, "probe", None, None)
sys.exit(0 if w else 4)
"""


def check_display() -> None:
    """Raise DisplayError unless a window opens on this display.  The viewer's own
    failure to open one ends the whole interpreter (a notebook's kernel with it), so a
    separate process tries first: a display that refuses, or does not answer within
    DISPLAY_PROBE_S, is an exception here."""
    import subprocess
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise DisplayError("no display for the viewer (DISPLAY is not set); on a machine without one, "
                           "run it under xvfb-run -a")
    where = os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    try:
        r = subprocess.run([sys.executable, "-c", _PROBE], capture_output=True, timeout=DISPLAY_PROBE_S)
    except subprocess.TimeoutExpired:
        raise DisplayError(f"the display {where!r} did not answer within {DISPLAY_PROBE_S:g} s") from None
    if r.returncode != 0:
        raise DisplayError(f"no window opens on the display {where!r} (the viewer needs a working X or "
                           "Wayland display; on a machine without one, run it under xvfb-run -a)")


# Playback speeds, times real time: a frame every speed / fps of simulated time, so a hop
# sequence of 30 s at 1/100 is 90,000 frames (1e-300 asked for 1e302 of them).
SPEED_RANGE = (0.01, 100.0)


def view(obj, speed: float = 1.0, max_frames: int | None = None, params: Params | None = None,
         fps: float = 60.0) -> int:
    """Replay `obj` in the passive viewer at `speed` times real time; returns the frames shown.

    Parameters
    ----------
    obj : ClosedLoopResult, OpenLoopResult, list of StrideResult, or Trajectory
        The sequence (strides and closed loops need trajectory=True).
    speed : float
        Playback speed relative to simulated time.
    max_frames : int, optional
        Stop after this many frames (default: loop until the window is closed).
    """
    check_params(params)
    params = params or Params()
    _check_playback(speed, max_frames, fps)
    check_display()
    import mujoco
    from .mujoco_engine import Coordinates
    traj, _, ground, feet, _ = _sequence(obj)
    model = scene_spec(params, ground, feet).compile()
    data = mujoco.MjData(model)
    coords = Coordinates(model, params)
    times = np.arange(traj.t[0], traj.t[-1], speed / fps)

    def frame(shown: int) -> None:
        i = min(int(np.searchsorted(traj.t, times[shown % times.size])), traj.t.size - 1)
        data.qpos[:], _ = coords.to_mujoco(traj.q[i], traj.qd[i], traj.w_r[i])
        mujoco.mj_forward(model, data)
    return _play(model, data, frame, max_frames, fps)


def _check_playback(speed, max_frames, fps) -> None:
    from .video import check_fps
    check_fps(fps, "fps")
    lo, hi = SPEED_RANGE
    if isinstance(speed, bool) or not isinstance(speed, (int, float)) or not (math.isfinite(speed) and lo <= speed <= hi):
        raise InputError(f"speed={speed!r}: must be a number in [{lo:g}, {hi:g}] (times real time)")
    if max_frames is not None and (isinstance(max_frames, bool) or not isinstance(max_frames, int) or max_frames < 1):
        raise InputError(f"max_frames={max_frames!r}: must be a whole number >= 1 (or None: all)")


def load_keyframe(path=None, keyframe: str = "gait"):
    """(model, data) of an MJCF file as plain MuJoCo compiles it (default models/scene.xml;
    checked for the hopper's elements as the engines check it), the data at `keyframe`."""
    import mujoco
    from .mujoco_engine.mjcf import ModelError, load_spec
    spec, where = load_spec(path)
    # the numbers each keyframe gives, as the file has them (compiling fills a short one in)
    given = {key.name: {what: len(getattr(key, what)) for what in ("qpos", "qvel", "act", "ctrl", "mpos", "mquat")}
             for key in spec.keys}
    try:
        model = spec.compile()
    except Exception as exc:
        raise ModelError(f"model file {str(where)!r} does not compile: {' '.join(str(exc).split())}") from None
    names = [model.key(k).name for k in range(model.nkey)]
    if not isinstance(keyframe, str) or not keyframe or keyframe not in names:
        named = [n for n in names if n]
        raise InputError(f"keyframe={keyframe!r}: {where.name} has "
                         + (f"the keyframes {', '.join(named)}" if named else "no named keyframe")
                         + (" (give one by its name)" if isinstance(keyframe, str) and not keyframe else ""))
    k = names.index(keyframe)
    for what, size in (("qpos", model.nq), ("qvel", model.nv), ("act", model.na), ("ctrl", model.nu),
                       ("mpos", 3 * model.nmocap), ("mquat", 4 * model.nmocap)):
        n = given[keyframe][what]
        if n not in (0, size):     # MuJoCo fills a short one with the model's defaults (qpos0: theta = 0)
            raise InputError(f"keyframe {keyframe!r} of {where.name}: its {what} has {n} number{'s' * (n != 1)} "
                             f"where the model has {size} (give all {size}, or leave {what} out)")
    for what, values in (("time", model.key_time[k:k + 1]), ("qpos", model.key_qpos[k]), ("qvel", model.key_qvel[k]),
                         ("act", model.key_act[k]), ("ctrl", model.key_ctrl[k]), ("mpos", model.key_mpos[k]),
                         ("mquat", model.key_mquat[k])):
        if not np.all(np.isfinite(values)):
            raise InputError(f"keyframe {keyframe!r} of {where.name}: its {what} {values.tolist()} must be finite numbers")
    pitch = float(model.key_qpos[k][model.jnt_qposadr[model.joint("pitch").id]])
    if not 0.0 < pitch < math.pi:
        raise InputError(f"keyframe {keyframe!r} of {where.name}: its pitch {pitch!r} rad must lie in (0, pi) "
                         "(theta: the leg must point up, as a state's does)")
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, k)
    mujoco.mj_forward(model, data)
    if not np.all(np.isfinite(data.qacc)):
        raise ModelError(f"model file {str(where)!r}: at its keyframe {keyframe!r} the accelerations are not finite "
                         f"({data.qacc.tolist()}): a number of the file is NaN or infinite")
    return model, data


def _step_checked(model, data, steps: int, where: str) -> None:
    """`steps` of MuJoCo's steps, then ModelError if the simulation has diverged: MuJoCo
    reset a state whose acceleration was not finite (its warning mjWARN_BADQACC), or the
    state is not finite (a model file stiff past what the timestep can step)."""
    import mujoco
    from .mujoco_engine.mjcf import ModelError
    mujoco.mj_step(model, data, nstep=steps)
    bad = data.warning[mujoco.mjtWarning.mjWARN_BADQACC]
    if bad.number or not (np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))):
        raise ModelError(f"{where}: MuJoCo's simulation diverged by t = {data.time:.4g} s (its accelerations "
                         "were not finite): the model is stiffer or heavier than its timestep can step, or "
                         "holds a number that is not finite")


def view_model(path=None, keyframe: str = "gait", speed: float = 1.0, max_frames: int | None = None,
               fps: float = 60.0) -> int:
    """Open an MJCF file (default models/scene.xml) in the passive viewer at `keyframe` and
    let MuJoCo step it at `speed` times real time, on the track camera; returns the frames
    shown (until the window is closed, or `max_frames`)."""
    _check_playback(speed, max_frames, fps)
    check_display()
    model, data = load_keyframe(path, keyframe)
    steps = max(1, round(speed / fps / model.opt.timestep))
    where = f"model file {os.path.basename(str(path)) if path is not None else 'scene.xml'!r}"
    return _play(model, data, lambda shown: _step_checked(model, data, steps, where), max_frames, fps)


def _play(model, data, frame, max_frames: int | None, fps: float) -> int:
    """The passive viewer on the track camera, `frame(shown)` setting each frame's data
    under its lock, at `fps`, until the window is closed or `max_frames`; the frames shown."""
    import mujoco
    import mujoco.viewer
    shown = 0
    viewer = mujoco.viewer.launch_passive(model, data, show_left_ui=False, show_right_ui=False)
    try:
        viewer.cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
        viewer.cam.fixedcamid = model.camera("track").id
        while viewer.is_running() and (max_frames is None or shown < max_frames):
            with viewer.lock():
                frame(shown)
            viewer.sync()
            shown += 1
            time.sleep(1.0 / fps)
    finally:
        _close(viewer)
    return shown


def _close(viewer) -> None:
    viewer.close()
    while viewer.is_running():   # let the viewer's thread finish before returning
        time.sleep(0.02)
    time.sleep(0.5)              # and its window be torn down (else GLFW may crash at exit)


_OWN_MODEL = "models/scene.xml"    # --model alone: the project's own file (an empty name is refused)


def main(argv=None) -> int:
    ap = Parser(prog="python -m slom_mj.view", description=__doc__,
                formatter_class=argparse.RawDescriptionHelpFormatter)
    add_sequence_arguments(ap)
    ap.add_argument("--speed", type=float, default=1.0, help="playback speed (default real time)")
    ap.add_argument("--frames", type=int, default=None, help="stop after this many frames")
    ap.add_argument("--model", nargs="?", const=_OWN_MODEL, default=None, metavar="FILE",
                    help="open the MJCF file itself (default models/scene.xml) at --keyframe and let MuJoCo "
                         "step it, instead of replaying a run")
    ap.add_argument("--keyframe", default=None, help="with --model: the keyframe to start from (default gait)")
    tokens = negative_values(argv)
    args = ap.parse_args(tokens)
    with user_errors(ap.prog):
        if args.keyframe is not None and args.model is None:
            raise CLIError("--keyframe: give --model too (a replay starts from its run's own states)")
        if args.model is not None:
            not_with(tokens, "--model (the file as plain MuJoCo steps it, nothing simulated first or written "
                     "into it)", ["--hops", "--controller", "--disturbance", "--height", "--engine", "--set",
                                  "--mjcf"])
            if args.model is not _OWN_MODEL and not args.model.strip():
                raise CLIError(f"--model {args.model!r}: give the path of an MJCF file (or --model alone for "
                               "models/scene.xml)")
        params = check_sequence_arguments(args)
        lo, hi = SPEED_RANGE
        if not (math.isfinite(args.speed) and lo <= args.speed <= hi):
            raise CLIError(f"--speed {args.speed!r}: must be a number in [{lo:g}, {hi:g}] (times real time: "
                           "a slower replay would hold more frames than memory)")
        if args.frames is not None and args.frames < 1:
            raise CLIError(f"--frames {args.frames}: must be at least 1")
        try:
            check_display()
        except DisplayError as exc:
            raise CLIError(str(exc)) from None
        if args.model is not None:
            keyframe = "gait" if args.keyframe is None else args.keyframe
            own = args.model is _OWN_MODEL
            load_keyframe(None if own else args.model, keyframe)    # a bad file or keyframe said first
            stage("view", f"stepping the model in MuJoCo's viewer at {args.speed:g} x real time"
                  + (f" for {args.frames} frames" if args.frames else "") + "; close the window to stop")
            shown = view_model(None if own else args.model, keyframe, args.speed, args.frames)
            name = "scene.xml" if own else os.path.basename(args.model)
            print(f"stepped {name} from its keyframe {keyframe!r} for {shown} frames")
            return 0
        stage("view", f"simulating {args.hops} hops on {args.engine}")
        result, _ = simulate(args.hops, args.controller, args.disturbance, args.height, params, args.engine)
        stage("view", f"replaying them at {args.speed:g} x real time"
              + (f" for {args.frames} frames (about {args.frames / 60:.0f} s)" if args.frames else ", looping")
              + "; close the window to stop")
        shown = view(result, args.speed, args.frames, params)
    print(f"replayed {shown} frames")
    return 0


def run() -> int:
    """The console script: MUJOCO_GL=glfw unless set, then the tool."""
    os.environ.setdefault("MUJOCO_GL", "glfw")
    return entry(main, files=True)


if __name__ == "__main__":
    exit_program(run())
