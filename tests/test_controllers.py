"""Chapter 3 controllers: gains against the thesis, closed loops on both engines, bad input."""
import numpy as np
import pytest

from controllers import ControllerDesignError, build, design_model
from controllers.base import Design
from controllers.linear import ObserverFeedback, StateFeedback, lqr_gain, observer_gain, measurement_row
from controllers.registry import OBSERVER_POLES, Q_37, R_37, THESIS_A, THESIS_B, THESIS_X
from controllers.sliding import canonical_transform, switching_vector
from slom_mj.closed_loop import run
from slom_mj.terrain import Terrain, TerrainError

from thesis import G_353, KE_CURRENT, KE_PREDICTOR_THETA, K_37, POLES_37

THESIS_DESIGN = Design(THESIS_A, THESIS_B, THESIS_X, [0.05], ("ds",), "thesis")
T_353 = np.array([[-0.8040, 0.8906, 0.3743], [-3.9324, -54.4367, 11.6734], [1.2594, -5.9727, 3.0052]])


def test_lqr_gain_37_from_thesis_AB():
    K = lqr_gain(THESIS_A, THESIS_B, Q_37, R_37).ravel()
    np.testing.assert_allclose(K, K_37, rtol=1e-2)
    poles = np.sort(np.linalg.eigvals(THESIS_A - THESIS_B @ K[None]).real)
    np.testing.assert_allclose(poles, np.sort(POLES_37), rtol=1e-2)


def test_pole_placement_gives_the_lqr_gain():
    K = lqr_gain(THESIS_A, THESIS_B, Q_37, R_37)
    poles = np.linalg.eigvals(THESIS_A - THESIS_B @ K)
    pp = StateFeedback.pole_placement(THESIS_DESIGN, poles)
    np.testing.assert_allclose(pp.K, K, rtol=1e-8)
    np.testing.assert_allclose(np.sort(pp.closed_loop_poles.real), np.sort(poles.real), atol=1e-10)


@pytest.mark.parametrize("kind, measured, expected", [
    ("predictor", "theta", KE_PREDICTOR_THETA),
    ("current", "theta", KE_CURRENT["theta"]),
    ("current", "ldot", KE_CURRENT["ldot"]),
    ("current", "thetadot", KE_CURRENT["thetadot"]),
])
def test_observer_gains_table_3_1(kind, measured, expected):
    Ke = observer_gain(THESIS_A, measurement_row(measured, 3), OBSERVER_POLES, kind).ravel()
    np.testing.assert_allclose(Ke, expected, rtol=1e-2)
    # and the observer error dynamics have the asked poles
    C = measurement_row(measured, 3)
    Cx = C if kind == "predictor" else C @ THESIS_A
    err = THESIS_A - Ke[:, None] @ Cx
    np.testing.assert_allclose(np.sort(np.linalg.eigvals(err).real), np.sort(OBSERVER_POLES), atol=1e-8)


def test_canonical_transform_and_switching_vector_353():
    T, Ac, Bc = canonical_transform(THESIS_A, THESIS_B)
    np.testing.assert_allclose(T, T_353, rtol=1e-2, atol=2e-3)
    np.testing.assert_allclose(np.linalg.inv(T) @ THESIS_A @ T, Ac, atol=1e-9)
    np.testing.assert_allclose(Ac[:-1, :-1], [[0, 1], [0, 0]], atol=1e-12)
    G, _, F1 = switching_vector(THESIS_A, THESIS_B, [0.2068, 0.4158])
    np.testing.assert_allclose(F1, [0.0860, -0.6226], rtol=1e-2)
    np.testing.assert_allclose(G, G_353, rtol=1e-2)


# --- closed loops ------------------------------------------------------------------------

@pytest.mark.parametrize("engine", ["reference", "mujoco"])
def test_lqr_from_initial_deviation_converges_for_R_50_to_250(engine):
    """Figs. 3.6-3.9: Delta x0 = [-0.01, 0.1, 0.01], R = 50 ... 250; more R, more hops."""
    plant, rmap = design_model(engine)
    hops = []
    for R in (50, 100, 150, 200, 250):
        c = StateFeedback.lqr(plant, Q_37, R)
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
    """UAN, DAN, UDTN within 3 mm of Table 3.3 (0.043, -0.058, 0.030).  DUTN comes out near
    -0.085 m against the thesis's -0.065 m (see the issue note)."""
    from slom_mj.basin import SerialExecutor, Store, Progress, search
    rows = search([("lqr", d, "reference") for d in ("UAN", "DAN", "UDTN")], SerialExecutor(),
                  Store(None, {}), 1e-3, 200, "same", (), Progress(False))
    got = {r["disturbance"]: r["height"] for r in rows}
    assert got["UAN"] == pytest.approx(0.043, abs=3e-3)
    assert got["DAN"] == pytest.approx(-0.058, abs=3e-3)
    assert got["UDTN"] == pytest.approx(0.030, abs=3e-3)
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
        observer_gain(A, measurement_row("theta", 3), OBSERVER_POLES, "predictor")


def test_poles_outside_unit_circle_and_bad_R():
    with pytest.raises(ControllerDesignError, match="outside the unit circle"):
        StateFeedback.pole_placement(THESIS_DESIGN, [0.2, 1.2, 0.1])
    with pytest.raises(ControllerDesignError, match="outside the unit circle"):
        ObserverFeedback(THESIS_DESIGN, [[1, 0, 1]], "theta", [0.1, 0.2, -1.5])
    for R in (0.0, -5.0):
        with pytest.raises(ControllerDesignError, match="positive definite"):
            StateFeedback.lqr(THESIS_DESIGN, Q_37, R)


def test_unknown_measured_variable_and_names():
    with pytest.raises(ControllerDesignError, match="unknown measured variable 'phi'"):
        ObserverFeedback(THESIS_DESIGN, [[1, 0, 1]], "phi", OBSERVER_POLES)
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
    from slom_mj.basin import Progress, SerialExecutor, Store, search
    rows = search([("lqr", d, "reference") for d in ("UAN", "DAN", "UDTN", "DUTN")], SerialExecutor(),
                  Store(None, {}), 1e-3, 200, "same", (), Progress(False), criterion="no-saturation")
    got = {r["disturbance"]: r["height"] for r in rows}
    for d, th in dict(UAN=0.043, DAN=-0.058, UDTN=0.030, DUTN=-0.065).items():
        assert got[d] == pytest.approx(th, abs=1e-3 + 1e-12), (d, got[d])
