"""Friction at the foot on both rigid engines: the impulse and the stance force each stride needs
(checked against the momentum balance), the failure "slipped" with a finite mu, and the
no-slip default left alone."""
import math

import numpy as np
import pytest

from slom_mj import lagrangian as lg
from slom_mj.engines import make_engine
from slom_mj.params import Params
from slom_mj.stride import Inputs, State

X05 = State(1.39924559, 2.9192852, 0.14548611)     # the reference fixed point at 0.05 m
P = Params()
# The rigid engines, whose foot is a pin: a stride needing more friction than mu "slipped".
# (On mujoco-contact the foot slides instead: tests/test_mujoco_contact.py.)
ENGINES = ("reference", "mujoco")


def momentum(q, qd):
    """Total linear momentum: the x_b, y_b rows of D(q) q' (x_b, y_b translate the whole
    hopper, so their generalized momenta are the system's)."""
    return (lg.mass_matrix(P, q) @ qd)[:2]


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("H", [0.2, -0.5])
def test_landing_impulse_is_the_momentum_change(engine, H):
    """|P_x / P_y| of the landing equals that of the jump of the total linear momentum
    across the impact (the ground's impulse is the only external impulse there)."""
    res = make_engine(engine).stride(X05, Inputs(0.05), landing_height=H, trajectory=True)
    assert res.ok
    q, qd_minus = res.landing_state
    tr = res.trajectory
    i = np.flatnonzero(tr.phase == "stance")[0]
    assert tr.t[i] == pytest.approx(res.touchdown_time, abs=1e-12)
    dp = momentum(tr.q[i], tr.qd[i]) - momentum(q, qd_minus)
    assert dp[1] > 0
    assert res.landing_impulse_ratio == pytest.approx(abs(dp[0] / dp[1]), rel=1e-9)
    assert res.friction_ratio == max(res.landing_impulse_ratio, res.stance_friction_ratio)


