"""DOP853 as scipy.integrate.solve_ivp runs it, compiled: the same initial step, error
norm, step-size control and event rule.  The tables (read from scipy) are in
`dop853_tables.py`; the dense output, brentq on it, and the sampling of the solution in
`dense.py`."""
from __future__ import annotations

import math

import numpy as np

from .dense import _brentq, _dense_coefficients, _dense_eval
from .dop853_tables import (_A, _B, _C, _E3, _E5, _ERR_EXP, _MAX_FACTOR, _MIN_FACTOR, _NF, _NS, _NX,
                            _SAFETY)
from .hopper import C_NATURAL, FLIGHT, _event, _event_direction, _jit, _n_events, _rhs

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
    skip0 = kind != FLIGHT and c[C_NATURAL] != 0.0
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
