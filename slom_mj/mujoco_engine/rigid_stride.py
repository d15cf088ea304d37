"""The pinned mode's stride from the take-off to the end of the stance, and a drop's landing
and stance: in one C call (phase2.c's slom_pinned_stride and slom_pinned_land) where the
native library is built and no trajectory is recorded, else the same operations here, in
the same order (bit-identical; `tests/test_native.py` holds them equal).

Either path fills one vector of numbers (phase2.c's R_ layout) and ends with one of the
`ENDS`; `_result` makes the stride's result from them, once, for both.  The steps:

* the rigid take-off impact (the stop's impulse brings l' to 0), from MuJoCo's own M;
* flight phases 1 and 2 tracked (`flight.py`), the check after phase 2, the landing ground;
* phase 3 to the touchdown on a step boundary, the rigid landing impact from MuJoCo's M
  and the foot's Jacobian, and the stance on the pinned-foot model (`pinned.py`).
"""
from __future__ import annotations

import math

import mujoco
import numpy as np

from .. import friction
from ..schedule import STANCE_T_MAX, FlightTimes, flight_times, long_flight, rotor_speed_peak
from ..stride import Inputs, State, StrideResult
from . import flight, native, sliding, touchdown
from .checks import MuJoCoWarningError
from .devices import Devices
from .log import StrideLog
from .pinned import PinnedStance, StanceLoop, loop_of, stance_loop
from .world import TERRAIN_TILE

# the whole stride in one C call where the native library is built; False: the steps here
# (bit-identical), whose pieces run in C or in Python as their own switches say
C_STRIDE = True

# phase2.c's P_ layout: what its stride reads besides the touchdown's T_ numbers
(P_A_WHEEL, P_S_FOOT, P_B_LEG, P_MU, P_NATURAL, P_STANCE_T_MAX, P_Y_GROUND, P_DS, P_TAU, P_PROFILE,
 P_PHASE1_FRACTION, P_T_A, P_T_A_MAX_FRACTION, P_K_S, P_L_0, P_I_B, P_I_L, P_I_R, P_G_TERRAIN, P_R_FOOT,
 P_TERRAIN_HALF, P_TILE, P_CHECK_WARNINGS, P_W_R0, P_N) = range(25)
# phase2.c's R_ layout: what a stride found on the way (the stance's S_ numbers from R_S)
(R_CODE, R_STEPS, R_FOOT_VY, R_VY_B0, R_T_EST, R_T1, R_T2, R_E_TAKEOFF_BEFORE, R_E_TAKEOFF_AFTER,
 R_FOOT_H, R_T_TD, R_Q_TD) = range(12)
R_V_TD = R_Q_TD + 5
R_V_PLUS = R_V_TD + 5
R_P = R_V_PLUS + 5
R_E_LANDING_BEFORE, R_E_LANDING_AFTER, R_X_F, R_Z_F, R_STOP_RX, R_STOP_RY, R_W_R_PEAK, R_S = range(R_P + 2, R_P + 10)
R_N = R_S + native.STANCE_OUT_SIZE
assert (P_N, R_N, R_S) == native.STRIDE_SIZES
# how a stride ended (R_CODE; phase2.c's E_ names), in the order the stride meets them
ENDS = ("stance", "takeoff_into_ground", "no_flight", "no_progress", "foot_hit_1", "fell_1", "foot_hit_2",
        "fell_2", "broken_flight", "step_too_high", "no_landing", "fell_3", "landing_bounce", "at_stop")
E = {name: i for i, name in enumerate(ENDS)}
PROFILES = ("step", "quadratic", "square", "triangle")     # phase2.c's PROFILE_ codes


