"""Flight on the MuJoCo engine with the leg tracked: each step's leg actuator force is
deadbeat on the next step's leg length (through the inverse inertia from mj_solveM), so l
follows its schedule exactly at every step (`Stepper.tracked_step`).

* phase 2: the quintic retraction, with the wheel torque averaged over each step's window
  (the exact impulse); both engines' contact modes use it;
* phases 1 and 3 of the pinned mode: the leg held at the stop, then at L_to - Delta s.  No
  constraint is active in flight (the latch is a soft joint equality, whose time constant
  of two steps left the stride first order), so MuJoCo integrates a smooth system;
* the touchdown of the pinned mode falls on a step boundary: the flight is stepped to the
  predicted touchdown of the rigid hopper, and the last step is shortened to end there.

With the native library (`native.py`) the tracked steps run in C (phase2.c's
slom_tracked_steps), a block of the userdata's capacity a call; without it, or when
recording, `Stepper.tracked_step` makes the same MuJoCo calls and the same arithmetic here.
"""
from __future__ import annotations

import ctypes
import math

import numpy as np

from ..params import Params
from ..schedule import FLIGHT_T_MAX, FlightTimes, long_flight, quintic, torque_shape_integral
from ..stride import StrideResult
from . import touchdown
from .devices import Devices
from .log import StrideLog
from .model import PHASE2_HEADER
from .touchdown import predict_touchdown

NO_FLOOR = -1e300          # no foot check (phase 3 flies down to the landing ground)
# phase 3 in one C call where the native library is built; False: the Python loop
# (bit-identical), whose mj_step calls Python sees (benchmarks/floors.py records them)
C_PHASE3 = True


FOOT_HIT, TUMBLED = 1, 2     # what `failed` finds (phase2.c's flight_check codes)


def failed(dev: Devices, y_floor: float) -> int:
    """0, or FOOT_HIT (the foot below y_floor), or TUMBLED (the pitch outside (0, pi))."""
    if dev.sensors.foot()[1] < y_floor:
        return FOOT_HIT
    if not 0 < dev.data.qpos[dev.coords.iq["pitch"]] < math.pi:
        return TUMBLED
    return 0


def failure(log: StrideLog, code: int, phase: int) -> StrideResult:
    """The stride's failure for a `failed` code in flight phase `phase`."""
    if code == FOOT_HIT:
        return log.fail("foot_hit_ground", f"flight phase {phase}")
    return log.fail("fell", f"tumbled in flight phase {phase}")


def ended(log: StrideLog, end: str, vy_b0: float, ft: FlightTimes, e_after: float, w_r_peak: float,
          foot_h: float) -> StrideResult | None:
    """The result of a native stride that ended on its way to the landing (`end`, a name of
    rigid_stride.ENDS or contact_stride.ENDS), with what the stride records up to there:
    the take-off's vertical speed vy_b0, the flight's times, the energy after the take-off,
    the rotor's peak speed and the foot's height when phase 2 ends; None where it flew on
    (all of them recorded)."""
    if end == "no_flight":
        return log.fail("no_flight", f"vy_b+={vy_b0:.4g} m/s")
    if end == "no_progress":
        return log.fail("no_progress", long_flight(ft))
    log.times.update(flight1=ft.T1, flight2=ft.T2)
    if end in ("foot_hit_1", "fell_1"):
        return failure(log, FOOT_HIT if end == "foot_hit_1" else TUMBLED, 1)
    log.energies["takeoff_after"] = e_after
    if end in ("foot_hit_2", "fell_2"):
        return failure(log, FOOT_HIT if end == "foot_hit_2" else TUMBLED, 2)
    log.w_r_peak = w_r_peak
    log.foot_height_end_phase2 = foot_h
    if end == "step_too_high":
        return log.fail("step_too_high", f"foot {foot_h:+.4f} m relative to the landing ground")
    return None


def check(dev: Devices, log: StrideLog, y_floor: float, phase: int) -> StrideResult | None:
    code = failed(dev, y_floor)
    return failure(log, code, phase) if code else None


