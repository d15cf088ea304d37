"""The reference stride on scipy's solve_ivp: the readable back-end of `ReferenceEngine`
("reference-scipy"; the compiled back-end, `compiled/`, reproduces it to 1e-12).

Flight is integrated in (x_b, y_b, theta) with the leg length prescribed (the constant
latch lengths, or the quintic of phase 2); stance in (l, theta) with the foot fixed.
Impacts are the inelastic maps (A.47).  Every event is a solve_ivp event function with a
direction (touchdown, the stop l = L_to, the foot lifting, the leg falling); see
`schedule.py` for the sequence of phases.
"""
from __future__ import annotations

import math
from typing import Callable

import numpy as np

from .. import friction, lagrangian as lg
from ..params import Params
from ..schedule import (FLIGHT_T_MAX, STANCE_T_MAX, flight_times, long_flight, quintic, rotor_speed,
                        rotor_speed_peak, torque_breakpoints, torque_shape)
from ..stride import OK, Inputs, State, StrideResult, Trajectory, failure
from .guards import FOOT_DOWN_EARLY, STANCE, SWITCH, TOUCHDOWN, TUMBLE
from .solver import _solve


def _samples(t0: float, t1: float) -> np.ndarray:
    """Trajectory sample times: every millisecond, both ends included."""
    return np.linspace(t0, t1, max(2, int((t1 - t0) / 1e-3) + 1))


def _flight_samples(sol, t0: float, leg, label: str, w_r_of_t) -> Trajectory:
    ts = _samples(t0, sol.t[-1])
    ys = sol.sol(ts)
    legs = np.array([leg(t) for t in ts])
    q = np.column_stack([ys[0], ys[1], legs[:, 0], ys[2]])
    qd = np.column_stack([ys[3], ys[4], legs[:, 1], ys[5]])
    return Trajectory(ts, q, qd, np.full(ts.size, label), np.array([w_r_of_t(t) for t in ts]))


def _stance_samples(p: Params, sol, t0: float, st, mode: int, yf: float, w_r: float) -> Trajectory:
    ts = _samples(t0, sol.t[-1])
    rs = sol.sol(ts)
    qs = [st.full_q(mode, rs[:, i], yf) for i in range(ts.size)]
    return Trajectory(ts, np.array([a for a, _ in qs]), np.array([b for _, b in qs]),
                      np.full(ts.size, "stance"), np.full(ts.size, w_r))


