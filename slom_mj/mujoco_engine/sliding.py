"""The rigid engine's landing and stance with a finite friction: the foot sticks, or slides
with the Coulomb force, on MuJoCo's models.

The thesis's foot never slips, and the pinned stance (`pinned.py`, in C) is that stance.
With a finite `Params.mu` a stride whose landing impulse or stance force leaves the cone
|R_x| <= mu R_y is run again from its touchdown here, as the reference engine runs it
(`friction.Stance` says the rule):

* the landing impulse from MuJoCo's own M and the foot's Jacobian J: the sticking impulse
  where it lies in the cone, else Routh's sliding impulse on the cone's edge
  (`lagrangian.cone_impulse`, with G = J M^-1 J^T from mj_solveM);
* a sticking stretch on the pinned model, stepped by MuJoCo's RK4 as the pinned stance is,
  to the step where the force leaves the cone; the crossing located inside that step on the
  cubic Hermites of the state (Brent's method on mu R_y - |R_x|, the force from MuJoCo's
  `cfrc_int` at each trial);
* a sliding stretch on the sliding model (the pinned model with a slide joint along the
  ground under the leg's hinge, `pinned.stance_model(slide=True)`), its friction force
  applied on that joint: F = -mu sign(v) R_y, and since MuJoCo's R_y depends on F linearly,
  two forward passes at F = 0 and F = 1 give the F that meets the law exactly.  RK4 on it,
  each stage with its own F (MuJoCo's own RK4 would hold an applied force over the step and
  be first order), at the pinned stance's step; the foot's stop (v = 0) and the take-off
  located inside the step as the pinned stance's take-off is.
"""
from __future__ import annotations

import math

import mujoco
import numpy as np

from .. import friction, lagrangian as lg
from ..schedule import STANCE_T_MAX
from ..stride import State, StrideResult
from .checks import MuJoCoWarningError
from .devices import Devices
from .log import StrideLog
from .pinned import STEP_FACTOR, PinnedStance, hermite, stance_model
from .roots import brent


def needs_sliding(p, landing_ratio: float, slip_t: float) -> bool:
    """Whether a pinned stride's friction needs leave the cone (a finite mu, a landing
    impulse beyond it, or a stance force that left it: the pinned loop's first slip time)."""
    return not math.isinf(p.mu) and (landing_ratio > p.mu or not math.isnan(slip_t))


def landing(dev: Devices, q_td, v_td):
    """(v+, P, the foot's horizontal speed after) of the landing with friction mu, from
    MuJoCo's own M and J (the flight model's coordinates): `impacts.rigid`'s sticking
    impulse where |P_x| <= mu P_y (the foot at rest after it), else Routh's
    (`lagrangian.cone_impulse`)."""
    imp, p = dev.impacts, dev.params
    J = imp.foot_jacobian(q_td)
    v_plus, P = imp.rigid(q_td, v_td, J)
    if P[1] <= 0 or abs(P[0]) <= p.mu * P[1]:
        return v_plus, np.array(P), 0.0
    m, d = dev.model, dev.data
    X = np.zeros((2, m.nv))
    mujoco.mj_solveM(m, d, X, np.ascontiguousarray(J))     # M^-1 J^T from MuJoCo's factor of M
    return friction.sliding_landing(J, X, v_td, p.mu)


class SlideStance:
    """The sliding model (qpos: x along the ground from the touchdown, theta, l - L_to, the
    rotor's angle) and its friction law."""

    def __init__(self, pinned: PinnedStance):
        self.params = pinned.params
        self.model = stance_model(pinned.params, pinned.h / STEP_FACTOR, slide=True)
        self.data = mujoco.MjData(self.model)
        self.h = self.model.opt.timestep
        self.b_leg = self.model.body("leg").id

    def _pass(self, q, v, F: float):
        m, d = self.model, self.data
        d.qpos[:], d.qvel[:] = q, v
        d.qfrc_applied[0] = F
        mujoco.mj_forward(m, d)
        mujoco.mj_rnePostConstraint(m, d)
        return d.qacc.copy(), float(d.cfrc_int[self.b_leg, 5])

    def accel(self, q, v, sign: float):
        """(q'', F, R_y) with the Coulomb force F = -mu sign R_y on the slide."""
        mus = self.params.mu * sign
        a0, R0 = self._pass(q, v, 0.0)
        a1, R1 = self._pass(q, v, 1.0)
        F = -mus * R0 / (1.0 + mus * (R1 - R0))
        return a0 + F * (a1 - a0), F, R0 + F * (R1 - R0)

    def step(self, y, sign: float):
        """One classic RK4 step of y = (q (4), v (4), work) with the friction law at each stage."""
        h = self.h

        def f(y):
            a, F, _ = self.accel(y[:4], y[4:8], sign)
            return np.concatenate((y[4:8], a, [F * y[4]]))
        k1 = f(y)
        k2 = f(y + 0.5 * h * k1)
        k3 = f(y + 0.5 * h * k2)
        k4 = f(y + h * k3)
        return y + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)


