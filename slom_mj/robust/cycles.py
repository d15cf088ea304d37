"""Where a controller settles with digital inputs: at its fixed point, or on a cycle
around it (thesis recommendation 6.2.4).  A closed loop from the fixed point on flat ground
runs `hops` hops; the second half tells the amplitude of what remains, its period (the
shortest p with x(k + p) = x(k) to 1e-9, if any), and the inputs it takes."""
from __future__ import annotations

import numpy as np

from ..params import Params
from ..stride import STATE_NAMES


def limit_cycle(controller: str, engine: str, params: Params, hops: int = 200) -> dict:
    from ..basin.runs import SweepSettings, controller as make_controller, plant
    from ..closed_loop import run
    from ..controllers import PLANT_INPUTS
    settings = SweepSettings.overriding(params)
    design, rmap = plant(engine, settings.params, PLANT_INPUTS[controller])
    ctrl = make_controller(controller, "same", engine, settings.params)
    ctrl.at_setpoint(design.x_bar, design.u_bar)
    res = run(rmap, ctrl, design.x_bar, max_hops=hops, until_converged=False)
    x = res.x
    half = x[len(x) // 2:]
    dev = half - design.x_bar
    amp = 0.5 * (half.max(axis=0) - half.min(axis=0))
    period = None
    for p in range(1, min(64, len(half) // 2)):
        if np.max(np.abs(half[p:] - half[:-p])) < 1e-9:
            period = p
            break
    names = STATE_NAMES[: x.shape[1]]
    u = res.u[len(res.u) // 2:]
    return dict(controller=controller, engine=engine, hops=res.hops, status=res.status, reason=res.reason,
                converged=bool(np.max(np.abs(dev)) < 1e-4), period=period,
                amplitude={n: float(a) for n, a in zip(names, amp)},
                offset={n: float(v) for n, v in zip(names, dev.mean(axis=0))},
                max_deviation=float(np.max(np.abs(dev))),
                inputs=sorted({round(float(v), 12) for v in u.ravel()})[:16],
                quanta=dict(ds=params.ds_quantum, tau=params.tau_quantum))


def cycle_table(rows) -> str:
    lines = []
    for r in rows:
        q = ", ".join(f"{k} {v:g}" for k, v in r["quanta"].items() if v) or "continuous inputs"
        where = ("settles at the fixed point (within 1e-4)" if r["converged"] else
                 f"a cycle of period {r['period']}" if r["period"] else "no period found within 64 hops")
        amp = ", ".join(f"{k} {v:.3g}" for k, v in r["amplitude"].items())
        stood = f"stood all {r['hops']} hops" if r["status"] != "fell" else f"fell at hop {r['hops']}: {r['reason']}"
        lines.append(f"{r['controller']} on {r['engine']} ({q}): {stood}; {where}; "
                     f"amplitude {amp}; inputs taken {r['inputs']}")
    return "\n".join(lines)
