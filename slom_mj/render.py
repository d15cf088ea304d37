"""Offscreen renders of hop sequences on the MuJoCo model, as a library and as a tool.

Library (never changes the process; it needs MUJOCO_GL set before mujoco is imported)::

    import os; os.environ["MUJOCO_GL"] = "egl"           # or "osmesa"
    from slom_mj import render
    frames = render.render(result)                       # a ClosedLoopResult, strides, a Trajectory
    render.show(frames)                                  # in Jupyter
    render.write_video("hops.gif", frames)

Tool::

    python -m slom_mj.render [--hops 6] [--controller NAME --disturbance UAN --height 0.03]
                             [--fps 30] [--size 640x480] [--out out/hops.mp4] [--gif]

Without --controller: the open-loop fixed point (Fig. 2.19), Delta s = 0.05 m every hop.
A still side camera frames the whole run at its true scale (--camera follow tracks the body);
each landing's ground is drawn at its height, with a 10 cm scale and the body's path traced;
a caption gives the hop, the run, the state and the time; --compare ENGINE adds a second
engine's run beside it.  The tool picks MUJOCO_GL=egl
when it is unset and falls back to osmesa (with a message) when EGL is not available.
"""
from __future__ import annotations

import argparse
import math
import os
import sys

import numpy as np

from .errors import RenderError, import_mujoco_for_rendering
from .program import exit_program
from .progress import Progress, stage
from .cli import CLIError, Parser, check_output_file, negative_values, user_errors
from .engines import ENGINE_CHOICES
from .params import Params, check_params
from .errors import InputError, check_flag
from .scene import (CAMERAS, MAX_SIZE, SCALE_M, TRACE_DT, add_sequence_arguments, add_trace,  # noqa: F401
                    caption, check_sequence_arguments, scene_spec, side_by_side, side_camera, simulate)
from .video import FPS_RANGE, VIDEO_SUFFIXES, check_fps, ffmpeg_exe, read_frames, show, write_video  # noqa: F401

__all__ = ["RenderError", "ffmpeg_exe", "main", "read_frames", "render", "run", "scene_spec", "show", "side_by_side",
           "simulate", "write_video"]

FALLBACK_FLAG = "SLOM_RENDER_FALLBACK"
MAX_FRAME_BYTES = 2 << 30   # the frames of one render, held in memory at once
GL_PACKAGES = "libegl1 libegl-mesa0 libgbm1 libgl1-mesa-dri (EGL) or libosmesa6 (OSMesa)"


def _sequence(obj):
    """(trajectory on one clock, hop index per sample, landing heights, foot positions,
    states) of a ClosedLoopResult, an OpenLoopResult, a list of StrideResults or a
    Trajectory; states[k]: x(k), the standard position hop k starts from, as the run
    reports it (None for the first hop of a list of strides or a trajectory)."""
    from .closed_loop import ClosedLoopResult, OpenLoopResult
    from .stride import StrideResult, Trajectory
    if isinstance(obj, Trajectory):
        return obj, np.zeros(obj.t.size, dtype=int), [0.0], [0.0], [None]
    if isinstance(obj, ClosedLoopResult):
        strides, ground, feet = [h.stride for h in obj.records], list(obj.ground), list(obj.x_foot)
    elif isinstance(obj, OpenLoopResult):
        strides, ground, feet = obj.strides, obj.ground, obj.x_foot
    elif isinstance(obj, (list, tuple)) and obj and all(isinstance(r, StrideResult) for r in obj):
        strides = list(obj)
        ground = [r.state.y_ground if r.ok else math.nan for r in strides]
        feet = [0.0] + [r.state.x_foot for r in strides if r.ok]
    elif isinstance(obj, (list, tuple)) and not obj:
        raise InputError("nothing to render: the list of strides is empty")
    else:
        raise InputError(f"cannot render a {type(obj).__name__}: give a ClosedLoopResult, an "
                         "OpenLoopResult, a list of StrideResults or a Trajectory")
    # a run that fell is drawn up to the last instant it has: its failed stride may carry
    # no trajectory (it ended before one began)
    strides = list(strides)
    while strides and strides[-1].trajectory is None and not strides[-1].ok:
        last = strides.pop()
        if not strides:
            raise InputError(f"nothing to draw: the first stride failed before any motion "
                             f"({last.status}: {last.reason})")
    trajs = [r.trajectory for r in strides]
    if not trajs or any(tr is None for tr in trajs):
        raise InputError("the strides carry no trajectory: run them with trajectory=True")
    ground = [g if math.isfinite(g) else ground[k - 1] if k else 0.0 for k, g in enumerate(ground)]
    traj, hop = Trajectory.chain(trajs, [tr.t[-1] for tr in trajs])
    first = np.asarray(obj.x0)[:3] if isinstance(obj, ClosedLoopResult) else None
    states = [first] + [None if r.state is None else r.state.x for r in strides]
    return traj, hop, ground, feet, states


