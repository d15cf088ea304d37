"""Friction at the foot: one rule for the rigid engines (Coulomb's, with Params.mu).

The thesis's foot never slips (mu = inf): the landing impulse P and the stance force R take
whatever direction the no-slip constraint needs.  With a finite mu the foot holds only
while the ground's force stays in the cone |R_x| <= mu R_y; otherwise it slides, with the
force on the cone's edge against its motion, and sticks again where its speed reaches 0 and
the force that holds it lies in the cone.  The landing impulse is Routh's for a planar
inelastic impact (`landing_impulse`); the stance switches between sticking and sliding at
events located exactly (`Stance`).  A slide is physics, not a failure: a stride reports how
far the foot slid (`slip`), when it first slid (`slip_time`), for how long (`slide_time`),
the work friction did (`friction_work`, J) and the foot's speed at the take-off
(`State.foot_vx`).  The mujoco-contact engine's foot slides on MuJoCo's own friction cone.

Every stride reports the friction it used: `StrideResult.friction_ratio` is the peak over
the landing impulse and the stance, and each part has its own field
(`landing_impulse_ratio`, `stance_friction_ratio`); with mu = inf that is what the no-slip
foot needs.
"""
from __future__ import annotations

import math

import numpy as np

from . import lagrangian as lg
from .params import Params
from .stride import SimulationError


def peak(*ratios: float) -> float:
    """The largest of the ratios that are known (nan when none is)."""
    known = [r for r in ratios if r is not None and not math.isnan(r)]
    return max(known) if known else math.nan


def impulse_ratio(P_x: float, P_y: float) -> float:
    """|P_x / P_y| of a landing impulse (nan when it has no vertical part)."""
    return abs(P_x / P_y) if P_y != 0 else math.nan


def fields(landing_ratio: float, stance_ratio: float) -> dict:
    """A result's friction fields: each part's ratio and their peak."""
    return dict(landing_impulse_ratio=landing_ratio, stance_friction_ratio=stance_ratio,
                friction_ratio=peak(landing_ratio, stance_ratio))


# --- the reference engine's friction: the landing impulse on the cone, stick and slip --
PULL_TOL = 1e-9     # of the weight: R_y below -PULL_TOL M g inside a stance is a pull
MAX_SWITCHES = 64   # stick-slip switches one stance may make (a stance makes 0 to 3)
# A slide that starts from rest starts at this speed in its direction (m/s): its stop (the
# speed falling through 0) needs a sign to leave from, or a first step that carries the
# speed back through 0 finds its root at the start.  Under the integrators' atol: the foot
# moves less than 1e-13 m more over a stance.
SLIDE_START_SPEED = 1e-12


def slide_start(vx: float, mode: int) -> float:
    """The speed a stretch in `mode` starts from: a slide from rest at SLIDE_START_SPEED."""
    return mode * SLIDE_START_SPEED if mode != 0 and vx == 0.0 else vx


def landing_impulse(p: Params, q, qd_minus):
    """The landing impact with friction mu: (q'+, P, the foot's horizontal speed after).

    The sticking impulse (the foot-position constraint, `lagrangian.impact`) where it lies
    in the cone |P_x| <= mu P_y (always with mu = inf: the thesis's landing, to the bit);
    otherwise the foot slides through the impact, P on the cone's edge (Routh's method,
    `lagrangian.cone_impulse`).  P is the ground's impulse on the foot (P_y > 0 pushes)."""
    J = lg.foot_jacobian(p, q)
    qd_plus, lam = lg.impact(p, q, qd_minus, J)
    P = -lam
    if P[1] <= 0 or abs(P[0]) <= p.mu * P[1]:
        return qd_plus, P, 0.0
    return sliding_landing(J, np.linalg.solve(lg.mass_matrix(p, q), J.T).T, qd_minus, p.mu)


def sliding_landing(J, X, v_minus, mu: float):
    """Routh's sliding landing impulse (`lagrangian.cone_impulse`) from the foot's Jacobian
    J (2 rows) and X = M^-1 J^T (as rows) in any engine's coordinates: (v+, P, the foot's
    horizontal speed after); a jam is a SimulationError (`jam`)."""
    G = J @ X.T
    w = J @ np.asarray(v_minus, dtype=float)
    P_x, P_y, ok = lg.cone_impulse(G[0, 0], G[0, 1], G[1, 1], w[0], w[1], mu)
    if not ok:
        raise jam(mu)
    P = np.array([P_x, P_y])
    v_plus = np.asarray(v_minus, dtype=float) + X.T @ P
    return v_plus, P, float((J @ v_plus)[0])


def jam(mu: float) -> SimulationError:
    """The error of a landing that sliding cannot stop (Painleve's paradox)."""
    return SimulationError(f"the landing with mu = {mu:g} jams: sliding cannot stop the foot's approach "
                           "(the rigid impact law has no solution; Painleve's paradox)")


