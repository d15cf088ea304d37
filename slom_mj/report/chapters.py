"""Chapters 2-5 of the report: the fixed points, eigenvalues and linear map, the Tests,
and the designs (gains, observers, the sliding surfaces, Table 4.1, (5.9))."""
from __future__ import annotations

import numpy as np

from .. import thesis
from ..params import Params
from ..tolerances import TOL, Tol
from .rows import PRINTED, Section, Table


# --- chapter 2 ---------------------------------------------------------------------------

def chapter2(engines, quick: bool) -> Section:
    from ..analysis import FixedPointError, nominal_fixed_point
    from ..linearization import linearize
    from ..schedule import CAPPED_ROWS, row_params
    from ..validate import checks, engine_report
    sec = Section("ch2", "Chapter 2: the model, the Poincare map, the fixed points")
    ds_values = sorted(thesis.FIXED_POINTS)
    if quick:
        ds_values = ds_values[::7]
    sweeps: dict[str, dict] = {e: {} for e in engines}
    for e in engines:
        for ds in ds_values:   # each from the thesis's point: a failure stays one row's
            try:
                rmap, fp = nominal_fixed_point(e, row_params(ds), ds=ds, x0=thesis.FIXED_POINTS[ds])
            except FixedPointError as exc:
                sweeps[e][ds] = None
                sec.text += f"{e}, Delta s = {ds:.2f} m: {exc}. "
                continue
            ev = np.sort(linearize(rmap, fp.x, fp.u).eigenvalues.real)
            sweeps[e][ds] = dict(zip(("theta", "ldot", "thetadot"), fp.x), eig=ev)
    capped = " and ".join(f"{r:.2f}" for r in CAPPED_ROWS)
    on_cap = (f"; rows {capped} m on the capped schedule, phase 2 at most 0.7 T_est: their hops are "
              "shorter than phase 1 + T_a")
    t23 = Table(f"Table 2.3: fixed points (theta rad, ldot m/s, thetadot rad/s{on_cap})", list(engines))
    t27 = Table(f"Table 2.7: open-loop eigenvalues ({on_cap[2:]})", list(engines))
    for ds in ds_values:
        for i, n in enumerate(("theta", "ldot", "thetadot")):
            t23.add(f"Delta s = {ds:.2f} m, {n}", thesis.FIXED_POINTS[ds][i],
                    {e: sweeps[e][ds] and sweeps[e][ds][n] for e in engines},
                    {e: TOL["fixed_points"][e] for e in engines})
        th = sorted(thesis.EIGENVALUES[ds])
        for i in range(3):
            vals = {e: sweeps[e][ds] and sweeps[e][ds]["eig"][i] for e in engines}
            t27.add(f"Delta s = {ds:.2f} m, lambda (sorted) {i + 1}", th[i], vals,
                    {e: TOL["open_loop_eigenvalues"][e] for e in engines})
    t220 = Table("(2.20): the linear return map at Delta s = 0.05 m (band of Table 2.4: "
                 f"x {thesis.LINEAR_BAND_X}, Delta s {thesis.LINEAR_BAND_U} m on the reference engine)",
                 list(engines))
    lins = {}
    for e in engines:
        rmap, fp = nominal_fixed_point(e)
        lins[e] = linearize(rmap, fp.x, fp.u)
    for i in range(3):
        for j in range(3):
            t220.add(f"A[{i + 1},{j + 1}]", thesis.LINEAR_A[i, j], {e: lins[e].A[i, j] for e in engines},
                     {e: TOL["linear_model"][e] for e in engines})
    for i in range(3):
        t220.add(f"B[{i + 1}]", thesis.LINEAR_B[i, 0], {e: lins[e].B[i, 0] for e in engines},
                 {e: TOL["linear_model"][e] for e in engines})
    tests = Table("Section 2.3, Tests 1-6, and the impact losses at the fixed point (python -m slom_mj.validate)",
                  list(engines))
    per_engine = {e: checks(e, engine_report(e, Params())) for e in engines}
    for k, (name, _, _, _) in enumerate(per_engine[engines[0]]):
        expected = {e: per_engine[e][k][2] for e in engines}
        vals = {e: per_engine[e][k][1] for e in engines}
        tols = {e: Tol(abs=per_engine[e][k][3]) for e in engines}
        if len(set(expected.values())) == 1:
            tests.add(name, expected[engines[0]], vals, tols)
        else:   # against a closed form of the engine's own run: one row each
            for e in engines:
                tests.add(f"{name} [{e}]", expected[e], {e: vals[e]}, {e: tols[e]})
    sec.tables = [t23, t27, t220, tests]
    return sec


