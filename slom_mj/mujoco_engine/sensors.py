"""What the foot reads on the flight model now: its tip's position, and its contact's
force, depth and friction ratio."""
from __future__ import annotations

import math

import mujoco
import numpy as np

from .coordinates import Coordinates


class FootSensors:
    """The foot's readings of one (model, data) pair."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, coords: Coordinates):
        self.model, self.data, self.coords = model, data, coords
        self._f6 = np.zeros(6)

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

    def normal_force(self) -> float:
        return float(self.contact_force()[0])

    def penetration(self) -> float:
        """How deep the foot is in the ground now (m; 0 without contact): MuJoCo's contact
        distance, negative when the surfaces overlap."""
        d = self.data
        return max(0.0, -float(d.contact.dist[0])) if d.ncon else 0.0

    def friction_ratio(self) -> float:
        """|tangential| / normal force of the foot contact (0 without contact)."""
        if not self.data.ncon:
            return 0.0
        f = self._f6
        mujoco.mj_contactForce(self.model, self.data, 0, f)
        return math.hypot(f[1], f[2]) / f[0] if f[0] > 1e-9 else 0.0
