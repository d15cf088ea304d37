"""Brent's root finder, as scipy.optimize.brentq runs it (its steps, rtol = 4 eps and 100
iterations at most), in plain Python floats: phase2.c's `brent` makes the same operations in
the same order, so the touchdown prediction and the stance's take-off give the same bits on
the native and the Python paths (and the same as brentq's)."""
from __future__ import annotations

import sys

RTOL, MAXITER = 4 * sys.float_info.epsilon, 100


def brent(f, a: float, b: float, xtol: float) -> float:
    """A root of f on [a, b] (f(a) and f(b) of opposite signs), to xtol + RTOL |x|."""
    xpre, xcur, xblk, fblk, spre, scur = a, b, 0.0, 0.0, 0.0, 0.0
    fpre, fcur = f(xpre), f(xcur)
    if fpre == 0.0:
        return xpre
    if fcur == 0.0:
        return xcur
    for _ in range(MAXITER):
        if fpre != 0.0 and fcur != 0.0 and ((fpre < 0.0) != (fcur < 0.0)):
            xblk, fblk = xpre, fpre
            spre = scur = xcur - xpre
        if abs(fblk) < abs(fcur):
            xpre, xcur, xblk = xcur, xblk, xcur
            fpre, fcur, fblk = fcur, fblk, fcur
        delta = (xtol + RTOL * abs(xcur)) / 2.0
        sbis = (xblk - xcur) / 2.0
        if fcur == 0.0 or abs(sbis) < delta:
            return xcur
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:
                stry = -fcur * (xcur - xpre) / (fcur - fpre)                       # secant
            else:
                dpre = (fpre - fcur) / (xpre - xcur)                               # inverse quadratic
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            lim = 3.0 * abs(sbis) - delta
            if 2.0 * abs(stry) < (lim if lim < abs(spre) else abs(spre)):
                spre, scur = scur, stry
            else:
                spre = scur = sbis
        else:
            spre = scur = sbis
        xpre, fpre = xcur, fcur
        xcur += scur if abs(scur) > delta else (delta if sbis > 0.0 else -delta)
        fcur = f(xcur)
    return xcur
