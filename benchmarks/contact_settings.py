"""The compliant engine's settings study (JSON): how the stride of "mujoco-contact" moves
with its contact's time constant and its timestep, and what a stride costs beside the
rigid "mujoco" engine's.

* accuracy: one stride from the reference's fixed point (Delta s = 0.05 m level, the same
  after a 0.5 m drop, Delta s = 0.15 m level) against the reference at rtol 1e-12, for the
  solref time constant at 2, 4 and 8 timesteps (0.5 ms), and for the timestep halved twice
  (time constant 2 timesteps), with the fitted order; the slip, penetration and impact
  steps of each stride;
* cost: the median wall time of one stride on each MuJoCo engine, over interleaved rounds in
  this one process, and their ratio.

    python benchmarks/contact_settings.py [--quick]
"""
import argparse
import json
import time

import numpy as np

from slom_mj.analysis import nominal_fixed_point
from slom_mj.engines import make_engine
from slom_mj.stride import Inputs, State

CASES = ((0.05, 0.0), (0.05, -0.5), (0.15, 0.0))
TIMECONSTS = (2.0, 4.0, 8.0)
TIMESTEPS = (5e-4, 2.5e-4, 1.25e-4)


def accuracy(cases, timeconsts, timesteps) -> dict:
    exact = make_engine("reference", rtol=1e-12, atol=1e-12)
    out = {}
    for ds, H in cases:
        _, fp = nominal_fixed_point("reference", ds=ds)
        s = State.from_vector(fp.x)
        x_ref = exact.stride(s, Inputs(ds), landing_height=H).state.x
        rows = []
        for tc in timeconsts:
            for dt in (timesteps if tc == timeconsts[0] else timesteps[:1]):
                res = make_engine("mujoco-contact", timestep=dt, timeconst=tc).stride(s, Inputs(ds),
                                                                                     landing_height=H)
                rows.append(dict(timeconst=tc, timestep=dt, status=res.status,
                                 error=float(np.max(np.abs(res.state.x - x_ref))) if res.ok else None,
                                 slip=res.slip, penetration=res.penetration, impact_steps=res.impact_steps))
        base = [r for r in rows if r["timeconst"] == timeconsts[0]]
        errs = [r["error"] for r in base]
        order = (float(np.polyfit(np.log(timesteps), np.log(errs), 1)[0])
                 if len(base) > 1 and all(e for e in errs) else None)
        out[f"ds={ds:g},H={H:g}"] = dict(rows=rows, fitted_order=order)
    return out


def cost(rounds: int) -> dict:
    s = State.from_vector(nominal_fixed_point("reference")[1].x)
    engines = {n: make_engine(n) for n in ("mujoco", "mujoco-contact")}
    times = {n: [] for n in engines}
    for e in engines.values():   # warm: the callback, the first allocations
        e.stride(s, Inputs(0.05))
    for _ in range(rounds):
        for n, e in engines.items():
            t = time.perf_counter()
            e.stride(s, Inputs(0.05))
            times[n].append(time.perf_counter() - t)
    med = {n: float(np.median(v)) for n, v in times.items()}
    return dict(rounds=rounds, median_stride_s=med, ratio_contact_to_rigid=med["mujoco-contact"] / med["mujoco"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="one case, two time constants, two timesteps (seconds)")
    args = ap.parse_args()
    if args.quick:
        acc = accuracy(CASES[:1], TIMECONSTS[:2], TIMESTEPS[:2])
        rounds = 5
    else:
        acc = accuracy(CASES, TIMECONSTS, TIMESTEPS)
        rounds = 41
    print(json.dumps(dict(accuracy=acc, cost=cost(rounds)), indent=1))


if __name__ == "__main__":
    from slom_mj.program import script
    raise SystemExit(script(main))
