"""Chapter 3 controllers: gains against the thesis, closed loops on both engines, bad input."""
import numpy as np
import pytest

from slom_mj.controllers import ControllerDesignError, build, design_model
from slom_mj.controllers.base import Design
from slom_mj.controllers.linear import ObserverFeedback, StateFeedback, lqr_gain, observer_gain, measurement_row
from slom_mj import thesis
from slom_mj.tolerances import TOL, basin_tol
from slom_mj.controllers.sliding import canonical_transform, switching_vector
from slom_mj.closed_loop import run
from slom_mj.terrain import Terrain, TerrainError


THESIS_DESIGN = Design(thesis.LINEAR_A, thesis.LINEAR_B, thesis.LINEAR_X, [0.05], ("ds",), "thesis")


def test_lqr_gain_37_from_thesis_AB():
    K = lqr_gain(thesis.LINEAR_A, thesis.LINEAR_B, thesis.LQR_Q, thesis.LQR_R).ravel()
    tol = TOL["lqr_gain"]["thesis"]
    assert tol.ok(K, thesis.LQR_GAIN), K
    poles = np.sort(np.linalg.eigvals(thesis.LINEAR_A - thesis.LINEAR_B @ K[None]).real)
    assert tol.ok(poles, np.sort(thesis.LQR_POLES)), poles


def test_pole_placement_gives_the_lqr_gain():
    K = lqr_gain(thesis.LINEAR_A, thesis.LINEAR_B, thesis.LQR_Q, thesis.LQR_R)
    poles = np.linalg.eigvals(thesis.LINEAR_A - thesis.LINEAR_B @ K)
    pp = StateFeedback.pole_placement(THESIS_DESIGN, poles)
    np.testing.assert_allclose(pp.K, K, rtol=1e-8)
    np.testing.assert_allclose(np.sort(pp.closed_loop_poles.real), np.sort(poles.real), atol=1e-10)


@pytest.mark.parametrize("kind, measured, expected", [
    ("predictor", "theta", thesis.PREDICTOR_GAIN_THETA),
    ("current", "theta", thesis.CURRENT_GAINS["theta"]),
    ("current", "ldot", thesis.CURRENT_GAINS["ldot"]),
    ("current", "thetadot", thesis.CURRENT_GAINS["thetadot"]),
])
def test_observer_gains_table_3_1(kind, measured, expected):
    Ke = observer_gain(thesis.LINEAR_A, measurement_row(measured, 3), thesis.OBSERVER_POLES, kind).ravel()
    assert TOL["observer_gains"]["thesis"].ok(Ke, expected), Ke
    # and the observer error dynamics have the asked poles
    C = measurement_row(measured, 3)
    Cx = C if kind == "predictor" else C @ thesis.LINEAR_A
    err = thesis.LINEAR_A - Ke[:, None] @ Cx
    np.testing.assert_allclose(np.sort(np.linalg.eigvals(err).real), np.sort(thesis.OBSERVER_POLES), atol=1e-8)


def test_canonical_transform_and_switching_vector_353():
    T, Ac, Bc = canonical_transform(thesis.LINEAR_A, thesis.LINEAR_B)
    tol = TOL["switching_vector"]["thesis"]
    assert tol.ok(T, thesis.CANONICAL_T), T
    np.testing.assert_allclose(np.linalg.inv(T) @ thesis.LINEAR_A @ T, Ac, atol=1e-9)
    np.testing.assert_allclose(Ac[:-1, :-1], [[0, 1], [0, 0]], atol=1e-12)
    G, _, F1 = switching_vector(thesis.LINEAR_A, thesis.LINEAR_B, [0.2068, 0.4158])
    assert tol.ok(F1, thesis.SWITCHING_F1) and tol.ok(G, thesis.SWITCHING_VECTOR), (F1, G)


# --- closed loops ------------------------------------------------------------------------

