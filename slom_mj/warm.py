"""python -m slom_mj.warm: build the compiled parts now, so that no tool compiles on its
first run.

Two parts of the project are machine code built on first use and cached on disk: the
reference stride in numba (`reference/compiled/`, about 40 s to compile; cached beside its
source, or in numba's user-wide cache where the package folder is read-only) and MuJoCo's
C steps (`mujoco_engine/phase2.c`, about 1 s; cached in the package folder or
in $XDG_CACHE_HOME/slom_mj).  This runs one stride and one drop on the compiled reference
engine (every compiled function the tools call) and one stride on each MuJoCo engine; then
it designs the main job's controllers (the fixed point and linearization of the MuJoCo and
reference engines, which the disk cache of `slom_mj.cache` keeps), and prints what each
took.  `setup.sh` runs it."""
from __future__ import annotations

import time

from .program import exit_program


def warm() -> dict[str, float]:
    """Compile (or load from the cache) every compiled part; seconds each took."""
    from .engines import make_engine
    from .stride import Inputs, State
    took = {}
    state, inputs = State(1.4, 0.5, 0.1), Inputs(0.05, 0.1)
    t0 = time.perf_counter()
    ref = make_engine("reference")
    if not ref.compiled:
        raise SystemExit("python -m slom_mj.warm: numba is not installed: nothing to compile "
                         "(pip install 'slom_mj[fast]')")
    for traj in (False, True):
        ref.stride(state, inputs, trajectory=traj)
        q = [0.0, 1.0, ref.params.L_to - 0.05, 1.6]
        ref.drop(q, [0.0, -1.0, 0.0, 0.1], trajectory=traj)
    took["reference (numba)"] = time.perf_counter() - t0
    for name in ("mujoco", "mujoco-contact"):
        t0 = time.perf_counter()
        make_engine(name).stride(state, inputs)
        took[f"{name} (C steps)"] = time.perf_counter() - t0
    from .controllers import design_model
    t0 = time.perf_counter()
    for name in ("mujoco", "reference"):    # the main job's (python -m slom_mj.basin)
        design_model(name)
    took["the main job's designs (cached)"] = time.perf_counter() - t0
    return took


def main(argv=None) -> int:
    from .cli import Parser
    Parser(prog="python -m slom_mj.warm", description=__doc__).parse_args(argv)   # --help, --version
    for what, seconds in warm().items():
        print(f"warm: {what}: {seconds:.1f} s")
    return 0


def run() -> int:
    from .cli import entry
    return entry(main)


if __name__ == "__main__":
    exit_program(run())
