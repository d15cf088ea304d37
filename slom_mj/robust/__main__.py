"""python -m slom_mj.robust: survival on random rough terrain, with digital inputs, sensor
noise and delay (thesis recommendations 6.2.3-6.2.5).

For each controller, engine and terrain roughness sigma: N seeded trials, each a closed
loop from the fixed point for a fixed number of hops over a ground whose height changes
every landing (i.i.d. Gaussian, or a random walk; capped by --max-step).  Reports the
fraction that survive with its Wilson 95 % interval, the median hops to fall, and the fall
reasons.  Digital inputs: --set ds_quantum=0.001 (and tau_quantum) round every applied
input to its grid.  Trials are the basin tool's unit of work: --out is the same resumable
store, --workers and --scheduler the same executors.

    python -m slom_mj.robust --controller lqr --controller mpc --sigma 0.005 --sigma 0.01
    python -m slom_mj.robust --controller lqr --set ds_quantum=0.001 --limit-cycle
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from ..basin.executors import executing, warm_designs
from ..basin.runs import CRITERIA, SweepSettings, run_one
from ..basin.store import Store
from ..progress import Progress
from ..cli import (CLIError, Parser, add_list_controllers, add_params, add_workers, check_distinct,
                   check_output_file, controller_help, entry, interrupted, negative_values, not_with, params_from,
                   user_errors, workers_from)
from ..engines import ENGINE_CHOICES
from ..outputs import json_text, save_figure
from ..tables import write_csv
from ..terrain import ROUGH_MODELS
from .survival import Study, summarise
from ..program import exit_program

PROG = "python -m slom_mj.robust"
# the study's and the store's arguments as this tool's options (the others are --NAME)
FLAGS = {"sigmas": "--sigma", "seed0": "--seed", "path": "--out", "address": "--scheduler"}
SIGMAS = (0.005, 0.01, 0.02, 0.04)


def parser() -> argparse.ArgumentParser:
    ap = Parser(prog=PROG, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--controller", action="append", help=controller_help("controller (repeatable; default lqr)"))
    add_list_controllers(ap)
    ap.add_argument("--engine", action="append", choices=ENGINE_CHOICES, help="plant engine (default reference)")
    ap.add_argument("--sigma", action="append", type=float, help="terrain roughness, m (repeatable; "
                    "default " + " ".join(f"{s:g}" for s in SIGMAS) + ")")
    ap.add_argument("--trials", type=int, default=200, help="seeded trials per setting (default 200)")
    ap.add_argument("--hops", type=int, default=200, help="hops a trial must survive (default 200)")
    ap.add_argument("--model", default="gaussian", help=f"terrain: {' or '.join(ROUGH_MODELS)} (default gaussian)")
    ap.add_argument("--max-step", type=float, default=None, help="cap on the change between landings, m")
    ap.add_argument("--noise", type=float, nargs="+", default=[], metavar="SD",
                    help="sensor noise: standard deviations of theta, ldot, thetadot (and w_r)")
    ap.add_argument("--delay", type=int, default=0, help="input delay, hops: 0 or 1")
    ap.add_argument("--seed", type=int, default=0, help="the first trial's seed (default 0)")
    ap.add_argument("--criterion", default="converge", choices=CRITERIA,
                    help="no-saturation: a trial that reaches an actuator limit does not survive")
    add_params(ap)
    add_workers(ap, "trials")
    ap.add_argument("--scheduler", default=None, metavar="ADDRESS", help="a Dask scheduler to spread trials over")
    ap.add_argument("--out", default=None, metavar="FILE", help="JSON-lines record of every trial (resumable)")
    ap.add_argument("--any-version", action="store_true", help="reuse a store written by another version")
    ap.add_argument("--csv", default=None, metavar="FILE",
                    help="write the table as CSV; - writes it to standard output instead of the table")
    ap.add_argument("--png", default=None, metavar="FILE", help="survival against sigma, one curve a controller")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--limit-cycle", action="store_true",
                    help="instead: run each controller from its fixed point on flat ground for --hops "
                         "and report where it settles (with digital inputs: the cycle's amplitude)")
    return ap


def main(argv=None) -> int:
    tokens = negative_values(argv)
    args = parser().parse_args(tokens)
    t0 = time.perf_counter()
    with user_errors(PROG, FLAGS):
        params = params_from(args)
        # a setting named twice is one setting: its trials are the same seeds, counted once
        controllers = tuple(dict.fromkeys(args.controller or ["lqr"]))
        sigmas = tuple(dict.fromkeys(float(s) for s in (args.sigma or SIGMAS)))
        from ..controllers import REGISTRY
        for c in controllers:
            if c not in REGISTRY:
                raise CLIError(f"--controller {c!r}: choose one of {', '.join(REGISTRY)}")
        engines = tuple(dict.fromkeys(args.engine or ["reference"]))
        if args.limit_cycle:   # flat ground, no noise, no store: the options of the trials do not apply
            not_with(tokens, "--limit-cycle", ["--sigma", "--trials", "--model", "--max-step", "--noise",
                                               "--delay", "--seed", "--criterion", "--out", "--csv", "--png",
                                               "--scheduler", "--any-version", "--workers", "--workers-force"])
            from .cycles import limit_cycle, cycle_table
            from .survival import MAX_HOPS
            if not 1 <= args.hops <= MAX_HOPS:
                raise CLIError(f"--hops {args.hops}: must be a whole number in [1, {MAX_HOPS}] "
                               "(a run's history is held in memory)")
            rows = [limit_cycle(c, e, params, args.hops) for c in controllers for e in engines]
            print(json_text(rows) if args.json else cycle_table(rows))
            return 0
        if len(args.noise) > 3 and args.noise[3] != 0:
            from ..controllers import PLANT_INPUTS
            three = [c for c in controllers if "tau" not in PLANT_INPUTS[c]]
            if three:
                raise CLIError(f"--noise {' '.join(f'{v:g}' for v in args.noise)}: the fourth (w_r) is "
                               f"noise on the rotor speed, which {three[0]}'s plant does not have "
                               "(its state is theta, ldot, thetadot)")
        study = Study(controllers, engines, sigmas, args.trials, args.hops, args.model,
                      args.max_step, tuple(args.noise), args.delay, args.seed,
                      SweepSettings.overriding(params).params, args.criterion)
        outputs = {f"--{k}": v for k, v in (("csv", args.csv), ("png", args.png), ("out", args.out)) if v is not None}
        for what, path in outputs.items():
            check_output_file(path, what, (".png",) if what == "--png" else (), stdout=what == "--csv")
        check_distinct(outputs)
        if args.csv == "-" and args.json:
            raise CLIError("--csv - and --json both write standard output: give --csv a file name, or drop --json")
        if args.any_version and args.out is None:
            raise CLIError("--any-version reuses the runs of a store written by another version: "
                           "it needs --out FILE")
        workers = workers_from(args, PROG)
        store = Store(args.out, study.config(), any_version=args.any_version, kind="robust",
                      warn=lambda text: print(f"robust: warning: {text}", file=sys.stderr))
        try:
            work = [(spec.key, spec) for _, spec in study.specs()]
            todo = store.missing(work)
            progress = Progress(True, "trials")     # on standard error, --json or not
            with interrupted(PROG, store.records, "trials", args.out), \
                    executing(workers if len(todo) > 1 else 1, args.scheduler,
                              warm_designs(study.settings, controllers, engines)) as executor:
                try:
                    store.run_missing(work, run_one, executor, lambda rec: progress.tick(0))
                finally:
                    progress.close()
            rows = summarise(study, store.records)
        finally:
            store.close()
        wall = time.perf_counter() - t0
        if args.csv is not None:
            write_csv(rows, args.csv, CSV_COLUMNS)
        if args.png is not None:
            write_png(args.png, rows, study)
    if args.csv == "-":            # the CSV is the standard output
        return 0
    if args.json:
        print(json_text(dict(rows=rows, wall_s=wall, ran=len(todo), study=study.config())))
    else:
        print(table(rows, study, wall, len(todo)))
    return 0


def table(rows, study: Study, wall: float, ran: int) -> str:
    head = (f"Survival over rough terrain ({study.model}"
            + (f", steps capped at {study.max_step:g} m" if study.max_step else "") + f"), {study.hops} hops, "
            f"{study.trials} trials a row" + (f", noise {list(study.noise)}" if any(study.noise) else "")
            + (", input delayed 1 hop" if study.delay else "") + f"; {ran} trials run, {wall:.1f} s")
    lines = [head, f"{'controller':16s} {'engine':10s} {'sigma':>7s} {'survive':>8s} {'95 % interval':>15s} "
             f"{'hops to fall':>12s}  fall reasons"]
    for r in rows:
        med = "-" if r["median_hops_to_fall"] is None else f"{r['median_hops_to_fall']:.0f}"
        why = ", ".join(f"{k} {v}" for k, v in r["reasons"].items()) or "-"
        lines.append(f"{r['controller']:16s} {r['engine']:10s} {r['sigma']:7.4g} {r['fraction']:8.3f} "
                     f"[{r['wilson_lo']:.3f}, {r['wilson_hi']:.3f}] {med:>12s}  {why}")
    return "\n".join(lines)


CSV_COLUMNS = ["controller", "engine", "sigma", "trials", "survived", "fraction", "wilson_lo", "wilson_hi",
               "median_hops_to_fall", "reasons", "friction_needed"]


def write_png(path: str, rows, study: Study) -> None:
    from ..figures import _plt
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.5, 4.2), dpi=120)
    for j, (c, e) in enumerate((c, e) for c in study.controllers for e in study.engines):
        rs = sorted((r for r in rows if r["controller"] == c and r["engine"] == e), key=lambda r: r["sigma"])
        # a small offset per curve, so that equal curves stay visible side by side
        s = np.array([r["sigma"] for r in rs]) * 1000 * (1 + 0.025 * j)
        f = np.array([r["fraction"] for r in rs])
        err = np.maximum(0.0, [[r["fraction"] - r["wilson_lo"] for r in rs], [r["wilson_hi"] - r["fraction"] for r in rs]])
        ax.errorbar(s, f, yerr=err, marker="o", capsize=3, ls="-" if e == "reference" else "--",
                    color=f"C{study.controllers.index(c)}", label=f"{c} ({e})")
    ax.set_xscale("log")
    sig = sorted({r["sigma"] * 1000 for r in rows})
    ax.set_xticks(sig, [f"{v:g}" for v in sig])
    ax.minorticks_off()
    ax.set_xlabel("terrain roughness sigma (mm; curves offset slightly to stay visible)")
    ax.set_ylabel(f"survival over {study.hops} hops")
    ax.set_ylim(-0.03, 1.03)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title(f"{study.trials} seeded trials a point, Wilson 95 % intervals")
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def run() -> int:
    """The console script."""
    return entry(main)


if __name__ == "__main__":
    exit_program(run())
