"""The flight model's world between steps: where the terrain stands under the foot, and
which constraints are on (the foot contact, the stop, the latch).  With none of them on,
MuJoCo's constraint stage is switched off as well: it would find no row to solve, and its
step without them is the same to the bit (`tests/test_native.py`), only shorter."""
from __future__ import annotations

import mujoco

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
        self.a_leg = m.actuator("leg_actuator").id
        bit = mujoco.mjtDisableBit
        self._flags0 = int(m.opt.disableflags | bit.mjDSBL_AUTORESET)
        self._bits = (int(bit.mjDSBL_CONTACT), int(bit.mjDSBL_LIMIT), int(bit.mjDSBL_CONSTRAINT))
        self._on = (True, True)     # (contact, limit) as last switched
        self.skip_idle_constraint = True    # False: the constraint stage always runs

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
        contact, limit = self._on
        no_contact, no_limit, no_constraint = self._bits
        f = self._flags0
        if not contact:
            f |= no_contact
        if not limit:
            f |= no_limit
        if self.skip_idle_constraint and not (contact or limit or self.data.eq_active[self.e_latch]):
            f |= no_constraint
        self.model.opt.disableflags = f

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