def stride_numbers(dev: Devices, b_leg: int = 0) -> np.ndarray:
    """phase2.c's P_ numbers of an engine (those of a call left at 0); `b_leg`: the pinned
    stance model's leg body."""
    pc = np.zeros(P_N)
    p, w = dev.params, dev.world
    pc[P_A_WHEEL], pc[P_S_FOOT], pc[P_B_LEG] = dev.stepper.a_wheel, dev.impacts.s_foot, b_leg
    pc[P_MU], pc[P_STANCE_T_MAX], pc[P_PROFILE] = p.mu, STANCE_T_MAX, PROFILES.index(p.torque_profile)
    pc[P_PHASE1_FRACTION], pc[P_T_A], pc[P_T_A_MAX_FRACTION] = p.phase1_fraction, p.T_a, p.T_a_max_fraction
    pc[P_K_S], pc[P_L_0], pc[P_I_B], pc[P_I_L], pc[P_I_R] = p.K_s, p.L_0, p.I_b, p.I_l, p.I_r
    pc[P_G_TERRAIN], pc[P_R_FOOT], pc[P_TERRAIN_HALF], pc[P_TILE] = (w.g_terrain, w.r_foot, w.terrain_half,
                                                                    TERRAIN_TILE)
    return pc


class RigidStride:
    """The pinned mode's stride and drop landing of one engine (its devices and its
    pinned-stance model), with the native calls' number vectors made once."""

    def __init__(self, dev: Devices, pinned: PinnedStance):
        self.dev, self.pinned = dev, pinned
        self.out = np.zeros(R_N)
        self.tc = np.array(touchdown.native_args(dev, 0.0)[:])
        self.pc = stride_numbers(dev, pinned.b_leg)
        self._addresses = (dev.model._address, dev.data._address, pinned.model._address, pinned.data._address,
                           self.tc.ctypes.data, self.pc.ctypes.data)
        self._out = self.out.ctypes.data

    def _native(self, lib, log: StrideLog, inputs: Inputs, y_ground: float, H: float, natural: bool,
                w_r0: float = 0.0) -> bool:
        """Whether the native path runs; if so, its numbers are set for this call."""
        if lib is None or not C_STRIDE or log.recording:
            return False
        self.dev.world.free()
        self.out.fill(0.0)
        self.tc[touchdown.T_HEIGHT] = H
        pc = self.pc
        pc[P_NATURAL], pc[P_Y_GROUND], pc[P_DS], pc[P_TAU] = float(natural), y_ground, inputs.ds, inputs.tau
        pc[P_CHECK_WARNINGS], pc[P_W_R0] = float(self.dev.stepper.check_warnings), w_r0
        return True

    def stride(self, log: StrideLog, w_r0: float, inputs: Inputs, y_ground: float, H: float, natural: bool,
               lib) -> StrideResult:
        """The stride from the take-off state written in the data (qpos, and the true
        velocity before the take-off impact in qvel), over the take-off ground y_ground,
        onto H; w_r0: the rotor's speed at the take-off."""
        dev, pinned = self.dev, self.pinned
        if self._native(lib, log, inputs, y_ground, H, natural, w_r0):
            out = self.out
            code = lib.slom_pinned_stride(*self._addresses, self._out)
            _count(dev, out, code)
            loop = None
        else:
            out = np.zeros(R_N)
            code, loop = _stride_python(dev, pinned, log, w_r0, inputs, y_ground, H, natural, lib, out)
        return _result(dev, pinned, log, out.tolist(), code, loop, H, natural)

    def land(self, log: StrideLog, s_target: float, H: float, t3: float, natural: bool, lib) -> StrideResult:
        """Flight phase 3 with the leg at s_target (from t3), the landing on H and the stance."""
        dev, pinned = self.dev, self.pinned
        if self._native(lib, log, Inputs(0.0), 0.0, H, natural):
            out = self.out
            code = lib.slom_pinned_land(*self._addresses, s_target, t3, self._out)
            _count(dev, out, code)
            loop = None
        else:
            out = np.zeros(R_N)
            code, loop = _land_python(dev, pinned, log, s_target, H, t3, natural, lib, out)
        return _landing_result(dev, pinned, log, out.tolist(), code, loop, t3, H, natural)


