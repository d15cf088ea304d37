"""python -m slom_mj.basin: basins of attraction against step disturbances (Tables 3.2-5.1).

For each controller, disturbance and engine: the largest |H| from which the controlled
hopper, started at the fixed point, survives and converges.  The search scans heights at a
coarse spacing (5 x --resolution) outward until three coarse heights in a row fail, refines
at --resolution above the largest coarse success, and reports as gaps the coarse heights
below it that failed (the survivable set is not assumed to be an interval).

The unit of work is one closed-loop run.  Runs spread over processes (--workers) or over a
Dask cluster (--scheduler ADDRESS); every finished run is appended to --out (JSON lines,
with its inputs, outcome and the software version), and a rerun with the same --out skips
what is recorded: an interrupted sweep loses only the runs in flight.

    python -m slom_mj.basin                         # LQR, all disturbances, MuJoCo and reference
    python -m slom_mj.basin --controller all --engine reference --out basin.jsonl
"""
from __future__ import annotations

import argparse
import math
import os
import time

from .. import __version__, thesis
from ..cli import (CLIError, Parser, add_list_controllers, add_params, add_workers, check_distinct,
                   check_output_file, controller_help, entry, interrupted, negative_values, not_with, params_from,
                   user_errors, workers_from)
from ..engines import ENGINE_CHOICES
from ..outputs import json_text
from ..terrain import DISTURBANCES
from .executors import executing, warm_designs
from .map_cli import MAP_OUT_DEFAULT, MAP_STATE_DEFAULT, check_map_prefix, parse_map_args, run_map, write_tables
from .runs import CRITERIA, DESIGNS, SweepSettings
from .cell import COARSE_FACTOR, STOP_AFTER
from .search import explain, search
from .store import Store
from ..progress import Progress

PROG = "python -m slom_mj.basin"
FLAGS = {"path": "--out", "address": "--scheduler"}   # library arguments -> this tool's options


def parser() -> argparse.ArgumentParser:
    ap = Parser(prog=PROG, description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--engine", action="append", choices=ENGINE_CHOICES,
                    help="plant engine (repeatable; default: mujoco and reference; mujoco for --map)")
    ap.add_argument("--controller", action="append",
                    help=controller_help("controller name (repeatable) or 'all' (default lqr)"))
    add_list_controllers(ap)
    ap.add_argument("--disturbance", action="append",
                    help="UAN, DAN, UDTN, DUTN (repeatable) or 'all' (default all; UAN for --map)")
    ap.add_argument("--design", default="same", choices=DESIGNS,
                    help="design model of the controllers (default: the plant engine itself)")
    ap.add_argument("--resolution", type=float, default=1e-3, help="height resolution, m (default 0.001)")
    ap.add_argument("--max-hops", type=int, default=200, help="hops before a run counts as not converged")
    ap.add_argument("--criterion", default="converge", choices=CRITERIA,
                    help="what surviving a step means: converging (3.6); converging without the "
                         "input ever reaching its limits or the rotor exceeding its speed limit "
                         "(no-saturation: reproduces Table 3.3); or still hopping after --max-hops "
                         "(survive: for digital inputs)")
    add_params(ap)
    ap.add_argument("--engine-option", dest="engine_options", action="append", default=[], metavar="NAME=VALUE",
                    help="an option of the MuJoCo plant engines: timestep=SECONDS, timeconst=STEPS (the "
                         "contact's time constant, mujoco-contact) or stance_timestep=SECONDS (the landing's "
                         "and stance's own timestep, dividing the timestep, mujoco-contact); the controllers "
                         "keep the gains of the engine's defaults, about the plant's own fixed point (repeatable)")
    add_workers(ap)
    ap.add_argument("--scheduler", default=None, metavar="ADDRESS", help="a Dask scheduler to spread runs over")
    ap.add_argument("--out", default=None, metavar="FILE", help="JSON-lines record of every run (resumable)")
    ap.add_argument("--any-version", action="store_true",
                    help="reuse the runs in --out even if another version of slom_mj wrote them")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--csv", default=None, metavar="FILE",
                    help="also write the table (or the map) as CSV; - writes it to standard output instead of the table")
    ap.add_argument("--parquet", default=None, metavar="FILE",
                    help="also write the table (or the map) as Parquet (needs slom_mj[data])")
    ap.add_argument("--map", default=None, metavar="START:STOP:COUNT",
                    help="basin map: step heights H to sweep (with --map-state)")
    ap.add_argument("--map-state", default=None, metavar="NAME=START:STOP:COUNT",
                    help="basin map: initial deviation of one state (theta, ldot, thetadot; default "
                         f"{MAP_STATE_DEFAULT})")
    ap.add_argument("--map-out", default=None, metavar="PREFIX",
                    help=f"basin map: writes PREFIX.json and PREFIX.png (default {MAP_OUT_DEFAULT})")
    return ap


