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

import functools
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


# --- fast reduced forms (scalar math; these are what the integrators call) -----------
#
# The two cores below take the parameters packed into one sequence (`packed`) and only
# scalars, so the same source runs as Python (the scipy path) and compiled by numba (the
# default reference engine, `slom_mj/reference/compiled/`).

# positions in `packed(p)`
P_M_B, P_M_L, P_I_B, P_I_L, P_D, P_H, P_K_S, P_L_0, P_G, P_M, P_I_R, P_L_TO = range(12)


@functools.lru_cache(maxsize=64)
def packed(p: Params) -> tuple:
    """The parameters the equations of motion read, in the order of the P_* constants."""
    return (p.m_b, p.m_l, p.I_b, p.I_l, p.d, p.h, p.K_s, p.L_0, p.g, p.M, p.I_r, p.L_to)


def flight_accel_core(P, xb, yb, l, th, xbd, ybd, ld, thd, ldd, tau):
    """`flight_accel` on packed parameters."""
    d, h, ml, M, g = P[P_D], P[P_H], P[P_M_L], P[P_M], P[P_G]
    s, c = math.sin(th), math.cos(th)
    lh = l - h
    A = lh * s + d * c
    B = lh * c - d * s
    thd2 = thd * thd
    r0 = -(2 * ml * ld * s * thd + ml * B * thd2) + ml * c * ldd
    r1 = -(-2 * ml * ld * c * thd + ml * A * thd2 + M * g) + ml * s * ldd
    r3 = tau - (2 * ml * lh * ld * thd - ml * g * B) + d * ml * ldd
    I = P[P_I_B] + P[P_I_L] + ml * (lh * lh + d * d)
    thdd = (r3 - ml * A * r0 / M + ml * B * r1 / M) / (I - ml * ml * (A * A + B * B) / M)
    return (r0 - ml * A * thdd) / M, (r1 + ml * B * thdd) / M, thdd


def flight_accel(p: Params, xb, yb, l, th, xbd, ybd, ld, thd, ldd, tau):
    """(x_b'', y_b'', theta'') with the leg length prescribed (l, l', l'' given).

    Rows 0, 1, 3 of D q'' + b = Gamma with q''_2 = l'' known; rows 0 and 1 give x_b'', y_b''
    in terms of theta'', which row 3 then fixes."""
    return flight_accel_core(packed(p), xb, yb, l, th, xbd, ybd, ld, thd, ldd, tau)


