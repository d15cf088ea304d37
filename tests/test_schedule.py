"""The stride schedule's closed forms (schedule.py) and the MuJoCo engine's touchdown
prediction (mujoco_engine/touchdown.py), each against what it must equal."""
import math

import numpy as np
import pytest
from scipy.integrate import quad

from slom_mj import lagrangian as lg
from slom_mj.engines import make_engine
from slom_mj.mujoco_engine import MuJoCoEngine
from slom_mj.mujoco_engine.touchdown import predict_touchdown
from slom_mj.params import Params
from slom_mj.schedule import rotor_speed, rotor_speed_peak, torque_breakpoints, torque_shape, torque_shape_integral

PROFILES = ("step", "quadratic", "square", "triangle")


@pytest.mark.parametrize("profile", PROFILES)
def test_torque_shape_integral_is_the_integral_of_the_shape(profile):
    """The closed form against quadrature of torque_shape, split at the profile's kinks
    (quad's own error estimate is below 1e-13 on these pieces)."""
    for s in np.linspace(0.0, 1.0, 41):
        cuts = [0.0] + [b for b in torque_breakpoints(profile) if b < s] + [s]
        num = sum(quad(lambda x: torque_shape(profile, x), a, b, epsabs=1e-14)[0] for a, b in zip(cuts, cuts[1:]))
        assert torque_shape_integral(profile, float(s)) == pytest.approx(num, abs=1e-13)
    # the impulse over the whole phase, as the README gives it: the mean of each profile
    mean = {"step": 1.0, "quadratic": 2.0 / 3.0, "square": 0.0, "triangle": 0.0}[profile]
    assert torque_shape_integral(profile, 1.0) == pytest.approx(mean, abs=1e-15)


@pytest.mark.parametrize("profile", PROFILES)
def test_torque_shape_integral_of_an_array_is_the_scalar_one_bit_for_bit(profile):
    """The MuJoCo engine's phase 2 takes each step's torque impulse from the array form;
    it must be the scalar form's arithmetic, element by element (outside [0, 1], at the
    kinks and just beside them too)."""
    rng = np.random.default_rng(3)
    s = np.r_[rng.uniform(-0.5, 1.5, 20000), 0.0, -0.0, 0.25, 0.5, 0.75, 1.0,
              np.nextafter(0.25, 0.0), np.nextafter(0.5, 0.0), np.nextafter(0.75, 1.0)]
    got = torque_shape_integral(profile, s)
    want = np.array([torque_shape_integral(profile, float(v)) for v in s])
    assert np.array_equal(got, want)


@pytest.mark.parametrize("profile", PROFILES)
def test_rotor_speed_peak_is_the_largest_of_its_samples(profile):
    """The peak over phase 2's 101 samples, each from I_r w_r' = -tau (4.2) one at a time."""
    p = Params(torque_profile=profile)
    rng = np.random.default_rng(4)
    for _ in range(50):
        w, tau, T2 = rng.uniform(-60, 60), rng.uniform(-2, 2), rng.uniform(0.05, 0.4)
        samples = [abs(rotor_speed(p, w, tau, T2, k * T2 / 100.0)) for k in range(101)]
        assert rotor_speed_peak(p, w, tau, T2) == max(samples)
    assert rotor_speed_peak(p, 12.5, 0.0, 0.26) == 12.5


def _flight_state(engine, rng):
    """A random flight state with the leg held (q, q', w_r), written into the engine."""
    p = engine.params
    q = np.array([0.0, rng.uniform(0.3, 2.5), rng.uniform(0.55, 0.95), rng.uniform(0.7, 2.4)])
    qd = np.array([rng.uniform(-2, 2), rng.uniform(-5, 5), 0.0, rng.uniform(-6, 6)])
    qpos, qvel = engine.to_mujoco(q, qd, rng.uniform(-30, 30))
    engine.dev.world.flags(contact=False, limit=False)
    engine.dev.world.latch(None)
    engine.data.qpos[:], engine.data.qvel[:] = qpos, qvel
    a = engine.dev.stepper.held_accel()
    engine.data.qvel[:] = qvel - 0.5 * engine.dev.stepper.dt * a     # stored as the half-step velocity
    q, qd, _ = engine.from_mujoco(engine.data.qpos, qvel)
    return p, q, qd


