"""Friction at the foot on the rigid engines: the impulse and the stance force each stride
needs with the no-slip foot (checked against the momentum balance), the stick-slip foot with
a finite mu (Coulomb's law in stance, Routh's impulse at the landing, the energy friction
takes, the two rigid engines against each other), and the no-slip default left alone."""
import dataclasses
import math

import numpy as np
import pytest

from slom_mj import lagrangian as lg
from slom_mj.engines import make_engine
from slom_mj.params import Params
from slom_mj.stride import Inputs, State

X05 = State(1.39924559, 2.9192852, 0.14548611)     # the reference fixed point at 0.05 m
P = Params()
# The rigid engines, whose foot sticks or slides by Coulomb's law (mujoco-contact's foot
# slides on MuJoCo's own friction cone: tests/test_mujoco_contact.py).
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


# -- the stick-slip foot (Coulomb's law) on the rigid engines ---------------------------------
SLIDING = ("reference", "reference-scipy", "mujoco")
CASES = [(ds, H) for ds in (0.05, 0.15) for H in (0.0, -0.5)]     # nominal and Delta s = 0.15, two drops


def _stride(engine, mu, ds=0.05, H=0.0, trajectory=False):
    return make_engine(engine, P.replace(mu=mu)).stride(X05, Inputs(ds), landing_height=H, trajectory=trajectory)


def _general_slide(p, l, th, ld, thd, mus):
    """The sliding foot's equations solved as written, independently of lagrangian's reduced
    form: D q'' + b = J^T R with R = (-mus R_y, R_y) and the foot's height held, y_f'' = 0
    (J_y q'' + J_y' q' = 0), for (q'', R_y)."""
    q, qd = lg.stance_q(p, 0.3, 0.0, l, th, ld, thd)
    qd[0] += 0.7                                  # any horizontal speed: the law only takes its sign
    J = lg.foot_jacobian(p, q)
    s, c = math.sin(th), math.cos(th)
    Jy_dot = np.array([0.0, 0.0, -c * thd, -(ld * c - l * s * thd - p.d * c * thd)])
    K = np.zeros((5, 5))
    K[:4, :4] = lg.mass_matrix(p, q)
    K[:4, 4] = -(J.T @ np.array([-mus, 1.0]))
    K[4, :4] = J[1]
    sol = np.linalg.solve(K, np.concatenate([-lg.bias(p, q, qd), [-Jy_dot @ qd]]))
    qdd, R_y = sol[:4], sol[4]
    # the foot's horizontal acceleration: d/dt (J_x q') = J_x q'' + J_x' q'
    Jx_dot = np.array([0.0, 0.0, s * thd, ld * s + l * c * thd - p.d * s * thd])
    xf_dd = J[0] @ qdd + Jx_dot @ qd
    return xf_dd, qdd[2], qdd[3], -mus * R_y, R_y


def test_the_sliding_equations_are_coulombs_law():
    """`lagrangian.slide_accel` (the reduced form both back-ends integrate) against the
    equations solved as written: every acceleration and force within 1e-9 relative, and the
    tangential force -mu sign(v) R_y within 1e-12 of R_y."""
    rng = np.random.default_rng(3)
    for _ in range(50):
        l, th = rng.uniform(0.45, 0.65), rng.uniform(0.9, 2.2)
        ld, thd, mus = rng.normal(0, 2), rng.normal(0, 2), rng.choice([-1, 1]) * rng.uniform(0.1, 1.5)
        got = lg.slide_accel(P, l, th, ld, thd, mus)
        want = _general_slide(P, l, th, ld, thd, mus)
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9 * abs(want[4]))
        assert abs(got[3] + mus * got[4]) <= 1e-12 * abs(got[4])


def test_the_sticking_equations_are_the_sliding_ones_at_zero_friction_and_the_pin():
    """Two closed forms tie the sliding equations to the pinned ones: at mu = 0 the foot's
    tangential force is 0; and the pinned stance's own R_x, fed back as the friction mu sign
    = -R_x / R_y, gives the pinned accelerations and a foot at rest (x_f'' = 0)."""
    rng = np.random.default_rng(4)
    for _ in range(20):
        r = (rng.uniform(0.45, 0.65), rng.uniform(0.9, 2.2), rng.normal(0, 2), rng.normal(0, 2))
        a0 = lg.slide_accel(P, *r, 0.0)
        assert abs(a0[3]) <= 1e-12 * a0[4]
        ldd, thdd, R_x, R_y = lg.stance_accel(P, *r)
        xdd, ldd2, thdd2, R_x2, R_y2 = lg.slide_accel(P, *r, -R_x / R_y)
        np.testing.assert_allclose([ldd2, thdd2, R_x2, R_y2], [ldd, thdd, R_x, R_y], rtol=1e-10, atol=1e-9)
        assert abs(xdd) < 1e-9


