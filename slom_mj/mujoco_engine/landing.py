"""Flight phase 3, the landing impact and stance on the MuJoCo engine.

* flight phase 3: latched at L_d, stepped in one batch up to a few steps before the
  predicted touchdown, then step by step until the foot crosses the landing ground;
* touchdown located inside the step (the state is rewound to the crossing), the latch
  released, contacts on: MuJoCo's contact constraint performs the landing impact;
* stance until l = L_to, located inside the step: the next standard position.  The foot
  may slide (MuJoCo's friction cone, with Params.mu): its travel is the stride's slip, and
  the next standard position stands where the foot ended.
"""
from __future__ import annotations

from dataclasses import replace
import math

import mujoco
import numpy as np

from .. import friction
from ..schedule import FLIGHT_T_MAX, STANCE_T_MAX
from ..errors import InputError
from ..stride import SimulationError, State, StrideResult
from .devices import Devices
from .log import StrideLog
from .pinned import hermite
from .roots import brent
from .touchdown import predict_touchdown

LANDING_IMPACT_STEPS = 3   # the landing energy is read this many steps after touchdown
STANCE_CHUNK = 16          # stance steps per call between event checks
LIFT_TOL = 1e-4            # m: a foot this far above its touchdown height has lifted
# The deepest the foot may go into the ground in a landing and stance.  Measured from the
# nominal state over Delta s 0.05 and 0.15 m, landing heights +0.3 to -0.9 m and mu inf and
# 0.3, at every timestep from 2 ms to 62.5 us: at most 0.24 mm (0.5 ms, mu 0.3, H = -0.5 m).
# A pyramidal cone with the no-slip friction let it sink 94 mm, and the stride still read
# "ok"; 5 mm, 20 times the largest measured, is a contact that no longer holds the foot.
PENETRATION_MAX = 5e-3


def _flight3(dev: Devices, log: StrideLog, H: float, t3: float, lib):
    """Step to the first step end with the foot at or below H.  Returns (z0, q0, t0) of
    the step before the crossing, or a failure."""
    d = dev.data
    t_pred = predict_touchdown(dev, H, lib)
    if not math.isfinite(t_pred):
        return log.fail("no_landing")
    log.steps(max(0, int(t_pred / dev.stepper.dt) - 3), "flight3")
    while True:
        if d.time - t3 > FLIGHT_T_MAX:
            return log.fail("no_landing")
        z0 = dev.sensors.foot()[1]
        q0 = d.qpos.copy()
        t0 = d.time
        log.step("flight3")
        if not 0 < d.qpos[dev.coords.iq["pitch"]] < math.pi:
            return log.fail("fell", "tumbled in flight phase 3")
        if dev.sensors.foot()[1] <= H:
            return z0, q0, t0


