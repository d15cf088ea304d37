"""The hopper's formulas for the compiled stride: the quintic, the torque profiles, the
rotor speed, D(q), the energy, the foot and its Jacobian, the impact map, the right-hand
sides of flight and stance and their event functions.  Each mirrors the scipy path's
function of the same name in `lagrangian.py` and `schedule.py`."""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from ... import lagrangian as lg

_jit = njit(cache=True, nogil=True, error_model="numpy")

_flight_accel = _jit(lg.flight_accel_core)
_stance_accel = _jit(lg.stance_accel_core)
_slide_accel = _jit(lg.slide_accel_core)
_cone_impulse = _jit(lg.cone_impulse)

# problem kinds: flight; stance with the foot sticking, in (l, theta, l', theta'); stance
# with it sliding, in (l, theta, l', theta', x_f, x_f', the work of friction)
FLIGHT, STANCE, SLIDE = 0, 1, 2
# phase configuration vector (one float array per integration)
(C_LEG_MODE, C_L, C_DS, C_T2, C_T2START, C_TAU_MODE, C_TAU, C_PROFILE, C_GROUND,
 C_NATURAL, C_TAU_CONST, C_MU, C_SIGN) = range(13)
_NC = 13
# positions of the stride schedule after lagrangian.packed's entries in `params_vector`
P_PHASE1, P_T_A, P_T_A_MAX = 12, 13, 14
PROFILES = ("step", "quadratic", "square", "triangle")


# --- the hopper's small formulas ---------------------------------------------------

@_jit
def _foot_y(P, yb, l, th):
    return yb - l * math.sin(th) - P[lg.P_D] * math.cos(th)


@_jit
def _quintic(L, ds, T, t):
    s = min(max(t / T, 0.0), 1.0)
    s2 = s * s
    return (L - ds * s2 * s * (10 - 15 * s + 6 * s2),
            -ds * 30 * s2 * (1 - s) ** 2 / T,
            -ds * 60 * s * (1 - s) * (1 - 2 * s) / (T * T))


@_jit
def _torque_shape(profile, s):
    if profile == 0:
        return 1.0
    if profile == 1:
        return 4.0 * s * (1.0 - s)
    if profile == 2:
        return 1.0 if s < 0.5 else -1.0
    if s < 0.25:
        return 4.0 * s
    if s < 0.75:
        return 2.0 - 4.0 * s
    return 4.0 * s - 4.0


@_jit
def _torque_shape_integral(profile, s):
    s = min(max(s, 0.0), 1.0)
    if profile == 0:
        return s
    if profile == 1:
        return 2.0 * s * s - 4.0 * (s * s * s) / 3.0
    if profile == 2:
        return s if s < 0.5 else 1.0 - s
    if s < 0.25:
        return 2.0 * s * s
    if s < 0.75:
        return 2.0 * s - 2.0 * s * s - 0.25
    return 2.0 * s * s - 4.0 * s + 2.0


@_jit
def _rotor_speed(P, profile, w_r0, tau, T2, t):
    return w_r0 - tau * T2 * _torque_shape_integral(profile, t / T2) / P[lg.P_I_R]


@_jit
def _leg(c, t):
    if c[C_LEG_MODE] == 0.0:
        return c[C_L], 0.0, 0.0
    return _quintic(c[C_L], c[C_DS], c[C_T2], t - c[C_T2START])


@_jit
def _tau(c, t):
    mode = c[C_TAU_MODE]
    if mode == 0.0:
        return 0.0
    if mode == 2.0:
        return c[C_TAU_CONST]
    return c[C_TAU] * _torque_shape(int(c[C_PROFILE]), (t - c[C_T2START]) / c[C_T2])


@_jit
def _mass_matrix(P, q):
    l, th = q[2], q[3]
    s, c = math.sin(th), math.cos(th)
    d, h, ml, M = P[lg.P_D], P[lg.P_H], P[lg.P_M_L], P[lg.P_M]
    A = (l - h) * s + d * c
    B = (l - h) * c - d * s
    I = P[lg.P_I_B] + P[lg.P_I_L] + ml * ((l - h) ** 2 + d ** 2)
    D = np.empty((4, 4))
    D[0, 0], D[0, 1], D[0, 2], D[0, 3] = M, 0.0, -ml * c, ml * A
    D[1, 0], D[1, 1], D[1, 2], D[1, 3] = 0.0, M, -ml * s, -ml * B
    D[2, 0], D[2, 1], D[2, 2], D[2, 3] = -ml * c, -ml * s, ml, -d * ml
    D[3, 0], D[3, 1], D[3, 2], D[3, 3] = ml * A, -ml * B, -d * ml, I
    return D


@_jit
def _energy(P, q, qd):
    D = _mass_matrix(P, q)
    T = 0.0
    for i in range(4):
        Dq = 0.0
        for j in range(4):
            Dq += D[i, j] * qd[j]
        T += qd[i] * Dq
    yb, l, th = q[1], q[2], q[3]
    A = (l - P[lg.P_H]) * math.sin(th) + P[lg.P_D] * math.cos(th)
    V = 0.5 * P[lg.P_K_S] * (l - P[lg.P_L_0]) ** 2 + P[lg.P_M] * P[lg.P_G] * yb \
        - P[lg.P_M_L] * P[lg.P_G] * A
    return 0.5 * T + V


