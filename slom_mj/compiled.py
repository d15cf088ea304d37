"""The reference stride, compiled: the same stride as `reference.ScipyReferenceEngine`,
in numba, about sixty times faster.

It is a port, not a new method.  The integrator is scipy's DOP853 step for step: the same
Butcher coefficients (read from scipy), the same initial step (`select_initial_step`), the
same error norm and step-size control, the same dense output, solve_ivp's event rule (a
sign change in the event's direction between two steps, the earliest root terminates) and
scipy's brentq on the dense output with xtol = rtol = 4 eps.  The equations of motion are
the very functions the scipy path calls (`lagrangian.flight_accel_core`,
`stance_accel_core`), compiled.  So the two paths take the same steps and agree to
rounding; `tests/test_compiled.py` holds them together to 1e-12 over random states, every
torque profile and every failure kind.

`stride_core` returns plain arrays; `reference.ReferenceEngine` turns them into a
`StrideResult`.  numba caches the machine code on disk (`cache=True`): the first call in a
fresh environment compiles for about a minute, later processes load it in about a second.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit
from scipy.integrate._ivp import dop853_coefficients as _dop

from . import lagrangian as lg

_jit = njit(cache=True, nogil=True, error_model="numpy")

_flight_accel = _jit(lg.flight_accel_core)
_stance_accel = _jit(lg.stance_accel_core)

# DOP853 (scipy.integrate.DOP853's tables)
_NS = _dop.N_STAGES                    # 12
_A = np.ascontiguousarray(_dop.A[:_NS, :_NS])
_B = np.ascontiguousarray(_dop.B)
_C = np.ascontiguousarray(_dop.C[:_NS])
_E3 = np.ascontiguousarray(_dop.E3)
_E5 = np.ascontiguousarray(_dop.E5)
_D = np.ascontiguousarray(_dop.D)
_A_EXTRA = np.ascontiguousarray(_dop.A[_NS + 1:])
_C_EXTRA = np.ascontiguousarray(_dop.C[_NS + 1:])
_NX = _dop.N_STAGES_EXTENDED           # 16
_NF = _dop.INTERPOLATOR_POWER          # 7
_SAFETY, _MIN_FACTOR, _MAX_FACTOR = 0.9, 0.2, 10.0
_ERR_EXP = -1.0 / 8.0                  # -1 / (error estimator order 7 + 1)
_EPS = np.finfo(float).eps

# problem kinds
FLIGHT, STANCE = 0, 1
# phase configuration vector (one float array per integration)
(C_LEG_MODE, C_L, C_DS, C_T2, C_T2START, C_TAU_MODE, C_TAU, C_PROFILE, C_GROUND,
 C_NATURAL, C_TAU_CONST) = range(11)
_NC = 11
# positions of the stride schedule after lagrangian.packed's entries in `params_vector`
P_PHASE1, P_T_A, P_T_A_MAX = 12, 13, 14
PROFILES = ("step", "quadratic", "square", "triangle")

# outcome codes (the order of STATUS) and trajectory phase labels (the order of LABELS)
STATUS = ("ok", "takeoff_into_ground", "no_flight", "fell", "foot_hit_ground",
          "step_too_high", "no_landing", "landing_bounce", "stance_timeout", "foot_lifted")
LABELS = ("flight1", "flight2", "flight3", "stance")
# the info vector stride_core returns (nan: not reached)
(I_T_END, I_E_TO_B, I_E_TO_A, I_E_LD_B, I_E_LD_A, I_T1, I_T2, I_T3, I_TST, I_TD_X, I_TD_Y,
 I_WR_PEAK, I_FRICTION, I_FOOT_H, I_NEXT, I_LAND_Q, I_LAND_QD, I_STANCE_END, I_DETAIL,
 I_DETAIL_VALUE, I_STATUS) = (0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 20, 24, 28, 32,
                              33, 34)
N_INFO = 35
# detail codes: what the reason's parenthesis says
(D_NONE, D_FOOT_VY, D_VYB, D_TUMBLED, D_FLIGHT_PHASE, D_FOOT_H, D_IMPULSE) = range(7)
_FLIGHT_T_MAX = 10.0
_STANCE_T_MAX = 5.0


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
        return 2.0 * s * s - 4.0 * s ** 3 / 3.0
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
    else:
        ldd, thdd, _, _ = _stance_accel(P, y[0], y[1], y[2], y[3])
        out[0], out[1], out[2], out[3] = y[2], y[3], ldd, thdd


@_jit
def _n_events(kind):
    return 3 if kind == FLIGHT else 4


@_jit
def _event(kind, P, c, k, t, y):
    """Event k.  Flight: the foot reaching the ground (down), theta reaching 0 or pi (the
    leg falling).  Stance: l reaching L_to (up), R_y reaching 0 (down), theta reaching 0
    or pi."""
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
        return _stance_accel(P, y[0], y[1], y[2], y[3])[3]
    if k == 2:
        return y[1]
    return math.pi - y[1]


@_jit
def _event_direction(kind, k):
    return 1.0 if (kind == STANCE and k == 0) else -1.0


# --- DOP853 as scipy.integrate.solve_ivp runs it ------------------------------------

@_jit
def _rms(x):
    return math.sqrt(np.dot(x, x)) / x.size ** 0.5


@_jit
def _initial_step(kind, P, c, t0, y0, t_bound, f0, direction, rtol, atol):
    """scipy.integrate._ivp.common.select_initial_step (max_step = inf)."""
    interval_length = abs(t_bound - t0)
    if interval_length == 0.0:
        return 0.0
    scale = atol + np.abs(y0) * rtol
    d0 = _rms(y0 / scale)
    d1 = _rms(f0 / scale)
    if d0 < 1e-5 or d1 < 1e-5:
        h0 = 1e-6
    else:
        h0 = 0.01 * d0 / d1
    h0 = min(h0, interval_length)
    y1 = y0 + h0 * direction * f0
    f1 = np.empty_like(y0)
    _rhs(kind, P, c, t0 + h0 * direction, y1, f1)
    d2 = _rms((f1 - f0) / scale) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)
    return min(100 * h0, h1, interval_length)


@_jit
def _dense_coefficients(kind, P, c, t_old, h, y_old, y_new, f_new, K):
    """DOP853._dense_output_impl: the three extra stages, then F (7, n)."""
    n = y_old.size
    ytmp, dy = np.empty(n), np.empty(n)
    for s in range(_NS + 1, _NX):
        np.dot(K[:s].T, _A_EXTRA[s - _NS - 1, :s], dy)
        for i in range(n):
            ytmp[i] = y_old[i] + dy[i] * h
        _rhs(kind, P, c, t_old + _C_EXTRA[s - _NS - 1] * h, ytmp, K[s])
    F = np.empty((_NF, n))
    f_old = K[0]
    delta_y = y_new - y_old
    F[0] = delta_y
    F[1] = h * f_old - delta_y
    F[2] = 2 * delta_y - h * (f_new + f_old)
    DK = np.empty((4, n))
    np.dot(_D, K, DK)
    F[3:] = h * DK
    return F


@_jit
def _dense_eval(t_old, h, y_old, F, t):
    x = (t - t_old) / h
    y = np.empty(y_old.size)
    for k in range(y_old.size):
        v = 0.0
        for i in range(_NF):
            v += F[_NF - 1 - i, k]
            if i % 2 == 0:
                v *= x
            else:
                v *= 1 - x
        y[k] = v + y_old[k]
    return y


@_jit
def _event_on_dense(kind, P, c, k, t_old, h, y_old, F, t):
    return _event(kind, P, c, k, t, _dense_eval(t_old, h, y_old, F, t))


@_jit
def _brentq(kind, P, c, k, t_old, h, y_old, F, xa, xb):
    """scipy.optimize.brentq (its C code) on event k of the dense output, xtol = rtol = 4 eps."""
    xtol = rtol = 4 * _EPS
    xpre, xcur = xa, xb
    xblk, fblk, spre, scur = 0.0, 0.0, 0.0, 0.0
    fpre = _event_on_dense(kind, P, c, k, t_old, h, y_old, F, xpre)
    fcur = _event_on_dense(kind, P, c, k, t_old, h, y_old, F, xcur)
    if fpre == 0:
        return xpre
    if fcur == 0:
        return xcur
    for _ in range(100):
        if fpre != 0 and fcur != 0 and (np.signbit(fpre) != np.signbit(fcur)):
            xblk, fblk = xpre, fpre
            spre = scur = xcur - xpre
        if abs(fblk) < abs(fcur):
            xpre, xcur, xblk = xcur, xblk, xcur
            fpre, fcur, fblk = fcur, fblk, fcur
        delta = (xtol + rtol * abs(xcur)) / 2
        sbis = (xblk - xcur) / 2
        if fcur == 0 or abs(sbis) < delta:
            return xcur
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2 * abs(stry) < min(abs(spre), 3 * abs(sbis) - delta):
                spre, scur = scur, stry
            else:
                spre, scur = sbis, sbis
        else:
            spre, scur = sbis, sbis
        xpre, fpre = xcur, fcur
        if abs(scur) > delta:
            xcur += scur
        else:
            xcur += delta if sbis > 0 else -delta
        fcur = _event_on_dense(kind, P, c, k, t_old, h, y_old, F, xcur)
    return xcur


@_jit
def _solve(kind, P, c, t0, t_bound, y0, rtol, atol, dense):
    """solve_ivp(method="DOP853", events=<all terminal>, dense_output=dense).

    Returns (status, t, y, event, seg_t, seg_h, seg_y, seg_F, nseg): status 0 (reached
    t_bound), 1 (an event ended it; `event` is its index) or -1 (the step became too
    small); t, y where it ended; the dense output's segments when `dense` (always the last
    one, so an event root can be interpolated)."""
    n = y0.size
    direction = 1.0 if t_bound >= t0 else -1.0
    t = t0
    y = y0.copy()
    f = np.empty(n)
    _rhs(kind, P, c, t, y, f)
    h_abs = _initial_step(kind, P, c, t, y, t_bound, f, direction, rtol, atol)
    K = np.empty((_NX, n))
    ytmp, dy, acc, e5, e3 = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    ne = _n_events(kind)
    skip0 = kind == STANCE and c[C_NATURAL] != 0.0
    g = np.empty(ne)
    for k in range(ne):
        g[k] = _event(kind, P, c, k, t, y)
    cap = 32
    seg_t = np.empty(cap)
    seg_h = np.empty(cap)
    seg_y = np.empty((cap, n))
    seg_F = np.empty((cap, _NF, n))
    nseg = 0
    status = -2
    event = -1
    while status == -2:
        if t == t_bound:
            break
        # --- RungeKutta._step_impl
        min_step = 10 * abs(np.nextafter(t, direction * np.inf) - t)
        if h_abs < min_step:
            h_abs = min_step
        accepted = False
        rejected = False
        failed = False
        y_new = y
        f_new = f
        t_new = t
        h = 0.0
        while not accepted:
            if h_abs < min_step:
                failed = True
                break
            h = h_abs * direction
            t_new = t + h
            if direction * (t_new - t_bound) > 0:
                t_new = t_bound
            h = t_new - t
            h_abs = abs(h)
            # rk_step.  The error estimate is a small difference of large sums, so the
            # sums' rounding steers the step size: every sum scipy makes with np.dot is
            # made here with np.dot too (numba calls the same OpenBLAS kernels), and every
            # elementwise operation in scipy's order, so both paths take the same steps
            K[0] = f
            for s in range(1, _NS):
                np.dot(K[:s].T, _A[s, :s], dy)
                for i in range(n):
                    ytmp[i] = y[i] + dy[i] * h
                _rhs(kind, P, c, t + _C[s] * h, ytmp, K[s])
            np.dot(K[:_NS].T, _B, acc)
            y_new = np.empty(n)
            for i in range(n):
                y_new[i] = y[i] + h * acc[i]
            f_new = np.empty(n)
            _rhs(kind, P, c, t + h, y_new, f_new)
            K[_NS] = f_new
            Ks = K[:_NS + 1].T
            np.dot(Ks, _E5, e5)
            np.dot(Ks, _E3, e3)
            for i in range(n):
                scale = atol + max(abs(y[i]), abs(y_new[i])) * rtol
                e5[i] /= scale
                e3[i] /= scale
            n5 = math.sqrt(np.dot(e5, e5)) ** 2      # np.linalg.norm(err) ** 2
            n3 = math.sqrt(np.dot(e3, e3)) ** 2
            if n5 == 0 and n3 == 0:
                error_norm = 0.0
            else:
                error_norm = abs(h) * n5 / math.sqrt((n5 + 0.01 * n3) * n)
            if error_norm < 1:
                if error_norm == 0:
                    factor = _MAX_FACTOR
                else:
                    factor = min(_MAX_FACTOR, _SAFETY * error_norm ** _ERR_EXP)
                if rejected:
                    factor = min(1.0, factor)
                h_abs *= factor
                accepted = True
            else:
                h_abs *= max(_MIN_FACTOR, _SAFETY * error_norm ** _ERR_EXP)
                rejected = True
        if failed:
            status = -1
            break
        t_old, y_old = t, y
        t, y, f = t_new, y_new, f_new
        if direction * (t - t_bound) >= 0:
            status = 0
        # --- solve_ivp's loop: dense output and events
        have_F = False
        F = np.empty((_NF, n))
        if dense:
            F = _dense_coefficients(kind, P, c, t_old, h, y_old, y, f, K)
            have_F = True
        g_new = np.empty(ne)
        for k in range(ne):
            g_new[k] = _event(kind, P, c, k, t, y)
        first_root = np.inf
        first_k = -1
        for k in range(ne):
            if k == 0 and skip0:
                continue
            if _event_direction(kind, k) > 0:
                active = g[k] <= 0 and g_new[k] >= 0
            else:
                active = g[k] >= 0 and g_new[k] <= 0
            if active:
                if not have_F:
                    F = _dense_coefficients(kind, P, c, t_old, h, y_old, y, f, K)
                    have_F = True
                root = _brentq(kind, P, c, k, t_old, h, y_old, F, t_old, t)
                if root < first_root:
                    first_root, first_k = root, k
        if have_F:
            if nseg == cap:
                cap *= 2
                seg_t = np.concatenate((seg_t, np.empty(cap - nseg)))
                seg_h = np.concatenate((seg_h, np.empty(cap - nseg)))
                seg_y = np.concatenate((seg_y, np.empty((cap - nseg, n))))
                seg_F = np.concatenate((seg_F, np.empty((cap - nseg, _NF, n))))
            seg_t[nseg] = t_old
            seg_h[nseg] = h
            seg_y[nseg] = y_old
            seg_F[nseg] = F
            nseg += 1
        if first_k >= 0:
            status = 1
            event = first_k
            t = first_root
            y = _dense_eval(t_old, h, y_old, F, t)
        g = g_new
    if status == -2:
        status = 0
    return status, t, y, event, seg_t, seg_h, seg_y, seg_F, nseg


@_jit
def _sol(seg_t, seg_h, seg_y, seg_F, nseg, t_end, t):
    """scipy's OdeSolution at t: the segment whose (t_old, t_new] holds t (the lower one
    at a boundary); its breakpoints are the steps' starts and the end time."""
    ind = nseg
    for i in range(1, nseg):
        if seg_t[i] >= t:
            ind = i
            break
    seg = min(max(ind - 1, 0), nseg - 1)
    return _dense_eval(seg_t[seg], seg_h[seg], seg_y[seg], seg_F[seg], t)


