"""Finite-friction basins on all three engines, the slipping gait, and the compliance study
(JSON).

* basins of lqr and wheel-lqr against the four step disturbances for each foot friction mu
  (Params.mu), on the reference and mujoco engines (the exact stick-slip foot) and on
  mujoco-contact (MuJoCo's sliding contact), with the friction the run at each basin's edge
  used and its total slip; a basin of 0 names why (the first run's fall); each cell's
  difference from the reference's;
* the gait itself below the no-slip gait's need (its landing needs |P_x / P_y| = 1.06): the
  foot slides at every landing; its fixed point, residual, per-stride slip and largest
  eigenvalue at each such mu, on the three engines.

* compliance (--compliance): the same basins (mu = inf) on mujoco-contact with the contact's
  time constant at 2, 4 and 8 timesteps, and with the timestep halved twice; the
  controllers keep the default engine's gains and regulate about each plant's own fixed
  point.

Each setting's runs go to its own resumable store under --out.

    python benchmarks/friction_basins.py [--quick] [--compliance] [--resolution 0.005] [--workers 2]
"""
import argparse
import json
import math
import os
import sys
import time
from _flags import folder, positive_float, positive_int, quick_sets

MUS = (0.3, 0.6, 0.8, 1.0, 1.2, math.inf)
ENGINES3 = ("reference", "mujoco", "mujoco-contact")
CONTROLLERS = ("lqr", "wheel-lqr")


COMPLIANCE = ((("timeconst", 2.0),), (("timeconst", 4.0),), (("timeconst", 8.0),),
              (("timestep", 2.5e-4),), (("timestep", 1.25e-4),))


def basins(mus, controllers, disturbances, engines, resolution, workers, out, options=()) -> list[dict]:
    from slom_mj.basin.executors import executing, warm_designs
    from slom_mj.basin.runs import SweepSettings
    from slom_mj.basin.cell import COARSE_FACTOR, STOP_AFTER
    from slom_mj.basin.search import search
    from slom_mj.basin.store import Store
    from slom_mj.progress import Progress
    rows = []
    for mu in mus:
        params = () if math.isinf(mu) else (("mu", float(mu)),)
        settings = SweepSettings(resolution=resolution, params=params, engine_options=tuple(options))
        os.makedirs(out, exist_ok=True)
        tag = "".join(f"-{k}-{v:g}" for k, v in options)
        store = Store(os.path.join(out, f"mu-{mu:g}{tag}.jsonl"), settings.config(COARSE_FACTOR, STOP_AFTER))
        t0 = time.time()
        with executing(workers, warm=warm_designs(settings, controllers, engines)) as executor:
            found = search([(c, d, e) for c in controllers for d in disturbances for e in engines],
                           settings, executor, store, Progress(False))
        for r in found:
            why = None
            if r["height"] == 0:   # the first coarse run's outcome says why
                recs = [v for v in store.records.values() if v["spec"]["controller"] == r["controller"]
                        and v["spec"]["engine"] == r["engine"] and v["spec"]["disturbance"] == r["disturbance"]]
                recs.sort(key=lambda v: abs(v["spec"]["height"]))
                why = recs[0]["reason"] if recs else None
            rows.append(dict(mu=None if math.isinf(mu) else mu, engine_options=dict(options),
                             controller=r["controller"], disturbance=r["disturbance"],
                             engine=r["engine"], height=r["height"], friction=r["friction_needed"],
                             total_slip=r["total_slip"], runs=r["runs"], why_zero=why))
        store.close()
        print(json.dumps(dict(mu=None if math.isinf(mu) else mu, engine_options=dict(options),
                              wall_s=time.time() - t0)), file=sys.stderr, flush=True)   # progress
    return rows


def slipping_gait(mus) -> list[dict]:
    from slom_mj.analysis import FixedPointError, nominal_fixed_point
    from slom_mj.linearization import linearize
    from slom_mj.params import Params
    out = []
    for mu in mus:
        for engine in ENGINES3:
            start = nominal_fixed_point(engine)[1].x     # from the no-slip gait
            try:
                rmap, fp = nominal_fixed_point(engine, Params(mu=mu), x0=start)
            except FixedPointError as exc:
                out.append(dict(mu=mu, engine=engine, fixed_point=None, why=str(exc)[:200]))
                continue
            res = rmap.stride(fp.x, fp.u)
            lam = max(linearize(rmap, fp.x, fp.u).eigenvalues, key=abs)
            out.append(dict(mu=mu, engine=engine, fixed_point=fp.x.tolist(), residual=fp.residual,
                            slip_per_stride=res.slip, foot_vx_at_takeoff=res.state.foot_vx,
                            friction_used=res.friction_ratio, lambda_1=[float(lam.real), float(lam.imag)]))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="mu = 0.6, lqr UAN, 1 cm, three engines (seconds)")
    ap.add_argument("--resolution", type=positive_float, default=0.005)
    ap.add_argument("--workers", type=positive_int, default=os.cpu_count() or 1)
    ap.add_argument("--out", type=folder, default="out/friction")
    ap.add_argument("--compliance", action="store_true", help="the compliance study instead (mujoco-contact)")
    args = ap.parse_args()
    quick_sets(ap, args, "resolution", "workers")
    from slom_mj.terrain import DISTURBANCES
    if args.compliance:
        rows = [r for opts in (COMPLIANCE[:2] if args.quick else COMPLIANCE)
                for r in basins((math.inf,), ("lqr",) if args.quick else CONTROLLERS,
                                ("UAN",) if args.quick else DISTURBANCES, ("mujoco-contact",),
                                0.01 if args.quick else args.resolution, args.workers, args.out, opts)]
        print(json.dumps(dict(compliance=rows), indent=1))
        return
    if args.quick:
        rows = basins((0.6,), ("lqr",), ("UAN",), ENGINES3, 0.01, 1, args.out + "-quick")
        gait = slipping_gait((0.6,))
    else:
        rows = basins(MUS, CONTROLLERS, DISTURBANCES, ENGINES3, args.resolution, args.workers, args.out)
        ref = {(r["mu"], r["controller"], r["disturbance"]): r["height"] for r in rows if r["engine"] == "reference"}
        for r in rows:
            h = ref.get((r["mu"], r["controller"], r["disturbance"]))
            r["minus_reference"] = None if h is None or r["height"] is None else r["height"] - h
        gait = slipping_gait((0.2, 0.3, 0.4, 0.5, 0.6, 0.8, 1.0))
    print(json.dumps(dict(basins=rows, slipping_gait=gait), indent=1))


if __name__ == "__main__":
    from slom_mj.program import script
    raise SystemExit(script(main))
