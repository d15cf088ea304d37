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
from .contact_steps import (C_AIR, C_CODE, C_FR, C_HOP, C_LONGEST, C_NEFC, C_PEN, C_Q0, C_STEPS, C_STRETCH, C_T0,
                            C_V0, CONTACT_FELL, CONTACT_LIFTED, CONTACT_NATURAL, CONTACT_TIMEOUT, L_A3, L_END,
                            L_F, L_IMPACT_END, L_IMPACT_N, L_NF, L_Q3, L_SIZE, L_V3, dot, land_python)
from .roots import brent
from .touchdown import predict_touchdown

LANDING_IMPACT_STEPS = 3   # the landing energy is read this many steps after touchdown
# A foot without contact for longer than this, in one stretch, has left the ground for real
# (s).  Measured on the compliant stance, every step, over 60 random strides (theta 1.3-1.45,
# ldot 2-4.5 m/s, Delta s 0.02-0.15 m, landings -0.6 to +0.15 m) for mu 0.2, 0.3, 0.6, 1 and
# inf at timesteps 2 ms, 1 ms, 0.5 ms and 0.125 ms: a sliding foot leaves the ground in
# micro-hops (MuJoCo's friction rows act on the velocity alone), up to 2.8 mm high after a
# hard sliding landing and at most 8.1 ms long, and the stride goes on to its take-off; where
# the rigid stance would need the ground to pull (chapter 3's optimal law past its UAN
# edge, hops 6-7), the foot is off for 6-13.5 ms, 1.9-4.4 mm high, and the run is lost
# within the hop.  No height separates the two (a micro-hop can be higher than a lift), and
# neither does a time below 13.5 ms: 25 ms, three times the longest micro-hop and a quarter
# of the nominal stance, is a foot in flight.  (It was a height, 0.1 mm, which every sliding
# stride at 1 ms crossed: a slide taken for a fall.)
LIFT_TIME = 0.025
# The deepest the foot may go into the ground in a landing and stance: a soft contact's depth
# grows with the touchdown speed v and the contact's time constant tc (2 timesteps).  Measured
# over 60 random strides (landings +0.15 to -0.6 m, touchdown speeds up to 5.1 m/s) for mu
# 0.3 and inf at 2 ms, 1 ms, 0.5 ms, 0.125 ms and 31 us: the depth is at most 0.37 v tc (5.5 mm
# at 2 ms; 0.17 v tc at 1 ms, 0.10 at 0.5 ms), and at most 0.24 mm from the nominal state at
# 0.5 ms.  A pyramidal cone with a high friction let the foot sink 27-94 mm (at 0.5 ms, about
# 30 v tc) and the stride still read "ok".  The bound: 3 v tc, eight times the deepest
# measured, and never below 5 mm.
PENETRATION_PER_SPEED = 3.0     # the bound in units of v tc
PENETRATION_MAX = 5e-3          # m, the bound's floor
# The friction the compliant contact used, as a quantity that converges with the timestep
# (the per-step peak of |f_t / f_n| does not: it was taken in the step after the impact,
# where f_n has fallen to a few newtons, and read 1.0, 1.57 and 2.23 at 0.5 ms, 62.5 us and
# 31 us with mu = inf, where the rigid stance needs 0.32).
# * The landing: the contact's impulse over the first LANDING_IMPACT_STEPS steps less the
#   stance force carried on through them (extrapolated back, linearly, from the next two
#   steps): the momentum jump of the rigid impact with the same motion after it.  Its
#   |P_x / P_y| from the nominal state with mu = inf: 1.116, 1.085, 1.071, 1.063, 1.059,
#   1.057 from 1 ms to 31 us (the rigid impact's 1.057); the plain impulse over the three
#   steps read 0.815 to 1.047.
# * The stance: |f_t / f_n| over the steps after the impact whose normal force carries at
#   least STANCE_SHARE of the weight (a smaller force's ratio is the contact's noise: the
#   rigid stance's need climbs as R_y falls to its take-off value, and a compliant step
#   there reads anything).
STANCE_SHARE = 0.25
EXTRAPOLATION_STEPS = 2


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
    d, dt = dev.data, dev.stepper.dt
    check_contact_settings(dev.model)
    # The contact stays off until the touchdown: with it on, a step that starts with the
    # foot within the contact's margin (1 um) above the ground already feels the contact,
    # and the touchdown read from that step comes out softened (the wheel-LQR's third hop
    # onto a 0.3 m step at mu = 0.3 started 0.3 um above the ground, lost half its speed
    # in that step, and the run fell where 0.2999 m and 0.3001 m converge)
    dev.world.flags(contact=False, limit=False)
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
    flight_dt = stance_clock(dev, dev.stance_dt)
    try:
        return _impact_and_stance(dev, log, q_td, v_td, t0 + alpha * dt, H, natural_takeoff, lib)
    finally:
        stance_clock(dev, flight_dt)


