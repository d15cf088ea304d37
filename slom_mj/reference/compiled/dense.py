"""DOP853's dense output as scipy.integrate.solve_ivp makes it, compiled: the interpolant's
coefficients and its evaluation, scipy's brentq on it for an event's root, and scipy's
OdeSolution and np.linspace for sampling it."""
from __future__ import annotations

import numpy as np

from .dop853_tables import _A_EXTRA, _C_EXTRA, _D, _EPS, _NF, _NS, _NX
from .hopper import _event, _jit, _rhs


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
