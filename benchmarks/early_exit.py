"""Is stopping a run at convergence safe?  The basin search stops a closed loop as soon as
it meets the criterion (max |x - xbar| < 1e-4 after the step, (3.6); Gao's chattering laws:
within CHATTER_BAND for CHATTER_HOLD hops).  That is safe only if no run that meets it
falls later.  This runs every controller and disturbance at the coarse heights of the
search (5 x --resolution, outward until three in a row fail, then the fine heights above
the last success) for all --max-hops hops, not
stopping at convergence, and reports:

* runs that met the criterion and then fell (the early exit would have been wrong): must
  be none;
* the closest approach to the fixed point (max-norm over the regulated states, after the
  step) of any run that fell, per controller: the margin the threshold has below it.

    python benchmarks/early_exit.py [--engine reference] [--resolution 0.001] [--workers 2]
                                    [--quick]                         -> one JSON object

--quick: the LQR against UAN at 1 cm for 50 hops (seconds): that the benchmark runs.
"""
from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from slom_mj.basin.runs import controller, plant
from slom_mj.closed_loop import CONVERGENCE_TOL, run
from slom_mj.controllers import CONTROLLERS, PLANT_INPUTS
from slom_mj.terrain import DISTURBANCES, Terrain
from slom_mj.engines import ENGINES
from _flags import positive_float, positive_int, quick_sets

STOP_AFTER = 3


def _cell(args):
    name, dist, engine, resolution, max_hops = args
    design, rmap = plant(engine, (), PLANT_INPUTS[name])
    sign = Terrain.sign(dist)
    out, fails, k, best = [], 0, 0, 0.0

    def one(H):
        ctrl = controller(name, "same", engine, ())
        ctrl.at_setpoint(design.x_bar, design.u_bar)
        res = run(rmap, ctrl, design.x_bar, Terrain(dist, H), max_hops=max_hops, until_converged=False)
        n_reg = min(design.x_bar.size, ctrl.regulated_states)
        first = Terrain(dist, H).last_disturbed_hop + 1
        dev = [float(np.max(np.abs((h.x_next - design.x_bar)[:n_reg])))
               for h in res.records[first - 1:] if h.x_next is not None]
        out.append(dict(H=H, fell=res.status == "fell", converged_at=res.converged_at, hops=res.hops,
                        closest=min(dev) if dev else None))
        return res.status != "fell" and res.converged_at is not None

    limit = 0.4 if sign > 0 else 1.0
    while fails < STOP_AFTER and (k + 1) * 5 * resolution <= limit + 1e-12:
        k += 1
        H = round(sign * 5 * resolution * k, 9)
        ok = one(H)
        fails = 0 if ok else fails + 1
        best = H if ok else best
    for j in range(1, 5):     # the fine heights above the last coarse success, as the search runs them
        H = round(best + sign * resolution * j, 9)
        if abs(H) <= limit:
            one(H)
    return name, dist, out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--engine", default="reference", choices=ENGINES)
    ap.add_argument("--resolution", type=positive_float, default=0.001)
    ap.add_argument("--max-hops", type=positive_int, default=200)
    ap.add_argument("--workers", type=positive_int, default=2)
    ap.add_argument("--quick", action="store_true", help="the LQR against UAN at 1 cm, 50 hops (seconds)")
    args = ap.parse_args(argv)
    quick_sets(ap, args, "resolution", "max_hops", "workers", argv=argv)
    if args.quick:
        args.resolution, args.max_hops, args.workers = 0.01, 50, 1
    t0 = time.perf_counter()
    cells = [(c, d, args.engine, args.resolution, args.max_hops)
             for c in (("lqr",) if args.quick else CONTROLLERS) for d in (("UAN",) if args.quick else DISTURBANCES)]
    with ProcessPoolExecutor(args.workers) as pool:
        results = list(pool.map(_cell, cells))
    wrong, closest = [], {}
    for name, dist, runs in results:
        for r in runs:
            if r["fell"] and r["converged_at"] is not None:
                wrong.append(dict(controller=name, disturbance=dist, **r))
            if r["fell"] and r["closest"] is not None:
                c = closest.setdefault(name, dict(closest=np.inf))
                if r["closest"] < c["closest"]:
                    closest[name] = dict(closest=r["closest"], disturbance=dist, H=r["H"])
    margin = min((c["closest"] for c in closest.values()), default=float("inf"))
    print(json.dumps(dict(benchmark="early_exit", engine=args.engine, resolution=args.resolution,
                          max_hops=args.max_hops, runs=sum(len(r) for _, _, r in results),
                          converged_then_fell=wrong, closest_approach_of_a_fall=closest,
                          smallest_closest_approach=margin, tol=CONVERGENCE_TOL,
                          safe=not wrong and margin > CONVERGENCE_TOL, quick=args.quick,
                          wall_s=time.perf_counter() - t0)))


if __name__ == "__main__":
    from slom_mj.program import script
    raise SystemExit(script(main))