def _count(dev: Devices, out: np.ndarray, code: int) -> None:
    if code < 0:
        raise touchdown.unsupported(dev, "the pinned stride")
    dev.stepper.steps_taken += int(out[R_STEPS])


# -- the Python path: phase2.c's slom_pinned_stride and slom_pinned_land, step by step ----------
def _stride_python(dev: Devices, pinned: PinnedStance, log: StrideLog, w_r0: float, inputs: Inputs,
                   y_ground: float, H: float, natural: bool, lib, out: np.ndarray) -> tuple[int, StanceLoop | None]:
    """The stride's steps; returns how it ended (`ENDS`) and the stance's loop if it ran."""
    p, d, st = dev.params, dev.data, dev.stepper
    dt = st.dt
    qpos, qvel = d.qpos.copy(), d.qvel.copy()
    out[R_E_TAKEOFF_BEFORE] = dev.coords.energy(qpos, qvel)
    v_plus, _ = dev.impacts.rigid(qpos, qvel, dev.impacts.leg_row)
    J = dev.impacts.foot_jacobian(qpos)[1].tolist()
    foot_vy = 0.0
    for j, v in zip(J, v_plus.tolist()):
        foot_vy += j * v
    out[R_FOOT_VY] = foot_vy
    if foot_vy < -1e-12:       # as the reference engine checks, first
        return E["takeoff_into_ground"], None
    d.qvel[:] = v_plus
    st.write_true_state(qpos, v_plus, 0.0, st.held_accel())
    vy = out[R_VY_B0] = v_plus[dev.coords.iv["root_z"]]
    if vy <= 0:
        return E["no_flight"], None
    ft = flight_times(p, vy)
    out[R_T_EST], out[R_T1], out[R_T2] = ft.T_est, ft.T1, ft.T2
    if long_flight(ft):
        return E["no_progress"], None
    t2, T2 = ft.T1, ft.T2
    t3 = t2 + T2
    n1 = flight.phase1_steps(t2, d.time, dt)          # phase 1: the leg at the stop
    code = flight.tracked_code(dev, log, np.zeros(n1), np.zeros(n1), y_ground - 1e-6, lib, "flight1")
    if code:
        return (E["foot_hit_1"] if code == flight.FOOT_HIT else E["fell_1"]), None
    a = st.held_accel()        # phase 1 is passive: its energy is the energy just after the take-off impact
    out[R_E_TAKEOFF_AFTER] = dev.coords.energy(d.qpos, d.qvel + 0.5 * dt * a)
    code = flight.phase2_code(dev, log, p, y_ground, inputs.ds, inputs.tau, T2, t2, t3, lib)
    if code:
        return (E["foot_hit_2"] if code == flight.FOOT_HIT else E["fell_2"]), None
    # peak rotor speed over phase 2, from I_r w_r' = -tau (4.2), as on the reference engine
    out[R_W_R_PEAK] = rotor_speed_peak(p, w_r0, inputs.tau, T2)
    d.ctrl[st.a_wheel] = 0.0
    st.check()                  # a non-finite state or a MuJoCo warning raises here (C: "broken_flight")
    x_f, z_f = dev.sensors.foot()
    foot_h = out[R_FOOT_H] = z_f - H
    if foot_h <= 0:
        return E["step_too_high"], None
    dev.world.set_ground(H, x_f)
    return _land_python(dev, pinned, log, -inputs.ds, H, t3, natural, lib, out)


