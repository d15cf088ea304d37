"""The compliant stance's own timestep: accuracy against cost (JSON).

mujoco-contact at its default timestep (0.5 ms) with the landing and stance stepped at
0.5 ms / n (n = 1, 2, 4, 8; the contact's time constant two of those steps), beside the
whole stride at the smaller timestep: each setting's error against the reference stride
(the largest of |theta|, |l'|, |theta'| at the next standard position, and the slip's), from
the nominal fixed point and from Delta s = 0.15 m, with mu = inf and 0.3; and its CPU time
per stride (medians of interleaved rounds, in one process), as a ratio to the default's.

    python benchmarks/stance_timestep.py [--rounds 5] [--quick]          -> one JSON object
"""
from __future__ import annotations

import argparse
import json
import math
import statistics
import time

from slom_mj.analysis import nominal_fixed_point
from slom_mj.mujoco_engine import MuJoCoContactEngine
from slom_mj.params import Params
from slom_mj.reference import ReferenceEngine
from slom_mj.stride import Inputs, State
from _flags import positive_int, quick_sets

DT = 5e-4
SETTINGS = [("default", {})] + [(f"stance dt/{n}", dict(stance_timestep=DT / n)) for n in (2, 4, 8)] + \
           [(f"all dt/{n}", dict(timestep=DT / n)) for n in (2, 4)]


def _error(res, exact) -> tuple[float, float]:
    a, b = res.state, exact.state
    return max(abs(a.theta - b.theta), abs(a.ldot - b.ldot), abs(a.thetadot - b.thetadot)), abs(res.slip - exact.slip)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rounds", type=positive_int, default=5)
    ap.add_argument("--quick", action="store_true", help="one round, mu = inf, two settings (seconds)")
    args = ap.parse_args()
    quick_sets(ap, args, "rounds")
    rounds = 1 if args.quick else args.rounds
    settings = SETTINGS[:2] if args.quick else SETTINGS
    cases = [(State.from_vector(nominal_fixed_point("reference", ds=ds)[1].x), ds) for ds in (0.05, 0.15)]
    rows = []
    for mu in ((math.inf,) if args.quick else (math.inf, 0.3)):
        p = Params(mu=mu)
        exact = [ReferenceEngine(p).stride(x, Inputs(ds)) for x, ds in cases]
        engines = {name: MuJoCoContactEngine(p, **opts) for name, opts in settings}
        errors = {name: [_error(e.stride(x, Inputs(ds)), ex) for (x, ds), ex in zip(cases, exact)]
                  for name, e in engines.items()}
        cpu: dict = {name: [] for name in engines}
        for _ in range(rounds):                   # interleaved rounds
            for name, e in engines.items():
                t0 = time.process_time()
                for x, ds in cases:
                    for _ in range(5):
                        e.stride(x, Inputs(ds))
                cpu[name].append((time.process_time() - t0) / (5 * len(cases)))
        base = statistics.median(cpu["default"])
        for name in engines:
            med = statistics.median(cpu[name])
            rows.append(dict(mu=None if math.isinf(mu) else mu, setting=name,
                             state_error=max(e for e, _ in errors[name]), slip_error=max(s for _, s in errors[name]),
                             cpu_ms=med * 1e3, cost_ratio=med / base))
    print(json.dumps(dict(rows=rows), indent=1))


if __name__ == "__main__":
    from slom_mj.program import script
    raise SystemExit(script(main))
