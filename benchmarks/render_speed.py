"""Render speed: frames per second at 640x480 (offscreen, MUJOCO_GL as set; default egl).

    python benchmarks/render_speed.py [--frames 60] [--quick]     -> one JSON object

--quick: 10 frames at 160x120 (seconds): that the benchmark runs.
"""
import argparse
import json
import os
import statistics
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402

from slom_mj.mujoco_engine import build_model  # noqa: E402
from slom_mj.params import Params  # noqa: E402
from _flags import at_least, image_size, quick_sets  # noqa: E402


WARM_UP = 5     # frames rendered before the timed ones
FRAMES_MAX = 10_000   # at about 60 frames a second on the CPU, three minutes


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=at_least(WARM_UP + 1, FRAMES_MAX), default=60,
                    help=f"frames rendered (the first {WARM_UP} warm up and are not timed; at most "
                         f"{FRAMES_MAX}, a few minutes)")
    ap.add_argument("--size", type=image_size, default=(640, 480), help="WIDTHxHEIGHT (default 640x480)")
    ap.add_argument("--quick", action="store_true", help="10 frames at 160x120 (seconds)")
    args = ap.parse_args(argv)
    quick_sets(ap, args, "frames", "size", argv=argv)
    if args.quick:
        args.frames, args.size = 10, (160, 120)
    w, h = args.size
    m = build_model(Params())
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    r = mujoco.Renderer(m, height=h, width=w)
    times = []
    for k in range(args.frames):
        d.qpos[3] = 0.1 * k
        mujoco.mj_forward(m, d)
        t = time.perf_counter()
        r.update_scene(d, camera="track")
        r.render()
        times.append(time.perf_counter() - t)
    med = statistics.median(times[WARM_UP:])
    print(json.dumps(dict(benchmark="render_speed", backend=os.environ["MUJOCO_GL"], size=f"{w}x{h}",
                          frames=args.frames, median_frame_ms=1e3 * med, fps=1 / med, quick=args.quick)))


if __name__ == "__main__":
    from slom_mj.program import script
    raise SystemExit(script(main))