def _choices(given, known, what: str) -> list[str]:
    for n in given:                     # every name given is checked, 'all' beside it too
        if n != "all" and n not in known:
            raise CLIError(f"unknown {what} {n!r}; choose from {', '.join(known)} or all")
    return list(known) if "all" in given else list(dict.fromkeys(given))   # each once


def _fmt(v):
    return f"{'-':>8s}" if v is None else f"{v:+.4f}"


LEGEND = """\
  height  the largest step H (m) from which the hopper, started at its fixed point, survives
          and converges, at the resolution; '>=' the search stopped at its limit (0.40 m up,
          1.00 m down)
  thesis  the thesis's basin for that controller and disturbance (Tables 3.2-3.4, 4.3, 4.4,
          5.1 and section 5.3), m; difference = height - thesis, m; '-' where the thesis
          prints none
  hops    hops to converge at that height; gaps: smaller coarse heights that failed, m (the
          basin is not an interval there)
  friction_needed  the friction the run at that height used: the largest |P_x / P_y| of a
          landing impulse or |R_x / R_y| of a stance force over its hops (with mu = inf, what
          the no-slip foot needs: a foot with a smaller --set mu slides; on mujoco-contact,
          the friction MuJoCo's contact used)
  total_slip  (with a finite --set mu or mujoco-contact) the run's total slip at that
          height: the sum over its hops of the foot's travel in stance, m
  runs    closed loops the search ran for the row (--json also gives their strides); no
          run is spent on a step at least as high as the foot when phase 2 ends (the
          geometric up-step limit), and a controller whose first coarse runs all reach
          max_hops is stopped there (chattering)
  UAN/DAN every landing H higher / lower than the take-off ground (a step that stays);
  UDTN/DUTN the first landing on a block / in a pit of |H|, then back on normal ground
  design  same: each controller designed on its plant engine's own fixed point and
          linearization; criterion converge: max|x - xbar| < 1e-4 after the step (3.6;
          Gao's chattering laws: within 5e-3 for 10 hops); survive: still hopping after
          max_hops (for digital inputs, --set ds_quantum=..., which circle the fixed point
          and never meet 3.6); no-saturation: also never an
          input at its limit nor the rotor over 1080 rpm (the thesis's operating limits)"""


# --out names whose suffix says a format the store is not (JSON lines)
NOT_A_STORE = {".json": "one JSON document", ".csv": "CSV", ".tsv": "TSV", ".xlsx": "a spreadsheet", ".parquet": "Parquet",
               ".html": "HTML", ".md": "Markdown", ".png": "an image", ".pdf": "a PDF"}


def _hopper_note(settings: SweepSettings) -> str:
    from ..params import hopper_note
    note = hopper_note(settings.params)
    return note + " (its column and the difference are the thesis's hopper's)" if note else ""


