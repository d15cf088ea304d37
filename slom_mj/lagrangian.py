"""The constrained Euler-Lagrange model of section 2.2 and appendix A.

Generalized coordinates q = [x_b, y_b, l, theta] (body CG, leg length, leg angle from
the horizontal).  With A = (l-h) sin(theta) + d cos(theta) and
B = (l-h) cos(theta) - d sin(theta) (A.11, A.12), the kinetic and potential energy are

    T = 1/2 (I_b + I_l) thetadot^2 + 1/2 m_b (xb'^2 + yb'^2)
        + 1/2 m_l (xb' - l' cos(theta) + A thetadot)^2
        + 1/2 m_l (yb' - l' sin(theta) - B thetadot)^2          (A.23)
    V = 1/2 K_s (l - L_0)^2 + M g y_b - m_l g A                   (A.24)

and Lagrange's equations give D(q) q'' + b(q, q') = Gamma - J^T lambda, with D of (2.2)
and the bias b = C q' + G of (A.38):

    b_0 = 2 m_l l' sin(theta) thetadot + m_l B thetadot^2
    b_1 = -2 m_l l' cos(theta) thetadot + m_l A thetadot^2 + M g
    b_2 = -m_l (l-h) thetadot^2 - m_l g sin(theta) + K_s (l - L_0)
    b_3 = 2 m_l (l-h) l' thetadot - m_l g B

(The thesis prints the last entry of G in (2.4) as -m_l B, without g: a misprint that
(A.36) corrects.  tests/test_lagrangian.py re-derives D and b from T and V with sympy.)

Two constraint sets act (appendix A.5): the leg length (J = [0 0 1 0]) in flight and at
take-off, the foot position (J of (A.54)) in stance and at landing.  Gamma = [0 0 0 tau]
is the rotor torque during flight phase 2 (4.1).
"""
from __future__ import annotations

import math

import numpy as np

from .params import Params


def mass_matrix(p: Params, q) -> np.ndarray:
    """D(q) of (2.2), 4x4, symmetric positive definite."""
    _, _, l, th = q
    s, c = math.sin(th), math.cos(th)
    A = (l - p.h) * s + p.d * c
    B = (l - p.h) * c - p.d * s
    ml = p.m_l
    I = p.I_b + p.I_l + ml * ((l - p.h) ** 2 + p.d ** 2)
    return np.array([
        [p.M, 0.0, -ml * c, ml * A],
        [0.0, p.M, -ml * s, -ml * B],
        [-ml * c, -ml * s, ml, -p.d * ml],
        [ml * A, -ml * B, -p.d * ml, I],
    ])


def bias(p: Params, q, qd) -> np.ndarray:
    """b(q, q') = C(q, q') q' + G(q) of (A.38) (G with the g of (A.36))."""
    _, _, l, th = q
    _, _, ld, thd = qd
    s, c = math.sin(th), math.cos(th)
    A = (l - p.h) * s + p.d * c
    B = (l - p.h) * c - p.d * s
    ml = p.m_l
    return np.array([
        2 * ml * ld * s * thd + ml * B * thd ** 2,
        -2 * ml * ld * c * thd + ml * A * thd ** 2 + p.M * p.g,
        -ml * (l - p.h) * thd ** 2 - ml * p.g * s + p.K_s * (l - p.L_0),
        2 * ml * (l - p.h) * ld * thd - ml * p.g * B,
    ])


def potential_energy(p: Params, q) -> float:
    _, yb, l, th = q
    A = (l - p.h) * math.sin(th) + p.d * math.cos(th)
    return 0.5 * p.K_s * (l - p.L_0) ** 2 + p.M * p.g * yb - p.m_l * p.g * A


def kinetic_energy(p: Params, q, qd) -> float:
    qd = np.asarray(qd, dtype=float)
    return 0.5 * float(qd @ mass_matrix(p, q) @ qd)


def energy(p: Params, q, qd) -> float:
    """Total mechanical energy E = T + V of (A.19), J (the spinning rotor not included)."""
    return kinetic_energy(p, q, qd) + potential_energy(p, q)


def foot_x(p: Params, xb, l, th) -> float:
    """x_f of (A.53)."""
    return xb - l * math.cos(th) + p.d * math.sin(th)


def foot_y(p: Params, yb, l, th) -> float:
    """y_f of (A.53): the foot tip's height."""
    return yb - l * math.sin(th) - p.d * math.cos(th)


