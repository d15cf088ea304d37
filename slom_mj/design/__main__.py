"""python -m slom_mj.design: choose the hopper's mechanical parameters by optimisation.

Varies the chosen `Params` fields within bounds (--vary NAME for nominal -+ --span, or
NAME:LOW:HIGH) to maximise a controller's basin against one step (designing the controller
anew on every candidate), or to minimise the open-loop spectral radius.  Seeded
differential evolution (default) or bounded Nelder-Mead.  Then the best design's four
basins beside the nominal hopper's, on the optimising engine and on each --verify engine.

Every evaluation is appended to --out (JSON lines); a rerun with the same --out and the
same settings replays what is recorded and goes on: a killed run loses only the
evaluations in flight.

    python -m slom_mj.design --vary K_s --vary d --vary m_l --out design.jsonl
    python -m slom_mj.design --objective spectral-radius --vary d:0.05:0.3 --verify none
"""
from __future__ import annotations

import argparse
import time

from .. import __version__, thesis
from ..basin.executors import SerialExecutor, executing
from ..progress import Progress
from ..cli import (CLIError, Parser, add_list_controllers, add_params, add_workers, check_output_file,
                   controller_help, entry, interrupted, negative_values, not_with, params_from, user_errors, workers_from)
from ..engines import ENGINE_CHOICES
from ..terrain import DISTURBANCES
from .objectives import KINDS, NO_GAIT, Objective
from .search import METHODS, Evaluator, basins, check_budget, config, open_store, optimise, parse_vary, start
from ..outputs import json_text
from ..program import exit_program

PROG = "python -m slom_mj.design"
# the objective's, the search's and the store's arguments as this tool's options (else --NAME)
FLAGS = {"kind": "--objective", "items": "--vary", "path": "--out", "address": "--scheduler"}
DEFAULT_VARY = ("K_s", "d", "m_l")


def parser() -> argparse.ArgumentParser:
    ap = Parser(prog=PROG, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--vary", action="append", default=None, metavar="NAME[:LOW:HIGH]",
                    help=f"a Params field to vary (repeatable; default {' '.join(DEFAULT_VARY)})")
    ap.add_argument("--span", type=float, default=0.3, help="bounds of a bare --vary NAME: nominal -+ this fraction")
    ap.add_argument("--objective", default="basin", help=f"one of {', '.join(KINDS)} (default basin)")
    ap.add_argument("--controller", default="lqr",
                    help=controller_help("the controller whose basin is scored (default lqr)"))
    add_list_controllers(ap)
    ap.add_argument("--disturbance", default="UAN", help=f"the step scored: {', '.join(DISTURBANCES)}")
    ap.add_argument("--engine", default="reference", choices=ENGINE_CHOICES, help="the optimising engine")
    ap.add_argument("--resolution", type=float, default=1e-3, help="basin height resolution, m (default 0.001)")
    ap.add_argument("--criterion", default="converge", help="basin criterion: converge, no-saturation or survive")
    ap.add_argument("--ds", type=float, default=thesis.NOMINAL_DS, help="Delta s of the spectral radius, m")
    ap.add_argument("--method", default="de", choices=METHODS, help="optimiser (default de)")
    ap.add_argument("--seed", type=int, default=0, help="the optimiser's random seed (default 0): the same seed, the same search")
    ap.add_argument("--maxiter", type=int, default=10, help="generations (de) or evaluations / (popsize x fields)")
    ap.add_argument("--popsize", type=int, default=5, help="population = popsize x fields (de)")
    ap.add_argument("--verify", action="append", default=None, metavar="ENGINE",
                    help="also measure the basins on this engine (repeatable; default mujoco; 'none')")
    add_params(ap)      # the base hopper (default: the thesis's)
    add_workers(ap, "evaluations")
    ap.add_argument("--out", default=None, metavar="FILE", help="JSON-lines record of every evaluation (resumable)")
    ap.add_argument("--any-version", action="store_true", help="reuse a store written by another version")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--progress", action="store_true",
                    help="show the evaluations as they finish (always, on standard error; kept for old scripts)")
    return ap


def _verify_engines(args) -> list[str]:
    items = args.verify or ["mujoco"]
    if items == ["none"]:
        return []
    if "none" in items:
        raise CLIError(f"--verify {' --verify '.join(items)}: 'none' verifies on no engine, so it "
                       "stands alone; drop it or the engines")
    bad = [e for e in items if e not in ENGINE_CHOICES]
    if bad:
        raise CLIError(f"--verify {bad[0]!r}: choose one of {', '.join(ENGINE_CHOICES)}, or none")
    return [e for e in dict.fromkeys(items) if e != args.engine]