def stance_accel_core(P, l, th, ld, thd):
    """`stance_accel` on packed parameters."""
    d, h, ml, M, g, K_s, L_0 = P[P_D], P[P_H], P[P_M_L], P[P_M], P[P_G], P[P_K_S], P[P_L_0]
    s, c = math.sin(th), math.cos(th)
    # J_r columns: u = dq/dl = (c, s, 1, 0), v = dq/dtheta = (jt0, jt1, 0, 1)
    jt0, jt1 = -l * s - d * c, l * c - d * s
    g0 = -2 * s * ld * thd - (l * c - d * s) * thd * thd
    g1 = 2 * c * ld * thd - (l * s + d * c) * thd * thd
    lh = l - h
    A = lh * s + d * c
    B = lh * c - d * s
    I = P[P_I_B] + P[P_I_L] + ml * (lh * lh + d * d)
    # D of (2.2), row by row (symmetric)
    D00, D01, D02, D03 = M, 0.0, -ml * c, ml * A
    D11, D12, D13 = M, -ml * s, -ml * B
    D22, D23 = ml, -d * ml
    D33 = I
    thd2 = thd * thd
    b0 = 2 * ml * ld * s * thd + ml * B * thd2
    b1 = -2 * ml * ld * c * thd + ml * A * thd2 + M * g
    b2 = -ml * lh * thd2 - ml * g * s + K_s * (l - L_0)
    b3 = 2 * ml * lh * ld * thd - ml * g * B
    # D u, D v, D gamma (gamma = J_r' r' = (g0, g1, 0, 0))
    Du0 = D00 * c + D01 * s + D02 * 1.0 + D03 * 0.0
    Du1 = D01 * c + D11 * s + D12 * 1.0 + D13 * 0.0
    Du2 = D02 * c + D12 * s + D22 * 1.0 + D23 * 0.0
    Du3 = D03 * c + D13 * s + D23 * 1.0 + D33 * 0.0
    Dv0 = D00 * jt0 + D01 * jt1 + D02 * 0.0 + D03 * 1.0
    Dv1 = D01 * jt0 + D11 * jt1 + D12 * 0.0 + D13 * 1.0
    Dv2 = D02 * jt0 + D12 * jt1 + D22 * 0.0 + D23 * 1.0
    Dv3 = D03 * jt0 + D13 * jt1 + D23 * 0.0 + D33 * 1.0
    f0 = -b0 - (D00 * g0 + D01 * g1)
    f1 = -b1 - (D01 * g0 + D11 * g1)
    f2 = -b2 - (D02 * g0 + D12 * g1)
    f3 = -b3 - (D03 * g0 + D13 * g1)
    m11 = c * Du0 + s * Du1 + 1.0 * Du2 + 0.0 * Du3
    m12 = c * Dv0 + s * Dv1 + 1.0 * Dv2 + 0.0 * Dv3
    m22 = jt0 * Dv0 + jt1 * Dv1 + 0.0 * Dv2 + 1.0 * Dv3
    F1 = c * f0 + s * f1 + 1.0 * f2 + 0.0 * f3
    F2 = jt0 * f0 + jt1 * f1 + 0.0 * f2 + 1.0 * f3
    det = m11 * m22 - m12 * m12
    ldd = (m22 * F1 - m12 * F2) / det
    thdd = (m11 * F2 - m12 * F1) / det
    qdd0 = c * ldd + jt0 * thdd + g0
    qdd1 = s * ldd + jt1 * thdd + g1
    Rx = M * qdd0 + D02 * ldd + D03 * thdd + b0
    Ry = M * qdd1 + D12 * ldd + D13 * thdd + b1
    return ldd, thdd, Rx, Ry


def stance_accel(p: Params, l, th, ld, thd):
    """(l'', theta'', R_x, R_y) with the foot fixed (A.53).

    With q = q(l, theta) and q' = J_r r', the reduced equations are
    J_r^T D J_r r'' = J_r^T (-b - D gamma), gamma = J_r' r'.  (R_x, R_y) is the ground's
    force on the foot, the first two rows of D q'' + b."""
    return stance_accel_core(packed(p), l, th, ld, thd)


def stance_q(p: Params, xf, yf, l, th, ld, thd):
    """Full (q, q') from the stance coordinates with the foot at (xf, yf)."""
    s, c = math.sin(th), math.cos(th)
    q = np.array([xf + l * c - p.d * s, yf + l * s + p.d * c, l, th])
    qd = np.array([c * ld + (-l * s - p.d * c) * thd, s * ld + (l * c - p.d * s) * thd, ld, thd])
    return q, qd