def test_routh_impulse():
    """`lagrangian.cone_impulse` ends the approach (v_n+ = 0), on the cone's edge where the
    foot slides through the impact (|P_x| = mu P_y, P_x against the foot's tangential speed,
    which keeps its sign), and reverses where the tangential speed reaches 0 first; a
    normal speed that does not grow with the impulse is a jam."""
    G = np.array([[2.0, 0.3], [0.3, 1.0]])
    P_x, P_y, ok = lg.cone_impulse(G[0, 0], G[0, 1], G[1, 1], 1.0, -1.0, 0.2)
    w = np.array([1.0, -1.0]) + G @ [P_x, P_y]
    assert ok and abs(w[1]) < 1e-15 and w[0] > 0 and P_x == pytest.approx(-0.2 * P_y, rel=1e-15)
    # a small tangential speed, a strong coupling: it stops, then slides back
    G = np.array([[1.0, -0.8], [-0.8, 1.0]])
    P_x, P_y, ok = lg.cone_impulse(G[0, 0], G[0, 1], G[1, 1], 0.05, -1.0, 0.3)
    w = np.array([0.05, -1.0]) + G @ [P_x, P_y]
    assert ok and abs(w[1]) < 1e-15 and w[0] < 0 and abs(P_x) < 0.3 * P_y
    assert not lg.cone_impulse(1.0, 2.0, 1.0, 1.0, -1.0, 1.0)[2]      # G11 - mu G01 < 0: a jam


@pytest.mark.parametrize("engine", SLIDING)
@pytest.mark.parametrize("mu", [0.3, 0.6])
def test_a_sliding_landing_is_on_the_cone_edge(engine, mu):
    """The nominal landing needs |P_x / P_y| = 1.06: with mu = 0.3 or 0.6 the foot slides
    through it.  The jump of the total momentum across the impact (the ground's impulse)
    lies on the cone's edge, |P_x| = mu P_y within 1e-12 of P_y on the reference engine (1e-9
    on mujoco, whose impact is MuJoCo's own M, 1e-12 from D), against the foot's tangential
    speed after it, whose vertical speed is 0; the foot first slid at the touchdown."""
    res = _stride(engine, mu, trajectory=True)
    assert res.ok and res.landing_impulse_ratio == pytest.approx(mu, rel=1e-12)
    q, qd_minus = res.landing_state
    tr = res.trajectory
    i = np.flatnonzero(tr.phase == "stance")[0]
    assert tr.t[i] == pytest.approx(res.touchdown_time, abs=1e-12)
    dp = momentum(tr.q[i], tr.qd[i]) - momentum(q, qd_minus)
    tol = 1e-12 if engine.startswith("reference") else 1e-9
    assert abs(abs(dp[0]) - mu * dp[1]) <= tol * dp[1]
    v_foot = lg.foot_jacobian(P, tr.q[i]) @ tr.qd[i]
    assert abs(v_foot[1]) < 1e-12 and v_foot[0] * dp[0] < 0
    assert res.slip_time == res.touchdown_time and res.slide_time > 0 and res.slip > 0


@pytest.mark.parametrize("engine", SLIDING)
@pytest.mark.parametrize("mu,ds,H", [(0.3, 0.05, 0.0), (0.6, 0.15, -0.5)])
def test_the_energy_lost_in_stance_is_the_work_of_friction(engine, mu, ds, H):
    """The stance is conservative but for friction: the mechanical energy at the take-off
    (the standard position, with the foot's sliding speed) less the energy just after the
    landing is the work friction did, within 1e-9 J on the reference engine (measured: at
    most 6e-10 J, its rtol of 1e-10 on about 30 J) and 2e-7 J on mujoco (its RK4 at 1 ms and
    the switches' cubic Hermites: measured at most 7e-8 J)."""
    res = _stride(engine, mu, ds, H)
    s = res.state
    q, qd = lg.stance_q(P, s.x_foot, s.y_ground, P.L_to, s.theta, s.ldot, s.thetadot)
    qd[0] += s.foot_vx
    lost = lg.energy(P, q, qd) - res.energies["landing_after"]
    assert res.friction_work < -0.05
    assert abs(lost - res.friction_work) <= (1e-9 if engine.startswith("reference") else 2e-7)


