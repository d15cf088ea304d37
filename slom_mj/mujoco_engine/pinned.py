"""The stance on the pinned-foot model (models/stance.xml).

The thesis's foot does not slip: in stance it is a pin.  MuJoCo's soft contact holds a pin
only to within its constraint's time constant, two timesteps, and leaves the stance first
order in the timestep (its error grows with the landing speed).  Here instead:

* the landing impact is the rigid, inelastic one, from MuJoCo's own mass matrix M and foot
  Jacobian J at the touchdown configuration (the latch released): the ground's impulse
  P = -(J M^-1 J^T)^-1 J v-, and v+ = v- + M^-1 J^T P (`impacts.Impacts.rigid`, applied by
  `rigid_stride.py`);
* the stance runs on a second MuJoCo model whose generalized coordinates are those of the
  pinned hopper (theta at the foot, l, the rotor), with no constraint at all, integrated by
  MuJoCo's RK4 at `STEP_FACTOR` times the flight timestep, its step loop in C where the
  native library is built (`stance_loop`; the Python loop is bit-identical); the take-off
  (l = L_to) is found inside the step by Hermite interpolation (`takeoff`, in C too);
* the ground's force on the foot is MuJoCo's interaction force between the leg and the world
  (`cfrc_int` after `mj_rnePostConstraint`): its ratio |R_x / R_y| is the friction the
  stance needs, and R_y <= 0 is a foot that lifts.
"""
from __future__ import annotations

import ctypes
import math
from typing import Any
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import mujoco
import numpy as np

from ..params import Params
from ..schedule import STANCE_T_MAX
from . import native
from .checks import MuJoCoWarningError
from .devices import Devices
from .log import StrideLog
from .mjcf import ModelError
from .roots import brent

STEP_FACTOR = 2            # stance step = this x the flight timestep (RK4 is fourth order)
# the stance's step loop in C where the native library is built; False: the Python loop
# (bit-identical), whose every mj_step call Python sees (benchmarks/floors.py records them)
C_STANCE = True


def stance_model(params: Params, timestep: float, slide: bool = False) -> mujoco.MjModel:
    """models/stance.xml with every physical number written from `params`; slide: with a
    slide joint "x" along the ground under the leg's hinge, the first coordinate (the
    sliding foot's model, `sliding.py`)."""
    path = Path(str(resources.files("slom_mj.models") / "stance.xml"))
    spec = mujoco.MjSpec.from_file(str(path))
    if slide:       # the joints of a body act in their order: the slide first, then the hinge
        spec.delete(spec.joint("theta"))
        spec.body("leg").add_joint(name="x", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1.0, 0.0, 0.0])
        spec.body("leg").add_joint(name="theta", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0.0, -1.0, 0.0])
    p = params
    spec.option.timestep = STEP_FACTOR * timestep
    spec.option.gravity = [0.0, 0.0, -p.g]
    leg, torso, rotor = spec.body("leg"), spec.body("torso"), spec.body("rotor")
    leg.mass, leg.inertia, leg.ipos = p.m_l, [p.I_l] * 3, [p.h, 0.0, 0.0]
    torso.pos = [p.L_to, 0.0, p.d]
    torso.mass, torso.inertia = p.m_b - p.m_r, [p.I_b] * 3
    rotor.mass, rotor.inertia = p.m_r, [p.I_r] * 3
    j = spec.joint("leg")
    j.stiffness[0] = p.K_s
    j.springref = p.delta
    try:
        return spec.compile()
    except Exception as exc:
        raise ModelError(f"the parameters make the stance model invalid: {exc}") from None


