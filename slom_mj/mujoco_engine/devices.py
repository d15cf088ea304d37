"""The integrator devices of the MuJoCo engine: what it does to MuJoCo between steps.

MuJoCo's step is semi-implicit.  Its stored velocity is read as the half-step velocity of
a leapfrog scheme: every state written is converted (v_stored = v - dt/2 a) and every state
read at an event is converted back (v = v_stored + (alpha - 1/2) dt a), which makes the
contact-free parts second order in the timestep.  At an impact the stored velocity is taken
with the post-event smooth acceleration, corrected for MuJoCo evaluating the first step's
velocity terms at the pre-impact velocity (`start_impact`).
"""
from __future__ import annotations

import math

import mujoco
import numpy as np
from scipy.optimize import brentq

from .. import lagrangian as lg
from ..params import Params
from ..schedule import FLIGHT_T_MAX
from ..stride import SimulationError
from .model import Coordinates

TERRAIN_TILE = 10.0   # m: the terrain box (100 m long) is re-centred on this grid under the foot
_WARNINGS = [(n, int(v)) for n, v in mujoco.mjtWarning.__members__.items() if n != "mjNWARNING"]


class MuJoCoWarningError(SimulationError):
    """MuJoCo raised a warning (or produced a non-finite state) during a stride."""