def make_renderer(model, width: int, height: int):
    """mujoco.Renderer, or RenderError naming MUJOCO_GL and what to set."""
    import warnings
    backend = os.environ.get("MUJOCO_GL")
    try:
        import mujoco
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")   # GLFW's own warnings when it finds no display
            return mujoco.Renderer(model, height=height, width=width)
    except Exception as exc:
        if backend is None:
            raise RenderError("no OpenGL context for offscreen rendering: MUJOCO_GL is not set; set "
                              "MUJOCO_GL=egl (or osmesa) before mujoco is first imported") from None
        raise RenderError(f"no working OpenGL backend for offscreen rendering (MUJOCO_GL={backend!r}: "
                          f"{' '.join(str(exc).split())}); set MUJOCO_GL=egl or osmesa, with "
                          f"{GL_PACKAGES} installed") from None


def render(obj, width: int = 640, height: int = 480, fps: float = 30.0, label: str = "",
           params: Params | None = None, camera: str = "side", trace: bool = True,
           progress: bool = False, first_hop: int = 1) -> list[np.ndarray]:
    """Frames (height x width x 3, uint8) of a hop sequence, `fps` a second of its time.

    Parameters
    ----------
    obj : ClosedLoopResult, OpenLoopResult, list of StrideResult, or Trajectory
        What to draw; strides and closed loops need trajectory=True.
    width, height : int
        Pixels, at most 1280 x 960.
    fps : float
        Frames per second of simulated time.
    label : str
        Caption text beside the hop number and the time.
    params : Params
        The hopper drawn (default: the nominal one).
    camera : str
        ``"side"`` (default): a still side view framing the whole sequence at its true scale
        (the ground stays still); ``"follow"``: a camera that tracks the body.
    trace : bool
        Draw the body's path so far (default True).
    progress : bool
        A bar of the frames drawn, with their total, on standard error (the tool's).
    first_hop : int
        The number the first hop drawn is captioned with (default 1; a stride of a longer
        run, as the environment draws it, its own).

    Each frame's caption gives the hop, the label, the landing height and the state at the
    hop's standard position, x = [theta, ldot, thetadot].

    Raises
    ------
    RenderError
        No OpenGL context (MUJOCO_GL unset, not working, or a value MuJoCo does not know).
    """
    import_mujoco_for_rendering()
    import mujoco
    from .mujoco_engine import Coordinates
    check_params(params)
    params = params or Params()
    check_fps(fps, "fps")
    if not isinstance(label, str):
        raise InputError(f"label={label!r}: must be text (the caption's words), a str")
    check_flag(trace, "render trace")
    check_flag(progress, "render progress")
    if isinstance(first_hop, bool) or not isinstance(first_hop, (int, np.integer)) or first_hop < 0:
        raise InputError(f"first_hop={first_hop!r}: must be a whole number >= 0 (the first hop's number)")
    if camera not in CAMERAS:
        raise InputError(f"camera={camera!r}: choose one of {', '.join(CAMERAS)}")
    for name, v, most in (("width", width, MAX_SIZE[0]), ("height", height, MAX_SIZE[1])):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not 1 <= v <= most:
            raise InputError(f"{name}={v!r}: must be a whole number of pixels in [1, {most}] (the "
                             "offscreen framebuffer)")
    if not (0 < width <= MAX_SIZE[0] and 0 < height <= MAX_SIZE[1]):
        raise InputError(f"size {width}x{height}: at most {MAX_SIZE[0]}x{MAX_SIZE[1]} (the offscreen framebuffer)")
    traj, hop, ground, feet, states = _sequence(obj)
    n_frames = int(math.ceil((traj.t[-1] - traj.t[0]) * fps))
    if n_frames * width * height * 3 > MAX_FRAME_BYTES:
        raise InputError(f"{n_frames} frames of {width}x{height} at {fps:g} fps would take "
                         f"{n_frames * width * height * 3 / 2**30:.1f} GiB, over the "
                         f"{MAX_FRAME_BYTES / 2**30:g} GiB a render holds: render fewer hops, "
                         "fewer frames a second or smaller frames")
    model = scene_spec(params, ground, feet).compile()
    renderer = make_renderer(model, width, height)
    data = mujoco.MjData(model)
    coords = Coordinates(model, params)
    # the rotor's angle relative to the body, integrated over the whole sequence
    rel = traj.w_r - traj.qd[:, 3]
    angle = np.concatenate([[0.0], np.cumsum(0.5 * (rel[1:] + rel[:-1]) * np.diff(traj.t))])
    frames = []
    cam = (side_camera(traj, ground, width, height, float(model.vis.global_.fovy)) if camera == "side"
           else model.camera("track").id)
    path = np.column_stack([traj.q[:, 0], np.zeros(traj.t.size), traj.q[:, 1]])   # the body's CG
    dots = np.unique(np.searchsorted(traj.t, np.arange(traj.t[0], traj.t[-1], TRACE_DT)))
    times = np.arange(traj.t[0], traj.t[-1], 1.0 / fps)
    bar = Progress(progress, f"frames{' (' + label + ')' if label else ''}", "frame", total=times.size)
    for t in times:
        i = min(int(np.searchsorted(traj.t, t)), traj.t.size - 1)
        data.qpos[:], _ = coords.to_mujoco(traj.q[i], traj.qd[i], traj.w_r[i], rotor_angle=angle[i])
        mujoco.mj_forward(model, data)
        renderer.update_scene(data, camera=cam)
        if trace:
            add_trace(renderer.scene, path[dots[dots <= i]])
        k = int(hop[i])
        H = ground[min(k, len(ground) - 1)]
        # the standard position this hop started from, x(k) = [theta, ldot, thetadot], as
        # the run reports it (a trajectory's sample there is a step's, off by mm/s on MuJoCo)
        x = states[k] if k < len(states) else None
        state = f"x({k}) = [{x[0]:.3f}, {x[1]:.3f}, {x[2]:+.3f}]" if x is not None else ""
        frames.append(caption(renderer.render(), f"hop {k + first_hop}  {label}  ground {H:+.3f} m  {state}  "
                                                 f"t = {t:5.2f} s  (bar {SCALE_M * 100:.0f} cm)"))
        bar.tick()
    bar.close()
    renderer.close()
    return frames


