"""python -m slom_mj.validate: section 2.3's Tests 1-6 and the impact losses at the nominal
fixed point, on both engines side by side.

    python -m slom_mj.validate [--json] [--set NAME=VALUE ...]
"""
from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np

from . import lagrangian as lg
from . import thesis
from .analysis import ReturnMap, nominal_fixed_point
from .cli import Parser, params_from, entry, negative_values, user_errors
from .engines import ENGINES, make_engine
from .stride import Inputs, State

DROP_Q = np.array([0.0, 0.8, 0.65, math.pi / 2])   # section 2.3's in-place drop
THESIS = dict(drop_loss=thesis.DROP_LANDING_LOSS_J, natural_takeoff_l=thesis.NATURAL_TAKEOFF_LENGTH)


def _flight_mask(tr):
    return np.flatnonzero(np.isin(tr.phase, ["flight1", "flight2", "flight3"]))[2:]


def engine_report(name: str, params) -> dict:
    p = params
    rmap, fp = nominal_fixed_point(name, p)
    x = State.from_vector(fp.x)
    out: dict = dict(engine=name, fixed_point=fp.x.tolist())
    passive = rmap.stride(x, [0.0], trajectory=True)
    tr = passive.trajectory
    E = np.array([lg.energy(p, q, qd) + 0.5 * p.I_r * w ** 2 for q, qd, w in zip(tr.q, tr.qd, tr.w_r)])
    out["test1_energy_variation_J"] = {ph: float(np.ptp(E[np.flatnonzero(tr.phase == ph)[2:]]))
                                       for ph in ("flight1", "flight2", "flight3", "stance")}
    ip = p.replace(d=0.0)
    ei = make_engine(name, ip)
    drop = ei.drop(DROP_Q, np.zeros(4))
    v = math.sqrt(2 * ip.g * 0.15)
    out["test2_drop_landing_loss_J"] = dict(
        engine=drop.energies["landing_before"] - drop.energies["landing_after"],
        leg_kinetic_energy=0.5 * ip.m_l * v * v, thesis=THESIS["drop_loss"])
    to = ReturnMap(ei, ("ds",), Inputs(0.0)).stride(drop.state, [0.0])
    vm = drop.state.ldot
    out["test3_inplace_takeoff_loss_J"] = dict(
        engine=to.energies["takeoff_before"] - to.energies["takeoff_after"],
        momentum_closed_form=ip.m_b * ip.m_l * vm * vm / (2 * ip.M))
    fwd = rmap.stride(x, [0.05], trajectory=True)
    tr = fwd.trajectory
    m = _flight_mask(tr)
    t = tr.t[m] - tr.t[m[0]]
    cg = np.array([lg.system_cg(p, q) for q in tr.q[m]])
    vc = (lg.mass_matrix(p, tr.q[m[0]]) @ tr.qd[m[0]])[:2] / p.M
    out["test4_ballistic_max_error_m"] = float(max(
        np.max(np.abs(cg[:, 0] - cg[0, 0] - vc[0] * t)),
        np.max(np.abs(cg[:, 1] - cg[0, 1] - vc[1] * t + 0.5 * p.g * t * t))))
    nat = make_engine(name, ip, natural_takeoff=True).drop(DROP_Q, np.zeros(4))
    out["test5_natural_takeoff_l_m"] = dict(engine=float(nat.extra["stance_end"][0]),
                                            closed_form=ip.L_0 + ip.m_l * ip.g / ip.K_s,
                                            thesis=THESIS["natural_takeoff_l"])
    H = np.array([lg.angular_momentum_about_cg(p, q, qd) for q, qd in zip(tr.q[m], tr.qd[m])])
    out["test6_flight_angular_momentum_variation"] = float(np.ptp(H))
    q, qd = fwd.extra["landing_state"]
    qp, _ = lg.impact(p, q, qd, lg.foot_jacobian(p, q))
    q0, qd0 = lg.stance_q(p, 0.0, 0.0, p.L_to, x.theta, x.ldot, x.thetadot)
    qp0, _ = lg.impact(p, q0, qd0, lg.LEG_JACOBIAN)
    out["impacts_at_fixed_point_J"] = dict(
        landing=fwd.energies["landing_before"] - fwd.energies["landing_after"],
        landing_rigid=lg.energy(p, q, qd) - lg.energy(p, q, qp),
        takeoff=fwd.energies["takeoff_before"] - fwd.energies["takeoff_after"],
        takeoff_rigid=lg.energy(p, q0, qd0) - lg.energy(p, q0, qp0))
    return out


def main(argv=None) -> int:
    ap = Parser(prog="python -m slom_mj.validate", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--set", dest="sets", action="append", default=[], metavar="NAME=VALUE")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(negative_values(argv))
    with user_errors(ap.prog):
        params = params_from(args)
        reports = {name: engine_report(name, params) for name in ENGINES}
    if args.json:
        print(json.dumps(reports))
        return 0
    ref, mj = reports["reference"], reports["mujoco"]

    def row(label, a, b, fmt="{:.6g}"):
        diff = "" if not (isinstance(a, float) and isinstance(b, float)) else f"{b - a:+.3g}"
        print(f"  {label:44s} {fmt.format(a):>14s} {fmt.format(b):>14s} {diff:>11s}")

    print(f"  {'':44s} {'reference':>14s} {'mujoco':>14s} {'mj - ref':>11s}")
    for i, k in enumerate(("theta", "ldot", "thetadot")):
        row(f"fixed point {k}", ref["fixed_point"][i], mj["fixed_point"][i])
    for ph in ("flight1", "flight2", "flight3", "stance"):
        row(f"Test 1 energy variation, {ph} (J)", ref["test1_energy_variation_J"][ph],
            mj["test1_energy_variation_J"][ph], "{:.2e}")
    t2r, t2m = ref["test2_drop_landing_loss_J"], mj["test2_drop_landing_loss_J"]
    row("Test 2 drop landing loss (J)", t2r["engine"], t2m["engine"])
    print(f"  {'   leg kinetic energy / thesis (J)':44s} {t2r['leg_kinetic_energy']:14.6g} {t2r['thesis']:14.6g}")
    t3r, t3m = ref["test3_inplace_takeoff_loss_J"], mj["test3_inplace_takeoff_loss_J"]
    row("Test 3 take-off loss (J)", t3r["engine"], t3m["engine"])
    row("   momentum closed form (J)", t3r["momentum_closed_form"], t3m["momentum_closed_form"])
    row("Test 4 CG off its parabola, max (m)", ref["test4_ballistic_max_error_m"],
        mj["test4_ballistic_max_error_m"], "{:.2e}")
    t5r, t5m = ref["test5_natural_takeoff_l_m"], mj["test5_natural_takeoff_l_m"]
    row("Test 5 natural take-off length (m)", t5r["engine"], t5m["engine"])
    print(f"  {'   closed form / thesis (m)':44s} {t5r['closed_form']:14.6g} {t5r['thesis']:14.6g}")
    row("Test 6 flight angular momentum variation", ref["test6_flight_angular_momentum_variation"],
        mj["test6_flight_angular_momentum_variation"], "{:.2e}")
    ir, im = ref["impacts_at_fixed_point_J"], mj["impacts_at_fixed_point_J"]
    for k in ("landing", "landing_rigid", "takeoff", "takeoff_rigid"):
        row(f"fixed point: {k.replace('_', ' ')} loss (J)", ir[k], im[k])
    return 0


if __name__ == "__main__":
    sys.exit(entry(main))