class ScipyPath:
    """The stride on scipy's solve_ivp, for a `ReferenceEngine` (whose params, rtol, atol,
    method and natural_takeoff it reads when it runs)."""

    def __init__(self, engine):
        self.engine = engine

    # -- phase integrators ----------------------------------------------------------
    def _flight(self, y0, t0, T, leg, tau_of_t, events, traj, label, w_r_of_t):
        """Integrate flight over [t0, t0+T] (T may be inf: ends at an event).

        y = [x_b, y_b, theta, x_b', y_b', theta']; leg(t) -> (l, l', l'')."""
        p = self.engine.params

        def rhs(t, y):
            l, ld, ldd = leg(t)
            a = lg.flight_accel(p, y[0], y[1], l, y[2], y[3], y[4], ld, y[5], ldd, tau_of_t(t))
            return [y[3], y[4], y[5], a[0], a[1], a[2]]

        t_end = t0 + (T if math.isfinite(T) else FLIGHT_T_MAX)
        back, forward = TUMBLE
        events = list(events) + [back.event(lambda t, y: y[2]), forward.event(lambda t, y: math.pi - y[2])]
        sol = _solve(rhs, (t0, t_end), y0, method=self.engine.method, rtol=self.engine.rtol, atol=self.engine.atol,
                     events=events, dense_output=traj is not None)
        sol.tumbled = sol.status == 1 and any(te.size for te in sol.t_events[-2:])
        if traj is not None and sol.status != -1:
            traj.append(_flight_samples(sol, t0, leg, label, w_r_of_t))
        return sol

    def _flight_q(self, y, l, ld):
        return (np.array([y[0], y[1], l, y[2]]), np.array([y[3], y[4], ld, y[5]]))

    def stride(self, state: State, inputs: Inputs, landing_height: float = 0.0,
               trajectory: bool = False) -> StrideResult:
        """One stride (the arguments already checked by the engine)."""
        p = self.engine.params
        traj: list[Trajectory] | None = [] if trajectory else None
        ds, tau = inputs.ds, inputs.tau
        L_to, L_d = p.L_to, p.L_to - ds
        xf0, yg0 = state.x_foot, state.y_ground
        H = landing_height
        energies: dict[str, float] = {}
        times: dict[str, float] = {}

        def result(status, t, detail="", **kw):
            return failure(status, t, detail, phase_times=times, energies=energies,
                           trajectory=Trajectory.concat(traj) if traj else None, **kw)

        # Standard position and take-off impact (leg-length constraint only).
        q, qd = lg.stance_q(p, xf0, yg0, L_to, state.theta, state.ldot, state.thetadot)
        qd[0] += state.foot_vx           # a foot that still slides (finite mu)
        energies["takeoff_before"] = lg.energy(p, q, qd)
        qd, _ = lg.impact(p, q, qd, lg.LEG_JACOBIAN)
        energies["takeoff_after"] = lg.energy(p, q, qd)
        foot_vy = (lg.foot_jacobian(p, q) @ qd)[1]
        if foot_vy < -1e-12:
            return result("takeoff_into_ground", 0.0, f"foot vy={foot_vy:.4g} m/s")
        if qd[1] <= 0:
            return result("no_flight", 0.0, f"vy_b+={qd[1]:.4g} m/s")
        ft = flight_times(p, qd[1])
        if long_flight(ft):
            return result("no_progress", 0.0, long_flight(ft))
        w_r0 = state.w_r
        zero = lambda t: 0.0  # noqa: E731

        def foot_height(l, ground):
            def ev(t, y):
                return lg.foot_y(p, y[1], l(t), y[2]) - ground
            return ev

        # Flight phase 1: leg at L_to.
        y = np.array([q[0], q[1], q[3], qd[0], qd[1], qd[3]])
        leg1 = lambda t: (L_to, 0.0, 0.0)  # noqa: E731
        ev1 = FOOT_DOWN_EARLY.event(foot_height(lambda t: L_to, yg0 - 1e-9))
        sol = self._flight(y, 0.0, ft.T1, leg1, zero, [ev1], traj, "flight1", lambda t: w_r0)
        if sol.status == -1:
            return result("no_progress", sol.t[-1], f"in flight phase 1: {sol.message}")
        if sol.tumbled:
            return result("fell", sol.t[-1], "tumbled in flight phase 1")
        if sol.status == 1:
            return result("foot_hit_ground", sol.t[-1], "flight phase 1")
        times["flight1"] = ft.T1
        y = sol.y[:, -1]

        # Flight phase 2: quintic retraction and rotor torque over T2, split at the
        # profile's breakpoints so the integrator never steps across a jump or a kink.
        t2 = ft.T1
        T2 = ft.T2
        leg2 = lambda t: quintic(L_to, ds, T2, t - t2)  # noqa: E731
        tau_t = lambda t: tau * torque_shape(p.torque_profile, (t - t2) / T2)  # noqa: E731
        w_r_t = lambda t: rotor_speed(p, w_r0, tau, T2, t - t2)  # noqa: E731
        cuts = [t2] + [t2 + b * T2 for b in torque_breakpoints(p.torque_profile)] + [t2 + T2]
        if tau == 0.0:
            cuts = [t2, t2 + T2]
        for a, b in zip(cuts[:-1], cuts[1:]):
            mid = 0.5 * (a + b)
            def half_period(t: float, m: float = mid) -> float:     # the square wave's sign here
                return tau * torque_shape(p.torque_profile, (m - t2) / T2)
            seg_tau: Callable[[float], float] = half_period if p.torque_profile == "square" else tau_t
            ev2 = FOOT_DOWN_EARLY.event(foot_height(lambda t: leg2(t)[0], yg0 - 1e-9))
            sol = self._flight(y, a, b - a, leg2, seg_tau, [ev2], traj, "flight2", w_r_t)
            if sol.status == -1:
                return result("no_progress", sol.t[-1], f"in flight phase 2: {sol.message}")
            if sol.tumbled:
                return result("fell", sol.t[-1], "tumbled in flight phase 2")
            if sol.status == 1:
                return result("foot_hit_ground", sol.t[-1], "flight phase 2")
            y = sol.y[:, -1]
        times["flight2"] = T2
        w_r = w_r_t(t2 + T2)
        w_r_peak = rotor_speed_peak(p, w_r0, tau, T2)
        t3 = t2 + T2
        foot_h = lg.foot_y(p, y[1], L_d, y[2]) - H
        if foot_h <= 0:
            return result("step_too_high", t3, f"foot {foot_h:+.4f} m relative to the landing ground",
                          foot_height_end_phase2=foot_h)

        return self._land_and_stance(y, t3, L_d, H, w_r, traj, times, energies,
                                     dict(w_r_peak=w_r_peak, foot_height_end_phase2=foot_h))

    def drop(self, q, qd, landing_height: float = 0.0, trajectory: bool = False) -> StrideResult:
        """The in-place drop (the arguments already checked by the engine)."""
        y = np.array([q[0], q[1], q[3], qd[0], qd[1], qd[3]], dtype=float)
        traj: list | None = [] if trajectory else None
        return self._land_and_stance(y, 0.0, float(q[2]), landing_height, 0.0, traj, {}, {}, {})

    def _land_and_stance(self, y, t3, L_d, H, w_r, traj, times, energies, kw):
        p = self.engine.params
        landing: dict = {}

        def result(status, t, detail="", **more):
            return failure(status, t, detail, phase_times=times, energies=energies,
                           trajectory=Trajectory.concat(traj) if traj else None, **{**kw, **more, **landing})

        def foot_height(t, y):
            return lg.foot_y(p, y[1], L_d, y[2]) - H

        # Flight phase 3: latched at L_d until the foot reaches the landing ground.
        leg3 = lambda t: (L_d, 0.0, 0.0)  # noqa: E731
        ev3 = TOUCHDOWN.event(foot_height)
        sol = self._flight(y, t3, math.inf, leg3, lambda t: 0.0, [ev3], traj, "flight3", lambda t: w_r)
        if sol.status == -1:
            return result("no_progress", sol.t[-1], f"in flight phase 3: {sol.message}")
        if sol.tumbled:
            return result("fell", sol.t[-1], "tumbled in flight phase 3")
        if sol.status != 1:
            return result("no_landing", sol.t[-1])
        t_td = sol.t_events[0][0]
        y = sol.y_events[0][0]
        times["flight3"] = t_td - t3
        q, qd = self._flight_q(y, L_d, 0.0)
        energies["landing_before"] = lg.energy(p, q, qd)
        landing.update(landing_state=(q.copy(), qd.copy()), touchdown_time=float(t_td))
        touchdown = lg.foot_position(p, q)

        # Landing impact: the foot-position constraint, its impulse inside the friction cone
        # (friction.landing_impulse: Routh's sliding impulse where sticking needs more than mu)
        qd, P, foot_vx = friction.landing_impulse(p, q, qd)
        energies["landing_after"] = lg.energy(p, q, qd)
        if P[1] <= 0:
            return result("landing_bounce", t_td, f"vertical impulse {P[1]:.4g} N s")
        landing.update(landing_impulse_ratio=friction.impulse_ratio(P[0], P[1]))

        return _stance(self.engine, q, qd, foot_vx, touchdown, t_td, w_r, traj, times, energies, result,
                       dict(kw, **landing))