# --- chapters 3-5: designs -----------------------------------------------------------------

def designs(engines) -> list[Section]:
    from ..controllers import design_model
    from ..controllers.catalog import dominant, dsmc_switching
    from ..controllers.linear import lqr_gain, measurement_row, observer_gain, placement_gain
    from ..controllers.registry import DesignContext
    from ..controllers.sliding import canonical_transform, disturbance_bound, switching_matrix, switching_vector
    from ..analysis import ReturnMap, fixed_point
    from ..linearization import linearize
    from ..engines import make_engine
    from ..stride import Inputs
    cols = [PRINTED] + list(engines)
    ch3 = Section("ch3", "Chapter 3: the linear actuator")
    t37 = Table("(3.7): the LQR gain K_p for Q = diag(1, 1, 10), R = 200, and its closed-loop poles", cols)
    d3 = {src: design_model(src)[0] for src in ["thesis"] + list(engines)}
    col = lambda src: PRINTED if src == "thesis" else src  # noqa: E731
    K = {col(s): lqr_gain(d.A, d.B, thesis.LQR_Q, thesis.LQR_R).ravel() for s, d in d3.items()}
    poles = {col(s): np.sort(np.linalg.eigvals(d.A - d.B @ K[col(s)][None]).real) for s, d in d3.items()}
    tol37 = {col(s): TOL["lqr_gain"][s] for s in d3}
    for i in range(3):
        t37.add(f"K_p[{i + 1}]", thesis.LQR_GAIN[i], {c: K[c][i] for c in K}, tol37)
    for i, p in enumerate(np.sort(thesis.LQR_POLES)):
        t37.add(f"pole {i + 1}", p, {c: poles[c][i] for c in poles}, tol37)
    t31 = Table("Table 3.1: observer gains K_e (poles 0.05, 0.01, 0.10) from the printed (A, C)", [PRINTED])
    A, B = thesis.LINEAR_A, thesis.LINEAR_B
    for kind, m, expected in [("predictor", "theta", thesis.PREDICTOR_GAIN_THETA)] + \
            [("current", m, g) for m, g in thesis.CURRENT_GAINS.items()]:
        Ke = observer_gain(A, measurement_row(m, 3), thesis.OBSERVER_POLES, kind).ravel()
        for i in range(3):
            t31.add(f"{kind} observer, {m} measured, K_e[{i + 1}]", expected[i], {PRINTED: Ke[i]},
                    {PRINTED: TOL["observer_gains"]["thesis"]})
    t353 = Table("3.5.3: the canonical transformation T, the switching vector G and the disturbance "
                 "bound gamma", [PRINTED] + list(engines))
    T, _, _ = canonical_transform(A, B)
    for i in range(3):
        for j in range(3):
            t353.add(f"T[{i + 1},{j + 1}]", thesis.CANONICAL_T[i, j], {PRINTED: T[i, j]},
                     {PRINTED: TOL["switching_vector"]["thesis"]})
    G, _, F1 = switching_vector(A, B, list(thesis.SWITCHING_POLES))
    for i in range(3):
        t353.add(f"G[{i + 1}]", thesis.SWITCHING_VECTOR[i], {PRINTED: G[i]}, {PRINTED: TOL["switching_vector"]["thesis"]})
    for e in engines:
        d, rmap = design_model(e)
        Ge = dsmc_switching(DesignContext("dsmc-sat", e, Params(), d), thesis.LQR_Q, thesis.LQR_R, 2)
        gamma, _, _ = disturbance_bound(rmap, d.x_bar, d.u_bar, Ge)
        t353.add(f"gamma, 3.5.3's switching vector ({e} map)", thesis.DISTURBANCE_BOUND, {e: gamma},
                 {e: TOL["disturbance_bound"][e]}, {e: "gamma"})
        # the same algorithm with chapter 4's switching vector (4.5), on the wheel's map
        d4, rmap4 = design_model(e, inputs=("tau",))
        G4 = dsmc_switching(DesignContext("wheel-dsmc-sat", e, Params(), d4), thesis.WHEEL_LQR_Q,
                            thesis.WHEEL_LQR_R, 3)
        gamma4, _, _ = disturbance_bound(rmap4, d4.x_bar, d4.u_bar, G4)
        t353.add(f"gamma, 4.5's switching vector ({e} map)", thesis.DISTURBANCE_BOUND, {e: gamma4},
                 {e: TOL["disturbance_bound"][e]})
    ch3.tables = [t37, t31, t353]
    ch4 = Section("ch4", "Chapter 4: the reaction wheel")
    t41 = Table("Table 4.1: B of the rotor torque, per torque profile", list(engines))
    Bs = {}
    for e in engines:
        for prof in thesis.TORQUE_B:
            rm = ReturnMap(make_engine(e, Params(torque_profile=prof)), ("tau",), Inputs(thesis.NOMINAL_DS))
            fp = fixed_point(rm, [0.0])
            Bs[e, prof] = linearize(rm, fp.x, fp.u).B[:3, 0]
    for prof, expected in thesis.TORQUE_B.items():
        for i, n in enumerate(("theta", "ldot", "thetadot")):
            t41.add(f"{prof}, {n}", expected[i], {e: Bs[e, prof][i] for e in engines},
                    {e: TOL["torque_input_matrix"][e] for e in engines},
                    {e: "square_wave" for e in engines} if prof == "square" else None)
    t415 = Table("(4.15): the wheel LQR gain for Q = diag(100, 1, 5, 1), R = 5000, from the printed "
                 "(A_e, B_e), and 4.5's switching vector", [PRINTED])
    de = design_model("thesis", inputs=("tau",))[0]
    Kw = lqr_gain(de.A, de.B, thesis.WHEEL_LQR_Q, thesis.WHEEL_LQR_R).ravel()
    for i in range(4):
        t415.add(f"K_p[{i + 1}]", thesis.WHEEL_LQR_GAIN[i], {PRINTED: Kw[i]}, {PRINTED: TOL["wheel_lqr_gain"]["thesis"]})
    pw = np.sort(np.linalg.eigvals(de.A - de.B @ Kw[None]).real)
    for i, p in enumerate(np.sort(thesis.WHEEL_LQR_POLES)):
        t415.add(f"pole {i + 1}", p, {PRINTED: pw[i]}, {PRINTED: TOL["wheel_lqr_poles"]["thesis"]})
    Gw, _, _ = switching_vector(de.A, de.B, dominant(np.linalg.eigvals(de.A - de.B @ Kw[None]), 3))
    for i in range(4):
        t415.add(f"G[{i + 1}] (4.5)", thesis.WHEEL_SWITCHING_VECTOR[i], {PRINTED: np.ravel(Gw)[i]},
                 {PRINTED: TOL["wheel_switching_vector"]["thesis"]})
    ch4.tables = [t41, t415]
    ch5 = Section("ch5", "Chapter 5: both actuators")
    t59 = Table("(5.9): a gain placing 0.5, 0.6, 0.2 with both inputs: the printed gain and ours "
                "(scipy's robust placement), their closed-loop poles", [PRINTED, "ours"])
    ours = placement_gain(A, thesis.DUAL_B, thesis.DUAL_POLES)
    for i in range(2):
        for j in range(3):
            t59.add(f"K[{i + 1},{j + 1}]", thesis.DUAL_GAIN[i, j], {"ours": ours[i, j]},
                    {"ours": TOL["dual_pole_gain"]["ours"]}, {"ours": "non_unique"})
    for name, Kd in ((PRINTED, thesis.DUAL_GAIN), ("ours", ours)):
        ev = np.sort(np.linalg.eigvals(A - thesis.DUAL_B @ Kd).real)
        for i, p in enumerate(np.sort(thesis.DUAL_POLES)):
            t59.add(f"closed-loop pole {i + 1} [{name}]", p, {name: ev[i]}, {name: TOL["dual_pole_poles"]["thesis"]})
    t54 = Table("(5.4): the printed switching matrix G on the printed (A, B): the pole left on s = 0, "
                "and the surface beside ours (scaled to G B = I)", [PRINTED])
    Gp = thesis.DUAL_SWITCHING_MATRIX
    Gu, _, _ = switching_matrix(A, thesis.DUAL_B, thesis.DUAL_SLIDING_POLE)
    for name, Gs in (("printed G", Gp), ("G B = I", Gu)):
        N = np.linalg.svd(Gs)[2][-1]                  # the surface s = 0: G's null space
        Acl = A - thesis.DUAL_B @ np.linalg.solve(Gs @ thesis.DUAL_B, Gs @ A)
        t54.add(f"sliding pole [{name}]", thesis.DUAL_SLIDING_POLE, {PRINTED: float(N @ Acl @ N)},
                {PRINTED: TOL["dual_sliding_pole"]["thesis"]})
    Np, Nu = (np.linalg.svd(Gs)[2][-1] for Gs in (Gp, Gu))
    t54.add("angle between the two sliding lines (the null spaces of G), rad", 0.0,
            {PRINTED: float(np.arccos(min(1.0, abs(Np @ Nu))))}, {PRINTED: TOL["dual_sliding_surface"]["thesis"]})
    ch5.tables = [t59, t54]
    return [ch3, ch4, ch5]
