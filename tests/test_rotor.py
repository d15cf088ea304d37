"""The reaction wheel (chapter 4) and both actuators (chapter 5)."""
import numpy as np
import pytest

from slom_mj.controllers import build, design_model
from slom_mj.controllers.linear import lqr_gain, placement_gain
from slom_mj import thesis
from slom_mj.tolerances import TOL
from slom_mj.controllers.catalog import dominant
from slom_mj.controllers.sliding import switching_matrix, switching_vector
from slom_mj.analysis import ReturnMap, fixed_point
from slom_mj.linearization import linearize
from slom_mj.closed_loop import run
from slom_mj.engines import make_engine
from slom_mj.params import Params
from slom_mj.stride import Inputs
from slom_mj.terrain import Terrain


AE = np.block([[thesis.LINEAR_A, np.zeros((3, 1))], [np.zeros((1, 3)), np.ones((1, 1))]])
BE = np.vstack([thesis.WHEEL_B, [[-thesis.ROTOR_GAIN]]])


@pytest.mark.parametrize("engine", ["reference", "mujoco"])
@pytest.mark.parametrize("profile", ["step", "triangle"])
def test_table_4_1_B(engine, profile):
    """Within 2 % of Table 4.1.  The quadratic profile (4 s (1 - s), not printed by the
    thesis) matches its column within 0.4 % in benchmarks/controller_report.py; the printed
    square-wave column is not reproduced by a zero-mean +tau/-tau wave (README)."""
    p = Params(torque_profile=profile)
    rmap = ReturnMap(make_engine(engine, p), ("tau",), Inputs(0.05))
    fp = fixed_point(rmap, [0.0])
    lin = linearize(rmap, fp.x, fp.u)
    assert TOL["torque_input_matrix"][engine].ok(lin.B[:3, 0], thesis.TORQUE_B[profile]), lin.B[:3, 0]
    # the rotor row of B_e is -(integral of the profile) / I_r: -T_a / I_r for the step
    mean = {"step": 1.0, "triangle": 0.0}[profile]
    assert lin.B[3, 0] == pytest.approx(-mean * p.T_a / p.I_r, abs=1e-3)
    np.testing.assert_allclose(lin.A[3], [0, 0, 0, 1], atol=1e-6)   # w_r does not feed back


def test_wheel_lqr_415_from_thesis_model():
    K = lqr_gain(AE, BE, thesis.WHEEL_LQR_Q, thesis.WHEEL_LQR_R).ravel()
    assert TOL["wheel_lqr_gain"]["thesis"].ok(K, thesis.WHEEL_LQR_GAIN), K
    poles = np.sort(np.linalg.eigvals(AE - BE @ K[None]).real)
    assert TOL["wheel_lqr_poles"]["thesis"].ok(poles, np.sort(thesis.WHEEL_LQR_POLES)), poles


def test_wheel_switching_vector_45():
    poles = dominant(np.linalg.eigvals(AE - BE @ lqr_gain(AE, BE, thesis.WHEEL_LQR_Q, thesis.WHEEL_LQR_R)), 3)
    G, _, _ = switching_vector(AE, BE, poles)
    # each entry within 1e-3 absolute (2e-4 of the largest entry): the second entry is printed
    # as -0.0060 and comes out -0.0053; the thesis's own poles are rounded to 4 decimals
    assert TOL["wheel_switching_vector"]["thesis"].ok(G, thesis.WHEEL_SWITCHING_VECTOR), G


def test_dual_pole_placement_both_gains_place_the_poles():
    """(5.9) is one of many gains placing [0.5, 0.6, 0.2]; ours (scipy's robust method)
    is another: both place the poles, and they differ."""
    ours = placement_gain(thesis.LINEAR_A, thesis.DUAL_B, thesis.DUAL_POLES)
    for K in (ours, thesis.DUAL_GAIN):
        ev = np.sort(np.linalg.eigvals(thesis.LINEAR_A - thesis.DUAL_B @ K).real)
        assert TOL["dual_pole_poles"]["thesis"].ok(ev, np.sort(thesis.DUAL_POLES)), ev
    assert np.max(np.abs(ours - thesis.DUAL_GAIN)) > 1e-2