class PinnedStance:
    """The stance model and its data; `q` = [theta, l - L_to, rotor angle]."""

    def __init__(self, params: Params, timestep: float):
        self.params = params
        self.model = stance_model(params, timestep)
        self.data = mujoco.MjData(self.model)
        self.h = self.model.opt.timestep
        self.b_leg = self.model.body("leg").id
        self.slide: Any = None    # its sliding model (sliding.SlideStance), made where a foot first slides

    def reaction(self) -> tuple[float, float]:
        """The ground's force on the foot (R_x, R_y) at the data's state (after forward)."""
        mujoco.mj_rnePostConstraint(self.model, self.data)
        f = self.data.cfrc_int[self.b_leg]
        return float(f[3]), float(f[5])

    def to_main(self, coords, x_f: float, z_f: float, qB, vB):
        """(qpos, qvel) of the main model for a stance state of this one."""
        p = self.params
        th, s, rot = qB
        thd, sd, rotd = vB
        l = s + p.L_to
        c, sn = math.cos(th), math.sin(th)
        q = np.array([x_f + l * c - p.d * sn, z_f + l * sn + p.d * c, l, th])
        qd = np.array([sd * c - l * sn * thd - p.d * c * thd, sd * sn + l * c * thd - p.d * sn * thd, sd, thd])
        return coords.to_mujoco(q, qd, thd + rotd, rot)


def hermite(y0, y1, m0, m1, h, s):
    """Cubic Hermite interpolation on [0, h] at the fraction s, from values y and slopes m."""
    s2, s3 = s * s, s * s * s
    return ((2 * s3 - 3 * s2 + 1) * y0 + (s3 - 2 * s2 + s) * h * m0 + (-2 * s3 + 3 * s2) * y1
            + (s3 - s2) * h * m1)


@dataclass
class StanceLoop:
    """Where the stance's step loop ended and what it held then: `end` ("takeoff": the leg
    reached L_to inside the last step, "lifted", "fell", "timeout", "broken": a non-finite
    state or a MuJoCo warning); the peak friction ratio `fr` and the first time `slip_t` it
    exceeded mu; the ground's last vertical force `R_y`, and the one before it (`R_prev`,
    with `qB_prev`, the stance's (theta, l - L_to) then; None before the first step); the
    state (`q0`, `v0`, `a0`, `t0`) at the start of the last step; at a take-off, `takeoff`:
    (s, theta, theta', l', rotor rate) there (`takeoff`), with `fr` and `slip_t` counting the
    ground's force there."""

    end: str
    fr: float
    slip_t: float
    R_y: float
    R_prev: float | None
    qB_prev: np.ndarray | None
    q0: np.ndarray
    v0: np.ndarray
    a0: np.ndarray
    t0: float
    takeoff: tuple[float, float, float, float, float] | None = None


_ENDS = {1: "lifted", 2: "takeoff", 3: "fell", 4: "timeout", 5: "broken"}   # phase2.c's STANCE_ codes
# where slom_pinned_stance's `out` holds each number (phase2.c's S_ names)
(S_CODE, S_STEPS, S_FR, S_SLIP_T, S_RY, S_HAS_PREV, S_R_PREV, S_QB_PREV, S_Q0, S_V0, S_A0,
 S_T0, S_TO) = (0, 1, 2, 3, 4, 5, 6, 7, 9, 12, 15, 18, 19)    # S_TO: (s, theta, theta', l', rotor rate)