def slide_model_of(pinned: PinnedStance) -> SlideStance:
    """The sliding model beside a pinned one (made at its first use, then kept)."""
    if pinned.slide is None:
        pinned.slide = SlideStance(pinned)
    return pinned.slide


class _Run:
    """One stance's state across its stretches: the foot's x from the touchdown, its speed,
    the mode, and what friction did (the fields of `friction.Stance`)."""

    def __init__(self, p, t_td: float, x_td: float):
        self.p, self.t, self.x, self.vx, self.x_td = p, t_td, 0.0, 0.0, x_td
        self.fr, self.slip_t, self.slide_time, self.work, self.switches = math.nan, math.nan, 0.0, 0.0, 0

    def count(self, R_x: float, R_y: float) -> None:
        if R_y > 0:
            self.fr = friction.peak(self.fr, abs(R_x) / R_y)

    def fields(self) -> dict:
        return dict(stance_friction_ratio=self.fr, slip_time=self.slip_t, slide_time=self.slide_time,
                    friction_work=self.work)


def stance_result(dev: Devices, pinned: PinnedStance, slide: SlideStance, log: StrideLog, q_td, v_td,
                  t_td: float, H: float, natural: bool) -> StrideResult:
    """The landing (with friction) and the stance from the touchdown (q_td, v_td) at t_td in
    the flight model's coordinates, to the take-off or the end that stops it; `log` holds
    what the stride found before the landing."""
    p, coords = dev.params, dev.coords
    if log.recording:        # the pinned stance's samples are drawn again from the touchdown
        log.rec = [r for r in log.rec if r[3] != "stance"]
    v_plus, P, vx = landing(dev, q_td, v_td)
    log.energies["landing_after"] = coords.energy(q_td, v_plus)
    log.facts["landing_impulse_ratio"] = landing_ratio = friction.impulse_ratio(P[0], P[1])
    x_f = log.touchdown[0]
    if P[1] <= 0:
        return log.fail("landing_bounce", f"vertical impulse {P[1]:.4g} N s", t_td)
    q, qd, w_r = coords.from_mujoco(q_td, v_plus)
    run = _Run(p, t_td, x_f)
    run.vx = vx
    qB = np.array([q[3], q[2] - p.L_to, q_td[coords.iq["rotor"]]])
    vB = np.array([qd[3], qd[2], w_r - qd[3]])
    if not natural and qB[1] >= 0.0 and vB[1] > 0.0:     # landed at the stop: a stance of no length
        end = "takeoff"
        if run.vx != 0.0:
            run.slip_t = t_td
    else:
        end, qB, vB = _stretches(pinned, slide, run, log, dev, qB, vB, natural)
    log.facts.update(run.fields())
    log.friction_ratio = friction.peak(landing_ratio, run.fr)
    log.slip = run.x
    log.times["stance"] = run.t - t_td
    if end == "takeoff":
        th, s, _ = qB
        thd, sd, rotd = vB
        nxt_state = State(theta=float(th), ldot=float(sd), thetadot=float(thd), w_r=float(thd + rotd),
                          x_foot=float(x_f + run.x), y_ground=float(H), foot_vx=float(run.vx))
        return log.done(nxt_state, run.t)
    if end == "lifted":
        log.facts["stance_end"] = np.array([qB[1] + p.L_to, qB[0]])
        return log.fail("foot_lifted", f"R_y <= 0 at t = {run.t:.4f} s", run.t)
    if end == "broken":
        raise MuJoCoWarningError(f"MuJoCo produced a non-finite state in the stance at t={run.t:.4f} s")
    if end == "switches":
        return log.fail("no_progress", f"in stance: the foot switched between sticking and sliding "
                        f"{run.switches} times", run.t)
    return log.fail({"fell": "fell", "timeout": "stance_timeout"}[end], "", run.t)


