"""One stride, compiled: take-off, flight phases 1-3, landing and stance, in the order and
with the outcomes of the scipy path (`reference.scipy_path`); `outcome.result` turns its
arrays into the same `StrideResult`."""
from __future__ import annotations

import math

import numpy as np

from ... import lagrangian as lg
from ...friction import PULL_TOL
from ...schedule import FLIGHT_T_MAX, STANCE_T_MAX
from .dense import _linspace, _sol
from .dop853 import _solve
from .hopper import (C_DS, C_GROUND, C_L, C_LEG_MODE, C_NATURAL, C_PROFILE, C_T2, C_T2START, C_TAU,
                     C_TAU_CONST, C_TAU_MODE, FLIGHT, P_PHASE1, P_T_A, P_T_A_MAX, STANCE, _NC, _energy,
                     _foot_jacobian, _foot_y, _impact, _jit, _leg, _rotor_speed, _stance_accel,
                     _stance_q, _torque_shape)
from .outcome import (D_FLIGHT_PHASE, D_FOOT_H, D_FOOT_VY, D_IMPULSE, D_LONG_FLIGHT, D_NONE, D_PULL,
                      D_STALLED, D_TUMBLED, D_VYB, I_DETAIL, I_DETAIL_VALUE, I_E_LD_A, I_E_LD_B,
                      I_E_TO_A, I_E_TO_B, I_FOOT_H, I_FRICTION, I_LAND_LAM, I_LAND_Q, I_LAND_QD, I_NEXT,
                      I_STANCE_END, I_STATUS, I_T1, I_T2, I_T3, I_T_END, I_TD_X, I_TD_Y, I_TST,
                      I_WR_PEAK, N_INFO, NO_PROGRESS)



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
    """(the largest |R_x / R_y| over the stance, at 201 points of the dense solution (nan
    if the ground never pushes); the first of those points where the ground would pull,
    R_y < -PULL_TOL M g (nan if none): a pull too brief for the lift event to see)."""
    seg_t, seg_h, seg_y, seg_F, nseg = seg
    ts = _linspace(t0, t1, 201)
    best = np.nan
    pull = np.nan
    for i in range(ts.size):
        r = _sol(seg_t, seg_h, seg_y, seg_F, nseg, t1, ts[i])
        _, _, Rx, Ry = _stance_accel(P, r[0], r[1], r[2], r[3])
        if Ry > 0:
            ratio = abs(Rx / Ry)
            if not math.isnan(ratio) and (math.isnan(best) or ratio > best):
                best = ratio
        elif math.isnan(pull) and Ry < -PULL_TOL * P[lg.P_M] * P[lg.P_G]:
            pull = ts[i]
    return best, pull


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
    if not T_est <= FLIGHT_T_MAX:     # a flight longer than any phase is integrated for
        return _finish(info, NO_PROGRESS, 0.0, D_LONG_FLIGHT, T_est), rows[:nrows]
    T1 = P[P_PHASE1] * T_est
    T2 = min(P[P_T_A], P[P_T_A_MAX] * T_est)
    # flight phase 1: leg at L_to
    y = np.array([q[0], q[1], q[3], qd[0], qd[1], qd[3]])
    c = _config()
    c[C_L] = L_to
    c[C_GROUND] = yg0 - 1e-9
    st, t, yy, ev, s_t, s_h, s_y, s_F, ns = _solve(FLIGHT, P, c, 0.0, T1, y, rtol, atol, traj)
    if st < 0:
        return _finish(info, NO_PROGRESS, t, D_STALLED, 1.0), rows[:nrows]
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
        if st < 0:
            return _finish(info, NO_PROGRESS, t, D_STALLED, 2.0), rows[:nrows]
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
    st, t, yy, ev, s_t, s_h, s_y, s_F, ns = _solve(FLIGHT, P, c, t3, t3 + FLIGHT_T_MAX, y,
                                                   rtol, atol, traj)
    if st < 0:
        return _finish(info, NO_PROGRESS, t, D_STALLED, 3.0), rows[:nrows]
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
    info[I_LAND_LAM:I_LAND_LAM + 2] = lam      # the friction the landing needs (a pushing impulse)
    # stance: (l, theta) with the foot fixed
    r0 = np.array([q[2], q[3], qd[2], qd[3]])
    info[I_TD_X], info[I_TD_Y] = xf, yf
    at_stop = r0[0] >= P[lg.P_L_TO] and r0[2] > 0.0    # a stance of no length: take-off at once
    if not at_stop and _stance_accel(P, r0[0], r0[1], r0[2], r0[3])[3] <= 0.0:
        # the ground would pull from the first instant: the stance's lift event, which
        # watches for R_y crossing 0, cannot see it
        info[I_TST] = 0.0
        info[I_STANCE_END:I_STANCE_END + 4] = r0
        return _finish(info, 9, t_td, D_NONE, 0.0), rows[:nrows]
    c = _config()
    c[C_NATURAL] = 1.0 if natural else 0.0
    st, t, r, ev, s_t, s_h, s_y, s_F, ns = _solve(STANCE, P, c, t_td, t_td + STANCE_T_MAX, r0,
                                                  rtol, atol, True)
    if st < 0:
        return _finish(info, NO_PROGRESS, t, D_STALLED, 4.0), rows[:nrows]
    seg = (s_t, s_h, s_y, s_F, ns)
    info[I_FRICTION], t_pull = _stance_friction(P, seg, t_td, t)
    if traj:
        rows, nrows = _append(rows, nrows, _stance_rows(P, t_td, t, seg, xf, yf, w_r))
    if st != 1:
        return _finish(info, 8, t, D_NONE, 0.0), rows[:nrows]
    if not natural and t_pull < t:     # the ground pulled before the stance's end
        info[I_TST] = t_pull - t_td
        info[I_STANCE_END:I_STANCE_END + 4] = _sol(s_t, s_h, s_y, s_F, ns, t, t_pull)
        return _finish(info, 9, t_pull, D_PULL, t_pull), rows[:nrows]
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