def main(argv=None) -> int:
    tokens = negative_values(argv)
    args = parser().parse_args(tokens)
    t0 = time.perf_counter()
    with user_errors(PROG, FLAGS):
        if args.objective == "spectral-radius":
            not_with(tokens, "--objective spectral-radius (the gait's largest eigenvalue, no basin)",
                     ["--controller", "--disturbance", "--resolution", "--criterion"])
        elif args.objective in KINDS:
            not_with(tokens, f"--objective {args.objective} (a basin; --ds is the spectral radius's)", ["--ds"])
        if args.method != "de":
            not_with(tokens, f"--method {args.method} (popsize is differential evolution's)", ["--popsize"])
        base = params_from(args)
        objective = Objective(args.objective, args.controller, args.disturbance, args.engine,
                              args.resolution, args.criterion, ds=args.ds)
        bounds = parse_vary(args.vary or list(DEFAULT_VARY), args.span, base)
        verify = _verify_engines(args)
        if args.seed < 0 or args.seed >= 2 ** 32:
            raise CLIError(f"--seed {args.seed}: must be a whole number in [0, 2**32 - 1]")
        if args.any_version and args.out is None:
            raise CLIError("--any-version reuses the evaluations of a store written by another version: "
                           "it needs --out FILE")
        workers = workers_from(args, PROG)
        if args.out is not None:
            check_output_file(args.out, "--out")
        check_budget(args.maxiter, args.popsize, len(bounds))
        cfg = config(objective, bounds, base, args.method, args.seed, args.maxiter, args.popsize)
        store = open_store(args.out, cfg, args.any_version)
        # the search scores at most (maxiter + 1) generations of the population (scipy's
        # differential evolution stops sooner where it converges), then the basins of the two designs
        most = (args.maxiter + 1) * args.popsize * len(bounds) + 1       # and the nominal design
        # the bar goes to standard error with --json too: the JSON alone is on standard output
        progress = Progress(True, f"evaluations (at most about {most})", "eval",
                            total=most)
        ev = Evaluator(base, store, SerialExecutor(), progress)
        try:
            with interrupted(PROG, store.records, "evaluations", args.out):
                ev.many("search", objective, [start(bounds)])   # here first: the pool's forked workers inherit it
                with executing(workers) as executor:
                    ev.executor = executor
                    found = optimise(objective, bounds, base, ev, args.method, args.seed, args.maxiter,
                                     args.popsize)
                    if objective.kind == "spectral-radius" and found["best"]["objective"] >= NO_GAIT:
                        raise CLIError(f"no design in the bounds has a gait: none of the {found['evaluations']} "
                                       "scored has a fixed point; widen or move the bounds, or change --ds")
                    designs = {"nominal": found["nominal"]["values"], "best": found["best"]["values"]}
                    table = basins(objective, ev, designs, [args.engine] + verify)
        finally:
            progress.close()
            store.close()
    out = dict(objective=objective.describe(), method=args.method, seed=args.seed, bounds=cfg["bounds"],
               nominal=found["nominal"], best=found["best"], evaluations=found["evaluations"],
               computed=ev.computed, from_store=ev.reused, basins=table,
               wall_s=time.perf_counter() - t0, version=__version__)
    print(json_text(out) if args.json else report(out))
    return 0


def report(out: dict) -> str:
    best, nominal = out["best"], out["nominal"]
    lines = [f"design: {out['objective']}; {out['method']} (seed {out['seed']}), {out['evaluations']} "
             f"designs scored ({out['computed']} computed, {out['from_store']} read from the store), "
             f"{out['wall_s']:.1f} s",
             f"{'field':<8} {'nominal':>10} {'best':>10}  bounds"]
    for name, lo, hi in out["bounds"]:
        lines.append(f"{name:<8} {nominal['values'][name]:10.5g} {best['values'][name]:10.5g}  [{lo:g}, {hi:g}]")
    lines.append(f"score: nominal {nominal['value']:.6g}, best {best['value']:.6g}"
                 + (f"  (nominal: {nominal['reason']})" if nominal.get("reason") else ""))
    if out["basins"]:
        lines.append(f"basins (m)          " + "".join(f"{d:>9}" for d in DISTURBANCES))
        for engine, designs in out["basins"].items():
            for name, cells in designs.items():
                lines.append(f"{name:<8} {engine:<10} " + "".join(f"{cells[d]['height']:9.3f}" for d in DISTURBANCES))
    return "\n".join(lines)


def run() -> int:
    """The console script."""
    return entry(main)


if __name__ == "__main__":
    exit_program(run())
