"""The touchdown prediction of the MuJoCo engine's flight: when the foot reaches a height
with the leg held, from the rigid hopper's passive flight."""
from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from .. import lagrangian as lg
from ..schedule import FLIGHT_T_MAX
from .devices import Devices

GRID = np.linspace(0.0, FLIGHT_T_MAX, 2001)   # the times scanned for the first crossing
BLOCK = 64                                     # grid intervals scanned at a time


def predict_touchdown(dev: Devices, H: float) -> float:
    """Time from now until the foot reaches height H with the leg latched: the system
    CG is ballistic and the rigid hopper turns at constant rate (flight is passive).  The
    first crossing is bracketed on GRID and located by Brent's method; GRID is scanned a
    block at a time from t = 0, so a near touchdown costs one short block."""
    p, d = dev.params, dev.data
    a = dev.stepper.held_accel()
    q, qd, _ = dev.coords.from_mujoco(d.qpos, d.qvel + 0.5 * dev.stepper.dt * a)
    xc, yc = lg.system_cg(p, q)
    vyc = (lg.mass_matrix(p, q) @ qd)[1] / p.M
    fx, fz = lg.foot_position(p, q)
    rx, rz = fx - xc, fz - yc
    w = qd[3]

    def z(t):
        c, s = np.cos(w * t), np.sin(w * t)
        return yc + vyc * t - 0.5 * p.g * t * t + s * rx + c * rz - H

    if z(0.0) <= 0:
        return 0.0
    for start in range(0, len(GRID) - 1, BLOCK):
        block = GRID[start:start + BLOCK + 1]
        below = np.flatnonzero(z(block) <= 0)
        if below.size:
            k = start + below[0]
            return brentq(z, GRID[k - 1], GRID[k], xtol=1e-12)
    return math.inf
