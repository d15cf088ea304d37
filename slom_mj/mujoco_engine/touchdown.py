"""The touchdown prediction of the MuJoCo engine's flight: when the foot reaches a height
with the leg held, from the rigid hopper's passive flight.

With the native library (`native.py`) it runs in C (phase2.c's slom_predict_touchdown),
which makes the same operations in the same order as the Python path here: the two give
the same bits (a test holds them equal).
"""
from __future__ import annotations

import ctypes
import math

from .. import lagrangian as lg
from ..schedule import FLIGHT_T_MAX
from . import native
from .devices import Devices
from .mjcf import ModelError
from .roots import brent

GRID = 2001               # times scanned for the first crossing: FLIGHT_T_MAX / (GRID - 1) apart
XTOL = 1e-12              # s: Brent's method's tolerance on the touchdown time
# where slom_predict_touchdown reads each number (phase2.c's T_ names; native.TOUCHDOWN_SIZE of them)
(T_DT, T_IV_LEG, T_A_LEG, T_L_TO, T_D, T_H, T_M_B, T_M_L, T_M, T_G, T_HEIGHT, T_T_MAX,
 T_GRID) = range(13)


def predict_touchdown(dev: Devices, H: float, lib=None) -> float:
    """Time from now until the foot reaches height H with the leg latched: the system
    CG is ballistic and the rigid hopper turns at constant rate (flight is passive).  The
    first crossing is bracketed on a grid of GRID times over FLIGHT_T_MAX, scanned from
    t = 0, and located by Brent's method; 0 when the foot is at or below H now, inf when it
    does not come down to H in FLIGHT_T_MAX.  Leaves qacc as `Stepper.held_accel` does.
    `lib`: the native library, which runs the same arithmetic in C."""
    p, d, st = dev.params, dev.data, dev.stepper
    if lib is not None:
        t = lib.slom_predict_touchdown(ctypes.c_void_p(dev.model._address), ctypes.c_void_p(d._address),
                                       native_args(dev, H))
        if math.isnan(t):        # phase2.c refuses a model of other sizes (never the engine's)
            raise unsupported(dev, "the touchdown prediction")
        return t
    a = st.held_accel()
    v = d.qvel + 0.5 * st.dt * a
    q_, qd, _ = dev.coords.from_mujoco(d.qpos, v)
    q = tuple(float(x) for x in q_)
    _, _, l, th = q
    ybd, ld, thd = float(qd[1]), float(qd[2]), float(qd[3])
    xc, yc = lg.system_cg(p, q)
    fx, fz = lg.foot_position(p, q)
    # the CG's vertical velocity, (m_b y_b' + m_l y_l') / M with y_l' from (A.6)
    B = (l - p.h) * math.cos(th) - p.d * math.sin(th)
    vyc = (p.m_b * ybd + p.m_l * (ybd - ld * math.sin(th) - B * thd)) / p.M
    k = (yc, vyc, p.g, fx - xc, fz - yc, thd, H)
    if _height(k, 0.0) <= 0.0:
        return 0.0
    step, t_prev = FLIGHT_T_MAX / (GRID - 1), 0.0
    for i in range(1, GRID):
        t = i * step if i < GRID - 1 else FLIGHT_T_MAX
        if _height(k, t) <= 0.0:
            return brent(lambda t: _height(k, t), t_prev, t, XTOL)
        t_prev = t
    return math.inf


def native_args(dev: Devices, H: float):
    """The numbers phase2.c's prediction reads (its T_ layout) for the landing height H."""
    p, st = dev.params, dev.stepper
    args = (ctypes.c_double * native.TOUCHDOWN_SIZE)()
    args[T_DT], args[T_IV_LEG], args[T_A_LEG], args[T_L_TO], args[T_D], args[T_H] = \
        st.dt, dev.coords.iv["leg"], st.a_leg, p.L_to, p.d, p.h
    args[T_M_B], args[T_M_L], args[T_M], args[T_G], args[T_HEIGHT], args[T_T_MAX], args[T_GRID] = \
        p.m_b, p.m_l, p.M, p.g, H, FLIGHT_T_MAX, GRID
    return args


def unsupported(dev: Devices, what: str) -> ModelError:
    return ModelError(f"{what} in C cannot run on this model (nq={dev.model.nq}, nv={dev.model.nv}: "
                      f"it needs nq >= 5 and nv <= 64)")


def _height(k, t: float) -> float:
    """The foot's height above H at time t, for k = (yc, vyc, g, rx, rz, w, H)."""
    yc, vyc, g, rx, rz, w, H = k
    s, c = math.sin(w * t), math.cos(w * t)
    return yc + vyc * t - 0.5 * g * t * t + s * rx + c * rz - H