def tracked_code(dev: Devices, log: StrideLog, targets, torques, y_floor: float, lib, label: str) -> int:
    """Step len(targets) tracked steps (leg coordinate targets, wheel torques), checking
    every eighth step and the last.  Returns the `failed` code (0 when the steps are done)."""
    d = dev.data
    n = len(targets)
    if lib is not None and not log.recording:
        # blocks of whole eights, so the C loop's checks fall where this loop's do
        capacity = (dev.model.nuserdata - PHASE2_HEADER) // 2 // 8 * 8
        for k in range(0, n, capacity):
            code = _native(dev, lib, targets[k:k + capacity], torques[k:k + capacity], y_floor)
            if code:
                return code
        return 0
    for k in range(n):
        d.ctrl[dev.stepper.a_wheel] = torques[k]
        dev.stepper.tracked_step(targets[k])
        if log.recording:
            log.stepped(label)
        if k % 8 == 7 or k == n - 1:
            code = failed(dev, y_floor)
            if code:
                return code
    return 0


def _native(dev: Devices, lib, targets, torques, y_floor: float) -> int:
    """The tracked steps in one C call (phase2.c's slom_tracked_steps: the same steps and
    checks as the loop above); returns the `failed` code."""
    d, m = dev.data, dev.model
    n, u = len(targets), d.userdata
    H = PHASE2_HEADER
    _header(dev, n, y_floor)
    u[H:H + n] = targets
    u[H + n:H + 2 * n] = torques
    out = (ctypes.c_double * 1)()
    code = lib.slom_tracked_steps(ctypes.c_void_p(m._address), ctypes.c_void_p(d._address), out)
    dev.stepper.steps_taken += int(out[0])
    if code < 0:
        raise touchdown.unsupported(dev, "the tracked flight steps")
    return code


def _header(dev: Devices, n: int, y_floor: float) -> None:
    """The tracked steps' userdata header (phase2.c's U_ layout) for n steps."""
    st, iq, iv = dev.stepper, dev.coords.iq, dev.coords.iv
    dev.data.userdata[:PHASE2_HEADER] = (
        0, n, st.dt, iq["leg"], iv["leg"], iv["rotor"], st.a_leg, st.a_wheel, y_floor, dev.params.L_to,
        dev.params.d, 1.0 if st.correct_velocity else 0.0)


def phase1_steps(t2: float, t0: float, dt: float) -> int:
    """Phase 1's steps from t0: up to the first step whose torque window [t - dt/2,
    t + dt/2] reaches t2."""
    return max(0, math.ceil((t2 - 0.5 * dt - t0) / dt - 1e-9))


def phase2(dev: Devices, log: StrideLog, p: Params, y_ground: float, ds: float, tau: float,
           T2: float, t2: float, t3: float, lib) -> StrideResult | None:
    """Flight phase 2: the quintic and the wheel torque over the grid of step times."""
    code = phase2_code(dev, log, p, y_ground, ds, tau, T2, t2, t3, lib)
    return failure(log, code, 2) if code else None


def phase2_code(dev: Devices, log: StrideLog, p: Params, y_ground: float, ds: float, tau: float,
                T2: float, t2: float, t3: float, lib) -> int:
    """`phase2`, returning the `failed` code (0 when phase 2 is done)."""
    d, dt = dev.data, dev.stepper.dt
    # steps up to the first whose torque window [t - dt/2, t + dt/2] reaches t3 (the
    # windows of phase 1's end and phase 2's must cover [t2, t3] whole: the torque's impulse)
    n2 = max(0, math.ceil((t3 - d.time) / dt + 0.5 - 1e-9))
    times = d.time + dt * np.arange(n2)
    targets = quintic(p.L_to, ds, T2, times + dt - t2)[0] - p.L_to
    if tau != 0.0:
        prof = p.torque_profile
        torques = tau * (torque_shape_integral(prof, (times + 0.5 * dt - t2) / T2)
                         - torque_shape_integral(prof, (times - 0.5 * dt - t2) / T2)) * T2 / dt
    else:
        torques = np.zeros(n2)
    return tracked_code(dev, log, targets, torques, y_ground - 1e-6, lib, "flight2")