def stance_clock(dev: Devices, dt: float | None) -> float | None:
    """Step the landing and the stance at dt (the contact's time constant the same number of
    those steps); returns the timestep it replaced (None where dt is None: nothing changes)."""
    if dt is None:
        return None
    m, old = dev.model, dev.stepper.dt
    steps = m.geom_solref[m.geom("foot").id, 0] / old
    m.opt.timestep = dev.stepper.dt = dt
    for name in ("foot", "terrain"):
        m.geom_solref[m.geom(name).id, 0] = steps * dt
    return old


def _impact_and_stance(dev: Devices, log: StrideLog, q_td, v_td, t_event: float, H: float,
                       natural_takeoff: bool, lib) -> StrideResult:
    """The landing impact from the touchdown (q_td, v_td) at t_event, and the stance."""
    p, d, dt = dev.params, dev.data, dev.stepper.dt
    dev.impacts.start(q_td, v_td, t_event, contact=True, limit=False,
                      steps=LANDING_IMPACT_STEPS, zero_leg=False)
    x_td, z_td = dev.sensors.foot()
    log.touchdown = (x_td, z_td)
    vz_td = abs(dot(dev.impacts.foot_jacobian(q_td)[1], v_td))   # (in phase2.c's order)
    bound = penetration_bound(vz_td, float(dev.model.geom_solref[dev.model.geom("foot").id, 0]))
    t_td = d.time
    log.facts["touchdown_time"] = t_td
    if log.recording:
        log.rec.append((t_td, q_td.copy(), np.asarray(v_td, dtype=float).copy(), "stance"))
    # Landing impact and stance: latch released, contacts on, the stop off until l = L_to.
    d.ctrl[:] = 0.0
    dev.world.flags(contact=True, limit=False)
    i_leg = dev.coords.iq["leg"]
    # the stance's running figures, in the order of phase2.c's C_ outputs: friction peak,
    # penetration, highest foot above its touchdown height, time without contact
    run = np.zeros(L_SIZE + 2)     # the C call's outputs, and the natural take-off's two
    fn_min = STANCE_SHARE * p.M * p.g
    k = np.array([i_leg, dev.coords.iq["pitch"], p.L_to, p.d, z_td, t_td, STANCE_T_MAX, LIFT_TIME, fn_min],
                 dtype=float)

    # The landing impact, step by step, until the foot has stopped, then the stance: every
    # step checked (the take-off, the time, the pitch, a lift) and counted (friction,
    # penetration, the foot's height and its time in the air), in one C call where the
    # library is built and no trajectory is recorded, else in Python (the same operations in
    # the same order: bit-identical); a natural take-off's stance, which watches the normal
    # force, in Python
    k_land = np.array(k.tolist() + [vz_td, dt, dev.impacts.s_foot, LANDING_IMPACT_STEPS,
                                    LANDING_IMPACT_STEPS + EXTRAPOLATION_STEPS, log.impact_steps])
    run[C_NEFC] = log.constraint_rows.get("stance", 0)
    if lib is not None and C_STANCE and not log.recording and not natural_takeoff:
        lib.slom_contact_land(dev.model._address, d._address, k_land.ctypes.data, run.ctypes.data)
        dev.stepper.steps_taken += int(run[C_STEPS])
        if run[C_NEFC] > log.constraint_rows.get("stance", 0):
            log.constraint_rows["stance"] = int(run[C_NEFC])
    else:
        land_python(dev, log, k_land, run, natural_takeoff)
    return landing_end(dev, log, run, x_td, bound, t_td, H)


