"""The compiled reference stride against the scipy path it ports.

The two run the same DOP853 steps, events and equations, so they agree to rounding: every
quantity of a StrideResult is held to 1e-12 (relative for energies, which are tens of
joules), over random states near the gaits, every torque profile, every failure kind,
the drop, the natural take-off, and the trajectory output."""
from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from slom_mj.reference.compiled import STATUS
from slom_mj.params import Params
from slom_mj.reference import ReferenceEngine, ScipyReferenceEngine
from slom_mj.stride import Inputs, State

TOL = 1e-12


def assert_same(a, b, what=""):
    assert (a.status, a.reason) == (b.status, b.reason), what
    assert abs(a.t_end - b.t_end) <= TOL, what
    if a.ok:
        va = np.array([a.state.theta, a.state.ldot, a.state.thetadot, a.state.w_r,
                       a.state.x_foot, a.state.y_ground, a.state.foot_vx])
        vb = np.array([b.state.theta, b.state.ldot, b.state.thetadot, b.state.w_r,
                       b.state.x_foot, b.state.y_ground, b.state.foot_vx])
        np.testing.assert_allclose(va, vb, rtol=0, atol=TOL, err_msg=what)
    assert a.energies.keys() == b.energies.keys(), what
    for k in a.energies:
        assert a.energies[k] == pytest.approx(b.energies[k], rel=TOL), (what, k)
    assert a.phase_times.keys() == b.phase_times.keys(), what
    for k in a.phase_times:
        assert abs(a.phase_times[k] - b.phase_times[k]) <= TOL, (what, k)
    np.testing.assert_allclose(a.touchdown, b.touchdown, rtol=0, atol=TOL, err_msg=what)
    for k in ("w_r_peak", "friction_ratio", "foot_height_end_phase2", "slip", "slide_time", "friction_work"):
        if k == "friction_ratio" and a.status == "foot_lifted":
            # the stance ends where R_y reaches 0, so the last sample's |R_x / R_y| is
            # 1 / (a rounding error), or left out where that error is negative
            continue
        np.testing.assert_allclose(getattr(a, k), getattr(b, k), rtol=TOL, atol=TOL,
                                   err_msg=f"{what} {k}")
    for k in ("landing_state", "touchdown_time", "stance_end", "landing_impulse_ratio",
              "stance_friction_ratio", "slip_time"):     # the stride's facts beyond the seam's state
        v, w = getattr(a, k), getattr(b, k)
        assert (v is None) == (w is None), (what, k)
        if v is None or (k == "stance_friction_ratio" and a.status == "foot_lifted"):
            continue          # friction_ratio's stance part: left out for the same reason
        flat = (lambda x: np.concatenate([np.ravel(y) for y in x])) if isinstance(v, tuple) else np.asarray
        np.testing.assert_allclose(flat(v), flat(w), rtol=0, atol=TOL, err_msg=f"{what} {k}")
    assert (a.trajectory is None) == (b.trajectory is None), what
    if a.trajectory is not None:
        ta, tb = a.trajectory, b.trajectory
        assert ta.t.shape == tb.t.shape, what
        assert list(ta.phase) == list(tb.phase), what
        for f in ("t", "q", "qd", "w_r"):
            np.testing.assert_allclose(getattr(ta, f), getattr(tb, f), rtol=0, atol=TOL,
                                       err_msg=f"{what} trajectory {f}")


@pytest.mark.parametrize("profile,mu", [("step", math.inf), ("quadratic", math.inf), ("square", math.inf),
                                        ("triangle", math.inf), ("step", 0.3), ("triangle", 0.6)])
def test_random_states_near_the_gaits(profile, mu, reference_fixed_point):
    """Random strides near the gaits, with the no-slip foot and with a foot that slides
    (mu = 0.3 and 0.6: a sliding landing, stick-slip switches, a slide at the take-off)."""
    p = Params(torque_profile=profile, mu=mu)
    fast, slow = ReferenceEngine(p), ScipyReferenceEngine(p)
    x_bar = reference_fixed_point(0.15).x
    rng = np.random.default_rng(["step", "quadratic", "square", "triangle"].index(profile))
    n_ok = n_slid = 0
    for k in range(12):
        x = x_bar + rng.normal(0, [0.02, 0.1, 0.1])
        state = State(float(x[0]), float(x[1]), float(x[2]), w_r=float(rng.uniform(-50, 50)),
                      x_foot=float(rng.uniform(-1, 1)), y_ground=float(rng.uniform(-0.3, 0.3)))
        inputs = Inputs(float(rng.uniform(0.1, 0.2)), float(rng.uniform(-1, 1)))
        H = state.y_ground + float(rng.choice([0.0, rng.uniform(-0.3, 0.1)]))
        traj = k % 3 == 0
        a = fast.stride(state, inputs, H, trajectory=traj)
        b = slow.stride(state, inputs, H, trajectory=traj)
        assert_same(a, b, f"{profile} #{k} {state} {inputs} H={H}")
        n_ok += a.ok
        n_slid += a.ok and a.slide_time > 0
        if a.ok and k < 6 and math.isfinite(mu):   # the next stride, from a foot that may still slide
            assert_same(fast.stride(a.state, inputs, H), slow.stride(b.state, inputs, H), f"after #{k}")
    assert n_ok >= 4    # most of these strides complete, so the stance and state are compared
    assert n_slid >= 4 if math.isfinite(mu) else n_slid == 0


