"""Controller design figures against the thesis, from its printed (A, B) and from each
engine's own: gains (3.7), Table 3.1, T and G of 3.5.3, gamma (3.42), D1 and D2 of (3.21),
(3.22), (4.15), G of 4.5, (5.9), G of 5.4, Table 4.1, and the hops the LQR needs from
Delta x0 = [-0.01, 0.1, 0.01] for R = 50 ... 250.

    python benchmarks/controller_report.py        -> one JSON object (takes about a minute)
"""
import json

import numpy as np

from controllers import design_model
from controllers.linear import StateFeedback, lqr_gain, measurement_row, observer_gain, placement_gain
from controllers.registry import (K_59, OBSERVER_POLES, POLES_59, Q_37, Q_415, R_37, R_415, _dominant,
                                  _gamma, _taylor, switching_for)
from controllers.sliding import canonical_transform, switching_matrix, switching_vector
from slom_mj.analysis import ReturnMap, fixed_point, linearize
from slom_mj.closed_loop import run
from slom_mj.engines import make_engine
from slom_mj.params import Params
from slom_mj.stride import Inputs

D1T_321 = [[0.3340, -8.2283, 0.1953], [-0.0196, 0.0478, -0.0469], [0.0681, -0.3864, 0.1439],
           [-1.1366, 184.4792, 25.5165], [0.2455, 0.3571, 1.7055], [0.2482, -1.9287, 0.4868],
           [-2.4387, -2.9485, -10.3435], [0.3235, 0.1713, 1.1102], [0.0686, -3.1985, -0.0456],
           [-0.5362, -0.5322, -2.8194]]
D2T_322 = [[-5.7708, -4.1363, -26.465], [-0.0048, -0.03500, -0.0330], [0.0033, -0.0065, -0.0524],
           [8.8853, -2209.8, -298.95], [0.2328, -2.9639, 0.2281], [-2.8171, -2.0782, -10.728],
           [-0.56957, 34.055, 1.1922], [0.0135, 0.0083, -0.0074], [0.0524, 0.0746, 0.3114],
           [0.0168, 1.5013, 0.2919], [-0.7360, -0.5025, -2.5913], [0.0493, -0.5115, 0.0716],
           [0.0176, 1.6039, 0.2460], [21.642, -28.514, 22.207], [-0.0423, -24.56, -3.5441],
           [8.4278, -8.8263, 5.5852], [0.1591, -1.4489, 0.2791], [-0.5060, 0.1950, -2.6961],
           [-0.2299, 7.3361, -0.1130], [-0.357, -0.1845, -1.6071]]
G_54 = [[0.3708, -0.9481, -0.3765], [6.7995, 0.0747, -1.1370]]


def rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-12)))


def chapter3(source):
    d, _ = design_model(source)
    K = lqr_gain(d.A, d.B, Q_37, R_37)
    out = dict(K_p=K.ravel().tolist(),
               closed_loop_poles=np.sort(np.linalg.eigvals(d.A - d.B @ K).real).tolist())
    out["K_e"] = {f"{kind}-{m}": observer_gain(d.A, measurement_row(m, 3), OBSERVER_POLES, kind).ravel().tolist()
                  for kind, m in (("predictor", "theta"), ("current", "theta"), ("current", "ldot"),
                                  ("current", "thetadot"))}
    T, _, _ = canonical_transform(d.A, d.B)
    G, _, F1 = switching_vector(d.A, d.B, _dominant(np.linalg.eigvals(d.A - d.B @ K), 2))
    out.update(T=T.tolist(), G=G.tolist(), F1=F1.tolist())
    return out


def main():
    report = {}
    thesis = chapter3("thesis")
    report["chapter3_from_thesis_AB"] = thesis
    for eng in ("reference", "mujoco"):
        own = chapter3(eng)
        own["relative_change_from_thesis_AB"] = {
            "K_p": rel(own["K_p"], thesis["K_p"]), "G": rel(own["G"], thesis["G"]),
            **{f"K_e {k}": rel(own["K_e"][k], thesis["K_e"][k]) for k in own["K_e"]}}
        d, _ = design_model(eng)
        G, _, _ = switching_vector(d.A, d.B, _dominant(np.linalg.eigvals(d.A - d.B @ lqr_gain(d.A, d.B, Q_37, R_37)), 2))
        gamma, H_at, used = _gamma(eng, Params(), ("ds",), tuple(G))
        own["gamma"] = dict(value=gamma, at_H=H_at, strides=used, thesis=0.31,
                            K=gamma + 2e-3, phi=gamma + 1e-3, thesis_K=0.7021, thesis_phi=1.701)
        tm = _taylor(eng, Params(), ("ds",))
        D1T, D2T = tm.D1.T, tm.D2.T
        off1 = [dict(row=i, col=j, ours=float(D1T[i, j]), thesis=D1T_321[i][j])
                for i in range(10) for j in range(3)
                if abs(D1T[i, j] - D1T_321[i][j]) > 0.05 * abs(D1T_321[i][j])]
        off2 = [dict(row=i, col=j, ours=float(D2T[i, j]), thesis=D2T_322[i][j])
                for i in range(20) for j in range(3)
                if abs(D2T[i, j] - D2T_322[i][j]) > 0.05 * abs(D2T_322[i][j])]
        own["taylor"] = dict(band=tm.band.tolist(), D1T=D1T.tolist(), D2T=D2T.tolist(),
                             D1_entries_off_by_more_than_5pct=off1, D2_entries_off_by_more_than_5pct=off2)
        plant, rmap = design_model(eng)
        hops = {}
        for R in (50, 100, 150, 200, 250):
            res = run(rmap, StateFeedback.lqr(plant, Q_37, R), plant.x_bar,
                      x0=plant.x_bar + np.array([-0.01, 0.1, 0.01]), max_hops=80)
            hops[str(R)] = res.converged_at
        own["lqr_hops_from_dx0"] = hops
        report[f"chapter3_{eng}"] = own
    # chapter 4
    ch4 = {}
    for src in ("thesis", "reference", "mujoco"):
        d, _ = design_model(src, inputs=("tau",))
        K = lqr_gain(d.A, d.B, Q_415, R_415)
        G = switching_for("wheel-dsmc-sat", d)
        ch4[src] = dict(K_p=K.ravel().tolist(), poles=np.sort(np.linalg.eigvals(d.A - d.B @ K).real).tolist(),
                        G=G.ravel().tolist(), B_e=d.B.ravel().tolist())
    ch4["thesis_printed"] = dict(K_p=[13.3564, -0.2181, 6.7144, 0.0020], G=[5.2774, -0.0060, 0.6285, 0.0019])
    table41 = {}
    for eng in ("reference", "mujoco"):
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
    for src in ("thesis", "reference", "mujoco"):
        d, _ = design_model(src, inputs=("ds", "tau"))
        A, B = d.A[:3, :3], d.B[:3]
        K = placement_gain(A, B, POLES_59)
        G, _, _ = switching_matrix(A, B, 0.6)
        ch5[src] = dict(K_p=K.tolist(), poles=np.sort(np.linalg.eigvals(A - B @ K).real).tolist(),
                        thesis_K_poles=np.sort(np.linalg.eigvals(A - B @ K_59).real).tolist(),
                        G=G.tolist(), B=B.tolist())
    ch5["thesis_printed"] = dict(K_p=K_59.tolist(), G=G_54)
    report["chapter5"] = ch5
    print(json.dumps(report))


if __name__ == "__main__":
    main()