def print_table(rows, settings: SweepSettings, wall: float) -> None:
    from ..engines import RIGID_ENGINES
    note = _hopper_note(settings)
    print(f"Basins of attraction (largest surviving step H, m; resolution {settings.resolution:g} m; "
          f"design: {settings.design}; criterion: {settings.criterion}); wall time {wall:.1f} s"
          + (f"\n{note}" if note else ""))
    w = max([10] + [len(r["engine"]) for r in rows])
    compliant = any(r["engine"] not in RIGID_ENGINES for r in rows) or "mu" in dict(settings.params)
    # the columns are named as in the records, the CSV and the DataFrame (units in the legend)
    print(f"{'controller':18s} {'disturbance':11s} {'engine':{w}s} {'height':>10s} {'thesis':>8s} "
          f"{'difference':>10s} {'hops':>5s} {'runs':>5s} {'friction_needed':>15s}"
          + (f" {'total_slip':>10s}" if compliant else "") + f"  {'gaps':14s} why it differs")
    for r in rows:
        gaps = ", ".join(f"{g:+.3f}" for g in r["gaps"]) or "-"
        mark = ">=" if r["search_limit_reached"] else "  "
        hops = "-" if r["hops"] is None else str(r["hops"])
        mu = "-" if r.get("friction_needed") is None else f"{r['friction_needed']:.2f}"
        slip = "" if not compliant else (f" {'-':>10s}" if r.get("total_slip") is None
                                         else f" {r['total_slip']:10.5f}")
        print(f"{r['controller']:18s} {r['disturbance']:11s} {r['engine']:{w}s} {mark}{r['height']:+8.4f} "
              f"{_fmt(r['thesis'])} {_fmt(r['difference']):>10s} {hops:>5s} {r['runs']:>5d} {mu:>15s}{slip}  "
              f"{gaps:14s} {r['reason']}".rstrip())
    print(LEGEND)


def main(argv=None) -> int:
    tokens = negative_values(argv)
    args = parser().parse_args(tokens)
    from ..controllers import CONTROLLERS
    with user_errors(PROG, FLAGS):
        params = params_from(args)
        mapping = args.map is not None   # a map draws one cell: its defaults are single
        if not mapping:
            for opt in ("map_state", "map_out"):
                if getattr(args, opt) is not None:
                    raise CLIError(f"--{opt.replace('_', '-')} {getattr(args, opt)!r} draws a basin map: "
                                   "give --map START:STOP:COUNT too (without it the tool prints the "
                                   "basin table)")
        else:
            # a map runs every height of --map as it is: the table search's resolution has no part
            not_with(tokens, "--map (its heights are --map's own)", ["--resolution"])
            if args.map_out is not None and not args.map_out.strip():
                raise CLIError(f"--map-out {args.map_out!r}: give a file name prefix (PREFIX.json and PREFIX.png "
                               f"are written; default {MAP_OUT_DEFAULT})")
            args.map_state = args.map_state or MAP_STATE_DEFAULT
            args.map_out = args.map_out or MAP_OUT_DEFAULT
        ctrls = _choices(args.controller or ["lqr"], CONTROLLERS, "controller")
        if "rough" in (args.disturbance or []):
            raise CLIError("--disturbance rough: rough terrain has no step height to search; its survival "
                           "statistics are python -m slom_mj.robust --sigma ...")
        dists = _choices(args.disturbance or ["UAN" if mapping else "all"], DISTURBANCES, "disturbance")
        if not (math.isfinite(args.resolution) and args.resolution > 0):
            raise CLIError(f"--resolution {args.resolution!r}: must be a positive number of metres")
        if args.max_hops < 1:
            raise CLIError(f"--max-hops {args.max_hops}: must be at least 1")
        from ..closed_loop import MAX_HOPS_LIMIT
        if args.max_hops > MAX_HOPS_LIMIT:
            raise CLIError(f"--max-hops {args.max_hops}: at most {MAX_HOPS_LIMIT} (a run's history is held in memory)")
        engines = list(dict.fromkeys(args.engine or (["mujoco"] if mapping else ["mujoco", "reference"])))
        workers = workers_from(args, PROG)
        options = _engine_options(args.engine_options, engines)
        settings = SweepSettings.overriding(params, resolution=args.resolution, max_hops=args.max_hops,
                                            design=args.design, criterion=args.criterion,
                                            engine_options=options)
        outputs = {}
        for opt in ("out", "csv", "parquet"):
            if getattr(args, opt) is not None:
                outputs[f"--{opt}"] = check_output_file(getattr(args, opt), f"--{opt}",
                                                        () if opt == "out" else (f".{opt}",), stdout=opt == "csv")
        if args.csv == "-" and args.json:
            raise CLIError("--csv - and --json both write standard output: give --csv a file name, or drop --json")
        if mapping:
            map_args = parse_map_args(args, dists[0])
            if len(ctrls) * len(dists) * len(engines) != 1:
                raise CLIError("--map draws one controller, one disturbance and one engine: name each "
                               f"once (got {len(ctrls)} controllers, {len(dists)} disturbances, "
                               f"{len(engines)} engines)")
            check_map_prefix(args.map_out)
            for ext in (".json", ".png"):
                outputs[f"--map-out {ext[1:]}"] = check_output_file(args.map_out + ext, "--map-out")
        check_distinct(outputs)
        if args.any_version and args.out is None:
            raise CLIError("--any-version reuses the runs of a store written by another version: "
                           "it needs --out FILE")
        if args.out is not None and os.path.splitext(str(args.out))[1].lower() in NOT_A_STORE:
            kind = NOT_A_STORE[os.path.splitext(str(args.out))[1].lower()]
            raise CLIError(f"--out {args.out!r}: the store is JSON lines (one record a run), not {kind}; name it "
                           "FILE.jsonl (--json prints the table itself as JSON)")
        store = Store(args.out, settings.config(COARSE_FACTOR, STOP_AFTER), any_version=args.any_version)
        try:
            return _sweep(args, settings, ctrls, dists, engines, workers, store,
                          map_args if mapping else None)
        finally:
            store.close()