def test_dual_switching_matrix_sliding_pole():
    G, T, F1 = switching_matrix(thesis.LINEAR_A, thesis.DUAL_B, 0.6)
    np.testing.assert_allclose(G @ thesis.DUAL_B, np.eye(2), atol=1e-10)
    # the dynamics left on s = 0: the null space of G, one-dimensional, with eigenvalue 0.6
    N = np.linalg.svd(G)[2][-1]
    Acl = thesis.LINEAR_A - thesis.DUAL_B @ np.linalg.solve(G @ thesis.DUAL_B, G @ thesis.LINEAR_A)
    assert np.allclose(Acl @ N, 0.6 * N, atol=1e-8)


def test_wheel_lqr_survives_uan_028_on_reference():
    plant, rmap = design_model("reference", inputs=("tau",))
    c = build("wheel-lqr", "reference").at_setpoint(plant.x_bar, plant.u_bar)
    res = run(rmap, c, plant.x_bar, Terrain("UAN", 0.28), max_hops=200)
    assert res.converged, res.reason
    assert np.all(np.abs(res.u) <= 4.0)
    assert res.extra["w_r_limit_exceeded"] == 0


@pytest.mark.parametrize("engine", ["reference", "mujoco"])
@pytest.mark.parametrize("name, terrain", [("wheel-lqr", Terrain("DAN", -0.2)),
                                           ("dual-pole", Terrain("UAN", 0.2))])
def test_figs_43_52_closed_loops(engine, name, terrain):
    plant, rmap = design_model(engine, inputs=("tau",) if name.startswith("wheel") else ("ds", "tau"))
    c = build(name, engine).at_setpoint(plant.x_bar, plant.u_bar)
    res = run(rmap, c, plant.x_bar, terrain, max_hops=200)
    assert res.converged, (res.status, res.reason)
    tau = res.u[:, -1]
    assert np.all(np.abs(tau) <= 4.0)
    assert np.all(res.w_r_peak <= rmap.engine.params.w_r_max)


def test_optimal_wheel_drifts_and_constrained_variant_bounds_it():
    plant, rmap = design_model("reference", inputs=("tau",))
    out = {}
    for name in ("wheel-optimal", "wheel-optimal-wr"):
        c = build(name, "reference").at_setpoint(plant.x_bar, plant.u_bar)
        out[name] = run(rmap, c, plant.x_bar, Terrain("UAN", 0.1), max_hops=200)
        assert out[name].converged, (name, out[name].reason)
    # (4.17): the 3-state optimal law leaves w_r away from 0 ...
    assert abs(out["wheel-optimal"].x[-1, 3]) > 1.0
    # ... the constrained one never lets it exceed its bound
    assert np.max(np.abs(out["wheel-optimal-wr"].x[:, 3])) <= 40.0 + 1e-9


def test_wheel_lqr_basin_within_operating_limits_matches_section_4_3():
    """Counting runs that reach an actuator limit (torque or rotor speed) as failed, the
    chapter 4 LQR's down-step basins are those the text of 4.3 and Fig. 4.3 give for it
    (-0.46, -0.73 m; Table 4.3 prints these in its optimal column), within 1 cm at 5 mm
    resolution.  Its up-steps (0.29, 0.33 m printed) end at 0.305 m on the thesis's schedule,
    where the hop after the step lands during the retraction (the report's unexplained
    chapter 4-5 up-step groups say so): 5 mm beyond each edge the run fails at hop 1, with the
    foot back on the ground in flight phase 2."""
    from slom_mj.basin import SweepSettings, run_one, search
    from slom_mj.explained import OPEN
    settings = SweepSettings(resolution=5e-3, criterion="no-saturation")
    rows = search([("wheel-lqr", d, "reference") for d in ("UAN", "DAN", "UDTN", "DUTN")], settings)
    got = {r["disturbance"]: r["height"] for r in rows}
    for d, th in dict(DAN=-0.46, DUTN=-0.73).items():
        assert got[d] == pytest.approx(th, abs=0.01 + 1e-9), (d, got[d])
    for d, group in (("UAN", "ch4_ch5_up_steps"), ("UDTN", "ch4_ch5_up_down")):
        assert f"wheel-lqr, {d}" in OPEN[group].rows
        beyond = run_one(settings.spec("wheel-lqr", "reference", d, got[d] + 0.005))
        assert beyond["fail_hop"] == 1 and "foot_hit_ground" in beyond["reason"] and "phase 2" in beyond["reason"], \
            (d, got[d], beyond["reason"])
