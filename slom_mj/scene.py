"""The scene a render draws: the MuJoCo model with visual-only ground under each stance at
its landing height (the collision terrain hidden), a 10 cm scale bar, the caption; and the
arguments that say which hop sequence the render tool and the viewer simulate."""
from __future__ import annotations

import math

import numpy as np

from .cli import (CLIError, add_list_controllers, add_params, controller_help, params_from)
from .engines import ENGINE_CHOICES
from .errors import InputError
from .params import Params, overrides

SCALE_M = 0.1            # height of the scale bar drawn beside the first step, m
MAX_SIZE = (1280, 960)   # the largest frame: the model's offscreen framebuffer (models/scene.xml, <visual><global>)
MAX_HOPS = 100           # hops the tool (and the viewer) simulate at most: the frames stay in memory


def _ground_pieces(ground, feet):
    """(start, end, height) of each stretch of ground: the take-off ground, then each
    landing's, from midway between footholds; equal neighbours merged (no false edges)."""
    heights = [0.0] + list(ground)
    xs = list(feet) + [feet[-1] + 0.3] * (len(heights) - len(feet))
    edges = [xs[0] - 3.0] + [0.5 * (a + b) for a, b in zip(xs[:-1], xs[1:])] + [xs[-1] + 3.0]
    # a falling hopper can land behind its last foothold: the edges then never move back
    edges = list(np.maximum.accumulate(edges))
    pieces: list[list[float]] = []
    for j, H in enumerate(heights):
        a, b = edges[j], edges[j + 1]
        if b - a < 1e-6:
            continue   # that stance left no ground of its own to draw
        if pieces and abs(pieces[-1][2] - H) < 1e-9:
            pieces[-1][1] = b
        else:
            pieces.append([a, b, H])
    return pieces


def scene_spec(params: Params, ground, feet):
    """The model with visual-only ground under each stance at its height, and a scale bar
    (the collision terrain hidden)."""
    import mujoco
    from .mujoco_engine import build_spec
    spec = build_spec(params)
    spec.geom("terrain").rgba = [0, 0, 0, 0]
    box = mujoco.mjtGeom.mjGEOM_BOX
    for j, (a, b, H) in enumerate(_ground_pieces(ground, feet)):
        shade = [0.70, 0.67, 0.60, 1] if abs(H) < 1e-9 else [0.80, 0.55, 0.35, 1] if H > 0 else [0.45, 0.50, 0.62, 1]
        spec.worldbody.add_geom(name=f"step{j}", type=box, size=[(b - a) / 2, 0.4, 2.0],
                                pos=[(a + b) / 2, 0.0, H - 2.0], contype=0, conaffinity=0, rgba=shade)
    x0 = feet[0] - 0.5
    spec.worldbody.add_geom(name="scale", type=box, size=[0.004, 0.005, SCALE_M / 2],
                            pos=[x0, -0.45, SCALE_M / 2], contype=0, conaffinity=0, rgba=[0.1, 0.1, 0.1, 1])
    for k in range(3):
        spec.worldbody.add_geom(name=f"scale_tick{k}", type=box, size=[0.02, 0.005, 0.002],
                                pos=[x0, -0.45, k * SCALE_M / 2], contype=0, conaffinity=0,
                                rgba=[0.1, 0.1, 0.1, 1])
    return spec


CAMERAS = ("side", "follow")   # a still side view framing the whole sequence; the body-tracking one
TRACE_DT = 0.01                # s between the points of the body's traced path
TRACE_MAX = 3000               # points of the traced path at most (the scene's geoms)


def side_camera(traj, ground, width: int, height: int, fovy_deg: float):
    """A still camera from the side (looking along +y) that frames the whole sequence at its
    true scale: every body position, each ground's height and a margin, so the ground stays
    still and a step is as big as it is."""
    import mujoco
    # the body's CG, its foot (about 0.65 m behind and below it) and the scale bar
    x = np.concatenate([traj.q[:, 0], traj.q[:, 0] - 0.7, [traj.q[0, 0] - 0.6]])
    z_lo = min(min(ground), 0.0) - 0.05
    z_hi = float(np.max(traj.q[:, 1])) + 0.35                       # the body's top above its CG
    half_w, half_h = 0.5 * np.ptp(x) + 0.35, 0.5 * (z_hi - z_lo) + 0.05
    tan = math.tan(math.radians(fovy_deg) / 2)
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = [0.5 * (x.min() + x.max()), 0.0, 0.5 * (z_lo + z_hi)]
    cam.distance = max(half_h / tan, half_w / (tan * width / height))
    cam.azimuth, cam.elevation = 90.0, 0.0
    return cam


def add_trace(scene, points: np.ndarray, rgba=(0.9, 0.2, 0.1, 1.0)) -> None:
    """The body's path so far: small spheres at `points` (N x 3, world), as many as the
    scene has room for."""
    import mujoco
    room = scene.maxgeom - scene.ngeom
    for p in points[-min(room, TRACE_MAX):]:
        mujoco.mjv_initGeom(scene.geoms[scene.ngeom], mujoco.mjtGeom.mjGEOM_SPHERE,
                            np.array([0.006, 0.0, 0.0]), np.asarray(p, dtype=float), np.eye(3).ravel(),
                            np.asarray(rgba, dtype=np.float32))
        scene.ngeom += 1