@pytest.mark.parametrize("engine", ["reference", "mujoco"])
def test_lqr_from_initial_deviation_converges_for_R_50_to_250(engine):
    """Figs. 3.6-3.9: Delta x0 = [-0.01, 0.1, 0.01], R = 50 ... 250; more R, more hops."""
    plant, rmap = design_model(engine)
    hops = []
    for R in (50, 100, 150, 200, 250):
        c = StateFeedback.lqr(plant, thesis.LQR_Q, R)
        res = run(rmap, c, plant.x_bar, x0=plant.x_bar + np.array([-0.01, 0.1, 0.01]), max_hops=60)
        assert res.converged, (R, res.status, res.reason)
        assert not res.clipped.any()
        hops.append(res.converged_at)
    assert hops == sorted(hops)


def test_reference_designed_lqr_stabilises_mujoco_after_1cm_uan():
    ref, _ = design_model("reference")
    plant, rmap = design_model("mujoco")
    c = build("lqr", "reference").at_setpoint(plant.x_bar, plant.u_bar)
    res = run(rmap, c, plant.x_bar, Terrain("UAN", 0.01), max_hops=60)
    assert res.converged, res.reason
    assert np.all(res.ground == 0.01)


def test_mujoco_designed_lqr_stabilises_reference_after_1cm_dan():
    plant, rmap = design_model("reference")
    c = build("lqr", "mujoco").at_setpoint(plant.x_bar, plant.u_bar)
    res = run(rmap, c, plant.x_bar, Terrain("DAN", -0.01), max_hops=60)
    assert res.converged, res.reason


@pytest.mark.parametrize("name", ["current-theta", "predictor-theta", "current-thetadot", "optimal",
                                  "dsmc-gao", "dsmc-sat"])
def test_each_controller_crosses_a_small_step(name):
    plant, rmap = design_model("reference")
    c = build(name, "reference").at_setpoint(plant.x_bar, plant.u_bar)
    res = run(rmap, c, plant.x_bar, Terrain("UAN", 1e-4), max_hops=150)
    assert res.converged, (name, res.status, res.reason)
    if name.startswith(("current", "predictor")):
        assert res.estimate is not None and res.estimate.shape == res.x.shape
    if name.startswith("dsmc"):
        assert res.s is not None and np.all(np.isfinite(res.s))


def test_clipping_is_recorded():
    plant, rmap = design_model("reference")
    c = StateFeedback(plant, np.array([[0.0, 0.0, 50.0]]))  # absurd gain: saturates at once
    res = run(rmap, c, plant.x_bar, x0=plant.x_bar + np.array([0, 0, 0.01]), max_hops=3)
    assert res.clipped.any()
    assert np.all((res.u >= 0) & (res.u <= 0.2))
    assert np.any(res.u != res.u_cmd)


def test_lqr_basin_on_reference_against_table_3_3():
    """UAN, DAN, UDTN within the report's basin tolerance of Table 3.3 (0.043, -0.058, 0.030:
    the 1 mm resolution plus the thesis's last digit).  DUTN comes out near
    -0.085 m against the thesis's -0.065 m: with clipping allowed the hopper survives deeper
    pits; the thesis's numbers are the steps at which the input never clips, which
    test_lqr_basin_without_saturation_is_table_3_3 reproduces exactly."""
    from slom_mj.basin import SweepSettings, search
    rows = search([("lqr", d, "reference") for d in ("UAN", "DAN", "UDTN")], SweepSettings(resolution=1e-3))
    got = {r["disturbance"]: r["height"] for r in rows}
    for d in ("UAN", "DAN", "UDTN"):
        th = thesis.BASINS["lqr"][d]
        assert basin_tol(th, 1e-3).ok(got[d], th), (d, got[d])
    assert all(not r["gaps"] for r in rows)


# --- bad input ---------------------------------------------------------------------------

def test_uncontrollable_pair():
    A = np.diag([2.0, 0.5, 0.3])
    B = np.array([[1.0], [0.0], [0.0]])
    d = Design(A, B, np.zeros(3), [0.05])
    with pytest.raises(ControllerDesignError, match="not controllable"):
        StateFeedback.lqr(d, np.eye(3), 1.0)
    with pytest.raises(ControllerDesignError, match="not controllable"):
        switching_vector(A, B, [0.1, 0.2])


def test_unobservable_pair():
    A = np.diag([2.0, 0.5, 0.3])
    with pytest.raises(ControllerDesignError, match=r"\(A, C\) is not observable"):
        observer_gain(A, measurement_row("theta", 3), thesis.OBSERVER_POLES, "predictor")


