"""Controller design figures against the thesis, from its printed (A, B) and from each
engine's own: gains (3.7), Table 3.1, T and G of 3.5.3, gamma (3.42), D1 and D2 of (3.21),
(3.22), (4.15), G of 4.5, (5.9), G of 5.4, Table 4.1, and the hops the LQR needs from
Delta x0 = [-0.01, 0.1, 0.01] for R = 50 ... 250.

    python benchmarks/controller_report.py [--quick]   -> one JSON object (takes about a minute)

--quick: from the printed (A, B) and the reference engine only, without the LQR's hops and
Table 4.1 (seconds): that the benchmark runs.
"""
import argparse
import json

import numpy as np

from slom_mj.controllers import design_model
from slom_mj.controllers.linear import StateFeedback, lqr_gain, measurement_row, observer_gain, placement_gain
from slom_mj import thesis
from slom_mj.controllers.catalog import dominant, dsmc_switching
from slom_mj.controllers.registry import DesignContext
from slom_mj.controllers.sliding import canonical_transform, disturbance_bound, switching_matrix, switching_vector
from slom_mj.analysis import ReturnMap, fixed_point
from slom_mj.linearization import linearize
from slom_mj.closed_loop import run
from slom_mj.engines import make_engine
from slom_mj.params import Params
from slom_mj.stride import Inputs


def rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-12)))


def chapter3(source):
    d, _ = design_model(source)
    K = lqr_gain(d.A, d.B, thesis.LQR_Q, thesis.LQR_R)
    out = dict(K_p=K.ravel().tolist(),
               closed_loop_poles=np.sort(np.linalg.eigvals(d.A - d.B @ K).real).tolist())
    out["K_e"] = {f"{kind}-{m}": observer_gain(d.A, measurement_row(m, 3), thesis.OBSERVER_POLES, kind).ravel().tolist()
                  for kind, m in (("predictor", "theta"), ("current", "theta"), ("current", "ldot"),
                                  ("current", "thetadot"))}
    T, _, _ = canonical_transform(d.A, d.B)
    G, _, F1 = switching_vector(d.A, d.B, dominant(np.linalg.eigvals(d.A - d.B @ K), 2))
    out.update(T=T.tolist(), G=G.tolist(), F1=F1.tolist())
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="the printed (A, B) and the reference only (seconds)")
    quick = ap.parse_args(argv).quick
    engines = ("reference",) if quick else ("reference", "mujoco")
    report = {"quick": quick}
    printed = chapter3("thesis")
    report["chapter3_from_thesis_AB"] = printed
    for eng in engines:
        own = chapter3(eng)
        own["relative_change_from_thesis_AB"] = {
            "K_p": rel(own["K_p"], printed["K_p"]), "G": rel(own["G"], printed["G"]),
            **{f"K_e {k}": rel(own["K_e"][k], printed["K_e"][k]) for k in own["K_e"]}}
        d, rmap = design_model(eng)
        ctx = DesignContext("dsmc-sat", eng, Params(), d)
        G = dsmc_switching(ctx, thesis.LQR_Q, thesis.LQR_R, 2)
        gamma, H_at, used = disturbance_bound(rmap, d.x_bar, d.u_bar, G)
        own["gamma"] = dict(value=gamma, at_H=H_at, strides=used, thesis=0.31,
                            K=gamma + 2e-3, phi=gamma + 1e-3, thesis_K=0.7021, thesis_phi=1.701)
        tm = ctx.taylor()
        D1T, D2T = tm.D1.T, tm.D2.T
        off1 = [dict(row=i, col=j, ours=float(D1T[i, j]), thesis=thesis.TAYLOR_D1_T[i][j])
                for i in range(10) for j in range(3)
                if abs(D1T[i, j] - thesis.TAYLOR_D1_T[i][j]) > 0.05 * abs(thesis.TAYLOR_D1_T[i][j])]
        off2 = [dict(row=i, col=j, ours=float(D2T[i, j]), thesis=thesis.TAYLOR_D2_T[i][j])
                for i in range(20) for j in range(3)
                if abs(D2T[i, j] - thesis.TAYLOR_D2_T[i][j]) > 0.05 * abs(thesis.TAYLOR_D2_T[i][j])]
        own["taylor"] = dict(band=tm.band.tolist(), D1T=D1T.tolist(), D2T=D2T.tolist(),
                             D1_entries_off_by_more_than_5pct=off1, D2_entries_off_by_more_than_5pct=off2)
        plant, rmap = design_model(eng)
        hops = {}
        for R in () if quick else (50, 100, 150, 200, 250):
            res = run(rmap, StateFeedback.lqr(plant, thesis.LQR_Q, R), plant.x_bar,
                      x0=plant.x_bar + np.array([-0.01, 0.1, 0.01]), max_hops=80)
            hops[str(R)] = res.converged_at
        own["lqr_hops_from_dx0"] = hops
        report[f"chapter3_{eng}"] = own
    # chapter 4
    ch4 = {}
    for src in ("thesis", *engines):
        d, _ = design_model(src, inputs=("tau",))
        K = lqr_gain(d.A, d.B, thesis.WHEEL_LQR_Q, thesis.WHEEL_LQR_R)
        G = dsmc_switching(DesignContext("wheel-dsmc-sat", src, Params(), d),
                           thesis.WHEEL_LQR_Q, thesis.WHEEL_LQR_R, 3)
        ch4[src] = dict(K_p=K.ravel().tolist(), poles=np.sort(np.linalg.eigvals(d.A - d.B @ K).real).tolist(),
                        G=G.ravel().tolist(), B_e=d.B.ravel().tolist())
    ch4["thesis_printed"] = dict(K_p=[13.3564, -0.2181, 6.7144, 0.0020], G=[5.2774, -0.0060, 0.6285, 0.0019])
    table41 = {}
    for eng in () if quick else engines:
        for prof in ("step", "quadratic", "square", "triangle"):
            rm = ReturnMap(make_engine(eng, Params(torque_profile=prof)), ("tau",), Inputs(0.05))
            fp = fixed_point(rm, [0.0])
            table41[f"{eng} {prof}"] = linearize(rm, fp.x, fp.u).B.ravel().tolist()
    ch4["table_4_1"] = table41
    ch4["table_4_1_thesis"] = {"step": [0.1509, 0.0312, 0.4813], "quadratic": [0.1006, 0.0208, 0.3209],
                               "square": [0.0798, 0.0191, 0.2411], "triangle": [0.0138, 0.0044, 0.0364]}
    report["chapter4"] = ch4
    # chapter 5
    ch5 = {}
    for src in ("thesis", *engines):
        d, _ = design_model(src, inputs=("ds", "tau"))
        A, B = d.A[:3, :3], d.B[:3]
        K = placement_gain(A, B, thesis.DUAL_POLES)
        G, _, _ = switching_matrix(A, B, 0.6)
        ch5[src] = dict(K_p=K.tolist(), poles=np.sort(np.linalg.eigvals(A - B @ K).real).tolist(),
                        thesis_K_poles=np.sort(np.linalg.eigvals(A - B @ thesis.DUAL_GAIN).real).tolist(),
                        G=G.tolist(), B=B.tolist())
    ch5["thesis_printed"] = dict(K_p=thesis.DUAL_GAIN.tolist(), G=thesis.DUAL_SWITCHING_MATRIX.tolist())
    report["chapter5"] = ch5
    print(json.dumps(report))


if __name__ == "__main__":
    from slom_mj.program import script
    raise SystemExit(script(main))
