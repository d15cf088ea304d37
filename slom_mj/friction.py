"""Friction at the foot: one rule for both engines.

The thesis's foot never slips (mu = inf): the landing impulse P and the stance force R take
whatever direction the no-slip constraint needs.  With a finite `Params.mu` the foot holds
only while the ground's force stays in the friction cone |R_x / R_y| <= mu; a stride whose
landing impulse needs |P_x / P_y| > mu, or whose stance force leaves the cone, ends as the
failure "slipped", with the time, the phase and the ratio it needed.

Every stride reports what it needed, whatever mu is: `StrideResult.friction_ratio` is the
peak over the landing impulse and the stance, and each part has its own field
(`landing_impulse_ratio`, `stance_friction_ratio`).
"""
from __future__ import annotations

from dataclasses import replace
import math

import numpy as np

from . import lagrangian as lg
from .params import Params
from .stride import StrideResult, failure


def peak(*ratios: float) -> float:
    """The largest of the ratios that are known (nan when none is)."""
    known = [r for r in ratios if r is not None and not math.isnan(r)]
    return max(known) if known else math.nan


def impulse_ratio(P_x: float, P_y: float) -> float:
    """|P_x / P_y| of a landing impulse (nan when it has no vertical part)."""
    return abs(P_x / P_y) if P_y != 0 else math.nan


def judge(p: Params, res: StrideResult, landing_ratio: float, stance_ratio: float,
          t_touchdown: float, stance_slip_time=None) -> StrideResult:
    """Record the friction the stride needed; with a finite mu, a stride that needed more
    is "slipped" (at the landing impact, or in stance at `stance_slip_time()`, the first
    time its stance force leaves the cone, where the engine can say)."""
    return verdict(p, replace(res, **fields(landing_ratio, stance_ratio)), t_touchdown, stance_slip_time)


def fields(landing_ratio: float, stance_ratio: float) -> dict:
    """A result's friction fields: each part's ratio and their peak."""
    return dict(landing_impulse_ratio=landing_ratio, stance_friction_ratio=stance_ratio,
                friction_ratio=peak(landing_ratio, stance_ratio))


def verdict(p: Params, res: StrideResult, t_touchdown: float, stance_slip_time=None) -> StrideResult:
    """`judge` of a result whose friction fields are set: itself, or "slipped" where a
    part needed more than a finite mu."""
    mu = p.mu
    if math.isinf(mu):
        return res
    landing_ratio, stance_ratio = res.landing_impulse_ratio, res.stance_friction_ratio
    if landing_ratio > mu:
        return _slipped(res, t_touchdown, f"at the landing impact, t = {t_touchdown:.4f} s: the impulse "
                        f"needs |P_x / P_y| = {landing_ratio:.3g} > mu = {mu:g}")
    if stance_ratio > mu:
        t = stance_slip_time() if stance_slip_time is not None else math.nan
        when = f"t = {t:.4f} s" if math.isfinite(t) else "its peak"
        return _slipped(res, t if math.isfinite(t) else res.t_end,
                        f"in stance, {when}: the ground force needs |R_x / R_y| = {stance_ratio:.3g} "
                        f"> mu = {mu:g}")
    return res


def _slipped(res: StrideResult, t: float, detail: str) -> StrideResult:
    return failure("slipped", t, detail, phase_times=res.phase_times, energies=res.energies,
                   touchdown=res.touchdown, w_r_peak=res.w_r_peak, friction_ratio=res.friction_ratio,
                   foot_height_end_phase2=res.foot_height_end_phase2, trajectory=res.trajectory,
                   landing_state=res.landing_state, touchdown_time=res.touchdown_time,
                   stance_end=res.stance_end, landing_impulse_ratio=res.landing_impulse_ratio,
                   stance_friction_ratio=res.stance_friction_ratio, slip_time=t)


# --- the reference engine's stance, sampled (its scipy path; the compiled one mirrors it) -
PULL_TOL = 1e-9     # of the weight: R_y below -PULL_TOL M g inside a stance is a pull


def stance_scan(p: Params, sol, t_td: float) -> tuple[float, float]:
    """From 201 points of the dense solution: the largest |R_x / R_y| over the stance (the
    friction the no-slip stance needs; nan if the ground never pushes), and the first point
    where the ground would pull (nan if none): a pull too brief for the lift event, which
    looks for a sign change between the integrator's steps, to see."""
    ts = np.linspace(t_td, sol.t[-1], 201)
    rs = sol.sol(ts)
    forces = np.array([lg.stance_accel(p, *rs[:, i])[2:] for i in range(rs.shape[1])])
    pulls = np.flatnonzero(forces[:, 1] < -PULL_TOL * p.M * p.g)
    pull = float(ts[pulls[0]]) if pulls.size else math.nan
    pushing = forces[:, 1] > 0
    if not np.any(pushing):
        return math.nan, pull
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.abs(forces[:, 0] / forces[:, 1])
    return float(np.nanmax(np.where(pushing, ratio, np.nan))), pull


def slip_time(p: Params, res: StrideResult) -> float:
    """The first trajectory sample of the stance whose ground force leaves the cone
    |R_x / R_y| <= mu (or stops pushing); nan where the samples miss it."""
    tr = res.trajectory
    if tr is None:
        return math.nan
    for i in np.flatnonzero(tr.phase == "stance"):
        q, qd = tr.q[i], tr.qd[i]
        R_x, R_y = lg.stance_accel(p, q[2], q[3], qd[2], qd[3])[2:]
        if R_y <= 0 or abs(R_x) > p.mu * R_y:
            return float(tr.t[i])
    return math.nan
