"""The reference engine's physics beyond section 2.3's Tests 1-6.

Tests 1-6 themselves are written once, in `slom_mj.validate`, and run on every engine at the
tolerances of `tolerances.TESTS_TOL` by tests/test_validate_cli.py.  This file checks what
they do not: the work of phase 2's retraction, the thesis's printed numbers of the drop and of
the in-place take-off, the forward take-off's momentum row by row, Test 6's closed form, the
rotor's momentum balance, and failures as results.

Tolerances follow from the integrator (DOP853, rtol 1e-10, atol 1e-12): over one phase the
accumulated relative error stays below ~1e-9, so energy (about 33 J) is held to 1e-7 J,
positions to 1e-9 m, and angular momentum (about 0.1-1 kg m^2/s) to 1e-9.  Closed-form
impacts are linear algebra: 1e-12.  Comparisons with the thesis's printed numbers use the
precision it prints.
"""
import math

import numpy as np
import pytest

from slom_mj import lagrangian as lg
from slom_mj.params import Params
from slom_mj.reference import ReferenceEngine
from slom_mj.stride import Inputs, State
from slom_mj import thesis


P = Params()
X05 = State(*thesis.FIXED_POINTS[0.05])
IN_PLACE = Params(d=0.0)
DROP_Q = np.array([0.0, 0.8, 0.65, math.pi / 2])  # section 2.3 initial conditions


@pytest.fixture(scope="module")
def forward_stride():
    return ReferenceEngine().stride(X05, Inputs(0.05), trajectory=True)


def _energy(traj, p=P):
    return np.array([lg.energy(p, q, qd) for q, qd in zip(traj.q, traj.qd)])


def test_phase2_retraction_does_work(forward_stride):
    """The retraction of phase 2 is the one phase that does work: energy rises there (Test 1
    holds it constant in the passive phases)."""
    tr = forward_stride.trajectory
    e2 = _energy(tr)[tr.phase == "flight2"]
    assert e2[-1] - e2[0] > 1.0


def test2_drop_energy_matches_the_thesis():
    """The drop's energy before the landing: the thesis prints "24.7 J" (its loss, 0.441 J,
    is Test 2, in validate)."""
    res = ReferenceEngine(IN_PLACE).drop(DROP_Q, np.zeros(4))
    assert res.ok
    assert res.energies["landing_before"] == pytest.approx(24.7, abs=0.05)


def test3_takeoff_conserves_vertical_momentum_in_place():
    v_minus = math.sqrt(2 * IN_PLACE.g * 0.15)
    state = State(theta=math.pi / 2, ldot=v_minus, thetadot=0.0)
    q, qd = lg.stance_q(IN_PLACE, 0.0, 0.0, IN_PLACE.L_to, state.theta, state.ldot, state.thetadot)
    qp, _ = lg.impact(IN_PLACE, q, qd, lg.LEG_JACOBIAN)
    assert IN_PLACE.m_b * qd[1] == pytest.approx(IN_PLACE.M * qp[1], abs=1e-12)
    # the thesis's numbers, taken with g = 9.8: v- = 1.7146 m/s becomes vy_b+ = 1.55876 m/s
    p98 = IN_PLACE.replace(g=9.8)
    v98 = math.sqrt(2 * p98.g * 0.15)
    q, qd = lg.stance_q(p98, 0.0, 0.0, p98.L_to, math.pi / 2, v98, 0.0)
    qp, _ = lg.impact(p98, q, qd, lg.LEG_JACOBIAN)
    assert v98 == pytest.approx(1.7146, abs=5e-5)
    assert qp[1] == pytest.approx(1.55876, abs=5e-5)
    # the engine's own take-off, after the stance rebound from the drop
    res = ReferenceEngine(IN_PLACE).drop(DROP_Q, np.zeros(4))
    assert res.state.ldot == pytest.approx(v_minus, rel=1e-8)  # stance is elastic


def test3_forward_takeoff_conserves_linear_and_angular_momentum(forward_stride):
    q, qd = lg.stance_q(P, 0.0, 0.0, P.L_to, X05.theta, X05.ldot, X05.thetadot)
    qp, _ = lg.impact(P, q, qd, lg.LEG_JACOBIAN)
    tr = forward_stride.trajectory
    np.testing.assert_allclose(tr.qd[0], qp, atol=1e-12)
    D = lg.mass_matrix(P, q)
    np.testing.assert_allclose((D @ qp)[:2], (D @ qd)[:2], atol=1e-12)
    assert lg.angular_momentum_about_cg(P, q, qp) == pytest.approx(
        lg.angular_momentum_about_cg(P, q, qd), abs=1e-12)


def test6_closed_form_in_the_fixed_length_phases(forward_stride):
    """Test 6's closed form where the leg's length is fixed (phases 1 and 3): H = I_CG
    thetadot (its constancy over the flight is Test 6, in validate)."""
    tr = forward_stride.trajectory
    for ph in ("flight1", "flight3"):
        i = np.flatnonzero(tr.phase == ph)[0]
        l, thd = tr.q[i, 2], tr.qd[i, 3]
        I_cg = P.I_b + P.I_l + P.m_b * P.m_l / P.M * ((l - P.h) ** 2 + P.d ** 2)
        assert lg.angular_momentum_about_cg(P, tr.q[i], tr.qd[i]) == pytest.approx(I_cg * thd, rel=1e-12)


def test6_total_angular_momentum_with_rotor_torque():
    """With the rotor torque on, body+leg angular momentum changes by the torque's impulse
    and H + I_r w_r stays constant (4.1)-(4.2)."""
    p = P.replace(torque_profile="step")
    res = ReferenceEngine(p).stride(X05, Inputs(0.05, tau=1.0), trajectory=True)
    tr = res.trajectory
    m = np.isin(tr.phase, ["flight1", "flight2", "flight3"])
    H = np.array([lg.angular_momentum_about_cg(p, q, qd) for q, qd in zip(tr.q[m], tr.qd[m])])
    total = H + p.I_r * tr.w_r[m]
    assert np.ptp(total) < 1e-9
    assert H[-1] - H[0] == pytest.approx(1.0 * res.phase_times["flight2"], rel=1e-9)
    assert res.state.w_r == pytest.approx(-1.0 * res.phase_times["flight2"] / p.I_r, rel=1e-12)


def test_failures_are_results_not_exceptions():
    e = ReferenceEngine()
    # too little upward speed: no flight
    r = e.stride(State(1.4, -0.5, 0.1), Inputs(0.05))
    assert r.status in ("no_flight", "takeoff_into_ground") and not r.ok and r.reason
    # a step far higher than the foot reaches
    r = e.stride(X05, Inputs(0.05), landing_height=0.5)
    assert r.status == "step_too_high" and r.t_end > 0
    # spinning fast: the hopper falls over in stance
    r = e.stride(State(1.4, 2.9, 3.0), Inputs(0.05))
    assert not r.ok and r.status in ("fell", "foot_lifted", "foot_hit_ground")


@pytest.mark.parametrize("bad", [dict(theta=math.nan), dict(ldot=math.inf), dict(theta=-0.1)])
def test_non_finite_or_inadmissible_state(bad):
    from slom_mj.stride import StateError
    kw = dict(theta=1.4, ldot=2.9, thetadot=0.1) | bad
    with pytest.raises(StateError, match=list(bad)[0]):
        State(**kw)