@_jit
def _foot_jacobian(P, q):
    l, th = q[2], q[3]
    s, c = math.sin(th), math.cos(th)
    d = P[lg.P_D]
    J = np.zeros((2, 4))
    J[0, 0], J[0, 2], J[0, 3] = 1.0, -c, l * s + d * c
    J[1, 1], J[1, 2], J[1, 3] = 1.0, -s, -(l * c - d * s)
    return J


@_jit
def _impact(P, q, qd, J):
    """`lagrangian.impact`: (q'+, lambda)."""
    D = _mass_matrix(P, q)
    DinvJt = np.linalg.solve(D, np.ascontiguousarray(J.T))
    lam = np.linalg.solve(J @ DinvJt, J @ qd)
    return qd - DinvJt @ lam, lam


@_jit
def _stance_q(P, xf, yf, l, th, ld, thd):
    s, c = math.sin(th), math.cos(th)
    d = P[lg.P_D]
    q = np.array([xf + l * c - d * s, yf + l * s + d * c, l, th])
    qd = np.array([c * ld + (-l * s - d * c) * thd, s * ld + (l * c - d * s) * thd, ld, thd])
    return q, qd


# --- the right-hand sides and event functions ---------------------------------------

@_jit
def _rhs(kind, P, c, t, y, out):
    if kind == FLIGHT:
        l, ld, ldd = _leg(c, t)
        a0, a1, a2 = _flight_accel(P, y[0], y[1], l, y[2], y[3], y[4], ld, y[5], ldd, _tau(c, t))
        out[0], out[1], out[2], out[3], out[4], out[5] = y[3], y[4], y[5], a0, a1, a2
    elif kind == STANCE:
        ldd, thdd, _, _ = _stance_accel(P, y[0], y[1], y[2], y[3])
        out[0], out[1], out[2], out[3] = y[2], y[3], ldd, thdd
    else:
        xdd, ldd, thdd, Rx, _ = _slide_accel(P, y[0], y[1], y[2], y[3], c[C_MU] * c[C_SIGN])
        out[0], out[1], out[2], out[3] = y[2], y[3], ldd, thdd
        out[4], out[5], out[6] = y[5], xdd, Rx * y[5]


@_jit
def _n_events(kind):
    return 3 if kind == FLIGHT else 5


@_jit
def _ground_force(kind, P, c, y):
    """(R_x, R_y) of a stance kind at y."""
    if kind == STANCE:
        _, _, Rx, Ry = _stance_accel(P, y[0], y[1], y[2], y[3])
        return Rx, Ry
    _, _, _, Rx, Ry = _slide_accel(P, y[0], y[1], y[2], y[3], c[C_MU] * c[C_SIGN])
    return Rx, Ry


@_jit
def _event(kind, P, c, k, t, y):
    """Event k.  Flight: the foot reaching the ground (down), theta reaching 0 or pi (the
    leg falling).  Stance: l reaching L_to (up), R_y reaching 0 (down), theta reaching 0
    or pi, and a stick-slip switch (down): sticking, mu R_y - |R_x| (never with mu = inf);
    sliding, the foot's speed reaching 0."""
    if kind == FLIGHT:
        if k == 0:
            l, _, _ = _leg(c, t)
            return _foot_y(P, y[1], l, y[2]) - c[C_GROUND]
        if k == 1:
            return y[2]
        return math.pi - y[2]
    if k == 0:
        return y[0] - P[lg.P_L_TO]
    if k == 1:
        return _ground_force(kind, P, c, y)[1]
    if k == 2:
        return y[1]
    if k == 3:
        return math.pi - y[1]
    if kind == SLIDE:
        return c[C_SIGN] * y[5]
    if math.isinf(c[C_MU]):
        return 1.0
    Rx, Ry = _ground_force(kind, P, c, y)
    return c[C_MU] * Ry - abs(Rx)


@_jit
def _event_direction(kind, k):
    return 1.0 if (kind != FLIGHT and k == 0) else -1.0


@_jit
def _landing_impulse(P, mu, q, qd):
    """`friction.landing_impulse`: (q'+, P_x, P_y, the foot's horizontal speed after, ok)."""
    J = _foot_jacobian(P, q)
    qd_plus, lam = _impact(P, q, qd, J)
    Px, Py = -lam[0], -lam[1]
    if Py <= 0 or abs(Px) <= mu * Py:
        return qd_plus, Px, Py, 0.0, True
    D = _mass_matrix(P, q)
    DinvJt = np.linalg.solve(D, np.ascontiguousarray(J.T))
    G = J @ DinvJt
    w = J @ qd
    Px, Py, ok = _cone_impulse(G[0, 0], G[0, 1], G[1, 1], w[0], w[1], mu)
    qd_plus = qd + DinvJt @ np.array([Px, Py])
    return qd_plus, Px, Py, (J @ qd_plus)[0], ok
