"""python -m slom_mj.render: offscreen video of a hop sequence on the MuJoCo engine.

    python -m slom_mj.render [--hops 6] [--controller NAME --disturbance UAN --height 0.03]
                             [--fps 30] [--size 640x480] [--out renders/hops.mp4] [--gif]

Without --controller: the open-loop fixed point (Fig. 2.19), Delta s = 0.05 m every hop.
The camera follows the hopper; the steps are drawn where the hopper lands; a caption gives
the hop number and the controller.  Rendering is offscreen: MUJOCO_GL=egl by default,
falling back to osmesa (with a message) when EGL is not available.
"""
from __future__ import annotations

import os
import sys

if __name__ == "__main__" and "MUJOCO_GL" not in os.environ:
    os.environ["MUJOCO_GL"] = "egl"

import argparse  # noqa: E402
import math  # noqa: E402

import numpy as np  # noqa: E402

from .cli import CLIError, Parser, check_output_file, entry, negative_values, user_errors  # noqa: E402
from .params import parse_set  # noqa: E402

FALLBACK_FLAG = "SLOM_RENDER_FALLBACK"
MAX_SIZE = (1280, 960)   # the model's offscreen framebuffer (models/slom.xml, <visual><global>)


def simulate(hops: int, controller: str | None, disturbance: str, height: float, params):
    """Run the hop sequence on the MuJoCo engine; returns (trajectory, hop index per sample,
    landing heights, foot positions, caption label)."""
    from .stride import Trajectory
    from .terrain import Terrain
    terrain = Terrain(disturbance, height)
    if controller is None:
        from .analysis import nominal_fixed_point
        from .closed_loop import open_loop
        rmap, fp = nominal_fixed_point("mujoco", params)
        res = open_loop(rmap, fp.x, fp.u, hops, terrain)
        strides, ground, feet = res.strides, res.ground, res.x_foot
        label = "open loop, fixed point (Delta s = 0.05 m)"
    else:
        from .closed_loop import run
        from .controllers import PLANT_INPUTS, build, design_model
        plant, rmap = design_model("mujoco", params, PLANT_INPUTS[controller])
        c = build(controller, "mujoco", params).at_setpoint(plant.x_bar, plant.u_bar)
        res = run(rmap, c, plant.x_bar, terrain, max_hops=hops, trajectory=True, until_converged=False)
        strides = [h.stride for h in res.records]
        ground, feet = list(res.ground), list(res.x_foot)
        label = f"{controller}, {disturbance} step {height:+.3f} m"
    trajs = [r.trajectory for r in strides]
    traj, hop = Trajectory.chain(trajs, [tr.t[-1] for tr in trajs])
    return traj, hop, ground, feet, label


def scene_spec(params, ground, feet):
    """The model with visual-only step boxes under each stance (the collision terrain hidden)."""
    from .mujoco_engine import build_spec
    spec = build_spec(params)
    spec.geom("terrain").rgba = [0, 0, 0, 0]
    heights = [0.0] + list(ground)
    xs = list(feet) + [feet[-1] + 0.3] * (len(heights) - len(feet))
    edges = [xs[0] - 3.0] + [0.5 * (a + b) for a, b in zip(xs[:-1], xs[1:])] + [xs[-1] + 3.0]
    # a falling hopper can land behind its last foothold: the edges then never move back
    edges = list(np.maximum.accumulate(edges))
    for j, H in enumerate(heights):
        a, b = edges[j], edges[j + 1]
        if b - a < 1e-6:
            continue   # that stance left no ground of its own to draw
        spec.worldbody.add_geom(name=f"step{j}", type=mujoco_geom_box(), size=[(b - a) / 2, 0.4, 2.0],
                                pos=[(a + b) / 2, 0.0, H - 2.0], contype=0, conaffinity=0,
                                rgba=[0.62, 0.58, 0.52, 1] if j % 2 else [0.70, 0.67, 0.60, 1])
    return spec


def mujoco_geom_box():
    import mujoco
    return mujoco.mjtGeom.mjGEOM_BOX


def make_renderer(model, width: int, height: int):
    try:
        import mujoco
        return mujoco.Renderer(model, height=height, width=width)
    except Exception as exc:
        backend = os.environ.get("MUJOCO_GL", "")
        if backend == "egl" and not os.environ.get(FALLBACK_FLAG):
            print(f"render: EGL is not available ({exc}); falling back to osmesa", file=sys.stderr)
            os.environ["MUJOCO_GL"] = "osmesa"
            os.environ["PYOPENGL_PLATFORM"] = "osmesa"
            os.environ[FALLBACK_FLAG] = "1"
            os.execv(sys.executable, [sys.executable, "-m", "slom_mj.render"] + sys.argv[1:])
        raise CLIError(f"no working OpenGL backend for offscreen rendering (MUJOCO_GL={backend!r}: {exc}); "
                       "install libegl1 libegl-mesa0 libgbm1 libgl1-mesa-dri, or libosmesa6") from None


def probe_gl() -> None:
    """Fail fast (or fall back to osmesa) before any simulation if no GL backend works."""
    try:
        import mujoco
    except RuntimeError as exc:  # mujoco rejects an unknown MUJOCO_GL at import
        raise CLIError(f"no working OpenGL backend for offscreen rendering: {exc}") from None
    m = mujoco.MjModel.from_xml_string("<mujoco><worldbody><geom size='1'/></worldbody></mujoco>")
    make_renderer(m, 16, 16).close()


def caption(img: np.ndarray, text: str) -> np.ndarray:
    from PIL import Image, ImageDraw
    im = Image.fromarray(img)
    draw = ImageDraw.Draw(im)
    draw.rectangle([0, 0, im.width, 18], fill=(0, 0, 0))
    draw.text((6, 3), text, fill=(255, 255, 255))
    return np.asarray(im)


