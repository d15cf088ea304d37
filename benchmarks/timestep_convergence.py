"""Timestep convergence of the MuJoCo engine against the reference engine (JSON, and a PNG).

Two studies:

* one stride from the reference fixed point (Delta s = 0.05 m, tau = 0), landing at
  H = +0.3, 0, -0.5, -0.75 m: the error of theta, ldot and thetadot after the stride for
  each timestep, and the order fitted to them (least squares of log error on log timestep);
* the fixed point and lambda_1 at Delta s = 0.05 m for each timestep.

Both for the default stance (the pinned-foot model) and, with --contact, for MuJoCo's
soft-contact stance beside it; also the cost of a stride in each mode (medians of
interleaved rounds, in one process).

    python benchmarks/timestep_convergence.py [--out out/timestep_convergence.png] [--contact] [--quick]

--quick: two timesteps, two landings, a short cost round (seconds): that the benchmark runs.
"""
import argparse
import json
import math
import os
import time

import numpy as np

from slom_mj.analysis import ReturnMap, fixed_point

from slom_mj.linearization import linearize
from slom_mj.mujoco_engine import MuJoCoEngine
from slom_mj.reference import ReferenceEngine
from slom_mj.stride import Inputs, State

TIMESTEPS = (5e-4, 2.5e-4, 1.25e-4, 6.25e-5)
LANDINGS = (0.3, 0.0, -0.5, -0.75)
COMPONENTS = ("theta", "ldot", "thetadot")


def fitted_order(timesteps, errors) -> float | None:
    e = np.asarray(errors, dtype=float)
    if np.any(e <= 0):
        return None
    return float(np.polyfit(np.log(timesteps), np.log(e), 1)[0])


# the reference of the one-stride study: 100 times tighter than the engine's default, so
# its own error (about 1e-12) stays below what is measured
REFERENCE_TOL = dict(rtol=1e-12, atol=1e-14)


def one_stride(stance: str, timesteps=TIMESTEPS, landings=LANDINGS) -> list[dict]:
    ref_map = ReturnMap(ReferenceEngine(**REFERENCE_TOL), ("ds",), Inputs(0.05))
    x = State.from_vector(fixed_point(ref_map, [0.05]).x)
    rows = []
    for H in landings:
        r = ref_map.engine.stride(x, Inputs(0.05), landing_height=H)
        errs = []
        for h in timesteps:
            m = MuJoCoEngine(timestep=h, stance=stance).stride(x, Inputs(0.05), landing_height=H)
            errs.append(np.abs(m.state.x - r.state.x) if m.ok else np.full(3, np.nan))
        errs = np.array(errs)
        rows.append(dict(H=H, landing_speed=float(np.hypot(*r.landing_state[1][:2])),
                         errors={c: errs[:, i].tolist() for i, c in enumerate(COMPONENTS)},
                         order={c: fitted_order(timesteps, errs[:, i]) for i, c in enumerate(COMPONENTS)},
                         max_error_default=float(np.max(errs[0]))))
    return rows


def fixed_point_study(stance: str, timesteps=TIMESTEPS) -> list[dict]:
    ref_map = ReturnMap(ReferenceEngine(), ("ds",), Inputs(0.05))
    ref_fp = fixed_point(ref_map, [0.05])
    ref_l1 = max(abs(linearize(ref_map, ref_fp.x, ref_fp.u).eigenvalues))
    rows = []
    for h in timesteps:
        rmap = ReturnMap(MuJoCoEngine(timestep=h, stance=stance), ("ds",), Inputs(0.05))
        fp = fixed_point(rmap, [0.05], x0=ref_fp.x)
        l1 = max(abs(linearize(rmap, fp.x, fp.u).eigenvalues))
        rows.append(dict(timestep=h, fixed_point_error=np.abs(fp.x - ref_fp.x).tolist(),
                         lambda1_rel_error=float(abs(l1 - ref_l1) / ref_l1)))
    return rows


def cost(rounds: int = 7, n: int = 40) -> dict:
    """ms per stride of each mode, landing 0.3 m low (medians of interleaved rounds)."""
    x = State(1.39924559, 2.9192852, 0.14548611)
    engines = {s: MuJoCoEngine(stance=s) for s in ("pinned", "contact")}
    times = {s: [] for s in engines}
    for e in engines.values():
        e.stride(x, Inputs(0.05), landing_height=-0.3)
    for _ in range(rounds):
        for s, e in engines.items():
            t0 = time.perf_counter()
            for _ in range(n):
                e.stride(x, Inputs(0.05), landing_height=-0.3)
            times[s].append((time.perf_counter() - t0) / n * 1e3)
    med = {s: float(np.median(v)) for s, v in times.items()}
    return dict(ms_per_stride=med, pinned_over_contact=med["pinned"] / med["contact"])


def study(contact: bool = False, quick: bool = False) -> dict:
    modes = ("pinned", "contact") if contact else ("pinned",)
    steps = TIMESTEPS[:2] if quick else TIMESTEPS
    out = dict(benchmark="timestep_convergence", timesteps=list(steps), quick=quick)
    for s in modes:
        out[s] = dict(one_stride=one_stride(s, steps, LANDINGS[1:3] if quick else LANDINGS),
                      fixed_point=fixed_point_study(s, steps))
    out["cost"] = cost(1, 2) if quick else cost()
    return out


def plot(result, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    h = np.array(result["timesteps"]) * 1e3
    modes = [m for m in ("pinned", "contact") if m in result]
    fig, axes = plt.subplots(1, len(COMPONENTS), figsize=(12, 4), dpi=110, sharey=True)
    for i, c in enumerate(COMPONENTS):
        ax = axes[i]
        for mode, ls in zip(modes, ("-", "--")):
            for j, row in enumerate(result[mode]["one_stride"]):
                ax.loglog(h, row["errors"][c], ls, marker="o", ms=3, color=f"C{j}",
                          label=f"{mode}, H = {row['H']:+g} m")
        ax.loglog(h, 1e-4 * (h / h[0]) ** 2, ":", color="0.5", label="order 2")
        ax.axhline(1e-4, color="0.7", lw=0.8)
        ax.set_xlabel("timestep (ms)")
        ax.set_title(f"{c} after one stride")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("|MuJoCo - reference|")
    axes[0].legend(fontsize=6)
    fig.tight_layout()
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    fig.savefig(path)


def main(argv=None):
    from _flags import figure_file    # here: the tests import this file as a module, from elsewhere
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", type=figure_file, default="out/timestep_convergence.png")
    ap.add_argument("--contact", action="store_true", help="also MuJoCo's soft-contact stance")
    ap.add_argument("--quick", action="store_true", help="two timesteps, two landings (seconds)")
    args = ap.parse_args(argv)
    res = study(args.contact, args.quick)
    plot(res, args.out)
    res["png"] = args.out
    print(json.dumps(res))


if __name__ == "__main__":
    from slom_mj.program import script
    raise SystemExit(script(main))