@_jit
def _linspace(start, stop, num):
    """np.linspace(start, stop, num) as numpy computes it (i * step + start, the end exact)."""
    div = num - 1
    delta = stop - start
    step = delta / div
    out = np.empty(num)
    for i in range(num):
        out[i] = (i / div) * delta + start if step == 0 else i * step + start
    out[num - 1] = stop
    return out


@_jit
def _samples(t0, t1):
    return _linspace(t0, t1, max(2, int((t1 - t0) / 1e-3) + 1))


@_jit
def _flight_rows(P, c, t0, t1, seg, label, w_mode, w_r0, tau, T2, t2):
    """Trajectory rows [t, q (4), qd (4), label, w_r] of one flight integration."""
    seg_t, seg_h, seg_y, seg_F, nseg = seg
    ts = _samples(t0, t1)
    out = np.empty((ts.size, 11))
    profile = int(c[C_PROFILE])
    for i in range(ts.size):
        y = _sol(seg_t, seg_h, seg_y, seg_F, nseg, t1, ts[i])
        l, ld, _ = _leg(c, ts[i])
        out[i, 0] = ts[i]
        out[i, 1], out[i, 2], out[i, 3], out[i, 4] = y[0], y[1], l, y[2]
        out[i, 5], out[i, 6], out[i, 7], out[i, 8] = y[3], y[4], ld, y[5]
        out[i, 9] = label
        out[i, 10] = w_r0 if w_mode == 0 else _rotor_speed(P, profile, w_r0, tau, T2, ts[i] - t2)
    return out


