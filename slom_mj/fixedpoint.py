"""python -m slom_mj.fixedpoint: the fixed point, (A, B), eigenvalues and controllability.

    python -m slom_mj.fixedpoint [--engine reference|mujoco] [--ds 0.05] [--set NAME=VALUE ...] [--json]
"""
from __future__ import annotations

import argparse
import sys

import numpy as np

from .analysis import FixedPointError, nominal_fixed_point

from .linearization import linearize
from .cli import Parser, CLIError, add_common, entry, negative_values, params_from, user_errors
from .outputs import json_text
from .program import exit_program


def report(engine_name: str, params, ds: float, dx=None, du=None) -> dict:
    params.check_ds(ds)
    rmap, fp = nominal_fixed_point(engine_name, params, ds=ds)
    band = du[0] if du is not None else rmap.engine.input_band[0]
    if band > 0 and 2 * band > params.ds_max and du is not None:
        raise CLIError(f"--du {band!r} m: the linear band on Delta s must be below half the spring cavity "
                       f"({params.ds_max / 2:g} m), so that ds +- du fits inside [0, {params.ds_max:g}] m")
    if band > 0 and not band <= ds <= params.ds_max - band:   # (a bad band: linearize says)
        raise CLIError(f"--ds {ds!r} m: the linear band {band:g} m around it must stay inside the spring "
                       f"cavity [0, {params.ds_max:g}] m (choose {band:g} <= ds <= {params.ds_max - band:g})")
    lin = linearize(rmap, fp.x, fp.u, dx, du)
    return dict(
        engine=engine_name, x=fp.x.tolist(), u=fp.u.tolist(), residual=fp.residual,
        A=lin.A.tolist(), B=lin.B.tolist(),
        eigenvalues=[[float(z.real), float(z.imag)] for z in lin.eigenvalues],
        controllable=lin.controllability_rank == 3, controllability_rank=lin.controllability_rank,
        band=dict(dx=lin.dx.tolist(), du=lin.du.tolist()), params=params.as_dict())


def main(argv=None) -> int:
    parser = Parser(prog="python -m slom_mj.fixedpoint", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    add_common(parser)
    parser.add_argument("--ds", type=float, default=0.05, help="spring retraction Delta s, m (default 0.05)")
    parser.add_argument("--dx", type=float, nargs=3, default=None, metavar=("DTHETA", "DLDOT", "DTHETADOT"),
                        help="linear band for the state (default: Table 2.4)")
    parser.add_argument("--du", type=float, default=None, help="linear band for Delta s (default: Table 2.4)")
    args = parser.parse_args(negative_values(argv))
    prog = parser.prog
    with user_errors(prog):
        params = params_from(args)
        try:
            out = report(args.engine, params, args.ds, args.dx, None if args.du is None else [args.du])
        except FixedPointError as exc:
            print(f"{prog}: error: {exc}", file=sys.stderr)
            return 1
    if args.json:
        print(json_text(out))
        return 0
    np.set_printoptions(precision=5, suppress=True)
    x = out["x"]
    print(f"engine {out['engine']}, Delta s = {args.ds} m")
    print(f"fixed point: theta = {x[0]:.5f} rad, ldot = {x[1]:.5f} m/s, thetadot = {x[2]:.5f} rad/s"
          f"  (residual {out['residual']:.2g})")
    print("A =\n" + str(np.array(out["A"])))
    print("B = " + str(np.array(out["B"]).ravel()))
    ev = ", ".join(f"{re:.5f}" + (f"{im:+.5f}j" if im else "") for re, im in out["eigenvalues"])
    print(f"eigenvalues: {ev}")
    print(f"controllability rank: {out['controllability_rank']} "
          f"({'controllable' if out['controllable'] else 'NOT controllable'})")
    return 0


def run() -> int:
    """The console script."""
    return entry(main)


if __name__ == "__main__":
    exit_program(run())
