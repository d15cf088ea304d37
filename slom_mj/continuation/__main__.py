"""python -m slom_mj.continuation: the fixed point as a branch, with its special points.

Pseudo-arclength continuation of the chapter 2 gait (the return map with input Delta s,
tau = 0) in Delta s, in any `Params` field, or in a non-dimensional group with the others
held fixed; on either engine.  Along the branch: the eigenvalues of A, and the points
where one crosses +1 (fold, followed around), -1 (period doubling) or 0, where a complex
pair crosses the unit circle, and where Delta s loses controllability, each refined by
bisection.

    python -m slom_mj.continuation                                  # Delta s, 0.005 to 0.2 m
    python -m slom_mj.continuation --param K_s --range 1000:4000 --png ks.png
    python -m slom_mj.continuation --group gravity_stiffness --range 0.003:0.03
    python -m slom_mj.continuation --passive                         # where is the gait stable?
"""
from __future__ import annotations

import argparse

from .. import nondim, thesis
from ..engines import ENGINES
from ..cli import (CLIError, Parser, add_common, check_output_file, entry, negative_values, not_with, params_from,
                   user_errors)
from .hopper import branch, default_range
from .output import result, table, write_png
from ..outputs import json_text
from ..program import exit_program
from ..progress import stage

PROG = "python -m slom_mj.continuation"
FLAGS = {"lo, hi": "--range"}   # the branch's arguments as this tool's options (else --NAME)


def parse_span(text: str) -> tuple[float, float]:
    lo, sep, hi = text.partition(":")
    try:
        if not sep:
            raise ValueError
        return float(lo), float(hi)
    except ValueError:
        raise CLIError(f"--range {text!r}: expected LOW:HIGH, two numbers") from None


def parser() -> argparse.ArgumentParser:
    ap = Parser(prog=PROG, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_common(ap)
    which = ap.add_mutually_exclusive_group()
    which.add_argument("--param", default=None, help="ds (default) or a Params field, e.g. K_s")
    which.add_argument("--group", default=None, help="a non-dimensional group, the others held fixed: "
                       + ", ".join(nondim.GROUPS))
    ap.add_argument("--range", default=None, metavar="LOW:HIGH",
                    help="the interval (default: Delta s 0.005:0.2; a field or group 0.5 to 1.5 times nominal)")
    ap.add_argument("--ds", type=float, default=thesis.NOMINAL_DS,
                    help="Delta s held while another parameter moves, m (default 0.05)")
    ap.add_argument("--all", action="store_true", help="print every point, not only the marked ones")
    ap.add_argument("--png", default=None, metavar="FILE", help="write the branch figure")
    ap.add_argument("--compare", action="store_true",
                    help="also follow the branch on the other engine (both in the table and the figure)")
    ap.add_argument("--passive", action="store_true",
                    help="the passive-gait study: where, if anywhere, the open-loop gait is stable")
    return ap


def main(argv=None) -> int:
    ap = parser()
    tokens = negative_values(argv)
    args = ap.parse_args(tokens)
    with user_errors(PROG, FLAGS):
        if args.passive:
            not_with(tokens, "--passive (its own study of the open-loop gait)",
                     ["--param", "--group", "--range", "--ds", "--all", "--png"])
        elif (args.group or args.param or "ds") == "ds":
            not_with(tokens, "a branch in Delta s (--param ds, the default), whose --range sets Delta s,",
                     ["--ds"])
        base = params_from(args)
        if args.png is not None:
            check_output_file(args.png, "--png", (".png",))
        engines = [args.engine] + ([e for e in ENGINES if e != args.engine] if args.compare else [])
        if args.passive:
            from .passive import study, study_table
            rows = {e: study(e, base, progress=not args.json) for e in engines}
            print(json_text(rows) if args.json else
                  "\n\n".join(f"engine {e}:\n{study_table(r)}" for e, r in rows.items()))
            return 0
        param = args.group or args.param or "ds"
        if args.range is not None and not args.range.strip():
            raise CLIError("--range '': expected LOW:HIGH, two numbers (leave --range out for the default)")
        lo, hi = parse_span(args.range) if args.range else (None, None)
        found = {}
        for e in engines:
            if len(engines) > 1 and not args.json:
                stage("continuation", f"following {param} on {e} (engine {engines.index(e) + 1} of {len(engines)})")
            found[e] = branch(e, param, lo, hi, base=base, ds=args.ds, progress=not args.json)
        family = found[args.engine][0]
        lo, hi = (lo, hi) if lo is not None and hi is not None else default_range(family)
        if args.png is not None:
            write_png(args.png, family, {e: br for e, (_, br) in found.items()})
    if args.json:
        out = [result(f, br, lo, hi) for f, br in found.values()]
        print(json_text(out[0] if len(out) == 1 else out))
    else:
        print("\n\n".join(table(f, br, args.all) for f, br in found.values()))
    return 0


def run() -> int:
    """The console script."""
    return entry(main)


if __name__ == "__main__":
    exit_program(run())