@_jit
def _stance_rows(P, t0, t1, seg, xf, yf, w_r):
    seg_t, seg_h, seg_y, seg_F, nseg = seg
    ts = _samples(t0, t1)
    out = np.empty((ts.size, 11))
    for i in range(ts.size):
        r = _sol(seg_t, seg_h, seg_y, seg_F, nseg, t1, ts[i])
        q, qd = _stance_q(P, xf, yf, r[0], r[1], r[2], r[3])
        out[i, 0] = ts[i]
        out[i, 1:5] = q
        out[i, 5:9] = qd
        out[i, 9] = 3.0
        out[i, 10] = w_r
    return out


@_jit
def _stance_friction(P, seg, t0, t1):
    """The largest |R_x / R_y| over the stance, at 201 points of the dense solution (nan
    if the ground never pushes)."""
    seg_t, seg_h, seg_y, seg_F, nseg = seg
    ts = _linspace(t0, t1, 201)
    best = np.nan
    for i in range(ts.size):
        r = _sol(seg_t, seg_h, seg_y, seg_F, nseg, t1, ts[i])
        _, _, Rx, Ry = _stance_accel(P, r[0], r[1], r[2], r[3])
        if Ry > 0:
            ratio = abs(Rx / Ry)
            if not math.isnan(ratio) and (math.isnan(best) or ratio > best):
                best = ratio
    return best


