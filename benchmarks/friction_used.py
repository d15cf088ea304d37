"""The friction a stride used, as the timestep shrinks, on the three engines (JSON).

One stride from the nominal fixed point (Delta s = 0.05 m, flat ground) with mu = inf, 1,
0.6 and 0.3: the landing impulse's |P_x / P_y|, the stance's |R_x / R_y| (on mujoco-contact
over the steps whose normal force carries a quarter of the weight), their peak (the
friction used) and the foot's slip, on "reference" (exact: one row) and on "mujoco" and
"mujoco-contact" at timesteps from 1 ms to 31.25 us; with each MuJoCo row its difference
from the reference's.

    python benchmarks/friction_used.py [--timesteps 1e-3,5e-4,...] [--quick]   -> one JSON object
"""
from __future__ import annotations

import argparse
import json
import math

from _flags import quick_sets, timestep_list
from slom_mj.analysis import nominal_fixed_point
from slom_mj.mujoco_engine import MuJoCoContactEngine, MuJoCoEngine
from slom_mj.params import Params
from slom_mj.reference import ReferenceEngine
from slom_mj.stride import Inputs, State

MUS = (math.inf, 1.0, 0.6, 0.3)
TIMESTEPS = (1e-3, 5e-4, 2.5e-4, 1.25e-4, 6.25e-5, 3.125e-5)


def _row(res) -> dict:
    return dict(status=res.status, landing=res.landing_impulse_ratio, stance=res.stance_friction_ratio,
                used=res.friction_ratio, slip=res.slip)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--timesteps", type=timestep_list, default=list(TIMESTEPS),
                    help="comma-separated timesteps, s (default " + ",".join(f"{t:g}" for t in TIMESTEPS) + ")")
    ap.add_argument("--quick", action="store_true", help="mu = inf and 0.3 at 1 and 0.5 ms (seconds)")
    args = ap.parse_args()
    quick_sets(ap, args, "timesteps")
    timesteps = [1e-3, 5e-4] if args.quick else args.timesteps
    mus = (math.inf, 0.3) if args.quick else MUS
    x = State.from_vector(nominal_fixed_point("reference")[1].x)
    rows = []
    for mu in mus:
        p = Params(mu=mu)
        exact = _row(ReferenceEngine(p).stride(x, Inputs(0.05)))
        rows.append(dict(mu=None if math.isinf(mu) else mu, engine="reference", timestep=None, **exact))
        for cls in (MuJoCoEngine, MuJoCoContactEngine):
            for dt in timesteps:
                r = _row(cls(p, timestep=dt).stride(x, Inputs(0.05)))
                r["used_minus_reference"] = r["used"] - exact["used"]
                r["slip_minus_reference"] = r["slip"] - exact["slip"]
                rows.append(dict(mu=None if math.isinf(mu) else mu, engine=cls(p).name, timestep=dt, **r))
    contact = [r for r in rows if r["engine"] == "mujoco-contact" and r["mu"] is None]
    by_dt = {r["timestep"]: r["used"] for r in contact}
    change = (abs(by_dt[5e-4] / by_dt[6.25e-5] - 1) if 5e-4 in by_dt and 6.25e-5 in by_dt else None)
    print(json.dumps(dict(rows=rows, contact_used_change_500us_to_62us=change), indent=1))


if __name__ == "__main__":
    from slom_mj.program import script
    raise SystemExit(script(main))
