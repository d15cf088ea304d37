"""Stepping the flight model with the leg actuator driven.

MuJoCo's step is semi-implicit.  Its stored velocity is read as the half-step velocity of
a leapfrog scheme: every state written is converted (v_stored = v - dt/2 a) and every state
read at an event is converted back (v = v_stored + (alpha - 1/2) dt a), which makes the
contact-free parts second order in the timestep.
"""
from __future__ import annotations

import mujoco
import numpy as np

from .checks import check_state
from .coordinates import Coordinates


class Stepper:
    """Steps one (model, data) pair with the leg actuator's deadbeat force: the leg force,
    the tracked steps (second order with `correct_velocity`), the held leg's acceleration,
    states written as MuJoCo's half-step velocity, and the check of the
    state reached.  `steps_taken` counts the steps of a stride; `dt` is the timestep."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, coords: Coordinates,
                 check_warnings: bool = True):
        self.model, self.data = model, data
        m = model
        self.dt = m.opt.timestep
        self.check_warnings = check_warnings
        self.steps_taken = 0
        self.iq, self.iv = coords.iq, coords.iv
        self.a_leg = m.actuator("leg_actuator").id
        self.a_wheel = m.actuator("wheel_motor").id
        self._e_leg = np.zeros((1, m.nv))
        self._e_leg[0, self.iv["leg"]] = 1.0
        self.correct_velocity = False    # second-order tracked steps (the pinned mode)
        self._x2 = np.zeros((1, m.nv))
        self._x = self._x2[0]
        self._rhs2 = np.zeros((2, m.nv))
        self._sol2 = np.zeros((2, m.nv))

    def leg_force(self, s_target: float) -> float:
        """Leg actuator force that puts the leg coordinate on s_target after the next
        mj_step (the steps without the velocity correction: the contact engine's take-off)."""
        m, d = self.model, self.data
        d.ctrl[self.a_leg] = 0.0
        mujoco.mj_forward(m, d)
        mujoco.mj_solveM(m, d, self._x2, self._e_leg)
        i = self.iv["leg"]
        dt = self.dt
        return (((s_target - d.qpos[self.iq["leg"]]) / dt - d.qvel[i]) / dt - d.qacc[i]) / self._x[i]

    def tracked_step(self, s_target: float) -> None:
        """One step with the deadbeat leg force: mj_step1's stages, then the leg force from
        the smooth forces they computed (the tracked flight has no active constraint, so the
        acceleration is M^-1 times those forces), then mj_step2, so that the dynamics are
        evaluated once.
        With `correct_velocity`, mj_step1's velocity stage is evaluated at the velocity of
        the step's own time, v + dt/2 a (the stored velocity is half a step behind; a: the
        previous step's acceleration), with no applied force, and the stored velocity is put
        back before mj_step2 integrates: the step is then second order.  phase2.c's
        tracked_step makes the same calls in the same arithmetic."""
        m, d = self.model, self.data
        energy = bool(m.opt.enableflags & mujoco.mjtEnableBit.mjENBL_ENERGY)   # as mj_step1 asks
        mujoco.mj_checkPos(m, d)
        mujoco.mj_checkVel(m, d)
        mujoco.mj_fwdPosition(m, d)
        mujoco.mj_sensorPos(m, d)
        if energy:
            mujoco.mj_energyPos(m, d)
        if self.correct_velocity:
            v_s = d.qvel.copy()
            d.qvel[:] = v_s + 0.5 * self.dt * d.qacc
            d.qfrc_applied[:] = 0.0
        mujoco.mj_fwdVelocity(m, d)
        mujoco.mj_sensorVel(m, d)
        if energy:
            mujoco.mj_energyVel(m, d)
        if self.correct_velocity:
            d.qvel[:] = v_s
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

    def write_true_state(self, qpos, qvel_true, t: float, accel) -> None:
        """Store (q, v) at time t as MuJoCo's half-step velocity, with the acceleration a."""
        d = self.data
        d.qpos[:] = qpos
        d.qvel[:] = qvel_true - 0.5 * self.dt * np.asarray(accel)
        d.time = t

    def check(self) -> None:
        """Raise MuJoCoWarningError on a non-finite state or any MuJoCo warning (warnings
        only with `check_warnings`)."""
        check_state(self.data, self.check_warnings)
