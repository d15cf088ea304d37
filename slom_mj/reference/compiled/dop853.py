"""DOP853 as scipy.integrate.solve_ivp runs it, compiled: the same tables (read from
scipy), initial step, error norm, step-size control, dense output, event rule and brentq,
and scipy's OdeSolution and np.linspace for sampling it."""
from __future__ import annotations

import math

import numpy as np
from scipy.integrate._ivp import dop853_coefficients as _dop

from .hopper import C_NATURAL, STANCE, _event, _event_direction, _jit, _n_events, _rhs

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
# steps (accepted and rejected) one integration may take: a stride's phases take tens to
# hundreds; a problem that needs more makes no progress (a state or a parameter far outside
# the hopper's range), and ends with status -1 rather than running on
MAX_STEPS = 100_000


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
    t_bound), 1 (an event ended it; `event` is its index) or -1 (no progress: the step
    became too small, the state or the step size stopped being a number, or MAX_STEPS
    steps were taken); t, y where it ended; the dense output's segments when `dense` (always the last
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
    steps = 0
    while status == -2:
        if t == t_bound:
            break
        # --- RungeKutta._step_impl
        min_step = 10 * abs(np.nextafter(t, direction * np.inf) - t)
        if not h_abs >= min_step:      # (a step size that is not a number too)
            h_abs = min_step
        accepted = False
        rejected = False
        failed = False
        y_new = y
        f_new = f
        t_new = t
        h = 0.0
        while not accepted:
            steps += 1
            if not h_abs >= min_step or steps > MAX_STEPS or not math.isfinite(t):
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
                # max(_MIN_FACTOR, ...) as Python takes it: an error that is not a number
                # shrinks the step by _MIN_FACTOR (until it is too small), never to nan
                shrink = _SAFETY * error_norm ** _ERR_EXP
                h_abs *= shrink if shrink > _MIN_FACTOR else _MIN_FACTOR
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