def _engine_options(given: list[str], engines: list[str]) -> tuple:
    """--engine-option NAME=VALUE ..., sorted; only for the MuJoCo engines that take them."""
    out = {}
    for item in given:
        name, sep, value = item.partition("=")
        if name in out:
            raise CLIError(f"--engine-option {item!r}: {name} is given twice; give each option once")
        try:
            out[name] = float(value) if sep else None
        except ValueError:
            out[name] = None
        if out[name] is None:
            raise CLIError(f"--engine-option {item!r}: expected NAME=NUMBER")
    if out:
        takes = {"mujoco": ("timestep",), "mujoco-contact": ("timestep", "timeconst", "stance_timestep")}
        for e in engines:
            bad = [n for n in out if n not in takes.get(e, ())]
            if bad:
                raise CLIError(f"--engine-option {bad[0]}: the {e} engine takes "
                               + (", ".join(takes[e]) if e in takes else "no engine option"))
    return tuple(sorted(out.items()))


def _sweep(args, settings, ctrls, dists, engines, workers, store, map_args) -> int:
    progress = Progress(True)      # on standard error, --json or not: the JSON alone is on standard output
    t0 = time.time()
    with interrupted(PROG, store.records, "runs", args.out), \
            executing(workers, args.scheduler, warm_designs(settings, ctrls, engines)) as executor:
        try:
            if map_args is not None:
                return run_map(args, settings, ctrls[0], dists[0], engines[0], executor, store, progress, map_args)
            rows = search([(c, d, e) for c in ctrls for e in engines for d in dists], settings, executor,
                          store, progress)
        finally:
            progress.close()
    wall = time.time() - t0
    from ..params import overrides_text
    for r in rows:
        th = thesis.BASINS.get(r["controller"])
        r["thesis"] = None if th is None else th[r["disturbance"]]
        r["difference"] = None if r["thesis"] is None else r["height"] - r["thesis"]
        r["reason"] = explain(r, settings)
        r["hopper"] = overrides_text(settings.params)   # with each row, in the CSV too ("": the thesis's)
    write_tables(args, rows)
    if args.csv == "-":            # the CSV is the standard output
        return 0
    if args.json:
        # the hopper goes with the rows (the text table's header line says it)
        print(json_text(dict(rows=rows, wall_s=wall, resolution=args.resolution, criterion=args.criterion,
                              design=settings.design, params=dict(settings.params),
                              note=_hopper_note(settings) or None, version=__version__)))
        return 0
    print_table(rows, settings, wall)
    return 0


def run() -> int:
    """The console script."""
    return entry(main)
