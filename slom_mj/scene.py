"""The scene a render draws: the MuJoCo model with visual-only ground under each stance at
its landing height (the collision terrain hidden), a 10 cm scale bar, the caption; and the
arguments that say which hop sequence the render tool and the viewer simulate."""
from __future__ import annotations

import numpy as np

from .cli import (CLIError, add_list_controllers, add_params, controller_help, params_from)
from .engines import ENGINE_CHOICES
from .params import Params

SCALE_M = 0.1            # height of the scale bar drawn beside the first step, m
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


def caption(img: np.ndarray, text: str) -> np.ndarray:
    from PIL import Image, ImageDraw
    im = Image.fromarray(img)
    draw = ImageDraw.Draw(im)
    draw.rectangle([0, 0, im.width, 18], fill=(0, 0, 0))
    draw.text((6, 3), text, fill=(255, 255, 255))
    return np.asarray(im)


def add_sequence_arguments(ap) -> None:
    """The arguments that say which hop sequence to simulate (this tool and the viewer's)."""
    ap.add_argument("--hops", type=int, default=6, help="hops (default 6)")
    ap.add_argument("--controller", default=None, help=controller_help("a controller name (default: open loop)"))
    add_list_controllers(ap)
    ap.add_argument("--disturbance", default="UAN", help="UAN, DAN, UDTN or DUTN")
    ap.add_argument("--height", type=float, default=0.0, help="step height H, m")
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
    Terrain(args.disturbance, args.height)
    return params
