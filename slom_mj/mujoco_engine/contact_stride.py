"""The compliant engine's stride from the take-off to the end of the stance: in one C call
(phase2.c's slom_contact_stride) where the native library is built, no trajectory is
recorded, the take-off is the stop's and the model has the hopper's joints alone; else the
same operations in the same order in Python (`_stride_python`, then
`landing.land_and_stance`), bit-identical (`tests/test_mujoco_contact.py` holds them equal):

* the take-off impact the stop performs (`Impacts.start`), two steps with the stop, two
  with the leg force that puts the leg back on the stop;
* flight phase 1 latched at the stop beside the stop and the contact
  (`World.hold_at_stop`), its check, phase 2 tracked with the contact off, its check, the
  landing ground;
* phase 3 latched at L_to - Delta s to the step whose end crosses the landing height, the
  touchdown inside it, the landing impact the contact performs, the landing's and the
  stance's steps (`landing.py`).

The C call leaves the MuJoCo data where the Python path leaves it, and fills one vector of
numbers (phase2.c's Q_ layout): how the stride ended (`ENDS`), what it found on the way (the
energies, the flight's times, the touchdown) and, where it landed, the landing's and the
stance's numbers, from which `landing.landing_end` makes the result, as it does for the
Python path.
"""
from __future__ import annotations

import contextlib

import numpy as np

from ..schedule import STANCE_T_MAX, flight_times, long_flight, rotor_speed_peak
from ..stride import Inputs, SimulationError, State, StrideResult
from . import contact_steps, flight, landing, native, touchdown
from .devices import Devices
from .log import StrideLog
from .rigid_stride import P_CHECK_WARNINGS, P_DS, P_N, P_TAU, P_W_R0, P_Y_GROUND, stride_numbers

# the whole compliant stride in one C call where the native library is built; False: the
# steps in Python (bit-identical), whose pieces run in C or in Python as their own switches say
C_STRIDE = True

# phase2.c's X_ layout: the world's switch table (disableflags, then integrators, at
# 4 contact + 2 stop + latch), the latch, the foot geom, the stance's own timestep (0: none),
# the take-off's steps with the stop, then the landing's K_ and KL_ numbers
X_FLAGS, X_INTEGRATOR = 0, 8
X_E_LATCH, X_G_FOOT, X_STANCE_DT, X_TAKEOFF_STEPS, X_LAND = range(16, 21)
X_N = X_LAND + contact_steps.KL_N
# phase2.c's Q_ layout: what the stride found, then the landing's C_ and L_ numbers from Q_L
(Q_CODE, Q_STEPS, Q_NEFC_TAKEOFF, Q_NEFC_FLIGHT3, Q_CONTACT, Q_LIMIT, Q_CLOCK, Q_VY_B0, Q_E_TAKEOFF_BEFORE,
 Q_E_TAKEOFF_AFTER, Q_W_R_PEAK, Q_FOOT_H, Q_T_FLIGHT3, Q_E_LANDING_BEFORE, Q_T_EVENT, Q_Q_TD) = range(16)
Q_V_TD = Q_Q_TD + 5
Q_X_TD, Q_Z_TD, Q_VZ_TD, Q_T_TD, Q_L = range(Q_V_TD + 5, Q_V_TD + 10)
Q_N = Q_L + contact_steps.L_SIZE
assert (X_N, Q_N) == native.CONTACT_STRIDE_SIZES
# how a stride ended (Q_CODE; phase2.c's Q_ end names), in the order the stride meets them
ENDS = ("landed", "broken", "no_flight", "no_progress", "foot_hit_1", "fell_1", "foot_hit_2", "fell_2",
        "step_too_high", "no_landing", "fell_3")
E = {name: i for i, name in enumerate(ENDS)}
TAKEOFF_IMPACT_STEPS = 2   # steps with the stop active before the leg actuator holds it


