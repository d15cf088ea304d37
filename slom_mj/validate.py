"""python -m slom_mj.validate: section 2.3's Tests 1-6 and the impact losses at the nominal
fixed point, on every engine side by side (reference, mujoco, mujoco-contact), each at its
own tolerances (slom_mj/tolerances.py, TESTS_TOL).

    python -m slom_mj.validate [--json] [--set NAME=VALUE ...]
"""
from __future__ import annotations

import argparse
import math

import numpy as np

from . import lagrangian as lg
from . import thesis
from .analysis import ReturnMap, nominal_fixed_point
from .cli import Parser, add_params, entry, negative_values, params_from, user_errors
from .engines import ENGINES, make_engine
from .stride import Inputs, State
from .tolerances import TESTS_TOL as TOLERANCES, THESIS_DROP_TOL   # the one source of tolerances
from .outputs import json_text
from .program import exit_program
from .progress import stage


def drop_q(p) -> np.ndarray:
    """Section 2.3's in-place drop (0.8 m high, l = 0.65 m) for the hopper `p`: the leg at
    its own L_to, the body 0.15 m above it as in the thesis's."""
    return np.array([0.0, p.L_to + 0.15, p.L_to, math.pi / 2])


THESIS = dict(drop_loss=thesis.DROP_LANDING_LOSS_J, natural_takeoff_l=thesis.NATURAL_TAKEOFF_LENGTH)


def _flight_mask(tr):
    return np.flatnonzero(np.isin(tr.phase, ["flight1", "flight2", "flight3"]))[2:]


def _trajectory(res):
    """The stride's trajectory (a test stride that fails is the engine's defect, said)."""
    if res.trajectory is None:
        raise RuntimeError(f"a test stride failed: {res.status} ({res.reason})")
    return res.trajectory


def engine_report(name: str, params) -> dict:
    p = params
    rmap, fp = nominal_fixed_point(name, p)
    x = State.from_vector(fp.x)
    out: dict = dict(engine=name, fixed_point=fp.x.tolist())
    passive = rmap.stride(x, [0.0], trajectory=True)
    tr = _trajectory(passive)
    E = np.array([lg.energy(p, q, qd) + 0.5 * p.I_r * w ** 2 for q, qd, w in zip(tr.q, tr.qd, tr.w_r)])
    out["test1_energy_variation_J"] = {ph: float(np.ptp(E[np.flatnonzero(tr.phase == ph)[2:]]))
                                       for ph in ("flight1", "flight2", "flight3", "stance")}
    ip = p.replace(d=0.0)
    ei = make_engine(name, ip)
    drop = ei.drop(drop_q(ip), np.zeros(4))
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
    tr = _trajectory(fwd)
    m = _flight_mask(tr)
    t = tr.t[m] - tr.t[m[0]]
    cg = np.array([lg.system_cg(p, q) for q in tr.q[m]])
    vc = (lg.mass_matrix(p, tr.q[m[0]]) @ tr.qd[m[0]])[:2] / p.M
    out["test4_ballistic_max_error_m"] = float(max(
        np.max(np.abs(cg[:, 0] - cg[0, 0] - vc[0] * t)),
        np.max(np.abs(cg[:, 1] - cg[0, 1] - vc[1] * t + 0.5 * p.g * t * t))))
    nat = make_engine(name, ip, natural_takeoff=True).drop(drop_q(ip), np.zeros(4))
    out["test5_natural_takeoff_l_m"] = dict(engine=float(nat.stance_end[0]) if nat.stance_end is not None else float("nan"),
                                            closed_form=ip.L_0 + ip.m_l * ip.g / ip.K_s,
                                            thesis=THESIS["natural_takeoff_l"])
    H = np.array([lg.angular_momentum_about_cg(p, q, qd) for q, qd in zip(tr.q[m], tr.qd[m])])
    out["test6_flight_angular_momentum_variation"] = float(np.ptp(H))
    assert fwd.landing_state is not None     # a stride that landed
    q, qd = fwd.landing_state
    qp, _ = lg.impact(p, q, qd, lg.foot_jacobian(p, q))
    q0, qd0 = lg.stance_q(p, 0.0, 0.0, p.L_to, x.theta, x.ldot, x.thetadot)
    qp0, _ = lg.impact(p, q0, qd0, lg.LEG_JACOBIAN)
    out["impacts_at_fixed_point_J"] = dict(
        landing=fwd.energies["landing_before"] - fwd.energies["landing_after"],
        landing_rigid=lg.energy(p, q, qd) - lg.energy(p, q, qp),
        takeoff=fwd.energies["takeoff_before"] - fwd.energies["takeoff_after"],
        takeoff_rigid=lg.energy(p, q0, qd0) - lg.energy(p, q0, qp0))
    return out