def test_every_failure_kind():
    """A seeded search finds every outcome the reference engine has; each is compared."""
    fast, slow = ReferenceEngine(), ScipyReferenceEngine()
    rng = np.random.default_rng(5)
    found: dict[str, list] = {}
    for _ in range(4000):
        state = State(float(rng.uniform(0.2, 2.9)), float(rng.uniform(-2, 6)),
                      float(rng.uniform(-12, 12)))
        inputs = Inputs(float(rng.uniform(0, 0.2)), float(rng.uniform(-4, 4)))
        H = float(rng.uniform(-0.8, 0.35))
        r = fast.stride(state, inputs, H)
        if len(found.setdefault(r.reason, [])) < 2:
            found[r.reason].append((fast, slow, "stride", (state, inputs, H)))
    # the two outcomes a random stride does not reach: a drop from far above a pit, and a
    # balanced (d = 0) stance on a soft spring that never extends to L_to
    L = Params().L_to - 0.15
    q0 = np.array([0.0, L + 1e-7, L, math.pi / 2])
    found["no_landing"] = [(fast, slow, "drop", (np.array([0, 1, L, math.pi / 2]), np.zeros(4), -600.0))]
    soft = Params(d=0.0, K_s=300.0)
    found["stance_timeout"] = [(ReferenceEngine(soft), ScipyReferenceEngine(soft), "drop",
                                (q0, np.zeros(4), 0.0))]
    statuses = set()
    for reason, cases in found.items():
        for f, s, how, args in cases:
            a, b = getattr(f, how)(*args), getattr(s, how)(*args)
            assert_same(a, b, f"{reason}: {how}{args}")
            statuses.add(a.status)
    # no_progress is the compiled integrator's own limit (its step count, a step too small
    # or not a number), which no hopper state within the rules reaches: test_reliability
    assert statuses == set(STATUS) - {"no_progress"}
    assert any("flight phase 1" in r for r in found) and any("flight phase 2" in r for r in found)


def test_the_landing_impulse_ratio_is_the_impact_laws():
    """Each path gives the landing impulse's |P_x / P_y| from its own landing impact; it is
    that of `lagrangian.impact` at the result's landing state with mu = inf, and of
    `friction.landing_impulse` (Routh's, on the cone's edge where sticking needs more) with
    mu = 0.6, and nan where the landing bounces, on both paths.  The compiled path's impact is numba's LAPACK solve and the check's
    numpy's: equal to the bit with this project's wheels, within 2 ulp allowed."""
    from slom_mj import friction, lagrangian as lg
    rng = np.random.default_rng(5)                 # the seeded search of test_every_failure_kind
    cases: dict[str, list] = {}
    fast = ReferenceEngine()
    for _ in range(4000):
        state = State(float(rng.uniform(0.2, 2.9)), float(rng.uniform(-2, 6)), float(rng.uniform(-12, 12)))
        inputs = Inputs(float(rng.uniform(0, 0.2)), float(rng.uniform(-4, 4)))
        H = float(rng.uniform(-0.8, 0.35))
        r = fast.stride(state, inputs, H)
        if r.landing_state is not None and len(cases.setdefault(r.status, [])) < 6:
            cases[r.status].append((state, inputs, H))
    assert "landing_bounce" in cases and "ok" in cases and "foot_lifted" in cases
    checked = slid = 0
    for p in (Params(), Params(mu=0.6)):
        for engine in (ReferenceEngine(p), ScipyReferenceEngine(p)):
            for status, args in cases.items():
                for a in args[:2] if engine.name == "reference-scipy" else args:
                    res = engine.stride(*a)
                    q, qd = res.landing_state
                    lam = lg.impact(p, q, qd, lg.foot_jacobian(p, q))[1]
                    P = friction.landing_impulse(p, q, qd)[1]
                    if status == "landing_bounce":
                        assert res.status == status and math.isnan(res.landing_impulse_ratio)
                    elif math.isinf(p.mu):
                        np.testing.assert_array_max_ulp(res.landing_impulse_ratio,
                                                        friction.impulse_ratio(lam[0], lam[1]), maxulp=2)
                    else:
                        assert res.landing_impulse_ratio == pytest.approx(friction.impulse_ratio(P[0], P[1]),
                                                                          rel=1e-14, abs=0)
                        slid += abs(lam[0] / lam[1]) > p.mu
                    checked += 1
    assert checked >= 60 and slid >= 10