def land_and_stance(dev: Devices, log: StrideLog, ds: float, H: float, t3: float,
                    natural_takeoff: bool, lib=None) -> StrideResult:
    """Flight phase 3 with the leg latched at L_to - ds, then the landing and the stance on
    MuJoCo's foot contact, to the standard position (or, with natural_takeoff, to where the
    ground stops pushing).  The foot may slide: its travel is the stride's `slip`.  `lib`:
    the native library, which predicts the touchdown in C."""
    p, d, dt = dev.params, dev.data, dev.stepper.dt
    check_contact_settings(dev.model)
    dev.world.latch(-ds)
    crossing = _flight3(dev, log, H, t3, lib)
    if isinstance(crossing, StrideResult):
        return crossing
    z0, q0, t0 = crossing
    z1 = dev.sensors.foot()[1]
    dev.stepper.check()
    alpha = (z0 - H) / (z0 - z1)
    v_half, a = d.qvel.copy(), d.qacc.copy()
    q_td = q0 + alpha * (d.qpos - q0)
    v_td = v_half + (alpha - 0.5) * dt * a
    log.times["flight3"] = t0 + alpha * dt - t3
    log.energies["landing_before"] = dev.coords.energy(q_td, v_td)
    log.facts["landing_state"] = dev.coords.from_mujoco(q_td, v_td)[:2]
    # Rewind to the touchdown instant.  The stored (half-step) velocity is taken with the
    # acceleration of the dynamics after the event (latch released, no contact yet): the
    # contact constraint then projects it exactly as the rigid impact would.
    log.trim(1)
    dev.impacts.start(q_td, v_td, t0 + alpha * dt, contact=True, limit=False,
                      steps=LANDING_IMPACT_STEPS, zero_leg=False)
    x_td, z_td = dev.sensors.foot()
    log.touchdown = (x_td, z_td)
    vz_td = abs(float((dev.impacts.foot_jacobian(q_td) @ v_td)[1]))
    t_td = d.time
    log.facts["touchdown_time"] = t_td
    if log.recording:
        log.rec.append((t_td, q_td.copy(), np.asarray(v_td, dtype=float).copy(), "stance"))
    # Landing impact and stance: latch released, contacts on, the stop off until l = L_to.
    d.ctrl[:] = 0.0
    dev.world.flags(contact=True, limit=False)
    i_leg, i_pitch = dev.coords.iq["leg"], dev.coords.iq["pitch"]
    fr = 0.0
    impulse = np.zeros(2)          # the contact's (normal, tangential) impulse over the impact
    n = 0
    chunk = STANCE_CHUNK
    f_prev = l_prev = 0.0
    impact_done = False

    def fail(status: str, detail: str = "") -> StrideResult:
        log.slip = dev.sensors.foot()[0] - x_td      # the foot's travel up to the failure
        check_penetration(log.penetration)
        return _with_friction(log.fail(status, detail), impulse, fr)

    while True:
        if chunk > 1 and impact_done and not natural_takeoff:
            # a chunk of steps in one call; on any event, go back and step singly
            dev.stepper.save()
            log.steps(chunk, "stance")
            z_f = dev.sensors.foot()[1]
            if (d.qpos[i_leg] < 0.0 and d.time - t_td <= STANCE_T_MAX
                    and 0 < d.qpos[i_pitch] < math.pi and z_f - z_td <= LIFT_TOL):
                n += chunk
                fr = max(fr, dev.sensors.friction_ratio())
                log.penetration = max(log.penetration, dev.sensors.penetration())
                continue
            dev.stepper.restore(chunk)
            log.trim(chunk)
            chunk = 1
        q0, v0_s = d.qpos.copy(), d.qvel.copy()
        t0 = d.time
        log.step("stance")
        n += 1
        log.penetration = max(log.penetration, dev.sensors.penetration())
        f = dev.sensors.contact_force()
        if n <= LANDING_IMPACT_STEPS:
            impulse += dt * np.array([f[0], math.hypot(f[1], f[2])])
        if n == LANDING_IMPACT_STEPS:
            log.energies["landing_after"] = dev.coords.energy(d.qpos, d.qvel + 0.5 * dt * d.qacc)
        if not impact_done:
            vz = abs(float((dev.impacts.foot_jacobian(d.qpos) @ (d.qvel + 0.5 * dt * d.qacc))[1]))
            if vz <= 0.01 * vz_td and log.impact_steps == 0:
                log.impact_steps = n
            impact_done = n >= LANDING_IMPACT_STEPS and log.impact_steps > 0
        if natural_takeoff:
            # the contact force of a step belongs to the positions it started from
            f_n, l_n = dev.sensors.normal_force(), q0[i_leg] + p.L_to
            if n > LANDING_IMPACT_STEPS and f_n <= 0.0:
                w = f_prev / (f_prev - f_n)
                log.facts["stance_end"] = np.array([l_prev + w * (l_n - l_prev), q0[i_pitch]])
                return fail("foot_lifted", "natural take-off")
            f_prev, l_prev = f_n, l_n
        elif d.qpos[i_leg] >= 0.0 and (q0[i_leg] < 0.0 or (n >= LANDING_IMPACT_STEPS and d.qvel[i_leg] > 0)):
            break     # l reaches L_to from below (or, landed at the stop, the leg extends)
        if d.time - t_td > STANCE_T_MAX:
            return fail("stance_timeout")
        if not 0 < d.qpos[i_pitch] < math.pi:
            return fail("fell")
        z_f = dev.sensors.foot()[1]
        if z_f - z_td > LIFT_TOL:
            return fail("foot_lifted", f"foot {z_f - z_td:.3g} m above the ground")
        fr = max(fr, dev.sensors.friction_ratio())
    # The take-off (l = L_to) inside the last step, by cubic Hermite interpolation: in q with
    # the velocities at both ends, in v with the accelerations (MuJoCo's stored velocity is
    # half a step behind: v(t) = v_stored + dt/2 a).  A linear reading of the step left a
    # jump of about 7e-4 in ldot wherever the stance gained a step (Delta s = 0.15 m).
    a0 = d.qacc.copy()
    v0 = v0_s + 0.5 * dt * a0
    q1 = d.qpos.copy()
    mujoco.mj_forward(dev.model, d)
    a1 = d.qacc.copy()
    v1 = d.qvel + 0.5 * dt * a1
    if q0[i_leg] < 0.0:
        s = float(brent(lambda s: hermite(q0[i_leg], q1[i_leg], v0[i_leg], v1[i_leg], dt, s), 0.0, 1.0, 1e-15))
    else:     # landed at the stop and never compressed: the stance ends where the leg extends
        s = 0.0
    q_end = hermite(q0, q1, v0, v1, dt, s)
    v_end = hermite(v0, v1, a0, a1, dt, s)
    q_end[i_leg] = 0.0
    log.times["stance"] = t0 + s * dt - t_td
    if log.recording:
        log.rec[-1] = (t0 + s * dt, q_end, v_end.copy(), "stance")
    check_penetration(log.penetration)
    q, qd, w_r = dev.coords.from_mujoco(q_end, v_end)
    x_end = dev.coords.foot(q_end)[0]
    log.slip = x_end - x_td
    nxt = State(theta=float(q[3]), ldot=float(qd[2]), thetadot=float(qd[3]), w_r=w_r,
                x_foot=float(x_end), y_ground=float(H))
    return _with_friction(log.done(nxt, t0 + s * dt), impulse, fr)


