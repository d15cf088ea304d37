"""Pseudo-arclength continuation of the fixed points of a map, with its special points.

A `Problem` is a map P(x; lam) of R^n with one parameter lam.  `follow` traces the branch
F(x, lam) = x - P(x; lam) = 0 through an interval of lam: a tangent predictor, then a
Newton corrector on the hyperplane orthogonal to the tangent, so the branch is followed
around folds (where lam turns back) rather than stopping at them.  All Jacobians are
central differences with the problem's bands.

Along the branch it watches test functions of A = dP/dx (and b = dP/du, the control
input's column, where the problem has one) and refines every sign change by bisection
along the arclength:

* det(A - I): an eigenvalue crosses +1 -- a fold where lam turns, a branch point where not;
* det(A + I): an eigenvalue crosses -1 (period doubling);
* det(A): an eigenvalue crosses 0;
* prod_{i<j} (lambda_i lambda_j - 1): a complex pair crosses the unit circle (Neimark-Sacker;
  a sign change with a real pair instead is a neutral saddle, and is not reported);
* det([b, A b, A^2 b, ...]): the control input loses controllability (one input).

Work is in scaled coordinates: x in its own units, lam as a fraction of the interval, so
the arclength weighs a change of the state and of the parameter alike.
"""
from __future__ import annotations

import math

import numpy as np

from .points import CROSSING, TESTS, Branch, BranchError, Point, Problem, SpecialPoint

class _Tracer:
    """The numerics of one branch over [lo, hi]."""

    def __init__(self, problem: Problem, lo: float, hi: float, progress=None):
        self.p, self.lo, self.hi = problem, lo, hi
        self.width = hi - lo
        self.progress = progress          # progress(percent of [lo, hi] covered), or None
        self.seen: tuple[float, float] | None = None

    def covered(self, lam: float) -> None:
        """Count lam into the span the branch has covered, and tell `progress` its share."""
        a, b = self.seen or (lam, lam)
        a, b = min(a, lam), max(b, lam)
        self.seen = (a, b)
        if self.progress is not None:
            self.progress(round(100 * (b - a) / self.width))

    # --- scaled coordinates: y = [x, (lam - lo) / width] ------------------------------
    def lam_of(self, y) -> float:
        return self.lo + float(y[-1]) * self.width

    def y_of(self, x, lam) -> np.ndarray:
        return np.append(np.asarray(x, dtype=float), (lam - self.lo) / self.width)

    def P(self, x, lam) -> np.ndarray:
        return self.p.evaluate(x, lam)

    def F(self, y) -> np.ndarray:
        x = y[:-1]
        return x - self.P(x, self.lam_of(y))

    def jacobian(self, y):
        """(A, dP/dlam_scaled) by central differences."""
        x, lam = y[:-1], self.lam_of(y)
        n = len(x)
        A = np.zeros((n, n))
        for i in range(n):
            e = np.zeros(n)
            e[i] = self.p.dx[i]
            A[:, i] = (self.P(x + e, lam) - self.P(x - e, lam)) / (2 * e[i])
        return A, self.p.dP_dlam(x, lam) * self.width

    def tangent(self, A, Pl, previous=None) -> np.ndarray:
        n = A.shape[0]
        J = np.hstack([np.eye(n) - A, -Pl[:, None]])
        t = np.linalg.svd(J)[2][-1]
        if previous is not None and t @ previous < 0:
            t = -t
        return t / np.linalg.norm(t)

    def correct(self, y_pred, normal, target, max_iter=8):
        """Newton on [F(y); normal . y - target] = 0 from y_pred.  Returns (y, A, Pl,
        residual) at the solution, or None."""
        y = y_pred.copy()
        n = len(y) - 1
        for _ in range(max_iter):
            try:
                Fy = self.F(y)
                A, Pl = self.jacobian(y)
            except Exception:
                return None
            res = float(np.max(np.abs(Fy)))
            if res <= self.p.tol:
                return y, A, Pl, res
            G = np.append(Fy, normal @ y - target)
            J = np.vstack([np.hstack([np.eye(n) - A, -Pl[:, None]]), normal])
            try:
                dy = np.linalg.solve(J, -G)
            except np.linalg.LinAlgError:
                return None
            if not np.all(np.isfinite(dy)) or np.max(np.abs(dy)) > 0.5:
                return None
            y = y + dy
        try:
            res = float(np.max(np.abs(self.F(y))))
        except Exception:
            return None
        if res <= self.p.tol:
            A, Pl = self.jacobian(y)
            return y, A, Pl, res
        return None

    def point(self, y, A, res, s, tangent, mark=False, lam=None) -> Point:
        x, lam = y[:-1].copy(), self.lam_of(y) if lam is None else float(lam)
        return Point(x=x, lam=lam, s=s, A=A, residual=res, b=self.p.control(x, lam),
                     tangent=tangent, mark=mark)

    def at_lam(self, y_guess, lam):
        """The branch point at a given lam (natural parameter), from a guess."""
        e = np.zeros(len(y_guess))
        e[-1] = 1.0
        return self.correct(y_guess, e, (lam - self.lo) / self.width)


