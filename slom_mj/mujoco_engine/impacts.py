"""Impacts on the flight model: the rigid impact from MuJoCo's own mass matrix, and the
set-up of an impact that MuJoCo's constraint performs.

At an impact MuJoCo performs, the stored velocity is taken with the post-event smooth
acceleration, corrected for MuJoCo evaluating the first step's velocity terms at the
pre-impact velocity (`Impacts.start`).
"""
from __future__ import annotations

import mujoco
import numpy as np

from .model import Coordinates
from .stepper import Stepper
from .world import World

try:    # numpy's own LAPACK solvers, the ones np.linalg.solve calls (the same bits)
    from numpy.linalg import _umath_linalg as _lapack
except ImportError:      # pragma: no cover - a numpy without them: its public solve
    _lapack = None  # type: ignore[assignment]


def solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """np.linalg.solve(a, b) for float arrays, as its own gufunc call: without its argument
    checks and error state, which cost more than the solve at these sizes (a mass matrix
    is never singular; a non-finite result is caught by the state checks that follow)."""
    if _lapack is None:
        return np.linalg.solve(a, b)
    return (_lapack.solve1 if b.ndim == 1 else _lapack.solve)(a, b, signature="dd->d")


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
        """(v+, P) of the rigid inelastic impact that brings J v to zero at qpos, from
        MuJoCo's own mass matrix M (latch released, no contact, no stop): the impulse
        P = -(J M^-1 J^T)^-1 J v- and v+ = v- + M^-1 J^T P."""
        m, d = self.model, self.data
        self.world.free()
        d.ctrl[:] = 0.0
        d.qfrc_applied[:] = 0.0
        d.qpos[:], d.qvel[:] = qpos, v_pre
        mujoco.mj_forward(m, d)
        M = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M)
        MiJt = solve(M, J.T)
        P = -solve(J @ MiJt, J @ np.asarray(v_pre))
        return np.asarray(v_pre) + MiJt @ P, P

    def foot_jacobian(self, qpos) -> np.ndarray:
        """The foot tip's (x, z) rows of its Jacobian at qpos."""
        m, d = self.model, self.data
        d.qpos[:] = qpos
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        J3 = np.zeros((3, m.nv))
        mujoco.mj_jacSite(m, d, J3, None, self.s_foot)
        return J3[[0, 2]]
