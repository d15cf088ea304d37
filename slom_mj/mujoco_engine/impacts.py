"""Impacts on the flight model: the rigid impact from MuJoCo's own mass matrix, and the
set-up of an impact that MuJoCo's constraint performs.

At an impact MuJoCo performs, the stored velocity is taken with the post-event smooth
acceleration, corrected for MuJoCo evaluating the first step's velocity terms at the
pre-impact velocity (`Impacts.start`).
"""
from __future__ import annotations

import mujoco
import numpy as np

from .coordinates import Coordinates
from .stepper import Stepper
from .world import World


def impulse(J: list, X: list, v: list) -> tuple[np.ndarray, list]:
    """(v+, P) of the rigid impact from the k = 1 or 2 constraint rows J, X = M^-1 J^T (as
    rows) and the velocity v before it: A = J X^T, b = J v, P = -A^-1 b (Cramer's rule for
    two rows), v+ = v + X^T P; in scalars, in the order phase2.c's rigid computes them."""
    k, nv = len(J), len(v)
    A = [[0.0] * k for _ in range(k)]
    b = [0.0] * k
    for i in range(k):
        for j in range(k):
            acc = 0.0
            for t in range(nv):
                acc += J[i][t] * X[j][t]
            A[i][j] = acc
        acc = 0.0
        for t in range(nv):
            acc += J[i][t] * v[t]
        b[i] = acc
    if k == 1:
        P = [-(b[0] / A[0][0])]
    else:
        det = A[0][0] * A[1][1] - A[0][1] * A[1][0]
        P = [-((b[0] * A[1][1] - A[0][1] * b[1]) / det), -((A[0][0] * b[1] - b[0] * A[1][0]) / det)]
    v_plus = []
    for t in range(nv):
        acc = 0.0
        for i in range(k):
            acc += X[i][t] * P[i]
        v_plus.append(v[t] + acc)
    return np.array(v_plus), P


class Impacts:
    """The impacts of one (model, data) pair, with the world's switches and the stepper
    they act through.  `leg_row` is the stop's Jacobian (l' = 0 at the take-off impact)."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, coords: Coordinates,
                 world: World, stepper: Stepper):
        self.model, self.data = model, data
        self.world, self.stepper = world, stepper
        self.iv = coords.iv
        self.s_foot = model.site("foot_tip").id
        self.leg_row = np.zeros((1, model.nv))
        self.leg_row[0, self.iv["leg"]] = 1.0

    def start(self, qpos, v_pre, t, contact, limit, steps, zero_leg) -> None:
        """Write the pre-impact state (q, v-) at time t for an impact that MuJoCo's
        constraint (the stop, or the contact) will perform in the next steps.

        The stored half-step velocity is v- - dt/2 a+, with a+ the smooth acceleration of
        the dynamics after the event (no contact, no stop, latch released) at the
        post-impact velocity: the constraint then projects it as the rigid impact would.
        The post-impact velocity is estimated by a first pass over the impact steps."""
        m, d, world = self.model, self.data, self.world
        v_est = np.array(v_pre, dtype=float)
        if zero_leg:
            v_est[self.iv["leg"]] = 0.0
        dt = self.stepper.dt
        world.latch(None)
        for first in (True, False):
            world.flags(contact=False, limit=False)
            d.ctrl[:] = 0.0
            d.qpos[:], d.qvel[:] = qpos, v_est
            mujoco.mj_forward(m, d)
            a_plus = d.qacc.copy()
            v_s = np.asarray(v_pre) - 0.5 * dt * a_plus
            # MuJoCo's first step evaluates the velocity-dependent forces at the stored,
            # pre-impact velocity; correct for their difference from the post-impact ones.
            d.qvel[:] = v_s
            mujoco.mj_forward(m, d)
            v_s = v_s - dt * (d.qacc - a_plus)
            d.qpos[:], d.qvel[:] = qpos, v_s
            d.time = t
            world.flags(contact=contact, limit=limit)
            if first:
                for _ in range(steps):
                    mujoco.mj_step(m, d)
                v_est = d.qvel + 0.5 * self.stepper.dt * d.qacc
                if zero_leg:
                    v_est[self.iv["leg"]] = 0.0
        self.stepper.check()

    def rigid(self, qpos, v_pre, J: np.ndarray):
        """(v+, P) of the rigid inelastic impact that brings J v to zero at qpos (J: one or
        two rows), from MuJoCo's own mass matrix M (latch released, no contact, no stop):
        the impulse P = -(J M^-1 J^T)^-1 J v- and v+ = v- + M^-1 J^T P, with M^-1 J^T from
        MuJoCo's factor of M (mj_solveM)."""
        m, d = self.model, self.data
        self.world.free()
        d.ctrl[:] = 0.0
        d.qfrc_applied[:] = 0.0
        d.qpos[:], d.qvel[:] = qpos, v_pre
        mujoco.mj_forward(m, d)
        X = np.zeros((len(J), m.nv))
        mujoco.mj_solveM(m, d, X, np.ascontiguousarray(J, dtype=float))
        return impulse(np.asarray(J, dtype=float).tolist(), X.tolist(), np.asarray(v_pre, dtype=float).tolist())

    def foot_jacobian(self, qpos) -> np.ndarray:
        """The foot tip's (x, z) rows of its Jacobian at qpos."""
        m, d = self.model, self.data
        d.qpos[:] = qpos
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        J3 = np.zeros((3, m.nv))
        mujoco.mj_jacSite(m, d, J3, None, self.s_foot)
        return J3[[0, 2]]