def params_vector(p) -> np.ndarray:
    """The float vector stride_core reads: `lagrangian.packed(p)` and the schedule."""
    return np.array(lg.packed(p) + (p.phase1_fraction, p.T_a, p.T_a_max_fraction), dtype=float)


@_jit
def _config():
    return np.zeros(_NC)


@_jit
def _append(rows, nrows, block):
    while nrows + block.shape[0] > rows.shape[0]:
        rows = np.concatenate((rows, np.empty((rows.shape[0] + 64, 11))))
    rows[nrows:nrows + block.shape[0]] = block
    return rows, nrows + block.shape[0]


@_jit
def _finish(info, status, t, detail, value):
    info[I_STATUS] = status
    info[I_T_END] = t
    info[I_DETAIL] = detail
    info[I_DETAIL_VALUE] = value
    return info


@_jit
def stride_core(P, profile, natural, rtol, atol, theta, ldot, thetadot, w_r0, xf0, yg0, ds,
                tau, H, traj):
    """One stride from the standard position.  Returns (info, rows): `info` (N_INFO,) as
    laid out by the I_* constants, `rows` the trajectory (empty unless `traj`)."""
    info = np.full(N_INFO, np.nan)
    rows = np.empty((64 if traj else 0, 11))
    nrows = 0
    L_to = P[lg.P_L_TO]
    L_d = L_to - ds
    # standard position and take-off impact (leg-length constraint only)
    q, qd = _stance_q(P, xf0, yg0, L_to, theta, ldot, thetadot)
    info[I_E_TO_B] = _energy(P, q, qd)
    Jleg = np.zeros((1, 4))
    Jleg[0, 2] = 1.0
    qd, _ = _impact(P, q, qd, Jleg)
    info[I_E_TO_A] = _energy(P, q, qd)
    foot_vy = (_foot_jacobian(P, q) @ qd)[1]
    if foot_vy < -1e-12:
        return _finish(info, 1, 0.0, D_FOOT_VY, foot_vy), rows[:nrows]
    if qd[1] <= 0:
        return _finish(info, 2, 0.0, D_VYB, qd[1]), rows[:nrows]
    T_est = 2.0 * qd[1] / P[lg.P_G]
    T1 = P[P_PHASE1] * T_est
    T2 = min(P[P_T_A], P[P_T_A_MAX] * T_est)
    # flight phase 1: leg at L_to
    y = np.array([q[0], q[1], q[3], qd[0], qd[1], qd[3]])
    c = _config()
    c[C_L] = L_to
    c[C_GROUND] = yg0 - 1e-9
    st, t, yy, ev, s_t, s_h, s_y, s_F, ns = _solve(FLIGHT, P, c, 0.0, T1, y, rtol, atol, traj)
    if traj:
        rows, nrows = _append(rows, nrows, _flight_rows(
            P, c, 0.0, t, (s_t, s_h, s_y, s_F, ns), 0.0, 0, w_r0, tau, T2, T1))
    if st == 1 and ev > 0:
        return _finish(info, 3, t, D_TUMBLED, 1.0), rows[:nrows]
    if st == 1:
        return _finish(info, 4, t, D_FLIGHT_PHASE, 1.0), rows[:nrows]
    info[I_T1] = T1
    y = yy
    # flight phase 2: the quintic and the torque, split at the profile's breakpoints
    t2 = T1
    if tau == 0.0 or profile < 2:
        cuts = np.array([t2, t2 + T2])
    elif profile == 2:
        cuts = np.array([t2, t2 + 0.5 * T2, t2 + T2])
    else:
        cuts = np.array([t2, t2 + 0.25 * T2, t2 + 0.75 * T2, t2 + T2])
    for i in range(cuts.size - 1):
        a, b = cuts[i], cuts[i + 1]
        c = _config()
        c[C_LEG_MODE] = 1.0
        c[C_L], c[C_DS], c[C_T2], c[C_T2START] = L_to, ds, T2, t2
        c[C_TAU], c[C_PROFILE], c[C_GROUND] = tau, profile, yg0 - 1e-9
        if profile == 2:
            c[C_TAU_MODE] = 2.0
            c[C_TAU_CONST] = tau * _torque_shape(profile, (0.5 * (a + b) - t2) / T2)
        else:
            c[C_TAU_MODE] = 1.0
        st, t, yy, ev, s_t, s_h, s_y, s_F, ns = _solve(FLIGHT, P, c, a, b, y, rtol, atol, traj)
        if traj:
            rows, nrows = _append(rows, nrows, _flight_rows(
                P, c, a, t, (s_t, s_h, s_y, s_F, ns), 1.0, 1, w_r0, tau, T2, t2))
        if st == 1 and ev > 0:
            return _finish(info, 3, t, D_TUMBLED, 2.0), rows[:nrows]
        if st == 1:
            return _finish(info, 4, t, D_FLIGHT_PHASE, 2.0), rows[:nrows]
        y = yy
    info[I_T2] = T2
    w_r = _rotor_speed(P, profile, w_r0, tau, T2, T2)
    peak = 0.0
    for k in range(101):
        peak = max(peak, abs(_rotor_speed(P, profile, w_r0, tau, T2, k * T2 / 100.0)))
    info[I_WR_PEAK] = peak
    t3 = t2 + T2
    foot_h = _foot_y(P, y[1], L_d, y[2]) - H
    info[I_FOOT_H] = foot_h
    if foot_h <= 0:
        info[I_WR_PEAK] = np.nan   # not reported with this failure
        return _finish(info, 5, t3, D_FOOT_H, foot_h), rows[:nrows]
    return land_and_stance(P, natural, rtol, atol, y, t3, L_d, H, w_r, info, rows, nrows, traj)