def _short_step(dev: Devices, log: StrideLog, target: float, h: float) -> None:
    """One tracked step of length h < dt: the stored half-step velocity is moved to the
    half of the short step first (v(t) - h/2 a), and the timestep restored after."""
    m, d = dev.model, dev.data
    dt = dev.stepper.dt
    a = dev.stepper.held_accel()
    d.qvel[:] = d.qvel + 0.5 * (dt - h) * a
    m.opt.timestep, dev.stepper.dt = h, h
    try:
        dev.stepper.tracked_step(target)
        if log.recording:
            log.stepped("flight3")
    finally:
        m.opt.timestep, dev.stepper.dt = dt, dt
    d.qvel[:] = d.qvel + 0.5 * (h - dt) * dev.stepper.held_accel()     # back to the dt half step


NO_LANDING = 3               # phase 3's own code besides `failed`'s (phase2.c's slom_phase3 returns 1)


def phase3(dev: Devices, log: StrideLog, s_target: float, H: float, t3: float, lib):
    """Flight phase 3 with the leg held at s_target, to the touchdown on a step boundary.
    Returns (0, qpos, true velocity, time) at touchdown, or (NO_LANDING or TUMBLED, None,
    None, None).  With the native library (and no trajectory recorded) the whole of it
    runs in C (phase2.c's slom_phase3), in the same operations as here."""
    if lib is not None and C_PHASE3 and not log.recording:
        return _phase3_native(dev, s_target, H, t3, lib)
    nothing = (None, None, None)
    d, dt = dev.data, dev.stepper.dt
    t_pred = predict_touchdown(dev, H, lib)
    if not math.isfinite(t_pred):
        return (NO_LANDING, *nothing)
    n = max(0, int(t_pred / dt) - 2)
    if tracked_code(dev, log, np.full(n, s_target), np.zeros(n), NO_FLOOR, lib, "flight3"):
        return (TUMBLED, *nothing)
    while True:
        if d.time - t3 > FLIGHT_T_MAX:
            return (NO_LANDING, *nothing)
        t_pred = predict_touchdown(dev, H, lib)
        if not math.isfinite(t_pred):
            return (NO_LANDING, *nothing)
        if t_pred <= dt * (1 + 1e-9):
            break
        if tracked_code(dev, log, [s_target], [0.0], NO_FLOOR, None, "flight3"):
            return (TUMBLED, *nothing)
    for _ in range(3):     # the rigid hopper's touchdown time, corrected for MuJoCo's own flight
        if t_pred > 1e-12 * dt:
            _short_step(dev, log, s_target, t_pred)
        if failed(dev, NO_FLOOR):
            return (TUMBLED, *nothing)
        t_pred = predict_touchdown(dev, H, lib)
        if not (math.isfinite(t_pred) and t_pred > 1e-12 * dt):
            break
    a = dev.stepper.held_accel()
    return 0, d.qpos.copy(), d.qvel + 0.5 * dt * a, float(d.time)


def _phase3_native(dev: Devices, s_target: float, H: float, t3: float, lib):
    """`phase3` in one call of phase2.c's slom_phase3."""
    d, m = dev.data, dev.model
    _header(dev, 0, NO_FLOOR)
    out = (ctypes.c_double * (1 + m.nv))()
    code = lib.slom_phase3(ctypes.c_void_p(m._address), ctypes.c_void_p(d._address),
                           touchdown.native_args(dev, H), ctypes.c_double(s_target), ctypes.c_double(t3), out)
    if code < 0:
        raise touchdown.unsupported(dev, "flight phase 3")
    dev.stepper.steps_taken += int(out[0])
    if code == 1:
        return NO_LANDING, None, None, None
    if code == 2:
        return TUMBLED, None, None, None
    return 0, d.qpos.copy(), np.array(out[1:]), float(d.time)