def _stretches(pinned: PinnedStance, slide: SlideStance, run: _Run, log: StrideLog, dev: Devices, qB, vB,
               natural: bool):
    """Sticking and sliding stretches, each to its end, until one ends the stance: (how it
    ended, qB, vB there)."""
    nxt = None
    while True:
        mode = _mode(pinned, run, qB, vB, nxt)
        if mode != 0 and math.isnan(run.slip_t):
            run.slip_t = run.t
        if mode == 0:
            end, qB, vB = _stick(pinned, run, log, dev, qB, vB, natural)
        else:
            end, qB, vB = _slide(slide, run, log, dev, qB, vB, mode, natural)
        if end != "switch":
            return end, qB, vB
        run.switches += 1
        if run.switches > friction.MAX_SWITCHES:
            return "switches", qB, vB
        nxt = -_sign(_stick_force(pinned, qB, vB)[0]) if mode == 0 else None   # stuck: slide away from the force
        if mode != 0:
            run.vx = 0.0


def _sign(v: float) -> int:
    return 1 if v > 0 else -1


def _stick_force(pinned: PinnedStance, qB, vB) -> tuple[float, float]:
    pinned.data.qpos[:], pinned.data.qvel[:] = qB, vB
    mujoco.mj_forward(pinned.model, pinned.data)
    return pinned.reaction()


def _mode(pinned: PinnedStance, run: _Run, qB, vB, nxt) -> int:
    """The mode of the next stretch (`friction.Stance.mode_at`'s rule)."""
    if nxt is not None:
        return nxt
    if run.vx != 0.0:
        return _sign(run.vx)
    R_x, R_y = _stick_force(pinned, qB, vB)
    if R_y <= 0 or abs(R_x) <= run.p.mu * R_y:
        return 0
    return -_sign(R_x)


def _record(log: StrideLog, dev: Devices, run: _Run, x: float, vx: float, qB, vB) -> None:
    """A trajectory sample of the stance at the state (x, vx; qB, vB)."""
    if not log.recording:
        return
    p = dev.params
    th, s, rot = qB
    thd, sd, rotd = vB
    q, qd = lg.stance_q(p, run.x_td + x, log.touchdown[1], s + p.L_to, th, sd, thd)
    qd[0] += vx
    qpos, qvel = dev.coords.to_mujoco(q, qd, thd + rotd, rot)
    log.rec.append((run.t, qpos, qvel, "stance"))


def _stick(pinned: PinnedStance, run: _Run, log: StrideLog, dev: Devices, qB, vB, natural: bool):
    """A sticking stretch on the pinned model, stepped as the pinned stance is, to the first
    end: ("takeoff" | "lifted" | "fell" | "timeout" | "broken" | "switch", qB, vB there)."""
    mB, dB, h, mu = pinned.model, pinned.data, pinned.h, run.p.mu
    dB.qpos[:], dB.qvel[:] = qB, vB
    dB.time = t_start = t_prev = run.t
    prev = None                # the state at the last step's start (none before the first step)
    while True:
        mujoco.mj_forward(mB, dB)
        R_x, R_y = pinned.reaction()
        run.t = float(dB.time)
        _record(log, dev, run, run.x, 0.0, dB.qpos, dB.qvel)
        cur = (dB.qpos.copy(), dB.qvel.copy(), dB.qacc.copy())
        if R_y <= 0.0:
            return "lifted", cur[0], cur[1]
        if abs(R_x) > mu * R_y:
            if prev is None:          # outside the cone from the stretch's start
                return "switch", cur[0], cur[1]
            return ("switch",) + _cone_exit(pinned, prev, cur, mu, run, t_prev)
        run.count(R_x, R_y)
        prev, t_prev = cur, run.t
        mujoco.mj_step(mB, dB)
        dev.stepper.steps_taken += 1
        if not (np.all(np.isfinite(dB.qpos)) and np.all(np.isfinite(dB.qvel))) or dB.warning.number.any():
            return "broken", dB.qpos.copy(), dB.qvel.copy()
        if not natural and prev[0][1] < 0.0 <= dB.qpos[1]:
            q1, v1 = dB.qpos.copy(), dB.qvel.copy()
            mujoco.mj_forward(mB, dB)
            s = brent(lambda s: hermite(prev[0][1], q1[1], prev[1][1], v1[1], h, s), 0.0, 1.0, 1e-15)
            nxt = (q1, v1, dB.qacc.copy())
            qB, vB = _between(prev, nxt, h, s)
            qB[1] = 0.0
            R_x, R_y = _stick_force(pinned, qB, vB)
            if R_y > 0 and abs(R_x) > mu * R_y:     # the force left the cone before the take-off
                return ("switch",) + _cone_exit(pinned, prev, nxt, mu, run, t_prev, s)
            run.t = float(t_prev + s * h)
            run.count(R_x, R_y)
            return "takeoff", qB, vB
        if not 0.0 < dB.qpos[0] < math.pi:
            run.t = float(dB.time)
            return "fell", dB.qpos.copy(), dB.qvel.copy()
        if dB.time - t_start > STANCE_T_MAX:
            run.t = float(dB.time)
            return "timeout", dB.qpos.copy(), dB.qvel.copy()


