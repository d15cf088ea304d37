"""The unit of work of a sweep (one closed-loop run) and the sweep's settings."""
from __future__ import annotations

import functools
import json
import time
from dataclasses import asdict, dataclass

import numpy as np

from .. import __version__
from ..params import Params
from ..terrain import Terrain

CRITERIA = ("converge", "no-saturation")
DESIGNS = ("same", "reference", "mujoco", "thesis")


@dataclass(frozen=True)
class RunSpec:
    """One closed-loop run: the unit of work."""

    controller: str
    design: str          # design model: "same" (the plant engine), "reference", "mujoco", "thesis"
    engine: str          # the plant
    disturbance: str
    H: float
    max_hops: int
    params: tuple        # sorted (name, value) overrides of Params
    dx0: tuple = ()      # initial deviation from the fixed point (basin maps)
    criterion: str = "converge"   # or "no-saturation": a run that reaches an actuator limit fails

    @property
    def key(self) -> str:
        return json.dumps([self.controller, self.design, self.engine, self.disturbance,
                           round(self.H, 9), self.max_hops, list(self.params),
                           [round(v, 12) for v in self.dx0], self.criterion])


@dataclass(frozen=True)
class SweepSettings:
    """What every run of a sweep shares.  resolution: the height resolution (m); max_hops:
    hops before a run counts as not converged; design: the controllers' design model
    ("same": the plant engine); criterion: "converge" (3.6), or "no-saturation" (converging
    without the input ever reaching its limits or the rotor exceeding its speed limit);
    params: sorted (name, value) overrides of `Params`."""

    resolution: float = 1e-3
    max_hops: int = 200
    design: str = "same"
    criterion: str = "converge"
    params: tuple = ()

    @classmethod
    def overriding(cls, params: Params, **kw) -> "SweepSettings":
        """Settings whose `params` are the fields of `params` that differ from the defaults."""
        default = Params()
        overrides = tuple(sorted((k, v) for k, v in params.as_dict().items() if v != getattr(default, k)))
        return cls(params=overrides, **kw)

    def spec(self, controller: str, engine: str, disturbance: str, H: float, dx0: tuple = ()) -> RunSpec:
        return RunSpec(controller, self.design, engine, disturbance, H, self.max_hops, self.params,
                       dx0, self.criterion)

    def config(self, coarse_factor: int, stop_after: int) -> dict:
        """The record store's configuration header: runs of other settings do not mix."""
        return dict(resolution=self.resolution, max_hops=self.max_hops, design=self.design,
                    criterion=self.criterion, params=[list(p) for p in self.params],
                    coarse_factor=coarse_factor, stop_after=stop_after)


@functools.lru_cache(maxsize=8)
def plant(engine: str, params: tuple, inputs: tuple):
    """(design, return map) of the plant engine about its own fixed point."""
    from ..controllers import design_model
    return design_model(engine, Params(**dict(params)), inputs)


@functools.lru_cache(maxsize=32)
def controller(name: str, design: str, engine: str, params: tuple):
    from ..controllers import build
    source = engine if design == "same" else design
    return build(name, source, Params(**dict(params)))


def warm(spec: RunSpec) -> None:
    """Design the plant and the controller of `spec` now (forked workers inherit them)."""
    from ..controllers import PLANT_INPUTS
    plant(spec.engine, spec.params, PLANT_INPUTS[spec.controller])
    controller(spec.controller, spec.design, spec.engine, spec.params)


def run_one(spec: RunSpec) -> dict:
    """Run one closed loop; returns a JSON-able record."""
    from ..closed_loop import run
    from ..controllers import PLANT_INPUTS
    t0 = time.perf_counter()
    plant_design, rmap = plant(spec.engine, spec.params, PLANT_INPUTS[spec.controller])
    ctrl = controller(spec.controller, spec.design, spec.engine, spec.params)
    ctrl.at_setpoint(plant_design.x_bar, plant_design.u_bar)
    x0 = None
    if spec.dx0:
        x0 = plant_design.x_bar + np.asarray(spec.dx0, dtype=float)
    res = run(rmap, ctrl, plant_design.x_bar, Terrain(spec.disturbance, spec.H), x0=x0,
              max_hops=spec.max_hops)
    within_limits = not res.clipped.any() and res.extra.get("w_r_limit_exceeded", 0) == 0
    survived = res.converged and (spec.criterion != "no-saturation" or within_limits)
    return dict(key=spec.key, spec=asdict(spec), status=res.status, converged=survived,
                hops=res.hops, converged_at=res.converged_at, reason=res.reason,
                fail_hop=res.fail_hop, clipped=int(res.clipped.sum()),
                w_r_limit_exceeded=res.extra.get("w_r_limit_exceeded", 0),
                wall_s=time.perf_counter() - t0, version=__version__)