def check_penetration(depth: float) -> None:
    """A stance whose foot went deeper than PENETRATION_MAX is no stance: SimulationError."""
    if depth > PENETRATION_MAX:
        raise SimulationError(f"the foot sank {depth * 1e3:.3g} mm into the ground in the landing and stance "
                              f"(at most {PENETRATION_MAX * 1e3:g} mm: MuJoCo's contact no longer holds it; "
                              "check the model's contact settings, such as its cone and friction)")


def check_contact_settings(model) -> None:
    """Contact settings that give no stance: a pyramidal cone with the no-slip friction (its
    pyramid lets the foot sink 94 mm) is refused, naming both."""
    from .model import NO_SLIP_FRICTION
    foot = model.geom("foot").id
    if model.opt.cone == mujoco.mjtCone.mjCONE_PYRAMIDAL and model.geom_friction[foot, 0] >= NO_SLIP_FRICTION:
        raise InputError(f"the model's cone is pyramidal with the foot's no-slip friction "
                         f"({model.geom_friction[foot, 0]:g}, for mu = inf): its pyramid lets the foot sink "
                         "(94 mm measured); use cone elliptic (the default) or a finite mu")


def _with_friction(res: StrideResult, impulse, stance_ratio: float) -> StrideResult:
    """The friction MuJoCo's contact used (its landing impulse's ratio and the stance's
    peak) on a stride of the compliant engine: slip is physics here, never a failure."""
    landing = impulse[1] / impulse[0] if impulse[0] > 0 else math.nan
    return replace(res, landing_impulse_ratio=landing, stance_friction_ratio=stance_ratio,
                   friction_ratio=friction.peak(landing, stance_ratio))
