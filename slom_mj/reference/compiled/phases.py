"""One stride, compiled: take-off, flight phases 1-3, landing and stance, in the order and
with the outcomes of the scipy path (`reference.scipy_path`); `outcome.result` turns its
arrays into the same `StrideResult`."""
from __future__ import annotations

import math

import numpy as np

from ... import lagrangian as lg
from ...friction import MAX_SWITCHES, PULL_TOL, SLIDE_START_SPEED
from ...schedule import FLIGHT_T_MAX, STANCE_T_MAX
from .dense import _linspace, _sol
from .dop853 import _solve
from .hopper import (C_DS, C_GROUND, C_L, C_LEG_MODE, C_MU, C_NATURAL, C_PROFILE, C_SIGN, C_T2, C_T2START,
                     C_TAU, C_TAU_CONST, C_TAU_MODE, FLIGHT, P_PHASE1, P_T_A, P_T_A_MAX, SLIDE, STANCE, _NC,
                     _energy, _foot_jacobian, _foot_y, _ground_force, _impact, _jit, _landing_impulse, _leg,
                     _rotor_speed, _stance_accel, _stance_q, _torque_shape)
from .outcome import (D_FLIGHT_PHASE, D_FOOT_H, D_FOOT_VY, D_IMPULSE, D_JAM, D_LONG_FLIGHT, D_NONE, D_PULL,
                      D_STALLED, D_SWITCHES, D_TUMBLED, D_VYB, I_DETAIL, I_DETAIL_VALUE, I_E_LD_A,
                      I_E_LD_B, I_E_TO_A, I_E_TO_B, I_FOOT_H, I_FOOT_VX, I_FRICTION, I_FWORK, I_LAND_LAM,
                      I_LAND_Q, I_LAND_QD, I_NEXT, I_SLIDE_T, I_SLIP, I_SLIP_T, I_STANCE_END, I_STATUS,
                      I_T1, I_T2, I_T3, I_T_END, I_TD_X, I_TD_Y, I_TST, I_WR_PEAK, N_INFO, NO_PROGRESS)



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
def _stance_rows(P, kind, t0, t1, seg, xf, yf, w_r):
    """Trajectory rows of one stance segment (the foot at xf while it sticks)."""
    seg_t, seg_h, seg_y, seg_F, nseg = seg
    ts = _samples(t0, t1)
    out = np.empty((ts.size, 11))
    for i in range(ts.size):
        r = _sol(seg_t, seg_h, seg_y, seg_F, nseg, t1, ts[i])
        x, vx = (xf, 0.0) if kind == STANCE else (r[4], r[5])
        q, qd = _stance_q(P, x, yf, r[0], r[1], r[2], r[3])
        qd[0] += vx
        out[i, 0] = ts[i]
        out[i, 1:5] = q
        out[i, 5:9] = qd
        out[i, 9] = 3.0
        out[i, 10] = w_r
    return out


@_jit
def _stance_friction(P, kind, c, seg, t0, t1, fr):
    """`friction.Stance.scan`: (the peak |R_x / R_y| so far, fr, and over the segment at 201
    points of its dense solution, where the ground pushes; the first of those points where
    the ground would pull, R_y < -PULL_TOL M g (nan if none): a pull too brief for the lift
    event to see)."""
    seg_t, seg_h, seg_y, seg_F, nseg = seg
    ts = _linspace(t0, t1, 201)
    best = np.nan
    pull = np.nan
    for i in range(ts.size):
        r = _sol(seg_t, seg_h, seg_y, seg_F, nseg, t1, ts[i])
        Rx, Ry = _ground_force(kind, P, c, r)
        if Ry > 0:
            ratio = abs(Rx / Ry)
            if not math.isnan(ratio) and (math.isnan(best) or ratio > best):
                best = ratio
        elif math.isnan(pull) and Ry < -PULL_TOL * P[lg.P_M] * P[lg.P_G]:
            pull = ts[i]
    return _peak(fr, best), pull


