"""The flight model's world between steps: where the terrain stands under the foot, and
which constraints are on (the foot contact, the stop, the latch).

Two shortcuts make the steps shorter and change no bit (`tests/test_native.py`):
* with none of the three on, MuJoCo's constraint stage is off: it would find no row to
  solve (taken only where the model has no other constraint: no other equality, no
  friction loss, no tendon, no flex);
* then, where no smooth force depends on the velocity (no joint damping, no actuator with
  a velocity term, no fluid, no tendon), the model's implicitfast integrator steps as
  Euler's does (its matrix M - h D is M itself, D = 0, and its solve the forward
  dynamics' own), so Euler's steps, which skips both.
`skip_idle_constraint = False` turns both off.
"""
from __future__ import annotations

import mujoco
import numpy as np

TERRAIN_TILE = 10.0   # m: the terrain box (100 m long) is re-centred on this grid under the foot


class World:
    """The terrain's place and the constraint switches of one (model, data) pair."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData):
        self.model, self.data = model, data
        m = model
        self.g_terrain = m.geom("terrain").id
        self.r_foot = float(m.geom_size[m.geom("foot").id][0])
        self.terrain_half = float(m.geom_size[self.g_terrain][2])
        self.e_latch = m.equality("latch").id
        # the file engages the latch (its keyframes step as flight phase 1 does); every
        # stride starts from mj_resetData with it released, and `latch` switches it
        m.eq_active0[self.e_latch] = 0
        data.eq_active[self.e_latch] = 0
        self.a_leg = m.actuator("leg_actuator").id
        bit = mujoco.mjtDisableBit
        self._flags0 = int(m.opt.disableflags | bit.mjDSBL_AUTORESET)
        self._bits = (int(bit.mjDSBL_CONTACT), int(bit.mjDSBL_LIMIT), int(bit.mjDSBL_CONSTRAINT))
        self._on = (True, True)     # (contact, limit) as last switched
        # the shortcuts, where they change no bit: the model's constraints are the three
        # switched here (a model file with other equalities, friction loss, tendons or
        # flexes keeps its constraint stage)
        self.skip_idle_constraint = (m.neq == 1 and m.ntendon == 0 and m.nflex == 0
                                     and not np.any(m.dof_frictionloss > 0))
        self._integrator = int(m.opt.integrator)    # the model's own (as compiled, or as set since)
        self._euler = int(mujoco.mjtIntegrator.mjINT_EULER)
        self._implicitfast = int(mujoco.mjtIntegrator.mjINT_IMPLICITFAST)
        self._in_euler = False                       # Euler's stands in now
        self._no_velocity_forces = _no_velocity_forces(m)

    def set_ground(self, height: float, x: float = 0.0) -> None:
        """Move the terrain's top face so that the foot tip touches it at `height`, and its
        centre to the multiple of TERRAIN_TILE nearest to x (the foot's position), so a run
        of any length lands on it."""
        pos = self.model.geom_pos[self.g_terrain]
        pos[0] = TERRAIN_TILE * round(x / TERRAIN_TILE)
        pos[2] = height - self.r_foot - self.terrain_half

    def flags(self, contact: bool, limit: bool) -> None:
        """Switch the foot contact and the stop (the leg joint's limit) on or off."""
        self._on = (bool(contact), bool(limit))
        self._apply()

    def _apply(self) -> None:
        self._keep_integrator()
        f, integrator, self._in_euler = self._setting(*self._on, bool(self.data.eq_active[self.e_latch]))
        self.model.opt.disableflags = f
        self.model.opt.integrator = integrator

    def _keep_integrator(self) -> None:
        """An integrator set on the model since is the model's own (Euler's standing in is not)."""
        now = int(self.model.opt.integrator)
        if not (self._in_euler and now == self._euler):
            self._integrator = now

    def _setting(self, contact: bool, limit: bool, latched: bool) -> tuple[int, int, bool]:
        """(disableflags, integrator, whether Euler's stands in) for these switches."""
        no_contact, no_limit, no_constraint = self._bits
        f = self._flags0
        if not contact:
            f |= no_contact
        if not limit:
            f |= no_limit
        idle = self.skip_idle_constraint and not (contact or limit or latched)
        if idle:
            f |= no_constraint
        euler = idle and self._no_velocity_forces and self._integrator == self._implicitfast
        return f, self._euler if euler else self._integrator, euler

    def switch_table(self) -> list[float]:
        """What `_apply` sets for each (contact, stop, latch) switch, for phase2.c's compliant
        stride (its X_FLAGS and X_INTEGRATOR numbers: the disableflags of the switches at 4
        contact + 2 stop + latch, then their integrators), on the model's integrator now."""
        self._keep_integrator()
        settings = [self._setting(c, s, e) for c in (False, True) for s in (False, True) for e in (False, True)]
        return [float(f) for f, _, _ in settings] + [float(i) for _, i, _ in settings]

    @property
    def switched(self) -> tuple[bool, bool]:
        """(contact, stop) as last switched."""
        return self._on

    def resume(self, contact: bool, limit: bool) -> None:
        """Take up the switches a native stride left (contact and stop as given, the latch as
        the data has it), as `flags` would have left them."""
        self._on = (bool(contact), bool(limit))
        _, _, self._in_euler = self._setting(*self._on, bool(self.data.eq_active[self.e_latch]))
        self._apply()

    def free(self) -> None:
        """Latch released, contact and stop off (`latch(None)` and `flags(False, False)` in
        one switch): the free hopper an impact law is solved on."""
        self._on = (False, False)
        self.latch(None)

    def hold_at_stop(self) -> None:
        """Flight phase 1's switches: the latch engaged at the stop (leg coordinate 0), the
        stop on beside it and the contact on, as the model file has them, so that its "gait"
        keyframe stepped in plain MuJoCo is this phase to the bit.  The leg sits on the stop,
        whose 1 um margin makes it a constraint row beside the latch's."""
        self.flags(contact=True, limit=True)
        self.latch(0.0)

    def latch(self, s_target: float | None) -> None:
        """Engage the latch (joint equality) at leg coordinate s_target, with the leg
        actuator off, or release it."""
        d = self.data
        if s_target is None:
            d.eq_active[self.e_latch] = 0
        else:
            self.model.eq_data[self.e_latch][0] = s_target
            d.eq_active[self.e_latch] = 1
            d.ctrl[self.a_leg] = 0.0
        self._apply()


def _no_velocity_forces(m: mujoco.MjModel) -> bool:
    """Whether no smooth force of the model depends on the velocity: what implicitfast
    differentiates (joint damping, actuators' velocity terms, fluid forces, tendons) is all
    absent, so its D is 0."""
    fixed, none = int(mujoco.mjtGain.mjGAIN_FIXED), int(mujoco.mjtBias.mjBIAS_NONE)
    return bool(np.all(m.dof_damping == 0.0) and m.ntendon == 0 and m.opt.viscosity == 0.0
                and m.opt.density == 0.0 and np.all(m.actuator_gaintype == fixed)
                and np.all(m.actuator_biastype == none)
                and np.all(m.actuator_dyntype == int(mujoco.mjtDyn.mjDYN_NONE)))