def _land_python(dev: Devices, pinned: PinnedStance, log: StrideLog, s_target: float, H: float, t3: float,
                 natural: bool, lib, out: np.ndarray) -> tuple[int, StanceLoop | None]:
    p, coords = dev.params, dev.coords
    code, q_td, v_td, t_td = flight.phase3(dev, log, s_target, H, t3, lib)
    if code:
        return (E["no_landing"] if code == flight.NO_LANDING else E["fell_3"]), None
    out[R_Q_TD:R_Q_TD + 5], out[R_V_TD:R_V_TD + 5], out[R_T_TD] = q_td, v_td, t_td
    out[R_E_LANDING_BEFORE] = coords.energy(q_td, v_td)
    v_plus, P = dev.impacts.rigid(q_td, v_td, dev.impacts.foot_jacobian(q_td))
    out[R_V_PLUS:R_V_PLUS + 5], out[R_P:R_P + 2] = v_plus, P
    out[R_E_LANDING_AFTER] = coords.energy(q_td, v_plus)
    out[R_X_F], out[R_Z_F] = log.touchdown = coords.foot(q_td)    # (the stance's samples are drawn from it)
    if P[1] <= 0:
        return E["landing_bounce"], None
    q, qd, w_r = coords.from_mujoco(q_td, v_plus)
    mB, dB = pinned.model, pinned.data
    mujoco.mj_resetData(mB, dB)
    dB.qpos[:] = (q[3], q[2] - p.L_to, q_td[coords.iq["rotor"]])
    dB.qvel[:] = (qd[3], qd[2], w_r - qd[3])
    dB.time = t_td
    if not natural and dB.qpos[1] >= 0.0 and dB.qvel[1] > 0.0:
        mujoco.mj_forward(mB, dB)
        out[R_STOP_RX], out[R_STOP_RY] = pinned.reaction()
        return E["at_stop"], None
    return E["stance"], stance_loop(pinned, dev, log, t_td, natural, p.mu, lib)


# -- the result, from either path's numbers --------------------------------------------------
def _result(dev: Devices, pinned: PinnedStance, log: StrideLog, o: list, code: int,
            loop: StanceLoop | None, H: float, natural: bool) -> StrideResult:
    """The stride's result from its numbers `o` (the R_ layout, as floats), how it ended
    (`code`) and, on the Python path, the stance's loop (on the native path it is read from
    `o`)."""
    log.energies["takeoff_before"] = o[R_E_TAKEOFF_BEFORE]
    if code == E["takeoff_into_ground"]:
        return log.fail("takeoff_into_ground", f"foot vy={o[R_FOOT_VY]:.4g} m/s")
    ft = FlightTimes(o[R_T_EST], o[R_T1], o[R_T2])
    if code == E["broken_flight"]:
        dev.stepper.check()                 # raises MuJoCoWarningError on the state C found broken
        raise MuJoCoWarningError(f"MuJoCo produced a non-finite state or a warning at t={dev.data.time:.4f} s")
    failed = flight.ended(log, ENDS[code], o[R_VY_B0], ft, o[R_E_TAKEOFF_AFTER], o[R_W_R_PEAK], o[R_FOOT_H])
    if failed is not None:
        return failed
    return _landing_result(dev, pinned, log, o, code, loop, ft.T1 + ft.T2, H, natural)