@_jit
def _peak(a, b):
    if math.isnan(a):
        return b
    if math.isnan(b):
        return a
    return max(a, b)


@_jit
def _stick_or_slide(P, mu, r):
    """`friction.Stance._stick_or_slide`: 0 (stick) or the way the foot slides."""
    _, _, Rx, Ry = _stance_accel(P, r[0], r[1], r[2], r[3])
    if Ry <= 0 or abs(Rx) <= mu * Ry:
        return 0
    return -1 if Rx > 0 else 1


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
def stride_core(P, profile, natural, rtol, atol, mu, theta, ldot, thetadot, w_r0, xf0, yg0, vx0,
                ds, tau, H, traj):
    """One stride from the standard position.  Returns (info, rows): `info` (N_INFO,) as
    laid out by the I_* constants, `rows` the trajectory (empty unless `traj`)."""
    info = np.full(N_INFO, np.nan)
    rows = np.empty((64 if traj else 0, 11))
    nrows = 0
    L_to = P[lg.P_L_TO]
    L_d = L_to - ds
    # standard position and take-off impact (leg-length constraint only)
    q, qd = _stance_q(P, xf0, yg0, L_to, theta, ldot, thetadot)
    qd[0] += vx0                       # a foot that still slides (finite mu)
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
    return land_and_stance(P, natural, rtol, atol, mu, y, t3, L_d, H, w_r, info, rows, nrows, traj)


@_jit
def land_and_stance(P, natural, rtol, atol, mu, y, t3, L_d, H, w_r, info, rows, nrows, traj):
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
    # landing impact: the foot-position constraint, its impulse inside the friction cone
    qd, Px, Py, vx, ok = _landing_impulse(P, mu, q, qd)
    if not ok:
        return _finish(info, NO_PROGRESS, t_td, D_JAM, mu), rows[:nrows]
    info[I_E_LD_A] = _energy(P, q, qd)
    if Py <= 0:
        return _finish(info, 7, t_td, D_IMPULSE, Py), rows[:nrows]
    info[I_LAND_LAM], info[I_LAND_LAM + 1] = -Px, -Py    # the friction the landing used
    info[I_TD_X], info[I_TD_Y] = xf, yf
    return _stance(P, natural, rtol, atol, mu, np.array([q[2], q[3], qd[2], qd[3]]), xf, yf, vx, t_td,
                   w_r, info, rows, nrows, traj)