def checks(name: str, r: dict) -> list[tuple[str, float, float, float]]:
    """(check, value, expected, tolerance) of one engine's report; PASS when
    |value - expected| <= tolerance."""
    tol = TOLERANCES[name]
    out = []
    for ph, E in r["test1_energy_variation_J"].items():
        out.append((f"Test 1 energy variation, {ph} (J)", E, 0.0,
                    tol["energy_stance" if ph == "stance" else "energy_flight"]))
    t2 = r["test2_drop_landing_loss_J"]
    out.append(("Test 2 drop landing loss vs leg kinetic energy (J)", t2["engine"], t2["leg_kinetic_energy"],
                tol["landing_loss_rel"] * t2["leg_kinetic_energy"]))
    out.append(("Test 2 drop landing loss vs the thesis (J)", t2["engine"], t2["thesis"], THESIS_DROP_TOL))
    t3 = r["test3_inplace_takeoff_loss_J"]
    out.append(("Test 3 take-off loss vs momentum closed form (J)", t3["engine"], t3["momentum_closed_form"],
                tol["loss_rel"] * t3["momentum_closed_form"]))
    out.append(("Test 4 CG off its parabola, max (m)", r["test4_ballistic_max_error_m"], 0.0, tol["ballistic"]))
    t5 = r["test5_natural_takeoff_l_m"]
    out.append(("Test 5 natural take-off length vs closed form (m)", t5["engine"], t5["closed_form"], tol["natural"]))
    out.append(("Test 5 natural take-off length vs the thesis (m)", t5["engine"], t5["thesis"],
                tol["thesis_natural"]))
    out.append(("Test 6 flight angular momentum variation", r["test6_flight_angular_momentum_variation"], 0.0,
                tol["momentum"]))
    im = r["impacts_at_fixed_point_J"]
    for k in ("landing", "takeoff"):
        out.append((f"fixed point: {k} loss vs the rigid map (J)", im[k], im[f"{k}_rigid"],
                    tol["landing_loss_rel" if k == "landing" else "loss_rel"] * im[f"{k}_rigid"]))
    return out


def main(argv=None) -> int:
    ap = Parser(prog="python -m slom_mj.validate", description=__doc__,
                formatter_class=argparse.RawDescriptionHelpFormatter)
    add_params(ap)
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args(negative_values(argv))
    with user_errors(ap.prog):
        params = params_from(args)
        reports = {}
        for name in ENGINES:         # said on standard error: each engine's checks take seconds
            stage("validate", f"section 2.3's tests on {name}")
            reports[name] = engine_report(name, params)
    table = {name: [dict(check=c, value=v, expected=e, tolerance=t, passed=bool(abs(v - e) <= t))
                    for c, v, e, t in checks(name, r)] for name, r in reports.items()}
    failed = sum(not row["passed"] for rows in table.values() for row in rows)
    if args.json:
        print(json_text(dict(reports=reports, checks=table, failed=failed)))
        return 1 if failed else 0
    from .params import overrides_text
    if overrides_text(params):
        print(f"hopper: {overrides_text(params)}, not the thesis's: the expected values from the thesis "
              "are its hopper's, so a check may fail for the change alone")
    for name in ENGINES:
        x = reports[name]["fixed_point"]
        print(f"{name} engine: fixed point theta = {x[0]:.6f} rad, ldot = {x[1]:.6f} m/s, "
              f"thetadot = {x[2]:.6f} rad/s")
        print(f"  {'check':52s} {'value':>13s} {'expected':>13s} {'tolerance':>10s}")
        for row in table[name]:
            print(f"  {row['check']:52s} {row['value']:13.6g} {row['expected']:13.6g} "
                  f"{row['tolerance']:10.2g}  {'PASS' if row['passed'] else 'FAIL'}")
    total = sum(len(rows) for rows in table.values())
    print(f"{total - failed} of {total} checks PASS" + (f", {failed} FAIL" if failed else ""))
    return 1 if failed else 0


def run() -> int:
    """The console script."""
    return entry(main)


if __name__ == "__main__":
    exit_program(run())
