"""The devices the MuJoCo engine works the flight model with between steps, one piece a
job: `world.py` (the terrain and the constraint switches), `stepper.py` (stepping with
the leg actuator), `impacts.py` (rigid impacts, and impacts MuJoCo performs) and
`sensors.py` (the foot's readings)."""
from __future__ import annotations

import mujoco

from ..params import Params
from .impacts import Impacts
from .coordinates import Coordinates
from .sensors import FootSensors
from .stepper import Stepper
from .world import World


class Devices:
    """The devices over one (model, data) pair, with its coordinates and parameters:
    `world`, `stepper`, `impacts` and `sensors`."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, coords: Coordinates,
                 params: Params, check_warnings: bool = True):
        self.model, self.data, self.coords, self.params = model, data, coords, params
        self.world = World(model, data)
        self.stepper = Stepper(model, data, coords, check_warnings)
        self.impacts = Impacts(model, data, coords, self.world, self.stepper)
        self.sensors = FootSensors(model, data, coords)
        self.stance_dt: float | None = None      # the compliant stance's own timestep (None: the timestep)