def test_predicted_touchdown_is_the_first_crossing_of_the_passive_flight():
    """The foot of the rigid hopper in passive flight: its CG falls ballistically and it
    turns at a constant rate.  The predicted time must be where that foot first reaches H,
    near (inside the first scanned block) and far (beyond it, up to seconds away): z is 0
    there to 1e-9 m and positive on a grid 100 times finer than the scan's before it."""
    engine = MuJoCoEngine()
    rng = np.random.default_rng(5)
    near = far = 0
    for _ in range(150):
        p, q, qd = _flight_state(engine, rng)
        H = rng.uniform(-0.3, 0.3)
        t = predict_touchdown(engine.dev, H)
        xc, yc = lg.system_cg(p, q)
        vyc = (lg.mass_matrix(p, q) @ qd)[1] / p.M
        fx, fz = lg.foot_position(p, q)

        def z(t):
            return yc + vyc * t - 0.5 * p.g * t * t + np.sin(qd[3] * t) * (fx - xc) + np.cos(qd[3] * t) * (fz - yc) - H

        if z(0.0) <= 0:
            assert t == 0.0
            continue
        assert math.isfinite(t) and abs(z(t)) < 1e-9
        before = np.linspace(0.0, t - 1e-9, max(2, int(t / 5e-5)))
        assert np.all(z(before) > -1e-12)
        near += t < 0.32
        far += t >= 0.32
    assert near > 10 and far > 10


def test_a_foot_that_never_comes_down_has_no_touchdown():
    """A landing ground far below: no crossing within the longest flight integrated."""
    engine = MuJoCoEngine()
    _flight_state(engine, np.random.default_rng(6))
    assert predict_touchdown(engine.dev, -1e4) == math.inf


def test_the_engines_brent_is_scipys_brentq_to_the_bit():
    """roots.brent (and phase2.c's brent, which the native tests hold to it) makes brentq's
    steps: the same root, to the bit, on the stance's take-off Hermites and on polynomials
    and trigonometric functions with one root anywhere in the bracket."""
    from scipy.optimize import brentq
    from slom_mj.mujoco_engine.pinned import hermite
    from slom_mj.mujoco_engine.roots import brent
    rng = np.random.default_rng(8)
    for _ in range(3000):
        y0, y1, m0, m1 = -rng.uniform(1e-6, 1e-2), rng.uniform(0, 1e-2), rng.uniform(0, 2), rng.uniform(0, 2)
        def f(s):
            return hermite(y0, y1, m0, m1, 1e-3, s)
        assert brent(f, 0.0, 1.0, 1e-15) == brentq(f, 0.0, 1.0, xtol=1e-15)
        r, w = rng.uniform(0.01, 0.99), rng.uniform(0.5, 20.0)
        for g in (lambda x: (x - r) * (1 + x * x), lambda x: math.sin(w * (x - r)) + 1.5 * w * (x - r)):
            assert brent(g, 0.0, 1.0, 1e-12) == brentq(g, 0.0, 1.0, xtol=1e-12)


@pytest.fixture(scope="module")
def after_uan_025():
    """The standard position after a 0.25 m UAN step from the nominal fixed point (the
    hopper stands on the step): its next hop is shorter than the nominal one."""
    from slom_mj.analysis import nominal_fixed_point
    from slom_mj.stride import Inputs, State
    _, fp = nominal_fixed_point("reference")
    res = make_engine("reference", Params()).stride(State.from_vector(fp.x), Inputs(0.05), landing_height=0.25)
    assert res.ok
    return res.state


@pytest.mark.parametrize("engine", ("reference", "reference-scipy", "mujoco", "mujoco-contact"))
def test_phase_2_lasts_T_a_after_a_uan_step_and_the_capped_option_shortens_it(engine, after_uan_025):
    """Section 4.2.1: the actuation time is fixed during each hop.  On the hop after a 0.25 m
    UAN step, T_est = 0.347 s, so the capped schedule (`Params.capped()`, the default before)
    ends phase 2 at 0.7 T_est = 0.243 s; the default keeps it at T_a = 0.26 s, on every
    engine and path."""
    from slom_mj.stride import Inputs
    for p, capped in ((Params(), False), (Params().capped(), True)):
        res = make_engine(engine, p).stride(after_uan_025, Inputs(0.05), landing_height=0.25)
        assert res.ok, res
        T_est = res.phase_times["flight1"] / p.phase1_fraction
        assert 0.7 * T_est < p.T_a - 0.01      # the cap binds on this hop
        want = 0.7 * T_est if capped else p.T_a
        assert res.phase_times["flight2"] == pytest.approx(want, rel=1e-12)


def test_the_capped_rows_are_the_rows_too_short_for_the_thesis_schedule():
    """`CAPPED_ROWS` by measurement: from Table 2.3's own point, the stride at Delta s = 0.01
    and 0.02 m hits the ground in flight phase 2 on the thesis's schedule; at 0.03 m it lands
    after phase 2, which lasts T_a."""
    from slom_mj import thesis
    from slom_mj.schedule import CAPPED_ROWS, row_params
    from slom_mj.stride import Inputs, State
    eng = make_engine("reference", Params())
    for ds in sorted(thesis.FIXED_POINTS)[:3]:
        res = eng.stride(State.from_vector(thesis.FIXED_POINTS[ds]), Inputs(ds))
        if ds in CAPPED_ROWS:
            assert res.status == "foot_hit_ground" and "phase 2" in res.reason, res
            assert row_params(ds).T_a_max_fraction == 0.7
        else:
            assert res.ok and res.phase_times["flight2"] == 0.26
            assert row_params(ds) == Params()
