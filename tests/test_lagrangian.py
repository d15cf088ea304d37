"""The hand-written D(q) and b(q, q') against a symbolic derivation from T and V (A.23,
A.24), and the fast reduced accelerations against the general constrained solve (A.42)."""
import math

import numpy as np
import pytest
import sympy as sp

from slom_mj import lagrangian as lg
from slom_mj.params import Params

P = Params()
RNG = np.random.default_rng(7)


def _random_states(n):
    for _ in range(n):
        q = np.array([RNG.normal(), RNG.uniform(0.3, 1.2), RNG.uniform(0.45, 0.66), RNG.uniform(0.8, 2.3)])
        qd = RNG.normal(size=4) * np.array([1.0, 2.0, 3.0, 1.0])
        yield q, qd


@pytest.fixture(scope="module")
def symbolic():
    """D and b derived from T and V with sympy, as numeric functions."""
    mb, ml, Ib, Il, d, h, Ks, L0, g = sp.symbols("m_b m_l I_b I_l d h K_s L_0 g")
    q = sp.symbols("x_b y_b l theta")
    qd = sp.symbols("xd yd ld thd")
    xb, yb, l, th = q
    A = (l - h) * sp.sin(th) + d * sp.cos(th)
    # leg CG (A.5, A.6) and its velocity by the chain rule
    xl = xb - (l - h) * sp.cos(th) + d * sp.sin(th)
    yl = yb - A
    vel = lambda e: sum(sp.diff(e, qi) * qdi for qi, qdi in zip(q, qd))  # noqa: E731
    T = (sp.Rational(1, 2) * (Ib + Il) * qd[3] ** 2 + sp.Rational(1, 2) * mb * (qd[0] ** 2 + qd[1] ** 2)
         + sp.Rational(1, 2) * ml * (vel(xl) ** 2 + vel(yl) ** 2))
    V = sp.Rational(1, 2) * Ks * (l - L0) ** 2 + mb * g * yb + ml * g * yl
    D = sp.Matrix(4, 4, lambda i, j: sp.diff(T, qd[i], qd[j]))
    # b_i = d/dt(dT/dqd_i) - D qdd - dT/dq_i + dV/dq_i = sum_j d(dT/dqd_i)/dq_j qd_j - dT/dq_i + dV/dq_i
    b = sp.Matrix([sum(sp.diff(sp.diff(T, qd[i]), q[j]) * qd[j] for j in range(4))
                   - sp.diff(T, q[i]) + sp.diff(V, q[i]) for i in range(4)])
    par = (mb, ml, Ib, Il, d, h, Ks, L0, g)
    fD = sp.lambdify((par, q), D, "numpy")
    fb = sp.lambdify((par, q, qd), b, "numpy")
    fV = sp.lambdify((par, q), V, "numpy")
    vals = (P.m_b, P.m_l, P.I_b, P.I_l, P.d, P.h, P.K_s, P.L_0, P.g)
    return (lambda qq: np.array(fD(vals, qq), dtype=float),
            lambda qq, vv: np.array(fb(vals, qq, vv), dtype=float).ravel(),
            lambda qq: float(fV(vals, qq)))


def test_mass_matrix_and_bias_match_symbolic_derivation(symbolic):
    fD, fb, fV = symbolic
    for q, qd in _random_states(20):
        np.testing.assert_allclose(lg.mass_matrix(P, q), fD(q), rtol=0, atol=1e-13)
        np.testing.assert_allclose(lg.bias(P, q, qd), fb(q, qd), rtol=0, atol=1e-11)
        assert lg.potential_energy(P, q) == pytest.approx(fV(q), abs=1e-12)


def test_mass_matrix_symmetric_positive_definite():  # property P.2
    for q, _ in _random_states(20):
        D = lg.mass_matrix(P, q)
        np.testing.assert_array_equal(D, D.T)
        assert np.all(np.linalg.eigvalsh(D) > 0)


def test_flight_accel_matches_general_constrained_solve():
    for q, qd in _random_states(20):
        ldd, tau = RNG.normal(), RNG.normal()
        qdd, _ = lg.constrained_accelerations(P, q, qd, lg.LEG_JACOBIAN, [0.0], rhs_c=[ldd],
                                              Gamma=[0, 0, 0, tau])
        fast = lg.flight_accel(P, q[0], q[1], q[2], q[3], qd[0], qd[1], qd[2], qd[3], ldd, tau)
        np.testing.assert_allclose(fast, qdd[[0, 1, 3]], rtol=1e-12, atol=1e-12)


def test_stance_accel_matches_general_constrained_solve():
    for q, qd in _random_states(20):
        q, qd = lg.stance_q(P, 0.0, 0.0, q[2], q[3], qd[2], qd[3])
        l, th, ld, thd = q[2], q[3], qd[2], qd[3]
        s, c = math.sin(th), math.cos(th)
        Jdot = np.array([[0, 0, s * thd, ld * s + (l * c - P.d * s) * thd],
                         [0, 0, -c * thd, -ld * c + (l * s + P.d * c) * thd]])  # (A.56)
        qdd, lam = lg.constrained_accelerations(P, q, qd, lg.foot_jacobian(P, q), Jdot @ qd)
        ldd, thdd, Rx, Ry = lg.stance_accel(P, l, th, ld, thd)
        np.testing.assert_allclose([ldd, thdd], qdd[[2, 3]], rtol=1e-11, atol=1e-11)
        np.testing.assert_allclose([Rx, Ry], -lam, rtol=1e-11, atol=1e-10)


def test_impact_conserves_what_it_must():
    """Take-off: the leg-length impulse is internal, so linear momentum and angular momentum
    about the CG are conserved and l' becomes 0; landing: J q'+ = 0 and energy is lost."""
    for q, qd in _random_states(10):
        qp, _ = lg.impact(P, q, qd, lg.LEG_JACOBIAN)
        assert qp[2] == pytest.approx(0.0, abs=1e-14)
        px = lambda v: (lg.mass_matrix(P, q) @ v)[0]  # noqa: E731  generalized momentum of x_b
        py = lambda v: (lg.mass_matrix(P, q) @ v)[1]  # noqa: E731
        assert px(qp) == pytest.approx(px(qd), abs=1e-12)
        assert py(qp) == pytest.approx(py(qd), abs=1e-12)
        assert lg.angular_momentum_about_cg(P, q, qp) == pytest.approx(
            lg.angular_momentum_about_cg(P, q, qd), abs=1e-12)
        assert lg.kinetic_energy(P, q, qp) <= lg.kinetic_energy(P, q, qd) + 1e-12
        J = lg.foot_jacobian(P, q)
        qp, _ = lg.impact(P, q, qd, J)
        np.testing.assert_allclose(J @ qp, 0.0, atol=1e-13)
        assert lg.kinetic_energy(P, q, qp) <= lg.kinetic_energy(P, q, qd) + 1e-12