@pytest.mark.parametrize("engine", ("reference", "mujoco"))
def test_in_a_slide_the_ground_force_is_on_the_cone_edge(engine):
    """Newton's law on the trajectory (R = dp/dt + M g, central differences 1 ms apart, the
    sampling's own error 1e-3 of M g): at every sample of a slide the ground's force lies on
    the cone's edge against the foot's motion, R_x = -mu sign(v) R_y; at every sample where
    the foot is at rest it lies inside the cone.  mu = 0.3 on the nominal gait: the foot
    slides through the landing (16 ms), sticks, and slides again in the last ms before the
    take-off, where it still slides."""
    mu = 0.3
    res = _stride(engine, mu, trajectory=True)
    tr = res.trajectory
    idx = np.flatnonzero(tr.phase == "stance")[1:-1]
    kinds = []
    for i in idx:
        dt = tr.t[i + 1] - tr.t[i - 1]
        if abs(dt - 2e-3) > 2e-4:
            continue       # at a segment's end: its last sample and the next one's first
        R = (momentum(tr.q[i + 1], tr.qd[i + 1]) - momentum(tr.q[i - 1], tr.qd[i - 1])) / dt
        R[1] += P.M * P.g
        v = (lg.foot_jacobian(P, tr.q[i]) @ tr.qd[i])[0]
        v_near = [(lg.foot_jacobian(P, tr.q[j]) @ tr.qd[j])[0] for j in (i - 1, i + 1)]
        if abs(v) > 1e-9 and all(np.sign(u) == np.sign(v) for u in v_near):
            assert abs(R[0] + mu * np.sign(v) * R[1]) < 1e-3 * P.M * P.g
            kinds.append("slide")
        elif max(abs(u) for u in v_near + [v]) < 1e-12:
            assert abs(R[0]) <= mu * R[1] + 1e-3 * P.M * P.g
            kinds.append("stick")
    runs = [k for j, k in enumerate(kinds) if j == 0 or kinds[j - 1] != k]
    assert runs == ["slide", "stick"], runs
    assert res.state.foot_vx > 0 and res.slip_time == res.touchdown_time   # the last slide: under 2 ms


@pytest.mark.parametrize("mu", [0.3, 0.6])
@pytest.mark.parametrize("ds,H", CASES)
def test_mujoco_slides_as_the_reference_does(mu, ds, H):
    """The rigid MuJoCo engine (its pinned and sliding models, RK4 at 1 ms) against the
    reference (exact): the next state, the foot's position and sliding speed, the slip
    within 1e-7 (measured: at most 5e-8); the friction used equal."""
    a, b = _stride("reference", mu, ds, H), _stride("mujoco", mu, ds, H)
    assert a.ok and b.ok and a.slide_time > 0
    va = [a.state.theta, a.state.ldot, a.state.thetadot, a.state.x_foot, a.state.foot_vx, a.slip]
    vb = [b.state.theta, b.state.ldot, b.state.thetadot, b.state.x_foot, b.state.foot_vx, b.slip]
    np.testing.assert_allclose(vb, va, rtol=0, atol=1e-7)
    assert b.friction_ratio == pytest.approx(a.friction_ratio, rel=1e-9)
    assert b.slide_time == pytest.approx(a.slide_time, abs=2e-6)


@pytest.mark.parametrize("engine", SLIDING)
def test_a_foot_that_slides_at_the_take_off_carries_its_speed(engine):
    """mu = 0.3 after a 0.5 m drop: the stance's force leaves the cone before the take-off
    and the foot still slides there (1.2 mm/s).  That speed is part of the next standard
    position: the next stride's take-off starts with the energy the stance ended with."""
    res = _stride(engine, 0.3, 0.05, -0.5)
    s = res.state
    assert s.foot_vx > 1e-3
    q, qd = lg.stance_q(P, s.x_foot, s.y_ground, P.L_to, s.theta, s.ldot, s.thetadot)
    qd[0] += s.foot_vx
    nxt = make_engine(engine, P.replace(mu=0.3)).stride(s, Inputs(0.05), landing_height=-0.5)
    assert nxt.ok and nxt.energies["takeoff_before"] == pytest.approx(lg.energy(P, q, qd), abs=1e-9)
    still = make_engine(engine, P.replace(mu=0.3)).stride(dataclasses.replace(s, foot_vx=0.0), Inputs(0.05),
                                                          landing_height=-0.5)
    assert abs(still.state.x_foot - nxt.state.x_foot) > 1e-5      # the speed moves the next landing