def landing_end(dev: Devices, log: StrideLog, run: np.ndarray, x_td: float, bound: float, t_td: float,
                H: float) -> StrideResult:
    """The stride's result from the landing's and the stance's steps (`run`: their C_ and L_
    numbers; x_td, t_td: the foot's x and the time at the touchdown; bound: the deepest the
    foot may go), with the take-off located inside the last step (phase2.c's compliant
    stride ends where this begins)."""
    p, d, dt = dev.params, dev.data, dev.stepper.dt
    i_leg = dev.coords.iq["leg"]

    def fail(status: str, detail: str = "") -> StrideResult:
        log.slip = dev.sensors.foot()[0] - x_td      # the foot's travel up to the failure
        log.penetration = max(log.penetration, float(run[C_PEN]))
        check_penetration(log.penetration, bound)
        log.facts.update(stance_hop_peak=float(run[C_HOP]), stance_air_time=float(run[C_AIR]),
                         stance_air_longest=float(run[C_LONGEST]))
        return _with_friction(log.fail(status, detail), forces, float(run[C_FR]), p.mu)

    def lifted() -> StrideResult:
        return fail("foot_lifted", f"the foot left the ground for real: {run[C_STRETCH] * 1e3:.3g} ms without "
                                   f"contact, up to {run[C_HOP] * 1e3:.3g} mm above it (the sliding contact's "
                                   f"micro-hops last under {LIFT_TIME * 1e3:g} ms)")

    log.impact_steps = int(run[L_IMPACT_END])
    # the contact's (normal, tangential along x) force of the landing's first steps
    forces = [(float(run[L_F + 2 * i]), float(run[L_F + 2 * i + 1])) for i in range(int(run[L_NF]))]
    if run[L_IMPACT_N] >= LANDING_IMPACT_STEPS:     # the landing's energy, read after its steps
        log.energies["landing_after"] = dev.coords.energy(run[L_Q3:L_Q3 + 5],
                                                          run[L_V3:L_V3 + 5] + 0.5 * dt * run[L_A3:L_A3 + 5])
    code = int(run[C_CODE])
    if code == CONTACT_TIMEOUT:
        return fail("stance_timeout")
    if code == CONTACT_FELL:
        return fail("fell")
    if code == CONTACT_LIFTED:
        return lifted()
    if code == CONTACT_NATURAL:
        log.facts["stance_end"] = run[L_END:L_END + 2].copy()
        return fail("foot_lifted", "natural take-off")
    q0, v0_s, t0 = run[C_Q0:C_Q0 + 5].copy(), run[C_V0:C_V0 + 5].copy(), float(run[C_T0])
    log.penetration = max(log.penetration, float(run[C_PEN]))
    fr = float(run[C_FR])
    log.facts.update(stance_hop_peak=float(run[C_HOP]), stance_air_time=float(run[C_AIR]),
                     stance_air_longest=float(run[C_LONGEST]))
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
    check_penetration(log.penetration, bound)
    q, qd, w_r = dev.coords.from_mujoco(q_end, v_end)
    x_end = dev.coords.foot(q_end)[0]
    log.slip = x_end - x_td
    nxt = State(theta=float(q[3]), ldot=float(qd[2]), thetadot=float(qd[3]), w_r=w_r,
                x_foot=float(x_end), y_ground=float(H))
    return _with_friction(log.done(nxt, t0 + s * dt), forces, fr, p.mu)


C_STANCE = True     # the landing's and the stance's steps in C where the library is built; False: the Python loops


def penetration_bound(vz_td: float, tc: float) -> float:
    """The deepest a landing at vertical speed vz_td (m/s) on a contact of time constant tc (s)
    may go: PENETRATION_PER_SPEED vz_td tc, at least PENETRATION_MAX."""
    return max(PENETRATION_MAX, PENETRATION_PER_SPEED * vz_td * tc)


def check_penetration(depth: float, bound: float) -> None:
    """A stance whose foot went deeper than `bound` is no stance: SimulationError."""
    if depth > bound:
        raise SimulationError(f"the foot sank {depth * 1e3:.3g} mm into the ground in the landing and stance "
                              f"(at most {bound * 1e3:.3g} mm here: MuJoCo's contact no longer holds it; "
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


def landing_ratio(forces, mu: float) -> float:
    """|P_x / P_y| of the landing impulse from the contact's forces step by step (normal,
    tangential along x): the impulse over the first LANDING_IMPACT_STEPS steps less the
    stance force carried on through them, extrapolated back linearly from the next
    EXTRAPOLATION_STEPS (the momentum jump of a rigid impact with the same motion after it);
    the plain impulse where one of those steps has no contact (a sliding contact's micro-hop:
    there every step's force lies on the cone's edge, and so does the impulse); at most mu
    (the extrapolation's first-order error can carry the jump's ratio past the cone where
    the contact held: 1.085 with mu = 1 at 0.5 ms); nan where the stance ended before those
    steps or the impulse does not push."""
    n = LANDING_IMPACT_STEPS
    if len(forces) < n + EXTRAPOLATION_STEPS:
        return math.nan
    f = np.asarray(forces, dtype=float)
    k = np.arange(n)[:, None]
    carried = f[n] - (n - k) * (f[n + 1] - f[n])
    if not np.all(f[n:n + EXTRAPOLATION_STEPS, 0] > 0):
        carried = 0.0 * carried
    P_y, P_x = (f[:n] - carried).sum(axis=0)
    return min(abs(P_x / P_y), mu) if P_y > 0 else math.nan


def _with_friction(res: StrideResult, forces, stance_ratio: float, mu: float) -> StrideResult:
    """The friction MuJoCo's contact used (its landing impulse's ratio, `landing_ratio`,
    and the stance's peak where the normal force carries STANCE_SHARE of the weight, 0 where
    none does) on a stride of the compliant engine: slip is physics here, never a failure."""
    landing = landing_ratio(forces, mu)
    return replace(res, landing_impulse_ratio=landing, stance_friction_ratio=stance_ratio,
                   friction_ratio=friction.peak(landing, stance_ratio))