def foot_position(p: Params, q) -> tuple[float, float]:
    """(x_f, y_f) of (A.53)."""
    xb, yb, l, th = q
    return foot_x(p, xb, l, th), foot_y(p, yb, l, th)


def leg_cg(p: Params, q) -> tuple[float, float]:
    """(x_l, y_l) of (A.5), (A.6)."""
    xb, yb, l, th = q
    return (xb - (l - p.h) * math.cos(th) + p.d * math.sin(th),
            yb - (l - p.h) * math.sin(th) - p.d * math.cos(th))


def foot_jacobian(p: Params, q) -> np.ndarray:
    """J of (A.54): d(x_f, y_f)/dq, 2x4."""
    _, _, l, th = q
    s, c = math.sin(th), math.cos(th)
    return np.array([[1.0, 0.0, -c, l * s + p.d * c],
                     [0.0, 1.0, -s, -(l * c - p.d * s)]])


LEG_JACOBIAN = np.array([[0.0, 0.0, 1.0, 0.0]])  # (A.50)


def system_cg(p: Params, q) -> tuple[float, float]:
    xb, yb = q[0], q[1]
    xl, yl = leg_cg(p, q)
    return ((p.m_b * xb + p.m_l * xl) / p.M, (p.m_b * yb + p.m_l * yl) / p.M)


def angular_momentum_about_cg(p: Params, q, qd) -> float:
    """Angular momentum of body and leg about the system CG, kg m^2/s (Test 6)."""
    xc, yc = system_cg(p, q)
    xl, yl = leg_cg(p, q)
    xb, yb, l, th = q
    xbd, ybd, ld, thd = qd
    s, c = math.sin(th), math.cos(th)
    A = (l - p.h) * s + p.d * c
    B = (l - p.h) * c - p.d * s
    xld = xbd - ld * c + A * thd
    yld = ybd - ld * s - B * thd
    vcx = (p.m_b * xbd + p.m_l * xld) / p.M
    vcy = (p.m_b * ybd + p.m_l * yld) / p.M
    hb = p.m_b * ((xb - xc) * (ybd - vcy) - (yb - yc) * (xbd - vcx))
    hl = p.m_l * ((xl - xc) * (yld - vcy) - (yl - yc) * (xld - vcx))
    return (p.I_b + p.I_l) * thd + hb + hl