def side_by_side(left: list[np.ndarray], right: list[np.ndarray]) -> list[np.ndarray]:
    """Two renders as one, left and right on one clock (the shorter holds its last frame)."""
    if not left or not right:
        raise InputError("side_by_side: both renders need at least one frame")
    n = max(len(left), len(right))
    pad = lambda f: list(f) + [f[-1]] * (n - len(f))  # noqa: E731
    return [np.hstack([a, b]) for a, b in zip(pad(left), pad(right))]


def caption(img: np.ndarray, text: str) -> np.ndarray:
    """The text in a black band at the top, on two lines at most (it breaks at double
    spaces, between its parts; what a narrow frame has no room for is left out)."""
    from PIL import Image, ImageDraw
    im = Image.fromarray(img)
    draw = ImageDraw.Draw(im)
    lines: list[str] = []
    for part in text.split("  "):
        if lines and draw.textlength(f"{lines[-1]}  {part}") <= im.width - 12:
            lines[-1] = f"{lines[-1]}  {part}"
        else:
            lines.append(part)
    lines = lines[:2]
    draw.rectangle([0, 0, im.width, 4 + 13 * len(lines)], fill=(0, 0, 0))
    for j, line in enumerate(lines):
        draw.text((6, 3 + 13 * j), line, fill=(255, 255, 255))
    return np.asarray(im)


def add_sequence_arguments(ap) -> None:
    """The arguments that say which hop sequence to simulate (this tool and the viewer's)."""
    ap.add_argument("--hops", type=int, default=6, help="hops (default 6)")
    ap.add_argument("--controller", default=None, help=controller_help("a controller name (default: open loop)"))
    add_list_controllers(ap)
    ap.add_argument("--disturbance", default=None, help="UAN, DAN, UDTN or DUTN (default UAN); needs --height")
    ap.add_argument("--height", type=float, default=None, help="step height H, m (default 0: flat ground)")
    add_params(ap)
    ap.add_argument("--engine", default="mujoco", choices=ENGINE_CHOICES,
                    help="the engine that simulates the hops (default mujoco); every engine's strides "
                         "are drawn through the MuJoCo model")


def check_sequence_arguments(args) -> Params:
    """Those arguments, checked before any work; returns the hopper's Params."""
    from .terrain import Terrain
    params = params_from(args)
    if args.hops < 1:
        raise CLIError(f"--hops {args.hops}: must be at least 1")
    if args.hops > MAX_HOPS:
        raise CLIError(f"--hops {args.hops}: at most {MAX_HOPS} (every hop's frames are held in memory)")
    if args.controller is not None:
        from .controllers import CONTROLLERS
        if args.controller not in CONTROLLERS:
            raise CLIError(f"unknown controller {args.controller!r}; choose from {', '.join(CONTROLLERS)}")
    if args.disturbance is not None and args.height is None:
        raise CLIError(f"--disturbance {args.disturbance}: give its step height with --height H (m); "
                       "without one the ground is flat")
    args.disturbance = args.disturbance or "UAN"
    args.height = 0.0 if args.height is None else args.height
    Terrain(args.disturbance, args.height)
    return params


def simulate(hops: int, controller: str | None, disturbance: str, height: float, params: Params,
             engine: str = "mujoco"):
    """The tool's run on `engine` (default the MuJoCo engine): the open-loop fixed point,
    or the named controller (designed on that engine) for all `hops` hops; returns
    (result, caption label).  The plant, its setpoint and the controller are the basin
    tool's own (`basin.runs.plant` and `controller`): on the compliant engine with a finite
    mu the loop regulates about the plant's own gait, where the foot slides, as the basin's
    runs do (before, the render regulated about the no-slip gait and drew a fall that the
    basin's loop does not have)."""
    from .basin.runs import controller as designed, plant
    from .controllers import PLANT_INPUTS
    from .terrain import Terrain
    terrain = Terrain(disturbance, height)
    changed = overrides(params)
    if controller is None:
        from .closed_loop import open_loop
        design, rmap = plant(engine, changed, ("ds",))
        step = f", {disturbance} step {height:+.3f} m" if height else ""
        return (open_loop(rmap, design.x_bar, design.u_bar, hops, terrain),
                f"open loop, fixed point (Delta s = 0.05 m){step}, {engine}")
    from .closed_loop import run
    design, rmap = plant(engine, changed, PLANT_INPUTS[controller])
    c = designed(controller, "same", engine, changed).at_setpoint(design.x_bar, design.u_bar)
    res = run(rmap, c, design.x_bar, terrain, max_hops=hops, trajectory=True, until_converged=False)
    return res, f"{controller}, {disturbance} step {height:+.3f} m" + ("" if engine == "mujoco" else f", {engine}")