def _stance(engine, q, qd, foot_vx: float, touchdown, t_td: float, w_r: float, traj, times: dict,
            energies: dict, result, kw: dict) -> StrideResult:
    """Stance from the state just after the landing impact to the take-off at the stop or
    the guard that ends it (`result` makes a failure; `kw`: what the stride found before,
    for a take-off).  The foot sticks, in (l, theta) with the foot fixed, or slides, in
    (l, theta, x_f) with the Coulomb force (`friction.Stance` says when each holds); every
    switch between them is an event, located as the others are."""
    p = engine.params
    L_to = p.L_to
    xf, yf = touchdown
    st = friction.Stance(p, t_td, xf, foot_vx)
    r = np.array([q[2], q[3], qd[2], qd[3]])
    at_stop = r[0] >= L_to and r[2] > 0.0    # a stance of no length: take-off at once
    # a natural take-off has no stop: the stance ends where the foot lifts
    guards = STANCE[1:] if engine.natural_takeoff else STANCE
    t = t_td
    while True:
        mode = st.mode_at(r)
        if not at_stop and st.accel(mode, r)[-1] <= 0.0:
            # the ground would pull from the first instant: the lift event below, which
            # watches for R_y crossing 0, cannot see it
            times["stance"] = t - t_td
            return result("foot_lifted", t, touchdown=touchdown, stance_end=r.copy(), **st.fields())
        if at_stop:
            st.scan_point(mode, r)
            break
        sol, fired = _stance_segment(engine, st, mode, r, t, guards)
        if sol.status == -1:
            return result("no_progress", sol.t[-1], f"in stance: {sol.message}", touchdown=touchdown)
        t_pull = st.scan(mode, sol, t)
        if traj is not None:
            traj.append(_stance_samples(p, sol, t, st, mode, yf, w_r))
        if sol.status != 1:
            return result("stance_timeout", sol.t[-1], touchdown=touchdown, **st.fields())
        t_end = sol.t[-1]
        if not engine.natural_takeoff and t_pull < t_end:    # the ground pulled before the end
            times["stance"] = t_pull - t_td
            return result("foot_lifted", t_pull, f"R_y < 0 inside the stance at t = {t_pull:.4f} s",
                          touchdown=touchdown, stance_end=sol.sol(t_pull)[:4], **st.fields())
        y = sol.y[:, -1]
        st.advance(mode, y, t_end, switched=fired is None)
        r, t = y[:4].copy(), t_end
        if fired is None:            # a switch between sticking and sliding: stance goes on
            if st.switches > friction.MAX_SWITCHES:
                return result("no_progress", t, f"in stance: the foot switched between sticking and sliding "
                              f"{st.switches} times", touchdown=touchdown, **st.fields())
            continue
        times["stance"] = t_end - t_td
        if fired.status != OK:
            return result(fired.status, t_end, touchdown=touchdown, stance_end=r.copy(), **st.fields())
        break
    times.setdefault("stance", t - t_td)
    nxt = State(theta=float(r[1]), ldot=float(r[2]), thetadot=float(r[3]), w_r=float(w_r),
                x_foot=float(st.xf), y_ground=float(yf), foot_vx=float(st.vx))
    kw = dict(kw, touchdown=touchdown, **st.fields())
    return StrideResult(status=OK, state=nxt, t_end=t, phase_times=times, energies=energies,
                        trajectory=Trajectory.concat(traj) if traj else None, **kw)


