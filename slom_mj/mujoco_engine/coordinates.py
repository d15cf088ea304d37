"""The map between MuJoCo's coordinates and the thesis's.

MuJoCo's generalized coordinates are [root_x, root_z, pitch, rotor, leg] (`model.JOINTS`)
with pitch = theta and leg = l - L_to; the thesis's are q = [x_b, y_b, l, theta] with the
rotor's absolute speed w_r beside them.
"""
from __future__ import annotations

import math

import mujoco
import numpy as np

from ..params import Params
from .mjcf import JOINTS, ModelError


class Coordinates:
    """The map between a compiled model's (qpos, qvel) and the thesis's (q, q', w_r)."""

    def __init__(self, model: mujoco.MjModel, params: Params):
        self.model, self.params = model, params
        self.iq = {n: model.joint(n).qposadr[0] for n in JOINTS}
        self.iv = {n: model.joint(n).dofadr[0] for n in JOINTS}
        self._L_to, self._d = params.L_to, params.d
        if [self.iq[n] for n in JOINTS] != [0, 1, 2, 3, 4]:
            raise ModelError("the model's joints must be root_x, root_z, pitch, rotor, leg, in this order")

    def to_mujoco(self, q, qd, w_r: float = 0.0, rotor_angle: float = 0.0):
        """(qpos, qvel) of the thesis's (q, q') with the rotor spinning at w_r (absolute)."""
        L_to = self.params.L_to
        qpos = np.zeros(self.model.nq)
        qvel = np.zeros(self.model.nv)
        iq, iv = self.iq, self.iv
        qpos[iq["root_x"]], qpos[iq["root_z"]], qpos[iq["pitch"]] = q[0], q[1], q[3]
        qpos[iq["leg"]] = q[2] - L_to
        qpos[iq["rotor"]] = rotor_angle
        qvel[iv["root_x"]], qvel[iv["root_z"]], qvel[iv["pitch"]] = qd[0], qd[1], qd[3]
        qvel[iv["leg"]] = qd[2]
        qvel[iv["rotor"]] = w_r - qd[3]
        return qpos, qvel

    def from_mujoco(self, qpos, qvel):
        """(q, q', w_r) in the thesis's coordinates."""
        iq, iv = self.iq, self.iv
        qp, qv = np.asarray(qpos, dtype=float).tolist(), np.asarray(qvel, dtype=float).tolist()   # floats: read cheaply
        q = np.array([qp[iq["root_x"]], qp[iq["root_z"]], qp[iq["leg"]] + self._L_to, qp[iq["pitch"]]])
        qd = np.array([qv[iv["root_x"]], qv[iv["root_z"]], qv[iv["leg"]], qv[iv["pitch"]]])
        return q, qd, qv[iv["pitch"]] + qv[iv["rotor"]]

    def foot(self, qpos) -> tuple[float, float]:
        """Foot tip (x, z) of a qpos, by the kinematics (A.53): lagrangian.foot_x and
        foot_y, written out (the engine asks for the foot every few steps)."""
        x, z, th, _, sl = qpos.tolist()
        l = sl + self._L_to
        s, c = math.sin(th), math.cos(th)
        return x - l * c + self._d * s, z - l * s - self._d * c

    def energy(self, qpos, qvel) -> float:
        """Total mechanical energy in the thesis's terms plus the rotor's spin, J: the T + V
        of (A.19) (lagrangian.energy) written out in scalars, in the order phase2.c's energy
        computes it (the native stride's energies are these to the bit)."""
        p = self.params
        _, z, th, _, sl = np.asarray(qpos, dtype=float).tolist()
        vx, vz, vth, vrot, vl = np.asarray(qvel, dtype=float).tolist()
        l, w_r = sl + self._L_to, vth + vrot
        dd, ml, M = self._d, p.m_l, p.M
        s, c, lh = math.sin(th), math.cos(th), l - p.h
        A, B = lh * s + dd * c, lh * c - dd * s
        inertia = p.I_b + p.I_l + ml * (lh * lh + dd * dd)
        qMq = (M * vx * vx + M * vz * vz + ml * vl * vl + inertia * vth * vth
               + 2.0 * (-ml * c * vx * vl + ml * A * vx * vth - ml * s * vz * vl - ml * B * vz * vth
                        - dd * ml * vl * vth))
        stretch = l - p.L_0
        V = 0.5 * p.K_s * stretch * stretch + M * p.g * z - ml * p.g * A
        return 0.5 * qMq + V + 0.5 * p.I_r * w_r * w_r