def impact(p: Params, q, qd_minus, J: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inelastic impact (2.5)/(A.47)-(A.48): returns (q'+, lambda_I).

    D (q'+ - q'-) = -J^T lambda_I and J q'+ = 0.  The impulse the constraint exerts is
    -lambda_I (for the foot: the ground's impulse on the foot)."""
    D = mass_matrix(p, q)
    qd_minus = np.asarray(qd_minus, dtype=float)
    DinvJt = np.linalg.solve(D, J.T)
    lam = np.linalg.solve(J @ DinvJt, J @ qd_minus)
    return qd_minus - DinvJt @ lam, lam


def constrained_accelerations(p: Params, q, qd, J, Jdot_qd, rhs_c=None, Gamma=None):
    """Solve D q'' + b = Gamma - J^T lambda, J q'' = rhs_c - Jdot q' (A.42)-(A.46).

    General (numpy) form, used by the tests to check the fast reduced forms below."""
    D = mass_matrix(p, q)
    b = bias(p, q, qd)
    m = J.shape[0]
    Gamma = np.zeros(4) if Gamma is None else np.asarray(Gamma, dtype=float)
    rhs_c = np.zeros(m) if rhs_c is None else np.asarray(rhs_c, dtype=float)
    K = np.zeros((4 + m, 4 + m))
    K[:4, :4] = D
    K[:4, 4:] = J.T
    K[4:, :4] = J
    sol = np.linalg.solve(K, np.concatenate([Gamma - b, rhs_c - np.asarray(Jdot_qd)]))
    return sol[:4], sol[4:]


# --- fast reduced forms (scalar math; these are what the integrator calls) -----------

def flight_accel(p: Params, xb, yb, l, th, xbd, ybd, ld, thd, ldd, tau):
    """(x_b'', y_b'', theta'') with the leg length prescribed (l, l', l'' given).

    Rows 0, 1, 3 of D q'' + b = Gamma with q''_2 = l'' known; rows 0 and 1 give x_b'', y_b''
    in terms of theta'', which row 3 then fixes."""
    s, c = math.sin(th), math.cos(th)
    lh = l - p.h
    A = lh * s + p.d * c
    B = lh * c - p.d * s
    ml, M = p.m_l, p.M
    thd2 = thd * thd
    r0 = -(2 * ml * ld * s * thd + ml * B * thd2) + ml * c * ldd
    r1 = -(-2 * ml * ld * c * thd + ml * A * thd2 + M * p.g) + ml * s * ldd
    r3 = tau - (2 * ml * lh * ld * thd - ml * p.g * B) + p.d * ml * ldd
    I = p.I_b + p.I_l + ml * (lh * lh + p.d * p.d)
    thdd = (r3 - ml * A * r0 / M + ml * B * r1 / M) / (I - ml * ml * (A * A + B * B) / M)
    return (r0 - ml * A * thdd) / M, (r1 + ml * B * thdd) / M, thdd


def stance_accel(p: Params, l, th, ld, thd):
    """(l'', theta'', R_x, R_y) with the foot fixed (A.53).

    With q = q(l, theta) and q' = J_r r', the reduced equations are
    J_r^T D J_r r'' = J_r^T (-b - D gamma), gamma = J_r' r'.  (R_x, R_y) is the ground's
    force on the foot, the first two rows of D q'' + b."""
    s, c = math.sin(th), math.cos(th)
    d = p.d
    # J_r columns: dq/dl = (c, s, 1, 0), dq/dtheta = (-l s - d c, l c - d s, 0, 1)
    jt0, jt1 = -l * s - d * c, l * c - d * s
    g0 = -2 * s * ld * thd - (l * c - d * s) * thd * thd
    g1 = 2 * c * ld * thd - (l * s + d * c) * thd * thd
    lh = l - p.h
    A = lh * s + d * c
    B = lh * c - d * s
    ml, M = p.m_l, p.M
    I = p.I_b + p.I_l + ml * (lh * lh + d * d)
    # D rows
    D = ((M, 0.0, -ml * c, ml * A),
         (0.0, M, -ml * s, -ml * B),
         (-ml * c, -ml * s, ml, -d * ml),
         (ml * A, -ml * B, -d * ml, I))
    thd2 = thd * thd
    b = (2 * ml * ld * s * thd + ml * B * thd2,
         -2 * ml * ld * c * thd + ml * A * thd2 + M * p.g,
         -ml * lh * thd2 - ml * p.g * s + p.K_s * (l - p.L_0),
         2 * ml * lh * ld * thd - ml * p.g * B)
    u = (c, s, 1.0, 0.0)
    v = (jt0, jt1, 0.0, 1.0)
    Du = [sum(D[i][j] * u[j] for j in range(4)) for i in range(4)]
    Dv = [sum(D[i][j] * v[j] for j in range(4)) for i in range(4)]
    Dg = [D[i][0] * g0 + D[i][1] * g1 for i in range(4)]
    f = [-b[i] - Dg[i] for i in range(4)]
    m11 = sum(u[i] * Du[i] for i in range(4))
    m12 = sum(u[i] * Dv[i] for i in range(4))
    m22 = sum(v[i] * Dv[i] for i in range(4))
    f1 = sum(u[i] * f[i] for i in range(4))
    f2 = sum(v[i] * f[i] for i in range(4))
    det = m11 * m22 - m12 * m12
    ldd = (m22 * f1 - m12 * f2) / det
    thdd = (m11 * f2 - m12 * f1) / det
    qdd0 = c * ldd + jt0 * thdd + g0
    qdd1 = s * ldd + jt1 * thdd + g1
    Rx = M * qdd0 + D[0][2] * ldd + D[0][3] * thdd + b[0]
    Ry = M * qdd1 + D[1][2] * ldd + D[1][3] * thdd + b[1]
    return ldd, thdd, Rx, Ry


def stance_q(p: Params, xf, yf, l, th, ld, thd):
    """Full (q, q') from the stance coordinates with the foot at (xf, yf)."""
    s, c = math.sin(th), math.cos(th)
    q = np.array([xf + l * c - p.d * s, yf + l * s + p.d * c, l, th])
    qd = np.array([c * ld + (-l * s - p.d * c) * thd, s * ld + (l * c - p.d * s) * thd, ld, thd])
    return q, qd