def follow(problem: Problem, x0, lam0: float, lo: float, hi: float, marks=(), h0: float = 0.02,
           h_min: float = 1e-5, h_max: float = 0.05, max_points: int = 2000,
           xtol: float = 1e-11, progress=None) -> Branch:
    """The branch through (x0, lam0) (x0 a guess, corrected at lam0) over lo <= lam <= hi,
    in both directions from lam0.  `marks`: values of lam to land on exactly (each a
    `Point` with mark=True, where the branch crosses it).  Steps are in scaled arclength,
    adapted between h_min and h_max; special points are bisected to `xtol` of it.
    `progress`, where given, hears the share of [lo, hi] covered (percent) at each point."""
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise BranchError(f"range {lo!r}:{hi!r}: must be two finite numbers, low < high")
    if not lo <= lam0 <= hi:
        raise BranchError(f"start {lam0!r} is outside the range [{lo!r}, {hi!r}]")
    tr = _Tracer(problem, lo, hi, progress)
    start_count = problem.evaluations
    first = tr.at_lam(tr.y_of(x0, lam0), lam0)
    if first is None:
        why = f" ({problem.last_error})" if problem.last_error else ""
        raise BranchError(f"no fixed point at the start, lam = {lam0!r}, near x = "
                          f"{np.round(np.asarray(x0, dtype=float), 6).tolist()}{why}")
    y0, A0, Pl0, res0 = first
    t0 = tr.tangent(A0, Pl0)
    sides, ends = [], []
    for direction in (-1.0, 1.0):
        t = t0 * direction * (1.0 if t0[-1] >= 0 else -1.0)
        pts, end = _trace(tr, y0, A0, Pl0, res0, t, direction, marks, h0, h_min, h_max, max_points,
                          start_lam=lam0)
        sides.append(pts)
        ends.append(end)
    back, fwd = sides
    points = [p for p in reversed(back[1:])] + fwd
    s0 = points[0].s
    for p in points:
        p.s -= s0
    special = _special_points(tr, points, xtol)
    return Branch(points=points, special=special, ends=(ends[0], ends[1]), evaluations=problem.evaluations - start_count)


def _trace(tr: _Tracer, y, A, Pl, res, t, direction, marks, h, h_min, h_max, max_points,
           start_lam=None):
    """One direction from y: (points, why it ended).  Arclength s is signed by direction."""
    lam0 = start_lam if start_lam is not None else tr.lam_of(y)
    points = [tr.point(y, A, res, 0.0, t, mark=lam0 in marks, lam=lam0)]
    s = 0.0
    while len(points) < max_points:
        y_pred = y + h * t
        lam_pred = tr.lam_of(y_pred)
        out = None
        if lam_pred < tr.lo - 1e-12 or lam_pred > tr.hi + 1e-12:
            edge = tr.lo if lam_pred < tr.lo else tr.hi
            frac = (edge - tr.lam_of(y)) / (lam_pred - tr.lam_of(y))
            got = tr.at_lam(y + frac * h * t, edge)
            if got is not None:
                ye, Ae, Ple, rese = got
                _land_marks(tr, points, y, ye, [m for m in marks if m != edge], direction)
                s += direction * float(np.linalg.norm(ye - y))
                points.append(tr.point(ye, Ae, rese, s, tr.tangent(Ae, Ple, t), mark=edge in marks, lam=edge))
                tr.covered(edge)
                return points, f"reached lam = {edge:g}"
        else:
            out = tr.correct(y_pred, t, t @ y_pred)
        if out is None:
            if h <= h_min:
                why = f": {tr.p.last_error}" if tr.p.last_error else ""
                return points, (f"lost the branch at lam = {tr.lam_of(y):.6g} (no fixed point within "
                                f"a step of {h:.2g}{why})")
            h = max(h / 2.0, h_min)
            continue
        y_new, A, Pl, res = out
        t_new = tr.tangent(A, Pl, t)
        if t_new @ t < 0.95 and h > h_min:     # turned more than 18 degrees: a smaller step
            h = max(h / 2.0, h_min)
            continue
        _land_marks(tr, points, y, y_new, marks, direction)
        s += direction * float(np.linalg.norm(y_new - y))
        t = t_new
        points.append(tr.point(y_new, A, res, s, t))
        tr.covered(tr.lam_of(y_new))
        y = y_new
        h = min(h * 1.5, h_max)
    return points, f"stopped after {max_points} points"