def _between(a, b, h: float, s: float):
    """The state at the fraction s of a step from a = (q, v, acc) to b: the Hermites of q
    (with v) and v (with acc)."""
    n = len(a[0])
    q = np.array([hermite(a[0][i], b[0][i], a[1][i], b[1][i], h, s) for i in range(n)])
    v = np.array([hermite(a[1][i], b[1][i], a[2][i], b[2][i], h, s) for i in range(n)])
    return q, v


def _cone_exit(pinned: PinnedStance, a, b, mu: float, run: _Run, t_a: float, s_end: float = 1.0):
    """Where inside the step from a (at t_a) to b, before its fraction s_end, the pinned
    stance's force leaves the cone: the state there, the clock moved to it."""
    h = pinned.h

    def g(s):
        R_x, R_y = _stick_force(pinned, *_between(a, b, h, s))
        return mu * R_y - abs(R_x)
    s = brent(g, 0.0, s_end, 1e-15)
    qB, vB = _between(a, b, h, s)
    run.t = float(t_a + s * h)
    run.count(*_stick_force(pinned, qB, vB))
    return qB, vB


def _slide(slide: SlideStance, run: _Run, log: StrideLog, dev: Devices, qB, vB, sign: int, natural: bool):
    """A sliding stretch on the sliding model, RK4 with the friction law at each stage, to
    the first end ("switch": the foot stopped)."""
    h = slide.h
    y = np.concatenate(([run.x], qB, [friction.slide_start(run.vx, sign)], vB, [0.0]))
    t0 = run.t
    while True:
        a, F, R_y = slide.accel(y[:4], y[4:8], sign)
        _record(log, dev, run, y[0], y[4], y[1:4], y[5:8])
        if R_y <= 0.0:
            return _leave(run, y, t0, "lifted")
        run.count(F, R_y)
        y1 = slide.step(y, sign)
        dev.stepper.steps_taken += 1
        if not np.all(np.isfinite(y1)):
            return _leave(run, y1, t0, "broken")
        a1, F1, _ = slide.accel(y1[:4], y1[4:8], sign)
        ends = []
        if not natural and y[2] < 0.0 <= y1[2]:
            ends.append((brent(lambda s: hermite(y[2], y1[2], y[6], y1[6], h, s), 0.0, 1.0, 1e-15), "takeoff"))
        if sign * y1[4] <= 0.0:
            ends.append((brent(lambda s: hermite(y[4], y1[4], a[0], a1[0], h, s), 0.0, 1.0, 1e-15), "switch"))
        if ends:
            s, end = min(ends)
            q, v = _between((y[:4], y[4:8], a), (y1[:4], y1[4:8], a1), h, s)
            ym = np.concatenate((q, v, [hermite(y[8], y1[8], F * y[4], F1 * y1[4], h, s)]))
            if end == "takeoff":
                ym[2] = 0.0
            else:
                ym[4] = 0.0
            run.t = run.t + s * h
            _, F_m, R_m = slide.accel(ym[:4], ym[4:8], sign)
            run.count(F_m, R_m)
            return _leave(run, ym, t0, end)
        y = y1
        run.t = run.t + h
        if not 0.0 < y[1] < math.pi:
            return _leave(run, y, t0, "fell")
        if run.t - t0 > STANCE_T_MAX:
            return _leave(run, y, t0, "timeout")


def _leave(run: _Run, y, t0: float, end: str):
    run.x, run.vx, run.work = float(y[0]), float(y[4]), run.work + float(y[8])
    run.slide_time += run.t - t0
    return end, np.array(y[1:4]), np.array(y[5:8])