def _landing_result(dev: Devices, pinned: PinnedStance, log: StrideLog, o: list, code: int,
                    loop: StanceLoop | None, t3: float, H: float, natural: bool) -> StrideResult:
    """The result from flight phase 3 on (phase 3 begun at t3)."""
    p = dev.params
    if code == E["no_landing"]:
        return log.fail("no_landing")
    if code == E["fell_3"]:
        return log.fail("fell", "tumbled in flight phase 3")
    t_td = o[R_T_TD]
    q_td, v_td = o[R_Q_TD:R_Q_TD + 5], o[R_V_TD:R_V_TD + 5]
    log.times["flight3"] = t_td - t3
    log.energies["landing_before"] = o[R_E_LANDING_BEFORE]
    log.energies["landing_after"] = o[R_E_LANDING_AFTER]
    x_f, z_f = log.touchdown = (o[R_X_F], o[R_Z_F])
    log.facts.update(landing_state=dev.coords.from_mujoco(q_td, v_td)[:2], touchdown_time=t_td)
    if code == E["landing_bounce"]:
        return log.fail("landing_bounce", f"vertical impulse {o[R_P + 1]:.4g} N s")
    landing_ratio = friction.impulse_ratio(o[R_P], o[R_P + 1])
    if loop is None and code == E["stance"]:
        loop = loop_of(o[R_S:])
    stop_ratio = abs(o[R_STOP_RX]) / o[R_STOP_RY] if code == E["at_stop"] and o[R_STOP_RY] > 0 else math.nan
    slip_t = loop.slip_t if loop is not None else (t_td if stop_ratio > p.mu else math.nan)
    if sliding.needs_sliding(p, landing_ratio, slip_t):
        # the foot slides: the landing and the stance again from the touchdown, with friction
        return sliding.stance_result(dev, pinned, sliding.slide_model_of(pinned), log, q_td, v_td, t_td, H,
                                     natural)
    if code == E["at_stop"]:
        # landed at the stop (Delta s = 0) with the leg extending: the standard position is
        # the touchdown itself, a stance of no length (as on the reference engine)
        _, qd, w_r = dev.coords.from_mujoco(q_td, o[R_V_PLUS:R_V_PLUS + 5])
        R_x, R_y = o[R_STOP_RX], o[R_STOP_RY]
        log.times["stance"] = 0.0
        _friction(log, landing_ratio, abs(R_x) / R_y if R_y > 0 else math.nan)
        nxt = State(theta=float(q_td[2]), ldot=float(qd[2]), thetadot=float(qd[3]), w_r=float(w_r),
                    x_foot=x_f, y_ground=float(H))
        return log.done(nxt, t_td)
    assert loop is not None
    return _stance_result(dev, pinned, log, loop, landing_ratio, x_f, t_td, H, natural)


def _stance_result(dev: Devices, pinned: PinnedStance, log: StrideLog, loop: StanceLoop, landing_ratio: float,
                   x_f: float, t_td: float, H: float, natural: bool) -> StrideResult:
    p, dB, h = dev.params, pinned.data, pinned.h
    fr, t0 = loop.fr, loop.t0
    _friction(log, landing_ratio, fr)
    t_stance = float(dB.time)     # a failure's time: the stance's clock, not the flight model's
    if loop.end == "lifted":
        if loop.R_prev is not None:
            w = loop.R_prev / (loop.R_prev - loop.R_y)
            stance_end = loop.qB_prev + w * (dB.qpos[:2] - loop.qB_prev)
            log.facts["stance_end"] = np.array([stance_end[1] + p.L_to, stance_end[0]])
        why = "natural take-off" if natural else f"R_y = {loop.R_y:.4g} N at t = {dB.time:.4f} s"
        result = log.fail("foot_lifted", why, t_stance)
    elif loop.end == "broken":
        raise MuJoCoWarningError(f"MuJoCo produced a non-finite state or a warning in the stance model "
                                 f"at t={dB.time:.4f} s")
    elif loop.end == "fell":
        result = log.fail("fell", "", t_stance)
    elif loop.end == "timeout":
        result = log.fail("stance_timeout", "", t_stance)
    else:
        assert loop.takeoff is not None        # the loop ended at a take-off: it located it
        s, th, thd, ld, rotd = loop.takeoff    # the take-off inside the last step (`pinned.takeoff`)
        log.times["stance"] = t0 + s * h - t_td
        nxt = State(theta=float(th), ldot=float(ld), thetadot=float(thd), w_r=float(thd + rotd),
                    x_foot=float(x_f), y_ground=float(H))
        result = log.done(nxt, t0 + s * h)
    # (log.done and log.fail have put the facts found on the way into the result)
    return result


def _friction(log: StrideLog, landing_ratio: float, stance_ratio: float) -> None:
    """The friction fields the result is built with (`friction.fields`)."""
    f = friction.fields(landing_ratio, stance_ratio)
    log.friction_ratio = f.pop("friction_ratio")
    log.facts.update(f)
