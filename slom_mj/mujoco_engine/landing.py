"""Flight phase 3, the landing impact and stance on the MuJoCo engine.

* flight phase 3: latched at L_d, stepped in one batch up to a few steps before the
  predicted touchdown, then step by step until the foot crosses the landing ground;
* touchdown located inside the step (the state is rewound to the crossing), the latch
  released, contacts on: MuJoCo's contact constraint performs the landing impact;
* stance until l = L_to, located inside the step: the next standard position.
"""
from __future__ import annotations

import math

import numpy as np

from .. import friction
from ..stride import State, StrideResult
from .devices import FLIGHT_T_MAX, Devices
from .log import StrideLog

STANCE_T_MAX = 5.0
LANDING_IMPACT_STEPS = 3   # the landing energy is read this many steps after touchdown
STANCE_CHUNK = 16          # stance steps per call between event checks
LIFT_TOL = 1e-4            # m: a foot this far above its touchdown height has lifted


def _flight3(dev: Devices, log: StrideLog, H: float, t3: float):
    """Step to the first step end with the foot at or below H.  Returns (z0, q0, t0) of
    the step before the crossing, or a failure."""
    d = dev.data
    t_pred = dev.predict_touchdown(H)
    if not math.isfinite(t_pred):
        return log.fail("no_landing")
    log.steps(max(0, int(t_pred / dev.dt) - 3), "flight3")
    while True:
        if d.time - t3 > FLIGHT_T_MAX:
            return log.fail("no_landing")
        z0 = dev.foot()[1]
        q0 = d.qpos.copy()
        t0 = d.time
        log.step("flight3")
        if not 0 < d.qpos[dev.iq["pitch"]] < math.pi:
            return log.fail("fell", "tumbled in flight phase 3")
        if dev.foot()[1] <= H:
            return z0, q0, t0