# --- the tool ----------------------------------------------------------------------------------

def parse_size(text: str) -> tuple[int, int]:
    if not isinstance(text, str):
        raise CLIError(f"--size {text!r}: expected WIDTHxHEIGHT, e.g. 640x480")
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise CLIError(f"--size {text!r}: expected WIDTHxHEIGHT, e.g. 640x480") from None
    if w <= 0 or h <= 0:
        raise CLIError(f"--size {text!r}: width and height must be positive")
    if w < 16 or h < 16 or w % 2 or h % 2:
        raise CLIError(f"--size {text!r}: width and height must be even and at least 16 (a video's 4:2:0 "
                       "colour, which players and browsers expect, halves them)")
    if w > MAX_SIZE[0] or h > MAX_SIZE[1]:
        raise CLIError(f"--size {text!r}: at most {MAX_SIZE[0]}x{MAX_SIZE[1]} (the offscreen framebuffer)")
    return w, h


def _probe_gl() -> None:
    """Make a tiny renderer: RenderError (or CLIError for a name MuJoCo rejects) if none works."""
    try:
        import mujoco
    except RuntimeError as exc:  # mujoco rejects an unknown MUJOCO_GL at import
        raise CLIError(f"no working OpenGL backend for offscreen rendering: {exc}") from None
    m = mujoco.MjModel.from_xml_string("<mujoco><worldbody><geom size='1'/></worldbody></mujoco>")
    make_renderer(m, 16, 16).close()