def slide_accel_core(P, l, th, ld, thd, mus):
    """`slide_accel` on packed parameters."""
    d, h, ml, M, g, K_s, L_0 = P[P_D], P[P_H], P[P_M_L], P[P_M], P[P_G], P[P_K_S], P[P_L_0]
    s, c = math.sin(th), math.cos(th)
    jt0, jt1 = -l * s - d * c, l * c - d * s
    g0 = -2 * s * ld * thd - (l * c - d * s) * thd * thd
    g1 = 2 * c * ld * thd - (l * s + d * c) * thd * thd
    lh = l - h
    A = lh * s + d * c
    B = lh * c - d * s
    I = P[P_I_B] + P[P_I_L] + ml * (lh * lh + d * d)
    D02, D03, D12, D13, D22, D23, D33 = -ml * c, ml * A, -ml * s, -ml * B, ml, -d * ml, I
    thd2 = thd * thd
    b0 = 2 * ml * ld * s * thd + ml * B * thd2
    b1 = -2 * ml * ld * c * thd + ml * A * thd2 + M * g
    b2 = -ml * lh * thd2 - ml * g * s + K_s * (l - L_0)
    b3 = 2 * ml * lh * ld * thd - ml * g * B
    # D u and D v (u = dq/dl, v = dq/dtheta), the force f = -(b + D gamma)
    Du0, Du1 = M * c + D02, M * s + D12
    Du2 = D02 * c + D12 * s + D22
    Dv0, Dv1 = M * jt0 + D03, M * jt1 + D13
    Dv2, Dv3 = D02 * jt0 + D12 * jt1 + D23, D03 * jt0 + D13 * jt1 + D33
    f0 = -b0 - M * g0
    f1 = -b1 - M * g1
    f2 = -b2 - (D02 * g0 + D12 * g1)
    f3 = -b3 - (D03 * g0 + D13 * g1)
    # unknowns (x_f'', l'', theta''): the l and theta rows as in stance, and the friction
    # law R_x + mu s R_y = 0 in place of the x_f row
    a00, a01, a02, r0 = M, Du0 + mus * Du1, Dv0 + mus * Dv1, f0 + mus * f1
    a10, a11, a12, r1 = Du0, c * Du0 + s * Du1 + Du2, c * Dv0 + s * Dv1 + Dv2, c * f0 + s * f1 + f2
    a20, a21, a22, r2 = Dv0, a12, jt0 * Dv0 + jt1 * Dv1 + Dv3, jt0 * f0 + jt1 * f1 + f3
    det = a00 * (a11 * a22 - a12 * a21) - a01 * (a10 * a22 - a12 * a20) + a02 * (a10 * a21 - a11 * a20)
    xdd = (r0 * (a11 * a22 - a12 * a21) - a01 * (r1 * a22 - a12 * r2) + a02 * (r1 * a21 - a11 * r2)) / det
    ldd = (a00 * (r1 * a22 - a12 * r2) - r0 * (a10 * a22 - a12 * a20) + a02 * (a10 * r2 - r1 * a20)) / det
    thdd = (a00 * (a11 * r2 - r1 * a21) - a01 * (a10 * r2 - r1 * a20) + r0 * (a10 * a21 - a11 * a20)) / det
    qdd0 = xdd + c * ldd + jt0 * thdd + g0
    qdd1 = s * ldd + jt1 * thdd + g1
    Rx = M * qdd0 + D02 * ldd + D03 * thdd + b0
    Ry = M * qdd1 + D12 * ldd + D13 * thdd + b1
    return xdd, ldd, thdd, Rx, Ry


def slide_accel(p: Params, l, th, ld, thd, mus):
    """(x_f'', l'', theta'', R_x, R_y) with the foot sliding on the ground: y_f fixed, x_f a
    coordinate, and the ground's tangential force the Coulomb one, R_x = -mus R_y with
    mus = mu sign(x_f').  The foot's horizontal speed does not enter (the equations are
    invariant under a horizontal drift); it only sets the sign."""
    return slide_accel_core(packed(p), l, th, ld, thd, mus)


def cone_impulse(G00, G01, G11, w_t, w_n, mu):
    """The ground's impulse (P_x, P_y) that ends a planar landing with friction mu, for
    the foot's velocity (w_t, w_n) just before (w_n < 0) and G = J D^-1 J^T (the foot's
    inverse effective mass, w+ = w- + G P): Routh's method for an inelastic impact.  The
    caller has checked that the sticking impulse P = -G^-1 w lies outside the cone; here
    the foot slides with P on the cone's edge, in the direction of its tangential velocity,
    until the normal velocity reaches 0, reversing where the tangential velocity reaches 0
    first.  Returns (P_x, P_y, ok): ok False where sliding cannot end the approach
    (the normal velocity does not grow with the impulse: a jam)."""
    if w_t > 0:
        sg = 1.0
    elif w_t < 0:
        sg = -1.0
    else:
        sg = 1.0 if G01 > 0 else -1.0
    px, py, vt, vn = 0.0, 0.0, w_t, w_n
    for _ in range(3):
        dvt = -mu * sg * G00 + G01
        dvn = -mu * sg * G01 + G11
        if not dvn > 0:
            return px, py, False
        p_n = -vn / dvn
        if sg * dvt < 0 and sg * vt > 0:
            p_t = -vt / dvt
            if p_t < p_n:
                px, py = px - mu * sg * p_t, py + p_t
                vt, vn = 0.0, vn + p_t * dvn
                sg = -sg
                continue
        return px - mu * sg * p_n, py + p_n, True
    return px, py, False