def test_poles_outside_unit_circle_and_bad_R():
    with pytest.raises(ControllerDesignError, match="outside the unit circle"):
        StateFeedback.pole_placement(THESIS_DESIGN, [0.2, 1.2, 0.1])
    with pytest.raises(ControllerDesignError, match="outside the unit circle"):
        ObserverFeedback(THESIS_DESIGN, [[1, 0, 1]], "theta", [0.1, 0.2, -1.5])
    for R in (0.0, -5.0):
        with pytest.raises(ControllerDesignError, match="positive definite"):
            StateFeedback.lqr(THESIS_DESIGN, thesis.LQR_Q, R)


def test_unknown_measured_variable_and_names():
    with pytest.raises(ControllerDesignError, match="unknown measured variable 'phi'"):
        ObserverFeedback(THESIS_DESIGN, [[1, 0, 1]], "phi", thesis.OBSERVER_POLES)
    with pytest.raises(ControllerDesignError, match="unknown controller 'pid'"):
        build("pid")
    with pytest.raises(TerrainError, match="UAN needs H >= 0"):
        Terrain("UAN", -0.01)
    with pytest.raises(TerrainError, match="unknown disturbance 'UP'"):
        Terrain("UP", 0.01)


def test_lqr_basin_without_saturation_is_table_3_3():
    """Counting a run whose input reaches a limit as not surviving reproduces all four
    entries of Table 3.3 (the thesis notes its LQR inputs never saturate in these runs):
    within 1 mm, the resolution."""
    from slom_mj.basin import SweepSettings, search
    rows = search([("lqr", d, "reference") for d in ("UAN", "DAN", "UDTN", "DUTN")],
                  SweepSettings(resolution=1e-3, criterion="no-saturation"))
    got = {r["disturbance"]: r["height"] for r in rows}
    for d, th in dict(UAN=0.043, DAN=-0.058, UDTN=0.030, DUTN=-0.065).items():
        assert got[d] == pytest.approx(th, abs=1e-3 + 1e-12), (d, got[d])


@pytest.mark.parametrize("name", ["optimal", "wheel-optimal"])
def test_optimal_grid_costs_are_the_scalar_cost_in_one_operation(name):
    """The vectorised grid (f_hat from its cubic in the input, `TaylorModel.in_input`, in
    one array operation) gives each input's cost (3.13) as the scalar definition
    f_hat^T W f_hat of the Taylor polynomial does, to rounding, and so the same input."""
    ctrl = build(name)
    rng = np.random.default_rng(3)
    n = ctrl.design.n
    for _ in range(5):
        dx = rng.normal(0, [0.02, 0.1, 0.2, 5.0][:n])
        grid = np.linspace(*ctrl.bounds, 301)
        scalar = np.array([ctrl.cost(dx, du) for du in grid])
        np.testing.assert_allclose(ctrl.costs(dx, grid), scalar, rtol=1e-12, atol=1e-15)
        assert np.argmin(ctrl.costs(dx, grid)) == np.argmin(scalar)


def test_the_lqr_gain_is_python_controls_to_the_bit(ref_lin05):
    """controllers.base.dlqr and ctrb run python-control's own steps without importing it
    (its import costs more than a basin job): the gains of the thesis's LQR designs and the
    controllability matrices equal python-control's exactly."""
    import control
    from slom_mj.controllers.base import ctrb, dlqr
    rng = np.random.default_rng(3)
    cases = [(ref_lin05.A, ref_lin05.B, np.diag([1.0, 1.0, 1.0]), np.array([[1.0]]))]
    for _ in range(5):
        A, B = rng.normal(size=(4, 4)) * 0.5, rng.normal(size=(4, 2))
        Q = np.diag(rng.uniform(0.1, 2.0, 4))
        cases.append((A, B, Q, np.diag(rng.uniform(0.1, 2.0, 2))))
    for A, B, Q, R in cases:
        K, _, _ = control.dlqr(A, B, Q, R)
        np.testing.assert_array_equal(dlqr(A, B, Q, R), K)
        np.testing.assert_array_equal(ctrb(A, B), control.ctrb(A, B))