@pytest.mark.parametrize("natural", [False, True])
def test_drops_and_natural_takeoff(natural):
    p = Params()
    fast = ReferenceEngine(p, natural_takeoff=natural)
    slow = ScipyReferenceEngine(p, natural_takeoff=natural)
    for th in (math.pi / 2, 1.3, 1.7):
        for dl in (0.01, 0.1, 0.19):
            l = p.L_to - dl
            q = np.array([0.0, l * math.sin(th) + p.d * math.cos(th) + 0.2, l, th])
            qd = np.array([0.3, -1.0, 0.0, 0.2])
            assert_same(fast.drop(q, qd, 0.0, trajectory=True), slow.drop(q, qd, 0.0, trajectory=True),
                        f"natural={natural} th={th} l={l}")


def test_engine_names_and_tolerances():
    from slom_mj.engines import make_engine
    fast, slow = make_engine("reference"), make_engine("reference-scipy")
    assert (fast.name, fast.backend, fast.compiled) == ("reference", "compiled", True)
    assert (slow.name, slow.backend, slow.compiled) == ("reference-scipy", "scipy", False)
    assert ScipyReferenceEngine().name == "reference-scipy" and type(slow) is ReferenceEngine
    with pytest.raises(ValueError, match="backend='numba': choose 'compiled' or 'scipy'"):
        ReferenceEngine(backend="numba")
    # another solve_ivp method is not compiled: it runs on scipy, as asked
    e = ReferenceEngine(method="RK45")
    assert not e.compiled
    r = e.stride(State(1.4, 2.9, 0.15), Inputs(0.15))
    assert r.ok


def test_without_numba_reference_falls_back_to_scipy():
    code = (
        "import sys, logging; sys.modules['numba'] = None\n"
        "logging.basicConfig(level=logging.WARNING)\n"
        "from slom_mj.reference import ReferenceEngine\n"
        "from slom_mj.stride import State, Inputs\n"
        "e = ReferenceEngine(); r = e.stride(State(1.4, 2.9, 0.15), Inputs(0.15))\n"
        "print(not e.compiled, r.ok)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["True", "True"]
    assert "numba is not installed" in out.stderr


def test_ctrl_c_during_a_compiled_stride_is_an_interruption():
    """The compiled stride runs without the GIL; a SIGINT that lands in it comes back as a
    SystemError chained to the KeyboardInterrupt, which the engine raises as the interrupt.
    The interrupt is sent once strides are running and again until one arrives (a
    condition, not a clock: on a busy machine a single timed signal once came too late).
    Python's own SIGINT handler is installed for the test: a process started in the
    background by a shell inherits SIGINT ignored, and would never see the interrupt."""
    import os
    import signal
    import threading
    import time
    e = ReferenceEngine()
    state, inputs = State(1.39925, 2.91929, 0.14549), Inputs(0.05)
    striding, done = threading.Event(), threading.Event()

    def interrupt():
        striding.wait()
        while not done.wait(0.2):
            os.kill(os.getpid(), signal.SIGINT)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    sender = threading.Thread(target=interrupt, daemon=True)
    sender.start()
    strides, give_up = 0, time.monotonic() + 600     # only against a hang: the test fails then
    try:
        with pytest.raises(KeyboardInterrupt):
            while time.monotonic() < give_up:
                e.stride(state, inputs)
                strides += 1
                striding.set()
    finally:
        done.set()
        sender.join()
        signal.signal(signal.SIGINT, previous)
    assert strides >= 1


def test_the_compiled_outcomes_hold_every_guard_of_the_stride():
    """The guards are named once (reference/guards.py); the compiled path reports what each
    ends a stride with among its outcome codes."""
    from slom_mj.reference.compiled.outcome import STATUS
    from slom_mj.reference.guards import FOOT_DOWN_EARLY, STANCE, TOUCHDOWN, TUMBLE
    for g in (*TUMBLE, FOOT_DOWN_EARLY, TOUCHDOWN, *STANCE):
        assert g.status in STATUS and g.direction in (-1, 1), g