class ContactStride:
    """The compliant stride of one engine, with the native call's number vectors made once."""

    def __init__(self, dev: Devices):
        self.dev = dev
        m = dev.model
        self.tc = np.array(touchdown.native_args(dev, 0.0)[:])
        self.pc = stride_numbers(dev)
        assert self.pc.size == P_N
        self.x = np.zeros(X_N)
        self.x[X_E_LATCH], self.x[X_G_FOOT], self.x[X_TAKEOFF_STEPS] = dev.world.e_latch, m.geom("foot").id, \
            TAKEOFF_IMPACT_STEPS
        self._sizes = m.nq == 5 and m.nv == 5 and m.nu <= 64     # the model phase2.c's stride steps
        self.out = np.zeros(Q_N + 2)     # (landing_end reads the natural take-off's two after the L_ numbers)
        self._addresses = (m._address, dev.data._address, self.tc.ctypes.data, self.pc.ctypes.data,
                           self.x.ctypes.data, self.out.ctypes.data)

    def stride(self, log: StrideLog, state: State, inputs: Inputs, H: float, natural: bool, lib) -> StrideResult:
        """The stride from the take-off state written in the data (qpos, and the true
        velocity before the take-off impact in qvel, at time 0) onto H: in one C call where
        it applies, else the same steps in Python (`_stride_python`)."""
        dev = self.dev
        if lib is None or not C_STRIDE or log.recording or natural or not self._sizes:
            return _stride_python(dev, log, state, inputs, H, natural, lib)
        world = dev.world
        self.tc[touchdown.T_HEIGHT], self.tc[touchdown.T_DT] = H, dev.stepper.dt
        pc, x, out = self.pc, self.x, self.out
        pc[P_Y_GROUND], pc[P_DS], pc[P_TAU] = state.y_ground, inputs.ds, inputs.tau
        pc[P_CHECK_WARNINGS], pc[P_W_R0] = float(dev.stepper.check_warnings), state.w_r
        x[X_FLAGS:X_E_LATCH] = world.switch_table()
        x[X_STANCE_DT] = dev.stance_dt or 0.0
        x[X_LAND:] = _land_numbers(dev)
        out.fill(0.0)
        out[Q_CONTACT], out[Q_LIMIT] = world.switched
        code = lib.slom_contact_stride(*self._addresses)
        if code < 0:
            raise touchdown.unsupported(dev, "the compliant stride")
        world.resume(bool(out[Q_CONTACT]), bool(out[Q_LIMIT]))
        dev.stepper.steps_taken += int(out[Q_STEPS])
        return _result(dev, log, out, code, H)


# -- the Python path: phase2.c's slom_contact_stride, step by step ---------------------------
def _stride_python(dev: Devices, log: StrideLog, state: State, inputs: Inputs, H: float, natural: bool,
                   lib) -> StrideResult:
    """The stride's steps, its result recorded on the way (`lib`: the native library, which
    runs its pieces: the tracked steps, the touchdown prediction, the landing and stance)."""
    p, d, coords = dev.params, dev.data, dev.coords
    dt = dev.stepper.dt
    qpos, qvel = d.qpos.copy(), d.qvel.copy()
    log.energies["takeoff_before"] = coords.energy(qpos, qvel)
    # Take-off impact: contacts off (the foot is free), the stop on.
    dev.impacts.start(qpos, qvel, 0.0, contact=False, limit=True, steps=TAKEOFF_IMPACT_STEPS, zero_leg=True)
    d.ctrl[:] = 0.0
    for _ in range(TAKEOFF_IMPACT_STEPS):
        log.step("takeoff")
    # The leg actuator takes over at the stop: a deadbeat step puts the leg back on L_to
    # exactly (it absorbs what the soft stop left); after a second the flight is smooth.
    dev.world.flags(contact=True, limit=False)
    for _ in range(2):  # the second step leaves the stored leg velocity at zero
        d.ctrl[dev.stepper.a_leg] = dev.stepper.leg_force(0.0)
        log.step("takeoff")
    a = dev.stepper.held_accel()
    _, qdt, _ = coords.from_mujoco(d.qpos, d.qvel + 0.5 * dt * a)
    # vy_b just after the impact: the flight is ballistic, extrapolate back to t = 0.
    vy_b0 = float(qdt[1]) + p.g * d.time
    if vy_b0 <= 0:
        return log.fail("no_flight", f"vy_b+={vy_b0:.4g} m/s")
    ft = flight_times(p, vy_b0)
    if long_flight(ft):
        return log.fail("no_progress", long_flight(ft))
    ds, tau = inputs.ds, inputs.tau
    t2, t3 = ft.T1, ft.T1 + ft.T2
    log.times.update(flight1=ft.T1, flight2=ft.T2)

    # Flight phase 1: the leg latched at the stop, up to the first step whose torque
    # window [t - dt/2, t + dt/2] reaches t2 (`World.hold_at_stop`).
    n1 = flight.phase1_steps(t2, d.time, dt)
    dev.world.hold_at_stop()
    log.steps(n1, "flight1")
    # phases 2 and 3 fly with the contact off: the touchdown is the foot's crossing of
    # the landing height, and the contact acts from that instant on (land_and_stance)
    dev.world.flags(contact=False, limit=False)
    failed = flight.check(dev, log, state.y_ground - 1e-6, 1)
    if failed is not None:
        return failed
    # phase 1 is passive: its energy is the energy just after the take-off impact
    a = dev.stepper.held_accel()
    log.energies["takeoff_after"] = coords.energy(d.qpos, d.qvel + 0.5 * dt * a)
    dev.world.latch(None)
    failed = flight.phase2(dev, log, p, state.y_ground, ds, tau, ft.T2, t2, t3, lib)
    if failed is not None:
        return failed
    # peak rotor speed over phase 2, from I_r w_r' = -tau (4.2), as on the reference engine
    log.w_r_peak = rotor_speed_peak(p, state.w_r, tau, ft.T2)
    d.ctrl[dev.stepper.a_wheel] = 0.0
    dev.stepper.check()
    foot_h = dev.sensors.foot()[1] - H
    log.foot_height_end_phase2 = foot_h
    if foot_h <= 0:
        return log.fail("step_too_high", f"foot {foot_h:+.4f} m relative to the landing ground")
    dev.world.set_ground(H, dev.sensors.foot()[0])
    return landing.land_and_stance(dev, log, ds, H, t3, natural, lib)