@_jit
def _stance(P, natural, rtol, atol, mu, r, xf, yf, vx, t_td, w_r, info, rows, nrows, traj):
    """The stance, segment by segment as the scipy path's `_stance` runs it (sticking, or
    sliding with the Coulomb force; `friction.Stance` is its bookkeeping)."""
    x_td = xf
    fr, slip_t, slide_t, work, switches = np.nan, np.nan, 0.0, 0.0, 0
    at_stop = r[0] >= P[lg.P_L_TO] and r[2] > 0.0    # a stance of no length: take-off at once
    t = t_td
    nxt = 99      # the mode the next segment runs in (99: from the foot's speed)
    while True:
        if nxt == 99:
            if vx != 0.0:
                mode = 1 if vx > 0 else -1
            else:
                mode = _stick_or_slide(P, mu, r)
        else:
            mode = nxt
        nxt = 99
        if mode != 0 and math.isnan(slip_t):
            slip_t = t
        kind = STANCE if mode == 0 else SLIDE
        c = _config()
        c[C_NATURAL] = 1.0 if natural else 0.0
        c[C_MU], c[C_SIGN] = mu, float(mode)
        _fill_friction(info, fr, slip_t, slide_t, work, xf - x_td)
        if not at_stop and _ground_force(kind, P, c, r)[1] <= 0.0:
            # the ground would pull from the first instant: the lift event, which watches
            # for R_y crossing 0, cannot see it
            info[I_TST] = t - t_td
            info[I_STANCE_END:I_STANCE_END + 4] = r
            return _finish(info, 9, t, D_NONE, 0.0), rows[:nrows]
        if at_stop:
            Rx, Ry = _ground_force(kind, P, c, r)
            if Ry > 0:
                fr = _peak(fr, abs(Rx / Ry))
            break
        if mode != 0 and vx == 0.0:      # friction.slide_start: a slide from rest
            vx = mode * SLIDE_START_SPEED
        y0 = r.copy() if mode == 0 else np.array([r[0], r[1], r[2], r[3], xf, vx, 0.0])
        st, t_end, y, ev, s_t, s_h, s_y, s_F, ns = _solve(kind, P, c, t, t + STANCE_T_MAX, y0, rtol, atol, True)
        if st < 0:
            return _finish(info, NO_PROGRESS, t_end, D_STALLED, 4.0), rows[:nrows]
        seg = (s_t, s_h, s_y, s_F, ns)
        fr, t_pull = _stance_friction(P, kind, c, seg, t, t_end, fr)
        if traj:
            rows, nrows = _append(rows, nrows, _stance_rows(P, kind, t, t_end, seg, xf, yf, w_r))
        _fill_friction(info, fr, slip_t, slide_t, work, xf - x_td)
        if st != 1:
            return _finish(info, 8, t_end, D_NONE, 0.0), rows[:nrows]
        if not natural and t_pull < t_end:     # the ground pulled before the segment's end
            info[I_TST] = t_pull - t_td
            info[I_STANCE_END:I_STANCE_END + 4] = _sol(s_t, s_h, s_y, s_F, ns, t_end, t_pull)[:4]
            return _finish(info, 9, t_pull, D_PULL, t_pull), rows[:nrows]
        if mode != 0:
            xf, vx, work = y[4], y[5], work + y[6]
            slide_t += t_end - t
        r, t = y[:4].copy(), t_end
        _fill_friction(info, fr, slip_t, slide_t, work, xf - x_td)
        if ev == 4:            # a stick-slip switch: the stance goes on
            switches += 1
            if mode == 0:      # the force left the cone: slide away from it
                Rx = _stance_accel(P, r[0], r[1], r[2], r[3])[2]
                nxt = -1 if Rx > 0 else 1
            else:              # the foot stopped: it sticks, or slides back
                vx = 0.0
                nxt = _stick_or_slide(P, mu, r)
            if switches > MAX_SWITCHES:
                return _finish(info, NO_PROGRESS, t, D_SWITCHES, float(switches)), rows[:nrows]
            continue
        info[I_TST] = t - t_td
        if ev != 0:
            info[I_STANCE_END:I_STANCE_END + 4] = r
            return _finish(info, 9 if ev == 1 else 3, t, D_NONE, 0.0), rows[:nrows]
        break
    if math.isnan(info[I_TST]):
        info[I_TST] = t - t_td
    _fill_friction(info, fr, slip_t, slide_t, work, xf - x_td)
    info[I_NEXT:I_NEXT + 6] = np.array([r[1], r[2], r[3], w_r, xf, yf])
    info[I_FOOT_VX] = vx
    return _finish(info, 0, t, D_NONE, 0.0), rows[:nrows]


@_jit
def _fill_friction(info, fr, slip_t, slide_t, work, slip):
    info[I_FRICTION], info[I_SLIP_T], info[I_SLIDE_T], info[I_FWORK], info[I_SLIP] = fr, slip_t, slide_t, work, slip


@_jit
def drop_core(P, natural, rtol, atol, mu, q, qd, H, traj):
    """The in-place drop: flight from (q, q') latched at l = q[2], landing and stance."""
    info = np.full(N_INFO, np.nan)
    rows = np.empty((64 if traj else 0, 11))
    y = np.array([q[0], q[1], q[3], qd[0], qd[1], qd[3]])
    return land_and_stance(P, natural, rtol, atol, mu, y, 0.0, q[2], H, 0.0, info, rows, 0, traj)