def _land_marks(tr: _Tracer, points, y_a, y_b, marks, direction) -> None:
    la, lb = tr.lam_of(y_a), tr.lam_of(y_b)
    for m in sorted(marks, reverse=lb < la):
        if m != la and min(la, lb) <= m <= max(la, lb):
            w = (m - la) / (lb - la) if lb != la else 0.0
            got = tr.at_lam(y_a + w * (y_b - y_a), m)
            if got is not None:
                ym, Am, Plm, resm = got
                sm = points[-1].s + direction * float(np.linalg.norm(ym - y_a))
                points.append(tr.point(ym, Am, resm, sm, tr.tangent(Am, Plm, points[-1].tangent),
                                       True, lam=m))


def _special_points(tr: _Tracer, points: list[Point], xtol: float) -> list[SpecialPoint]:
    out = []
    for a, b in zip(points, points[1:]):
        ta, tb = a.tests(), b.tests()
        for kind in TESTS:
            if kind not in ta or kind not in tb or not ta[kind] * tb[kind] < 0:
                continue
            ra, rb = a.controllability_rank, b.controllability_rank
            if kind == "controllability" and ra is not None and rb is not None and min(ra, rb) < len(a.x):
                continue      # the sign of a determinant that is already zero: rounding
            sp = _refine(tr, a, b, kind, xtol)
            if sp is not None:
                out.append(sp)
    lost = [p.controllability_rank is not None and p.controllability_rank < len(p.x) for p in points]
    if all(lost):
        p = points[0]
        out.append(SpecialPoint("controllability", p, complex(p.tests()["controllability"]), 0.0,
                                note=f"lost along the whole branch (rank {p.controllability_rank})"))
    else:
        for p, gone in ((points[0], lost[0]), (points[-1], lost[-1])):   # an end where it is lost
            if gone:
                out.append(SpecialPoint("controllability", p, complex(p.tests()["controllability"]), 0.0,
                                        note=f"at the end of the branch: rank {p.controllability_rank}"))
    out.sort(key=lambda sp: sp.point.s)
    merged: list[SpecialPoint] = []      # one loss found twice (a refined sign change at an end)
    for sp in out:
        if not any(m.kind == sp.kind and abs(m.point.lam - sp.point.lam) <= 1e-9 * tr.width for m in merged):
            merged.append(sp)
    return merged


def _refine(tr: _Tracer, a: Point, b: Point, kind: str, xtol: float) -> SpecialPoint | None:
    """Bisect along the chord from a to b: points on hyperplanes normal to it."""
    ya, yb = tr.y_of(a.x, a.lam), tr.y_of(b.x, b.lam)
    chord = yb - ya
    length = float(np.linalg.norm(chord))
    normal = chord / length
    fa = a.tests()[kind]
    lo_s, hi_s = 0.0, length
    lo_p, hi_p = a, b
    while hi_s - lo_s > xtol:
        mid = 0.5 * (lo_s + hi_s)
        got = tr.correct(ya + mid * normal, normal, normal @ ya + mid)
        if got is None:
            break
        y, A, Pl, res = got
        p = tr.point(y, A, res, a.s + (mid if b.s >= a.s else -mid), tr.tangent(A, Pl, a.tangent))
        fm = p.tests()[kind]
        if fm == 0.0:
            lo_p = hi_p = p
            break
        if (fm < 0) == (fa < 0):
            lo_s, lo_p = mid, p
        else:
            hi_s, hi_p = mid, p
    best = min((lo_p, hi_p), key=lambda p: abs(p.tests()[kind]))
    bracket = abs(hi_p.lam - lo_p.lam)
    ev = best.eigenvalues
    note = ""
    if kind in CROSSING:
        value = complex(ev[np.argmin(np.abs(ev - CROSSING[kind]))])
        if kind == "fold":
            turned = a.tangent is not None and b.tangent is not None and a.tangent[-1] * b.tangent[-1] < 0
            if not turned:
                kind, note = "branch_point", "an eigenvalue crosses +1 where the parameter does not turn"
    elif kind == "neimark_sacker":
        pair = [z for z in ev if abs(z.imag) > 1e-9]
        if not pair:
            return None                  # a real pair with product 1: a neutral saddle
        value = complex(pair[0])
    else:
        value = complex(best.tests()[kind])
    return SpecialPoint(kind, best, value, bracket, note)
