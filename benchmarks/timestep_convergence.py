"""Timestep convergence of the MuJoCo engine: fixed point and lambda_1 error against the
reference engine for several timesteps, with the observed order (JSON, and a PNG plot).

    python benchmarks/timestep_convergence.py [--out out/timestep_convergence.png]
"""
import argparse
import json
import os
import math

import numpy as np

from slom_mj.analysis import ReturnMap, fixed_point, linearize
from slom_mj.mujoco_engine import MuJoCoEngine
from slom_mj.reference import ReferenceEngine
from slom_mj.stride import Inputs

TIMESTEPS = (1e-3, 5e-4, 2.5e-4, 1.25e-4)


def study(timesteps=TIMESTEPS):
    ref_map = ReturnMap(ReferenceEngine(), ("ds",), Inputs(0.05))
    ref_fp = fixed_point(ref_map, [0.05])
    ref_l1 = max(abs(linearize(ref_map, ref_fp.x, ref_fp.u).eigenvalues))
    rows = []
    for h in timesteps:
        rmap = ReturnMap(MuJoCoEngine(timestep=h), ("ds",), Inputs(0.05))
        fp = fixed_point(rmap, [0.05], x0=ref_fp.x)
        lin = linearize(rmap, fp.x, fp.u)
        l1 = max(abs(lin.eigenvalues))
        rows.append(dict(timestep=h, fixed_point=fp.x.tolist(),
                         fixed_point_rel_error=float(np.max(np.abs(fp.x - ref_fp.x) / np.abs(ref_fp.x))),
                         lambda1=float(l1), lambda1_rel_error=float(abs(l1 - ref_l1) / ref_l1)))
    for key in ("fixed_point_rel_error", "lambda1_rel_error"):
        for a, b in zip(rows[:-1], rows[1:]):
            b[key.replace("rel_error", "order")] = (math.log(a[key] / b[key]) / math.log(a["timestep"] / b["timestep"])
                                                    if a[key] > 0 and b[key] > 0 else None)
    return dict(benchmark="timestep_convergence", reference_fixed_point=ref_fp.x.tolist(),
                reference_lambda1=float(ref_l1), rows=rows)


def plot(result, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    h = [r["timestep"] * 1e3 for r in result["rows"]]
    fig, ax = plt.subplots(figsize=(5.5, 4), dpi=110)
    ax.loglog(h, [r["fixed_point_rel_error"] for r in result["rows"]], "o-", label="fixed point (max rel. error)")
    ax.loglog(h, [r["lambda1_rel_error"] for r in result["rows"]], "s-", label="lambda_1 (rel. error)")
    ax.set_xlabel("timestep (ms)")
    ax.set_ylabel("error against the reference engine")
    ax.set_title("MuJoCo engine, Delta s = 0.05 m")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    fig.savefig(path)


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default="out/timestep_convergence.png")
    args = ap.parse_args(argv)
    res = study()
    plot(res, args.out)
    res["png"] = args.out
    print(json.dumps(res))


if __name__ == "__main__":
    main()
