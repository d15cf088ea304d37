"""The check of a MuJoCo state after steps: finite, and no MuJoCo warning raised."""
from __future__ import annotations

import math

import mujoco

from ..stride import SimulationError

_WARNINGS = [(n, int(v)) for n, v in mujoco.mjtWarning.__members__.items() if n != "mjNWARNING"]


class MuJoCoWarningError(SimulationError):
    """MuJoCo raised a warning (or produced a non-finite state) during a stride."""


def check_state(data: mujoco.MjData, warnings: bool = True) -> None:
    """Raise MuJoCoWarningError on a non-finite state, or (with `warnings`) on any MuJoCo
    warning counted in `data`."""
    d = data
    if not all(map(math.isfinite, d.qpos.tolist() + d.qvel.tolist())):
        raise MuJoCoWarningError(f"MuJoCo produced a non-finite state at t={d.time:.4f} s")
    if warnings and d.warning.number.any():   # all counts in one read
        for name, w in _WARNINGS:
            if d.warning[w].number > 0:
                raise MuJoCoWarningError(
                    f"MuJoCo warning {name} at t={d.time:.4f} s (info {d.warning[w].lastinfo})")