def main(argv=None) -> int:
    ap = Parser(prog="python -m slom_mj.render", description=__doc__,
                formatter_class=argparse.RawDescriptionHelpFormatter)
    add_sequence_arguments(ap)
    ap.add_argument("--fps", type=float, default=30.0, help="frames a second of the hopper's time, and of the video (default 30: real time)")
    ap.add_argument("--size", default="640x480", help="WIDTHxHEIGHT in pixels (at most 1280x960)")
    ap.add_argument("--out", default=None, help="output file (default out/hops.mp4, or .gif with --gif)")
    ap.add_argument("--gif", action="store_true", help="write a GIF instead of an mp4")
    ap.add_argument("--camera", default="side", choices=CAMERAS,
                    help="side: a still view framing the whole run at its true scale (default); "
                         "follow: a camera that tracks the body")
    ap.add_argument("--no-trace", action="store_true", help="do not draw the body's path")
    ap.add_argument("--compare", default=None, metavar="ENGINE", choices=ENGINE_CHOICES,
                    help="the same run on a second engine, drawn beside the first (each half "
                         "--size wide)")
    args = ap.parse_args(negative_values(argv))
    with user_errors(ap.prog):
        params = check_sequence_arguments(args)
        width, height = parse_size(args.size)
        if not (math.isfinite(args.fps) and args.fps > 0):
            raise CLIError(f"--fps {args.fps!r}: must be a positive number")
        check_fps(args.fps, "--fps")
        if args.out is not None and not args.out.strip():
            raise CLIError(f"--out {args.out!r}: give a file name ending in {' or '.join(VIDEO_SUFFIXES)} (or leave "
                           "--out out for the default out/hops.mp4)")
        if args.compare is not None and args.compare == args.engine:
            raise CLIError(f"--compare {args.compare}: that is the --engine itself (default mujoco); name another "
                           "engine to draw beside it")
        out = check_output_file(args.out or os.path.join("out", "hops.gif" if args.gif else "hops.mp4"), "--out",
                                (".gif",) if args.gif else VIDEO_SUFFIXES)
        try:
            _probe_gl()
        except RenderError as exc:
            if _fall_back(argv, exc):
                return 0   # not reached: the tool has re-run itself on OSMesa
            raise CLIError(str(exc)) from None
        stage("render", f"simulating {args.hops} hops on {args.engine}")
        result, label = simulate(args.hops, args.controller, args.disturbance, args.height, params, args.engine)
        draw = dict(fps=args.fps, params=params, camera=args.camera, trace=not args.no_trace, progress=True)
        other = None
        if args.compare is None:
            frames = render(result, width, height, label=label, **draw)
        else:
            stage("render", f"simulating {args.hops} hops on {args.compare}")
            other, other_label = simulate(args.hops, args.controller, args.disturbance, args.height, params,
                                          args.compare)
            def named(text, engine):
                return text if engine in text else f"{text}, {engine}"
            frames = side_by_side(render(result, width // 2, height, label=named(label, args.engine), **draw),
                                  render(other, width // 2, height, label=named(other_label, args.compare),
                                         **draw))
            width = 2 * (width // 2)
        write_video(out, frames, args.fps, gif=args.gif or out.endswith(".gif"))
    print(f"wrote {out}: {len(frames)} frames, {width}x{height}, {args.fps:g} fps "
          f"({os.environ.get('MUJOCO_GL')})")
    for engine, run_ in ((args.engine, result), (args.compare, other)):
        fell = fall_of(run_)                          # a fall is a result: said, with its hop and why
        if fell:
            print(f"the hopper fell on {engine} {fell}")
    return 0


def fall_of(run_) -> str:
    """'at hop k (why)' of a closed or open loop that fell, '' otherwise."""
    from .closed_loop import OpenLoopResult
    if run_ is None:
        return ""
    if isinstance(run_, OpenLoopResult):
        bad = [(k, r) for k, r in enumerate(run_.strides) if not r.ok]
        return f"at hop {bad[0][0]} ({bad[0][1].status}: {bad[0][1].reason})" if bad else ""
    if getattr(run_, "status", None) == "fell":
        return f"at hop {run_.fail_hop} ({run_.reason})"
    return ""


def _fall_back(argv, exc) -> bool:
    """The tool (never the library) re-runs itself on OSMesa when EGL does not start."""
    if os.environ.get("MUJOCO_GL") != "egl" or os.environ.get(FALLBACK_FLAG):
        return False
    print(f"render: EGL is not available ({exc}); falling back to osmesa", file=sys.stderr)
    env = dict(os.environ, MUJOCO_GL="osmesa", PYOPENGL_PLATFORM="osmesa", **{FALLBACK_FLAG: "1"})
    args = list(sys.argv[1:] if argv is None else argv)
    os.execve(sys.executable, [sys.executable, "-m", "slom_mj.render"] + args, env)
    return True


def run() -> int:
    """The console script: MUJOCO_GL=egl unless set, then the tool."""
    from .cli import entry
    os.environ.setdefault("MUJOCO_GL", "egl")
    return entry(main, files=True)


if __name__ == "__main__":
    exit_program(run())
