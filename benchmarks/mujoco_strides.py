"""Cost of a MuJoCo stride: strides per second, and the ratio of a stride's wall time to the
time of bare mj_step calls for the same number of steps, measured in one run (medians).

    python benchmarks/mujoco_strides.py [--n 30] [--timestep 5e-4]    -> one JSON object
"""
import argparse
import json
import statistics
import time

import mujoco

from slom_mj.mujoco_engine import MuJoCoEngine
from slom_mj.stride import Inputs, State

X = (1.39919415, 2.9190179, 0.14547024)  # the MuJoCo engine's fixed point at Delta s = 0.05 m


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=30)
    ap.add_argument("--timestep", type=float, default=5e-4)
    args = ap.parse_args(argv)
    e = MuJoCoEngine(timestep=args.timestep)
    s = State(*X)
    e.stride(s, Inputs(0.05))
    stride_t, loop_t, batch_t = [], [], []
    for _ in range(args.n):
        t = time.perf_counter()
        e.stride(s, Inputs(0.05))
        stride_t.append(time.perf_counter() - t)
        steps = e.steps_taken
        m, d = e.model, e.data
        mujoco.mj_resetDataKeyframe(m, d, 0)
        t = time.perf_counter()
        for _ in range(steps):
            mujoco.mj_step(m, d)
        loop_t.append(time.perf_counter() - t)
        mujoco.mj_resetDataKeyframe(m, d, 0)
        t = time.perf_counter()
        mujoco.mj_step(m, d, nstep=steps)
        batch_t.append(time.perf_counter() - t)
    med = statistics.median
    print(json.dumps(dict(
        benchmark="mujoco_strides", timestep=args.timestep, n=args.n, steps_per_stride=steps,
        stride_ms=1e3 * med(stride_t), strides_per_s=1 / med(stride_t),
        bare_mj_step_loop_ms=1e3 * med(loop_t), bare_mj_step_nstep_ms=1e3 * med(batch_t),
        ratio_to_mj_step_loop=med(s / b for s, b in zip(stride_t, loop_t)),
        ratio_to_mj_step_nstep=med(s / b for s, b in zip(stride_t, batch_t)), target_ratio=1.5)))


if __name__ == "__main__":
    main()