def render_frames(params, traj, hop, ground, feet, label, fps: float, width: int, height: int):
    import mujoco
    from .mujoco_engine import Coordinates
    spec = scene_spec(params, ground, feet)
    model = spec.compile()
    data = mujoco.MjData(model)
    coords = Coordinates(model, params)
    # the rotor's angle relative to the body, integrated over the whole sequence
    rel = traj.w_r - traj.qd[:, 3]
    angle = np.concatenate([[0.0], np.cumsum(0.5 * (rel[1:] + rel[:-1]) * np.diff(traj.t))])
    renderer = make_renderer(model, width, height)
    times = np.arange(traj.t[0], traj.t[-1], 1.0 / fps)
    frames = []
    cam = model.camera("track").id
    for t in times:
        i = min(int(np.searchsorted(traj.t, t)), traj.t.size - 1)
        qpos, _ = coords.to_mujoco(traj.q[i], traj.qd[i], traj.w_r[i], rotor_angle=angle[i])
        data.qpos[:] = qpos
        mujoco.mj_forward(model, data)
        renderer.update_scene(data, camera=cam)
        frames.append(caption(renderer.render(), f"hop {int(hop[i]) + 1}   {label}   t = {t:5.2f} s"))
    renderer.close()
    return frames


def video_writer():
    """mediapy, pointed at an ffmpeg: the system's, or the one imageio-ffmpeg ships."""
    import mediapy
    mediapy.set_ffmpeg(ffmpeg_exe())
    return mediapy


def ffmpeg_exe() -> str:
    import shutil
    exe = shutil.which("ffmpeg")
    if exe is None:
        import imageio_ffmpeg
        exe = imageio_ffmpeg.get_ffmpeg_exe()
    return exe


def read_frames(path: str) -> np.ndarray:
    """Decode a written video back into frames (N, H, W, 3), uint8: GIFs with Pillow, the
    rest with ffmpeg (mediapy's reader passes an option current ffmpeg no longer knows)."""
    import subprocess
    if path.endswith(".gif"):
        from PIL import Image, ImageSequence
        with Image.open(path) as im:
            return np.array([np.asarray(f.convert("RGB")) for f in ImageSequence.Iterator(im)])
    probe = subprocess.run([ffmpeg_exe(), "-i", path], capture_output=True, text=True)
    import re
    m = re.search(r"Video: .*?, (\d+)x(\d+)", probe.stderr)
    if m is None:
        raise CLIError(f"{path!r} does not decode as a video")
    w, h = int(m.group(1)), int(m.group(2))
    raw = subprocess.run([ffmpeg_exe(), "-v", "error", "-i", path, "-f", "rawvideo", "-pix_fmt", "rgb24", "-"],
                         capture_output=True, check=True).stdout
    return np.frombuffer(raw, np.uint8).reshape(-1, h, w, 3)


def parse_size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise CLIError(f"--size {text!r}: expected WIDTHxHEIGHT, e.g. 640x480") from None
    if w <= 0 or h <= 0:
        raise CLIError(f"--size {text!r}: width and height must be positive")
    if w > MAX_SIZE[0] or h > MAX_SIZE[1]:
        raise CLIError(f"--size {text!r}: at most {MAX_SIZE[0]}x{MAX_SIZE[1]} (the offscreen framebuffer)")
    return w, h


def main(argv=None) -> int:
    ap = Parser(prog="python -m slom_mj.render", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--hops", type=int, default=6)
    ap.add_argument("--controller", default=None, help="a controller name (default: open loop)")
    ap.add_argument("--disturbance", default="UAN", help="UAN, DAN, UDTN or DUTN")
    ap.add_argument("--height", type=float, default=0.0, help="step height H, m")
    ap.add_argument("--fps", type=float, default=30.0)
    ap.add_argument("--size", default="640x480", help="WIDTHxHEIGHT in pixels")
    ap.add_argument("--out", default=None, help="output file (default renders/hops.mp4, or .gif with --gif)")
    ap.add_argument("--gif", action="store_true", help="write a GIF instead of an mp4")
    ap.add_argument("--set", dest="sets", action="append", default=[], metavar="NAME=VALUE")
    args = ap.parse_args(negative_values(argv))
    with user_errors(ap.prog):
        params = parse_set(args.sets)
        width, height = parse_size(args.size)
        if not (math.isfinite(args.fps) and args.fps > 0):
            raise CLIError(f"--fps {args.fps!r}: must be a positive number")
        if args.hops < 1:
            raise CLIError(f"--hops {args.hops}: must be at least 1")
        out = check_output_file(args.out or os.path.join("renders", "hops.gif" if args.gif else "hops.mp4"),
                                "--out")
        if args.controller is not None:
            from .controllers import CONTROLLERS
            if args.controller not in CONTROLLERS:
                raise CLIError(f"unknown controller {args.controller!r}; choose from {', '.join(CONTROLLERS)}")
        from .terrain import Terrain
        Terrain(args.disturbance, args.height)
        probe_gl()
        traj, hop, ground, feet, label = simulate(args.hops, args.controller, args.disturbance,
                                                  args.height, params)
        frames = render_frames(params, traj, hop, ground, feet, label, args.fps, width, height)
        mediapy = video_writer()
        if args.gif or out.endswith(".gif"):
            mediapy.write_video(out, frames, fps=args.fps, codec="gif")
        else:
            mediapy.write_video(out, frames, fps=args.fps)
    print(f"wrote {out}: {len(frames)} frames, {width}x{height}, {args.fps:g} fps "
          f"({os.environ.get('MUJOCO_GL')})")
    return 0


if __name__ == "__main__":
    sys.exit(entry(main))