def test_a_stance_that_leaves_the_cone_slides_at_the_same_time_on_both_engines():
    """Landing 1 m low, the impulse needs 0.78 and the stance 1.01: with mu = 0.9 the foot
    sticks through the landing and starts to slide in stance, at the instant the pinned
    force leaves the cone, the same on both engines (within 1e-6 s)."""
    base = make_engine("reference").stride(X05, Inputs(0.05), landing_height=-1.0)
    out = {}
    for engine in ENGINES:
        res = make_engine(engine, P.replace(mu=0.9)).stride(X05, Inputs(0.05), landing_height=-1.0)
        assert res.ok and res.landing_impulse_ratio < 0.9 < base.stance_friction_ratio
        assert res.touchdown_time < res.slip_time < res.t_end and res.slide_time > 0
        assert res.stance_friction_ratio == pytest.approx(0.9, rel=1e-9)
        out[engine] = res.slip_time
    assert abs(out["reference"] - out["mujoco"]) <= 1e-6


@pytest.mark.parametrize("engine", ENGINES)
def test_a_friction_that_suffices_changes_nothing(engine):
    """A finite mu the stride never needs gives the no-slip stride exactly."""
    a = make_engine(engine).stride(X05, Inputs(0.05), landing_height=-0.3)
    b = make_engine(engine, P.replace(mu=1e6)).stride(X05, Inputs(0.05), landing_height=-0.3)
    assert a.ok and b.ok and (a.state, a.t_end) == (b.state, b.t_end)


def test_controllers_are_designed_without_slip():
    """A controller's gains come from the no-slip map whatever mu is (a finite mu moves the
    gait a plant regulates about, `basin.runs.plant`, not the design)."""
    from slom_mj.controllers import build
    a = build("lqr", "reference", P)
    b = build("lqr", "reference", P.replace(mu=0.8))
    np.testing.assert_array_equal(a.K, b.K)


def test_the_basin_record_carries_the_runs_friction():
    """A run's record has the friction it used and the foot's total slip: the no-slip
    gait's 1.06 and none; with mu = 0.8 the foot slides at every landing (the friction used
    is mu), 3.9 mm over the run, and the run still converges, about the plant's own
    slipping gait, in the same hops on both rigid engines, whose slips agree to 1e-7 m."""
    from slom_mj.basin.runs import SweepSettings, run_one
    rec = run_one(SweepSettings(resolution=5e-3).spec("lqr", "reference", "DAN", -0.03))
    assert rec["survived"] and 1.0 < rec["friction_needed"] < 1.2 and rec["total_slip"] == 0.0
    settings = SweepSettings.overriding(P.replace(mu=0.8), resolution=5e-3)
    ref, mj = (run_one(settings.spec("lqr", e, "DAN", -0.03)) for e in ENGINES)
    assert ref["survived"] and mj["survived"] and ref["hops"] == mj["hops"]
    assert ref["friction_needed"] == pytest.approx(0.8, rel=1e-12)
    assert 3e-3 < ref["total_slip"] < 5e-3 and abs(ref["total_slip"] - mj["total_slip"]) < 1e-7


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
    the friction its contact used (its landing's momentum jump, `landing.landing_ratio`)
    peaks 1.8 % above the rigid need (2.52 against 2.47), and the converged gait's 2.7 %
    above (1.086 against 1.057: first order in the timestep, 1.059 at 62.5 us); the foot
    creeps 1.6 mm over the run's 45 hops (MuJoCo's friction acts on velocities) and slides
    nowhere (under 0.2 mm a stance)."""
    from slom_mj.mujoco_engine import MuJoCoContactEngine
    from slom_mj.reference import ReferenceEngine
    ref, mc = _wheel_lqr_dan(ReferenceEngine(P)), _wheel_lqr_dan(MuJoCoContactEngine(P), "mujoco-contact")
    assert mc.converged and mc.hops == ref.hops, (mc.status, mc.reason)
    assert mc.friction_peak == pytest.approx(ref.friction_peak, rel=2.5e-2)
    assert mc.friction_ratio[-1] == pytest.approx(ref.friction_ratio[-1], rel=3.5e-2)
    assert mc.total_slip < 2e-3 and np.max(np.abs(mc.slip)) < 2e-4