def land_and_stance(dev: Devices, log: StrideLog, ds: float, H: float, t3: float,
                    slip_tol: float, natural_takeoff: bool, pinned=None) -> StrideResult:
    """Flight phase 3, then the landing and the stance: on the pinned-foot model
    (`pinned.py`, the default) or, with `pinned` None, on MuJoCo's foot contact."""
    p, d, dt = dev.params, dev.data, dev.dt
    dev.latch(-ds)
    crossing = _flight3(dev, log, H, t3)
    if isinstance(crossing, StrideResult):
        return crossing
    z0, q0, t0 = crossing
    z1 = dev.foot()[1]
    dev.check()
    alpha = (z0 - H) / (z0 - z1)
    v_half, a = d.qvel.copy(), d.qacc.copy()
    q_td = q0 + alpha * (d.qpos - q0)
    v_td = v_half + (alpha - 0.5) * dt * a
    log.times["flight3"] = t0 + alpha * dt - t3
    if pinned is not None:
        log.trim(1)
        from .pinned import land_and_stance as pinned_stance
        return pinned_stance(dev, log, pinned, q_td, v_td, t0 + alpha * dt, H, natural_takeoff)
    log.energies["landing_before"] = dev.coords.energy(q_td, v_td)
    log.extra["landing_state"] = dev.coords.from_mujoco(q_td, v_td)[:2]
    # Rewind to the touchdown instant.  The stored (half-step) velocity is taken with the
    # acceleration of the dynamics after the event (latch released, no contact yet): the
    # contact constraint then projects it exactly as the rigid impact would.
    log.trim(1)
    dev.start_impact(q_td, v_td, t0 + alpha * dt, contact=True, limit=False,
                     steps=LANDING_IMPACT_STEPS, zero_leg=False)
    x_td, z_td = dev.foot()
    log.touchdown = (x_td, z_td)
    t_td = d.time
    # Landing impact and stance: latch released, contacts on, the stop off until l = L_to.
    d.ctrl[:] = 0.0
    dev.flags(contact=True, limit=False)
    i_leg, i_pitch = dev.iq["leg"], dev.iq["pitch"]
    fr = 0.0
    impulse = np.zeros(2)          # the contact's (normal, tangential) impulse over the impact
    cone = float(dev.model.geom_friction[dev.model.geom("foot").id][0])
    n = 0
    chunk = STANCE_CHUNK
    f_prev = l_prev = 0.0
    while True:
        if chunk > 1 and n >= LANDING_IMPACT_STEPS and not natural_takeoff:
            # a chunk of steps in one call; on any event, go back and step singly
            dev.save()
            log.steps(chunk, "stance")
            x_f, z_f = dev.foot()
            if (d.qpos[i_leg] < 0.0 and d.time - t_td <= STANCE_T_MAX
                    and 0 < d.qpos[i_pitch] < math.pi
                    and abs(x_f - x_td) <= slip_tol and z_f - z_td <= LIFT_TOL):
                n += chunk
                fr = max(fr, dev.friction_ratio())
                continue
            dev.restore(chunk)
            log.trim(chunk)
            chunk = 1
        q0 = d.qpos.copy()
        t0 = d.time
        log.step("stance")
        n += 1
        f = dev.contact_force()
        if n <= LANDING_IMPACT_STEPS:
            impulse += dt * np.array([f[0], math.hypot(f[1], f[2])])
        if f[0] > 0 and math.hypot(f[1], f[2]) >= (1 - 1e-6) * cone * f[0]:
            # the soft contact can hold no more: the no-slip foot is not being simulated
            where = "landing impact" if n <= LANDING_IMPACT_STEPS else "stance"
            return log.fail("simulation_error", f"the foot contact reached its friction cone (mu = {cone:g} "
                            f"in the model) in the {where} at t={d.time:.4f} s")
        if n == LANDING_IMPACT_STEPS:
            log.energies["landing_after"] = dev.coords.energy(d.qpos, d.qvel + 0.5 * dt * d.qacc)
        if natural_takeoff:
            # the contact force of a step belongs to the positions it started from
            f_n, l_n = dev.normal_force(), q0[i_leg] + p.L_to
            if n > LANDING_IMPACT_STEPS and f_n <= 0.0:
                w = f_prev / (f_prev - f_n)
                log.extra["stance_end"] = np.array([l_prev + w * (l_n - l_prev), q0[i_pitch]])
                return log.fail("foot_lifted", "natural take-off")
            f_prev, l_prev = f_n, l_n
        elif d.qpos[i_leg] >= 0.0 and n > 1:
            break
        if d.time - t_td > STANCE_T_MAX:
            return log.fail("stance_timeout")
        if not 0 < d.qpos[i_pitch] < math.pi:
            return log.fail("fell")
        x_f, z_f = dev.foot()
        if abs(x_f - x_td) > slip_tol:
            return log.fail("slipped", f"foot moved {x_f - x_td:+.4g} m")
        if z_f - z_td > LIFT_TOL:
            return log.fail("foot_lifted", f"foot {z_f - z_td:.3g} m above the ground")
        fr = max(fr, dev.friction_ratio())
    alpha = (0.0 - q0[i_leg]) / (d.qpos[i_leg] - q0[i_leg])
    q_end = q0 + alpha * (d.qpos - q0)
    v_end = d.qvel + (alpha - 0.5) * dt * d.qacc
    log.times["stance"] = t0 + alpha * dt - t_td
    log.friction_ratio = fr
    q, qd, w_r = dev.coords.from_mujoco(q_end, v_end)
    log.extra["foot_slip"] = dev.foot()[0] - x_td
    nxt = State(theta=float(q[3]), ldot=float(qd[2]), thetadot=float(qd[3]), w_r=w_r,
                x_foot=float(x_td), y_ground=float(H))
    log.extra["touchdown_time"] = t_td
    res = log.done(nxt, t0 + alpha * dt)
    landing = impulse[1] / impulse[0] if impulse[0] > 0 else math.nan
    return friction.judge(p, res, landing, fr, t_td)