class Stance:
    """The reference stance's friction bookkeeping, segment by segment: where the foot is
    (`xf`) and how fast it slides (`vx`), the mode each segment runs in (0: sticking, +1 or
    -1: sliding that way), and what the stance did with friction: the peak |R_x / R_y|
    (`fr`), the first instant it slid (`slip_t`), the time it slid, the work friction did
    on it (J, <= 0) and the switches between sticking and sliding.

    The rule: a foot that slides goes on sliding until its speed reaches 0, then sticks if
    the force that holds it lies in the cone |R_x| <= mu R_y, else slides back; a foot that
    sticks slides when the force it needs leaves the cone, away from that force."""

    def __init__(self, p: Params, t_td: float, xf: float, vx: float):
        self.p, self.xf, self.vx, self.x_td = p, float(xf), float(vx), float(xf)
        self.fr, self.slip_t, self.slide_time, self.work = math.nan, math.nan, 0.0, 0.0
        self.switches, self.t0 = 0, t_td
        self._next: int | None = None

    def accel(self, mode: int, y) -> tuple:
        """The accelerations and (R_x, R_y) at y (stance coordinates first) in this mode."""
        if mode == 0:
            return lg.stance_accel(self.p, y[0], y[1], y[2], y[3])
        return lg.slide_accel(self.p, y[0], y[1], y[2], y[3], self.p.mu * mode)

    def mode_at(self, r) -> int:
        """The mode the next segment runs in, from the stance state r = (l, theta, l', theta')."""
        mode = self._next
        if mode is None:
            if self.vx != 0.0:
                mode = 1 if self.vx > 0 else -1
            else:
                mode = self._stick_or_slide(r)
        self._next = None
        if mode != 0 and math.isnan(self.slip_t):
            self.slip_t = self.t0
        return mode

    def _stick_or_slide(self, r) -> int:
        R_x, R_y = lg.stance_accel(self.p, r[0], r[1], r[2], r[3])[2:]
        if R_y <= 0 or abs(R_x) <= self.p.mu * R_y:
            return 0
        return -1 if R_x > 0 else 1

    def scan(self, mode: int, sol, t0: float) -> float:
        """From 201 points of the segment's dense solution: the peak |R_x / R_y| where the
        ground pushes (into `fr`), and the first point where the ground would pull (nan if
        none): a pull too brief for the lift event, which looks for a sign change between
        the integrator's steps, to see."""
        ts = np.linspace(t0, sol.t[-1], 201)
        ys = sol.sol(ts)
        forces = np.array([self.accel(mode, ys[:, i])[-2:] for i in range(ys.shape[1])])
        pulls = np.flatnonzero(forces[:, 1] < -PULL_TOL * self.p.M * self.p.g)
        pushing = forces[:, 1] > 0
        if np.any(pushing):
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = np.abs(forces[:, 0] / forces[:, 1])
            self.fr = peak(self.fr, float(np.nanmax(np.where(pushing, ratio, np.nan))))
        return float(ts[pulls[0]]) if pulls.size else math.nan

    def scan_point(self, mode: int, r) -> None:
        """`scan` of a stance of no length (the landing at the stop)."""
        R_x, R_y = self.accel(mode, r)[-2:]
        if R_y > 0:
            self.fr = peak(self.fr, abs(R_x / R_y))

    def advance(self, mode: int, y, t_end: float, switched: bool) -> None:
        """Take in a segment's end state y; `switched`: it ended at a stick-slip switch."""
        if mode != 0:
            self.xf, self.vx, self.work = float(y[4]), float(y[5]), self.work + float(y[6])
            self.slide_time += t_end - self.t0
        self.t0 = t_end
        if not switched:
            return
        self.switches += 1
        if mode == 0:    # the force left the cone: slide away from it
            R_x = lg.stance_accel(self.p, y[0], y[1], y[2], y[3])[2]
            self._next = -1 if R_x > 0 else 1
        else:            # the foot stopped: it sticks, or slides back
            self.vx = 0.0
            self._next = self._stick_or_slide(y)

    def full_q(self, mode: int, y, yf: float):
        """(q, q') of the hopper at the segment's state y."""
        if mode == 0:
            return lg.stance_q(self.p, self.xf, yf, y[0], y[1], y[2], y[3])
        q, qd = lg.stance_q(self.p, y[4], yf, y[0], y[1], y[2], y[3])
        qd[0] += y[5]
        return q, qd

    def fields(self) -> dict:
        """The result's friction fields from the stance."""
        return dict(stance_friction_ratio=self.fr, slip=self.xf - self.x_td, slip_time=self.slip_t,
                    slide_time=self.slide_time, friction_work=self.work)


def switch_event(p: Params, mode: int):
    """The event function of a switch out of this mode (None with mu = inf: the foot never
    slides): sticking, mu R_y - |R_x| falling through 0; sliding, the speed reaching 0."""
    if math.isinf(p.mu):
        return None
    if mode == 0:
        def leave_cone(t, y):
            R_x, R_y = lg.stance_accel(p, y[0], y[1], y[2], y[3])[2:]
            return p.mu * R_y - abs(R_x)
        return leave_cone
    return lambda t, y: mode * y[5]