@_jit
def land_and_stance(P, natural, rtol, atol, y, t3, L_d, H, w_r, info, rows, nrows, traj):
    """Flight phase 3 (latched at L_d) from flight state y at time t3, the landing impact,
    and the stance; fills `info` as `stride_core` does."""
    c = _config()
    c[C_L] = L_d
    c[C_GROUND] = H
    st, t, yy, ev, s_t, s_h, s_y, s_F, ns = _solve(FLIGHT, P, c, t3, t3 + _FLIGHT_T_MAX, y,
                                                   rtol, atol, traj)
    if traj:
        rows, nrows = _append(rows, nrows, _flight_rows(
            P, c, t3, t, (s_t, s_h, s_y, s_F, ns), 2.0, 0, w_r, 0.0, 1.0, 0.0))
    if st == 1 and ev > 0:
        return _finish(info, 3, t, D_TUMBLED, 3.0), rows[:nrows]
    if st != 1:
        return _finish(info, 6, t, D_NONE, 0.0), rows[:nrows]
    t_td = t
    info[I_T3] = t_td - t3
    q = np.array([yy[0], yy[1], L_d, yy[2]])
    qd = np.array([yy[3], yy[4], 0.0, yy[5]])
    info[I_E_LD_B] = _energy(P, q, qd)
    info[I_LAND_Q:I_LAND_Q + 4] = q
    info[I_LAND_QD:I_LAND_QD + 4] = qd
    xf = q[0] - q[2] * math.cos(q[3]) + P[lg.P_D] * math.sin(q[3])
    yf = _foot_y(P, q[1], q[2], q[3])
    # landing impact: foot-position constraint only (the latch is released)
    qd, lam = _impact(P, q, qd, _foot_jacobian(P, q))
    info[I_E_LD_A] = _energy(P, q, qd)
    if -lam[1] <= 0:
        return _finish(info, 7, t_td, D_IMPULSE, -lam[1]), rows[:nrows]
    # stance: (l, theta) with the foot fixed
    r0 = np.array([q[2], q[3], qd[2], qd[3]])
    c = _config()
    c[C_NATURAL] = 1.0 if natural else 0.0
    st, t, r, ev, s_t, s_h, s_y, s_F, ns = _solve(STANCE, P, c, t_td, t_td + _STANCE_T_MAX, r0,
                                                  rtol, atol, True)
    seg = (s_t, s_h, s_y, s_F, ns)
    info[I_FRICTION] = _stance_friction(P, seg, t_td, t)
    if traj:
        rows, nrows = _append(rows, nrows, _stance_rows(P, t_td, t, seg, xf, yf, w_r))
    info[I_TD_X], info[I_TD_Y] = xf, yf
    if st != 1:
        return _finish(info, 8, t, D_NONE, 0.0), rows[:nrows]
    info[I_TST] = t - t_td
    if ev != 0:
        info[I_STANCE_END:I_STANCE_END + 4] = r
        return _finish(info, 9 if ev == 1 else 3, t, D_NONE, 0.0), rows[:nrows]
    info[I_NEXT:I_NEXT + 6] = np.array([r[1], r[2], r[3], w_r, xf, yf])
    return _finish(info, 0, t, D_NONE, 0.0), rows[:nrows]


@_jit
def drop_core(P, natural, rtol, atol, q, qd, H, traj):
    """The in-place drop: flight from (q, q') latched at l = q[2], landing and stance."""
    info = np.full(N_INFO, np.nan)
    rows = np.empty((64 if traj else 0, 11))
    y = np.array([q[0], q[1], q[3], qd[0], qd[1], qd[3]])
    return land_and_stance(P, natural, rtol, atol, y, 0.0, q[2], H, 0.0, info, rows, 0, traj)