# -- the result of the native path, from its numbers ------------------------------------------
def _land_numbers(dev: Devices) -> list[float]:
    """The landing's K_ and KL_ numbers as landing._impact_and_stance makes them (the
    touchdown's height and time, its vertical speed and the stance's timestep left at 0:
    the call fills them in)."""
    p, iq = dev.params, dev.coords.iq
    n = landing.LANDING_IMPACT_STEPS
    return [iq["leg"], iq["pitch"], p.L_to, p.d, 0.0, 0.0, STANCE_T_MAX, landing.LIFT_TIME,
            landing.STANCE_SHARE * p.M * p.g, 0.0, 0.0, dev.impacts.s_foot, n, n + landing.EXTRAPOLATION_STEPS, 0.0]


def _result(dev: Devices, log: StrideLog, out: np.ndarray, code: int, H: float) -> StrideResult:
    """The stride's result from the C call's numbers: what `MuJoCoEngine._stride` and
    `landing.land_and_stance` record on the way, up to where the stride ended."""
    o = out[:Q_L].tolist()
    log.energies["takeoff_before"] = o[Q_E_TAKEOFF_BEFORE]
    _rows(log, "takeoff", o[Q_NEFC_TAKEOFF])
    if code == E["broken"]:
        return _broken(dev, o)
    failed = flight.ended(log, ENDS[code], o[Q_VY_B0], flight_times(dev.params, o[Q_VY_B0]), o[Q_E_TAKEOFF_AFTER],
                          o[Q_W_R_PEAK], o[Q_FOOT_H])
    if failed is not None:
        return failed
    landing.check_contact_settings(dev.model)
    if code == E["no_landing"]:
        return log.fail("no_landing")
    _rows(log, "flight3", o[Q_NEFC_FLIGHT3])
    if code == E["fell_3"]:
        return log.fail("fell", "tumbled in flight phase 3")
    q_td, v_td = out[Q_Q_TD:Q_Q_TD + 5].copy(), out[Q_V_TD:Q_V_TD + 5].copy()
    log.times["flight3"] = o[Q_T_FLIGHT3]
    log.energies["landing_before"] = o[Q_E_LANDING_BEFORE]
    log.facts["landing_state"] = dev.coords.from_mujoco(q_td, v_td)[:2]
    with _stance_clock(dev, o):
        x_td = o[Q_X_TD]
        log.touchdown = (x_td, o[Q_Z_TD])
        bound = landing.penetration_bound(o[Q_VZ_TD], float(dev.model.geom_solref[dev.model.geom("foot").id, 0]))
        t_td = o[Q_T_TD]
        log.facts["touchdown_time"] = t_td
        run = out[Q_L:]
        _rows(log, "stance", run[contact_steps.C_NEFC])
        return landing.landing_end(dev, log, run, x_td, bound, t_td, H)


@contextlib.contextmanager
def _stance_clock(dev: Devices, o: list):
    """Inside: the stepper at the stance's own timestep where the call left the model at it
    (Q_CLOCK), as the Python path's landing is; after: the flight's timestep back."""
    if not o[Q_CLOCK]:
        yield
        return
    flight_dt, dev.stepper.dt = dev.stepper.dt, dev.stance_dt
    try:
        yield
    finally:
        landing.stance_clock(dev, flight_dt)


def _rows(log: StrideLog, label: str, nefc: float) -> None:
    """The most constraint rows of a label's steps, as `StrideLog.stepped` keeps them."""
    if nefc > log.constraint_rows.get(label, 0):
        log.constraint_rows[label] = int(nefc)


def _broken(dev: Devices, o: list) -> StrideResult:
    """The C call found a non-finite state or a MuJoCo warning where the Python path checks
    for them: the same check here raises the same error."""
    with _stance_clock(dev, o):
        dev.stepper.check()
    raise SimulationError("the compliant stride's C path found a broken state that the check passes")