class Devices:
    """Stepping devices over one (model, data) pair: constraint switches, the deadbeat leg
    force, the latch, impacts started from a rigid pre-impact state, state save and restore,
    touchdown prediction, and contact readings.  `steps_taken` counts the steps of a stride."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, coords: Coordinates,
                 params: Params, check_warnings: bool = True):
        self.model, self.data, self.coords, self.params = model, data, coords, params
        self.dt = model.opt.timestep
        self.check_warnings = check_warnings
        self.steps_taken = 0
        m = model
        self.iq, self.iv = coords.iq, coords.iv
        self.a_leg = m.actuator("leg_actuator").id
        self.a_wheel = m.actuator("wheel_motor").id
        self.g_terrain = m.geom("terrain").id
        self.r_foot = float(m.geom_size[m.geom("foot").id][0])
        self.terrain_half = float(m.geom_size[self.g_terrain][2])
        self.e_latch = m.equality("latch").id
        self.s_foot = m.site("foot_tip").id
        self._e_leg = np.zeros((1, m.nv))
        self._e_leg[0, self.iv["leg"]] = 1.0
        self.leg_row = self._e_leg       # the stop's Jacobian: l' = 0 at the take-off impact
        self._bias = np.zeros(m.nv)
        self.correct_velocity = False    # second-order tracked steps (the pinned mode)
        self._x2 = np.zeros((1, m.nv))
        self._x = self._x2[0]
        self._rhs2 = np.zeros((2, m.nv))
        self._sol2 = np.zeros((2, m.nv))
        self._f6 = np.zeros(6)
        self._flags0 = m.opt.disableflags | mujoco.mjtDisableBit.mjDSBL_AUTORESET
        self._state_spec = mujoco.mjtState.mjSTATE_INTEGRATION
        self._state_buf = np.zeros(mujoco.mj_stateSize(m, self._state_spec))

    # -- the world ----------------------------------------------------------------------
    def set_ground(self, height: float, x: float = 0.0) -> None:
        """Move the terrain's top face so that the foot tip touches it at `height`, and its
        centre to the multiple of TERRAIN_TILE nearest to x (the foot's position), so a run
        of any length lands on it."""
        pos = self.model.geom_pos[self.g_terrain]
        pos[0] = TERRAIN_TILE * round(x / TERRAIN_TILE)
        pos[2] = height - self.r_foot - self.terrain_half

    def flags(self, contact: bool, limit: bool) -> None:
        """Switch the foot contact and the stop (the leg joint's limit) on or off."""
        f = self._flags0
        if not contact:
            f |= mujoco.mjtDisableBit.mjDSBL_CONTACT
        if not limit:
            f |= mujoco.mjtDisableBit.mjDSBL_LIMIT
        self.model.opt.disableflags = f

    # -- the leg --------------------------------------------------------------------------
    def leg_force(self, s_target: float) -> float:
        """Leg actuator force that puts the leg coordinate on s_target after the next step."""
        m, d = self.model, self.data
        d.ctrl[self.a_leg] = 0.0
        if self.correct_velocity:     # the tracked step's correction: its velocity stage first
            d.qfrc_applied[:] = 0.0
            mujoco.mj_fwdPosition(m, d)
            mujoco.mj_fwdVelocity(m, d)
            self.velocity_terms()
        mujoco.mj_forward(m, d)
        mujoco.mj_solveM(m, d, self._x2, self._e_leg)
        i = self.iv["leg"]
        dt = self.dt
        return (((s_target - d.qpos[self.iq["leg"]]) / dt - d.qvel[i]) / dt - d.qacc[i]) / self._x[i]

    def velocity_terms(self) -> None:
        """With `correct_velocity`: set qfrc_applied to the difference between the
        velocity-dependent forces at the stored velocity (half a step behind) and at the
        velocity of the step's own time, v + dt/2 a (a: the previous step's acceleration),
        so that a tracked step is second order (phase2.c does the same, in the same
        arithmetic).  Needs the velocity stage (mj_step1 or mj_forward) done."""
        m, d = self.model, self.data
        if not self.correct_velocity:
            return
        v_s = d.qvel.copy()
        d.qvel[:] = v_s + 0.5 * self.dt * d.qacc
        mujoco.mj_comVel(m, d)
        mujoco.mj_rne(m, d, 0, self._bias)
        d.qvel[:] = v_s
        mujoco.mj_comVel(m, d)
        d.qfrc_applied[:] = d.qfrc_bias - self._bias

    def tracked_step(self, s_target: float) -> None:
        """One step with the deadbeat leg force, computed between mj_step1 and mj_step2 so
        that the dynamics are evaluated once (the same force as `leg_force`; flight phase 2
        has no active constraint, so the acceleration is M^-1 times the smooth forces)."""
        m, d = self.model, self.data
        mujoco.mj_step1(m, d)
        self.velocity_terms()
        f = d.qfrc_passive - d.qfrc_bias + d.qfrc_applied
        f[self.iv["rotor"]] += m.actuator_gear[self.a_wheel][0] * d.ctrl[self.a_wheel]
        self._rhs2[0] = f
        self._rhs2[1] = self._e_leg[0]
        mujoco.mj_solveM(m, d, self._sol2, self._rhs2)
        i = self.iv["leg"]
        dt = self.dt
        a0, x = self._sol2[0, i], self._sol2[1, i]
        d.ctrl[self.a_leg] = (((s_target - d.qpos[self.iq["leg"]]) / dt - d.qvel[i]) / dt - a0) / x
        mujoco.mj_step2(m, d)
        self.steps_taken += 1

    def held_accel(self) -> np.ndarray:
        """qacc with the leg actuator holding the leg (zero leg acceleration)."""
        m, d = self.model, self.data
        d.ctrl[self.a_leg] = 0.0
        d.qfrc_applied[:] = 0.0
        mujoco.mj_forward(m, d)
        mujoco.mj_solveM(m, d, self._x2, self._e_leg)
        i = self.iv["leg"]
        F = -d.qacc[i] / self._x[i]
        d.qacc[:] = d.qacc + F * self._x    # what the next tracked step's correction reads
        return d.qacc.copy()

    def latch(self, s_target: float | None) -> None:
        """Engage the latch (joint equality) at leg coordinate s_target, or release it."""
        d = self.data
        if s_target is None:
            d.eq_active[self.e_latch] = 0
        else:
            self.model.eq_data[self.e_latch][0] = s_target
            d.eq_active[self.e_latch] = 1
            d.ctrl[self.a_leg] = 0.0

    # -- impacts and events ---------------------------------------------------------------
    def start_impact(self, qpos, v_pre, t, contact, limit, steps, zero_leg) -> None:
        """Write the pre-impact state (q, v-) at time t for an impact that MuJoCo's
        constraint (the stop, or the contact) will perform in the next steps.

        The stored half-step velocity is v- - dt/2 a+, with a+ the smooth acceleration of
        the dynamics after the event (no contact, no stop, latch released) at the
        post-impact velocity: the constraint then projects it as the rigid impact would.
        The post-impact velocity is estimated by a first pass over the impact steps."""
        m, d = self.model, self.data
        v_est = np.array(v_pre, dtype=float)
        if zero_leg:
            v_est[self.iv["leg"]] = 0.0
        dt = self.dt
        self.latch(None)
        for first in (True, False):
            self.flags(contact=False, limit=False)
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
            self.flags(contact=contact, limit=limit)
            if first:
                for _ in range(steps):
                    mujoco.mj_step(m, d)
                v_est = d.qvel + 0.5 * self.dt * d.qacc
                if zero_leg:
                    v_est[self.iv["leg"]] = 0.0
        self.check()

    def rigid_impact(self, qpos, v_pre, J: np.ndarray):
        """(v+, P) of the rigid inelastic impact that brings J v to zero at qpos, from
        MuJoCo's own mass matrix M (latch released, no contact, no stop): the impulse
        P = -(J M^-1 J^T)^-1 J v- and v+ = v- + M^-1 J^T P."""
        m, d = self.model, self.data
        self.latch(None)
        self.flags(contact=False, limit=False)
        d.ctrl[:] = 0.0
        d.qfrc_applied[:] = 0.0
        d.qpos[:], d.qvel[:] = qpos, v_pre
        mujoco.mj_forward(m, d)
        M = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M)
        MiJt = np.linalg.solve(M, J.T)
        P = -np.linalg.solve(J @ MiJt, J @ np.asarray(v_pre))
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

    def write_true_state(self, qpos, qvel_true, t: float, accel) -> None:
        """Store (q, v) at time t as MuJoCo's half-step velocity, with the acceleration a."""
        d = self.data
        d.qpos[:] = qpos
        d.qvel[:] = qvel_true - 0.5 * self.dt * np.asarray(accel)
        d.time = t

    def predict_touchdown(self, H: float) -> float:
        """Time from now until the foot reaches height H with the leg latched: the system
        CG is ballistic and the rigid hopper turns at constant rate (flight is passive)."""
        p, d = self.params, self.data
        a = self.held_accel()
        q, qd, _ = self.coords.from_mujoco(d.qpos, d.qvel + 0.5 * self.dt * a)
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
        ts = np.linspace(0.0, FLIGHT_T_MAX, 2001)
        zs = z(ts)
        below = np.flatnonzero(zs <= 0)
        if below.size == 0:
            return math.inf
        k = below[0]
        return brentq(z, ts[k - 1], ts[k], xtol=1e-12)

    # -- state and checks -------------------------------------------------------------------
    def save(self) -> None:
        mujoco.mj_getState(self.model, self.data, self._state_buf, self._state_spec)

    def restore(self, steps_undone: int) -> None:
        mujoco.mj_setState(self.model, self.data, self._state_buf, self._state_spec)
        self.steps_taken -= steps_undone

    def check(self) -> None:
        """Raise MuJoCoWarningError on a non-finite state or any MuJoCo warning."""
        d = self.data
        if not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))):
            raise MuJoCoWarningError(f"MuJoCo produced a non-finite state at t={d.time:.4f} s")
        if self.check_warnings and d.warning.number.any():   # all counts in one read
            for name, w in _WARNINGS:
                if d.warning[w].number > 0:
                    raise MuJoCoWarningError(
                        f"MuJoCo warning {name} at t={d.time:.4f} s (info {d.warning[w].lastinfo})")

    def foot(self) -> tuple[float, float]:
        """Foot tip (x, z) now."""
        return self.coords.foot(self.data.qpos)

    def contact_force(self) -> np.ndarray:
        """The foot contact's force in its frame (normal, tangential, tangential); zeros
        without contact."""
        f6 = self._f6
        f6[:] = 0.0
        if self.data.ncon:
            mujoco.mj_contactForce(self.model, self.data, 0, f6)
        return f6[:3].copy()

    def penetration(self) -> float:
        """How deep the foot is in the ground now (m; 0 without contact): MuJoCo's contact
        distance, negative when the surfaces overlap."""
        d = self.data
        return max(0.0, -float(d.contact.dist[0])) if d.ncon else 0.0

    def normal_force(self) -> float:
        return float(self.contact_force()[0])

    def friction_ratio(self) -> float:
        """|tangential| / normal force of the foot contact (0 without contact)."""
        if not self.data.ncon:
            return 0.0
        f = self._f6
        mujoco.mj_contactForce(self.model, self.data, 0, f)
        return math.hypot(f[1], f[2]) / f[0] if f[0] > 1e-9 else 0.0