def _stance_segment(engine, st, mode: int, r, t0: float, guards):
    """One stretch of stance in one mode (0: sticking, +-1: sliding that way), to the first
    guard or switch: (the solution, the guard that fired, or None for a switch)."""
    p = engine.params
    if mode == 0:
        def rhs(t, y):
            a = lg.stance_accel(p, y[0], y[1], y[2], y[3])
            return [y[2], y[3], a[0], a[1]]
        y0 = list(r)
    else:
        mus = p.mu * mode

        def rhs(t, y):
            a = lg.slide_accel(p, y[0], y[1], y[2], y[3], mus)
            return [y[2], y[3], a[1], a[2], y[5], a[0], a[3] * y[5]]
        y0 = [*r, st.xf, friction.slide_start(st.vx, mode), 0.0]
    ry = lambda y: st.accel(mode, y)[-1]  # noqa: E731
    watched = {"stop": lambda t, y: y[0] - p.L_to, "lift": lambda t, y: ry(y),
               "fell back": lambda t, y: y[1], "fell forward": lambda t, y: math.pi - y[1]}
    events = [g.event(watched[g.name]) for g in guards]
    switch = friction.switch_event(p, mode)
    if switch is not None:
        events.append(SWITCH.event(switch))
    sol = _solve(rhs, (t0, t0 + STANCE_T_MAX), y0, method=engine.method, rtol=engine.rtol,
                 atol=engine.atol, events=events, dense_output=True)
    fired = None
    if sol.status == 1:
        k = next(i for i, te in enumerate(sol.t_events) if te.size)
        fired = guards[k] if k < len(guards) else None
    return sol, fired