def stance_loop(pinned: PinnedStance, dev: Devices, log: StrideLog, t_td: float, natural: bool,
                mu: float, lib=None) -> StanceLoop:
    """The stance's steps from the pinned model's current state until one ends it: in C
    (`slom_pinned_stance` of phase2.c, the same operations in the same order: bit-identical)
    where the native library is loaded and no trajectory is recorded, else here."""
    mB, dB = pinned.model, pinned.data
    if lib is not None and C_STANCE and not log.recording:
        out = np.zeros(native.STANCE_OUT_SIZE)
        lib.slom_pinned_stance(ctypes.c_void_p(mB._address), ctypes.c_void_p(dB._address),
                               ctypes.c_int(pinned.b_leg), ctypes.c_double(mu), ctypes.c_int(int(natural)),
                               ctypes.c_double(t_td), ctypes.c_double(STANCE_T_MAX),
                               out.ctypes.data_as(ctypes.POINTER(ctypes.c_double)))
        if out[S_CODE] < 0:
            raise MuJoCoWarningError("the stance model is not the pinned hopper's (3 coordinates)")
        dev.stepper.steps_taken += int(out[S_STEPS])
        return loop_of(out)
    fr, slip_t = 0.0, math.nan
    R_prev = qB_prev = None
    q0 = v0 = a0 = np.zeros(3)
    t0 = math.nan
    while True:
        mujoco.mj_forward(mB, dB)
        R_x, R_y = pinned.reaction()
        if log.recording:
            log.rec.append((dB.time, *pinned.to_main(dev.coords, *log.touchdown, dB.qpos, dB.qvel), "stance"))
        if R_y <= 0.0:
            end = "lifted"
            break
        ratio = abs(R_x) / R_y
        fr = max(fr, ratio)
        if math.isnan(slip_t) and ratio > mu:
            slip_t = float(dB.time)
        R_prev, qB_prev = R_y, dB.qpos[:2].copy()
        q0, v0, a0, t0 = dB.qpos.copy(), dB.qvel.copy(), dB.qacc.copy(), dB.time
        mujoco.mj_step(mB, dB)
        dev.stepper.steps_taken += 1
        if not (np.all(np.isfinite(dB.qpos)) and np.all(np.isfinite(dB.qvel))) or dB.warning.number.any():
            end = "broken"
            break
        if not natural and q0[1] < 0.0 <= dB.qpos[1]:     # l reaches L_to from below
            end = "takeoff"
            break
        if not 0.0 < dB.qpos[0] < math.pi:
            end = "fell"
            break
        if dB.time - t_td > STANCE_T_MAX:
            end = "timeout"
            break
    to = None
    if end == "takeoff":
        to, fr, slip_t = takeoff(pinned, q0, v0, a0, float(t0), fr, slip_t, mu)
    return StanceLoop(end, fr, slip_t, float(R_y), R_prev, qB_prev, q0, v0, a0, float(t0), to)


def loop_of(out) -> StanceLoop:
    """The StanceLoop of slom_pinned_stance's `out` numbers (its S_ layout)."""
    o = (out.tolist() if isinstance(out, np.ndarray) else list(out))[:native.STANCE_OUT_SIZE]   # floats
    has_prev = o[S_HAS_PREV] != 0.0
    end = _ENDS[int(o[S_CODE])]
    return StanceLoop(end, o[S_FR], o[S_SLIP_T], o[S_RY], o[S_R_PREV] if has_prev else None,
                      np.array(o[S_QB_PREV:S_QB_PREV + 2]) if has_prev else None,
                      np.array(o[S_Q0:S_Q0 + 3]), np.array(o[S_V0:S_V0 + 3]), np.array(o[S_A0:S_A0 + 3]), o[S_T0],
                      _takeoff_of(o) if end == "takeoff" else None)


def _takeoff_of(out) -> tuple[float, float, float, float, float]:
    s, th, thd, ld, rotd = (float(v) for v in out[S_TO:S_TO + 5])
    return s, th, thd, ld, rotd


def takeoff(pinned: PinnedStance, q0, v0, a0, t0: float, fr: float, slip_t: float, mu: float):
    """The take-off inside the last step, from the state (q0, v0, a0, t0) at its start: the
    fraction s of the step where l = L_to, by Brent's method on the cubic Hermite of l (in q,
    with v), and the state there from the Hermites of q (with v) and v (with a), written
    into the stance model's data; the ground's force there (where it is smallest, so the
    peak ratio) is counted in the friction peak fr and the slip time.  Returns
    ((s, theta, theta', l', rotor rate), fr, slip_t)."""
    mB, dB, h = pinned.model, pinned.data, pinned.h
    q1, v1 = dB.qpos.copy(), dB.qvel.copy()
    mujoco.mj_forward(mB, dB)
    a1 = dB.qacc.copy()
    s = brent(lambda s: hermite(q0[1], q1[1], v0[1], v1[1], h, s), 0.0, 1.0, 1e-15)
    th = hermite(q0[0], q1[0], v0[0], v1[0], h, s)
    thd, ld, rotd = (hermite(v0[i], v1[i], a0[i], a1[i], h, s) for i in range(3))
    dB.qpos[:2], dB.qvel[:] = (th, 0.0), (thd, ld, rotd)
    mujoco.mj_forward(mB, dB)
    R_x, R_y = pinned.reaction()
    if R_y > 0:
        fr = max(fr, abs(R_x) / R_y)
        if math.isnan(slip_t) and abs(R_x) > mu * R_y:
            slip_t = float(t0 + s * h)
    return (float(s), float(th), float(thd), float(ld), float(rotd)), fr, slip_t