@pytest.mark.parametrize("engine", ENGINES)
def test_stance_force_is_newtons_law(engine):
    """The stance force whose ratio the engine reports is the total momentum's rate plus
    the weight: R = dp/dt + M g (central differences of the trajectory, 1 ms apart, agree
    to 1e-3 of M g); the reported peak is at least every sampled ratio."""
    res = make_engine(engine).stride(X05, Inputs(0.05), trajectory=True)
    tr = res.trajectory
    idx = np.flatnonzero(tr.phase == "stance")[1:-1]
    worst = 0.0
    for i in idx[:: max(1, len(idx) // 20)]:
        dt = tr.t[i + 1] - tr.t[i - 1]
        R = (momentum(tr.q[i + 1], tr.qd[i + 1]) - momentum(tr.q[i - 1], tr.qd[i - 1])) / dt
        R[1] += P.M * P.g
        R_ref = lg.stance_accel(P, tr.q[i, 2], tr.q[i, 3], tr.qd[i, 2], tr.qd[i, 3])[2:]
        assert np.abs(R - R_ref).max() < 1e-3 * P.M * P.g
        worst = max(worst, abs(R_ref[0]) / R_ref[1])
    assert res.stance_friction_ratio >= worst - 1e-9


@pytest.mark.parametrize("engine", ENGINES)
def test_a_landing_that_needs_more_friction_slips(engine):
    """The nominal gait's landing needs |P_x / P_y| = 1.06: with mu = 0.9 it slips there."""
    base = make_engine(engine).stride(X05, Inputs(0.05))
    res = make_engine(engine, P.replace(mu=0.9)).stride(X05, Inputs(0.05))
    assert base.ok and base.landing_impulse_ratio > 0.9
    assert res.status == "slipped" and "landing impact" in res.reason and "mu = 0.9" in res.reason
    assert res.t_end == pytest.approx(base.touchdown_time, abs=1e-12)
    assert res.friction_ratio == pytest.approx(base.friction_ratio, rel=1e-12)


def test_a_stance_that_needs_more_friction_slips_on_both_engines_at_the_same_time():
    """Landing 1 m low, the impulse needs 0.78 and the stance 1.01: with mu = 0.9 the foot
    slips in stance, at the same time on both engines (within their 1 ms sampling)."""
    out = {}
    for engine in ENGINES:
        res = make_engine(engine, P.replace(mu=0.9)).stride(X05, Inputs(0.05), landing_height=-1.0)
        assert res.status == "slipped" and "in stance" in res.reason, res.reason
        assert res.landing_impulse_ratio < 0.9 < res.stance_friction_ratio
        assert res.touchdown_time < res.t_end
        out[engine] = res.t_end
    assert abs(out["reference"] - out["mujoco"]) <= 2e-3


@pytest.mark.parametrize("engine", ENGINES)
def test_a_friction_that_suffices_changes_nothing(engine):
    """A finite mu the stride never needs gives the no-slip stride exactly."""
    a = make_engine(engine).stride(X05, Inputs(0.05), landing_height=-0.3)
    b = make_engine(engine, P.replace(mu=1e6)).stride(X05, Inputs(0.05), landing_height=-0.3)
    assert a.ok and b.ok and (a.state, a.t_end) == (b.state, b.t_end)


def test_controllers_are_designed_without_slip():
    """Friction bounds the map's domain, nothing inside it: a finite mu designs the same
    controller (the nominal gait itself needs 1.06, so mu = 0.8 has no gait to design on)."""
    from slom_mj.controllers import build
    a = build("lqr", "reference", P)
    b = build("lqr", "reference", P.replace(mu=0.8))
    np.testing.assert_array_equal(a.K, b.K)


def test_the_basin_record_carries_the_runs_friction():
    from slom_mj.basin.runs import SweepSettings, run_one
    rec = run_one(SweepSettings(resolution=5e-3).spec("lqr", "reference", "DAN", -0.03))
    assert rec["survived"] and 1.0 < rec["friction_peak"] < 1.2
    slipped = run_one(SweepSettings.overriding(P.replace(mu=0.8), resolution=5e-3)
                      .spec("lqr", "reference", "DAN", -0.03))
    assert not slipped["survived"] and slipped["status"] == "fell"
    assert "slipped" in slipped["reason"] and slipped["fail_hop"] == 0


def test_mu_rules():
    assert math.isinf(Params().mu)
    with pytest.raises(Exception, match="mu > 0"):
        Params(mu=0.0)
    with pytest.raises(Exception, match="must be finite"):
        Params(m_b=math.inf)


def _wheel_lqr_dan(engine, source="reference"):
    from slom_mj.analysis import ReturnMap
    from slom_mj.closed_loop import run
    from slom_mj.controllers import build, design_model
    from slom_mj.terrain import Terrain
    design, _ = design_model(source, P, ("tau",))
    ctrl = build("wheel-lqr", source, P)
    ctrl.at_setpoint(design.x_bar, design.u_bar)
    return run(ReturnMap(engine, ("tau",), Inputs(0.05)), ctrl, design.x_bar, Terrain("DAN", -0.5),
               max_hops=60)


def test_hard_landings_need_the_same_friction_on_both_engines():
    """wheel-lqr after a 0.5 m drop: its fourth landing needs |P_x / P_y| of about 2.5;
    the two engines agree on every hop's need to 1e-4 and both converge."""
    from slom_mj.mujoco_engine import MuJoCoEngine
    from slom_mj.reference import ReferenceEngine
    ref, mj = _wheel_lqr_dan(ReferenceEngine(P)), _wheel_lqr_dan(MuJoCoEngine(P))
    assert ref.converged and mj.converged and ref.hops == mj.hops
    assert 2.3 < ref.friction_peak < 2.7
    np.testing.assert_allclose(mj.friction_ratio, ref.friction_ratio, rtol=1e-4)


def test_the_compliant_contact_holds_that_landing_with_the_no_slip_friction():
    """MuJoCo's own contact (mujoco-contact, mu = inf written as NO_SLIP_FRICTION = 100;
    the controller designed on it) holds that landing: the run converges in the same hops;
    the friction its contact used peaks 3.2 % below the rigid need (2.39 against 2.47), and
    the converged gait's 4.2 % below (1.013 against 1.057: the soft impulse is spread over
    its impact steps, the foot creeps); the foot creeps 1.6 mm over the run's 45 hops
    (MuJoCo's friction acts on velocities) and slides nowhere (under 0.2 mm a stance)."""
    from slom_mj.mujoco_engine import MuJoCoContactEngine
    from slom_mj.reference import ReferenceEngine
    ref, mc = _wheel_lqr_dan(ReferenceEngine(P)), _wheel_lqr_dan(MuJoCoContactEngine(P), "mujoco-contact")
    assert mc.converged and mc.hops == ref.hops, (mc.status, mc.reason)
    assert mc.friction_peak == pytest.approx(ref.friction_peak, rel=4e-2)
    assert mc.friction_ratio[-1] == pytest.approx(ref.friction_ratio[-1], rel=5e-2)
    assert mc.total_slip < 2e-3 and np.max(np.abs(mc.slip)) < 2e-4

