"""The unit of work of a sweep (one closed-loop run) and the sweep's settings."""
from __future__ import annotations

import copy
import functools
import json
import math
import threading
import time
import warnings
from dataclasses import asdict, dataclass

import numpy as np

from .. import __version__
from ..mujoco_engine.options import TIMECONST_RANGE, TIMESTEP_RANGE
from ..errors import InputError
from ..params import Params, overrides
from ..terrain import RoughTerrain, Terrain

CRITERIA = ("converge", "no-saturation", "survive")
# The engine options a sweep may set on its plant, with their rule: the timestep (s) of the
# MuJoCo engines, the compliant contact's solref time constant (timesteps) and its stance's
# own timestep (s; the engine checks that it divides the timestep).
ENGINE_OPTIONS = {
    "timestep": ("a number of seconds in [%g, %g]" % TIMESTEP_RANGE,
                 lambda v: TIMESTEP_RANGE[0] <= v <= TIMESTEP_RANGE[1]),
    "timeconst": ("a number of timesteps in [%g, %g] (mujoco-contact only)" % TIMECONST_RANGE,
                  lambda v: TIMECONST_RANGE[0] <= v <= TIMECONST_RANGE[1]),
    "stance_timestep": ("a number of seconds dividing the timestep into 1 to 16 steps (mujoco-contact only)",
                        lambda v: 0 < v <= TIMESTEP_RANGE[1])}
DESIGNS = ("same", "reference", "mujoco", "mujoco-contact", "thesis")
RESOLUTION_RANGE = (1e-4, 0.04)   # m: finer needs millions of runs; coarser scans past the limit


def run_mode(criterion: str) -> str:
    """What a run does for a criterion: "survive" runs all max_hops; "converge" and
    "no-saturation" run until convergence (or the fall, or max_hops), the same run: the
    actuator limits are a verdict over its record, not a change to its physics.  So one
    run, recorded once, serves both (its spec and store carry the mode, not the criterion)."""
    return "survive" if criterion == "survive" else "converge"


def verdict(rec: dict, criterion: str) -> bool:
    """A criterion's verdict on a run record: `survived` (it converged, or, for a trial or
    under survive, it still stood after max_hops) and, under no-saturation, no input
    clipped and the rotor within its speed limit (`within_limits`)."""
    return bool(rec["survived"]) and (criterion != "no-saturation" or bool(rec["within_limits"]))


class SettingsError(InputError):
    """A sweep setting breaks its rule."""


@dataclass(frozen=True)
class RunSpec:
    """One closed-loop run: the unit of work."""

    controller: str
    design: str          # design model: "same" (the plant engine), an engine's name, "thesis"
    engine: str          # the plant
    disturbance: str
    height: float        # the step height H, m
    max_hops: int
    params: tuple        # sorted (name, value) overrides of Params
    dx0: tuple = ()      # initial deviation from the fixed point (basin maps)
    criterion: str = "converge"   # the run's mode (`run_mode`): "converge" runs until it
    # converges; "survive" runs all max_hops (digital inputs never converge to the fixed point:
    # they circle it).  The no-saturation criterion is a verdict over a converge run's record.
    # a survival trial (slom_mj.robust): rough terrain (model, sigma, seed, max_step) and the
    # sensor (noise per component, delay, seed); the run goes all max_hops, and surviving
    # them is what counts
    terrain: tuple = ()
    sensor: tuple = ()
    # sorted (name, value) options of the plant engine (ENGINE_OPTIONS: its timestep, its
    # contact's time constant); the controllers are designed on the engine's defaults
    engine_options: tuple = ()

    @property
    def key(self) -> str:
        base = [self.controller, self.design, self.engine, self.disturbance,
                round(self.height, 9), self.max_hops, list(self.params),
                [round(v, 12) for v in self.dx0], self.criterion]
        if self.terrain or self.sensor:
            base += [list(self.terrain), [list(v) if isinstance(v, tuple) else v for v in self.sensor]]
        if self.engine_options:     # absent from the keys of runs on the engines' defaults
            base += [{"engine_options": [list(o) for o in self.engine_options]}]
        return json.dumps(base)


@dataclass(frozen=True)
class SweepSettings:
    """What every run of a sweep shares.  resolution: the height resolution (m); max_hops:
    hops before a run counts as not converged; design: the controllers' design model
    ("same": the plant engine); criterion: "converge" (3.6), "survive" (still hopping after
    max_hops: the criterion for digital inputs, which circle the fixed point), or
    "no-saturation" (converging without the input ever reaching its limits or the rotor
    exceeding its speed limit); params: sorted (name, value) overrides of `Params`."""

    resolution: float = 1e-3
    max_hops: int = 200
    design: str = "same"
    criterion: str = "converge"
    params: tuple = ()
    engine_options: tuple = ()

    def __post_init__(self):
        lo, hi = RESOLUTION_RANGE
        r = self.resolution
        if not (isinstance(r, (int, float)) and math.isfinite(r) and lo <= r <= hi):
            raise SettingsError(f"resolution {r!r} m: must be a number of metres in [{lo:g}, {hi:g}] "
                                f"(the coarse scan steps 5 x resolution up to the search limit)")
        if isinstance(self.max_hops, bool) or not isinstance(self.max_hops, int) or self.max_hops < 1:
            raise SettingsError(f"max_hops {self.max_hops!r}: must be a whole number of hops >= 1")
        if self.design not in DESIGNS:
            raise SettingsError(f"design {self.design!r}: choose one of {', '.join(DESIGNS)}")
        if self.criterion not in CRITERIA:
            raise SettingsError(f"criterion {self.criterion!r}: choose one of {', '.join(CRITERIA)}")
        for name, value in self.engine_options:
            if name not in ENGINE_OPTIONS:
                raise SettingsError(f"engine option {name!r}: choose one of {', '.join(ENGINE_OPTIONS)}")
            rule, ok = ENGINE_OPTIONS[name]
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (math.isfinite(value)
                                                                                    and ok(value)):
                raise SettingsError(f"engine option {name}={value!r}: must be {rule}")

    @classmethod
    def overriding(cls, params: Params, **kw) -> "SweepSettings":
        """Settings whose `params` are the fields of `params` that differ from the defaults."""
        return cls(params=overrides(params), **kw)

    def spec(self, controller: str, engine: str, disturbance: str, H: float, dx0: tuple = ()) -> RunSpec:
        return RunSpec(controller, self.design, engine, disturbance, H, self.max_hops, self.params,
                       dx0, run_mode(self.criterion), engine_options=self.engine_options)

    def config(self, coarse_factor: int, stop_after: int) -> dict:
        """The record store's configuration header: runs of other settings do not mix."""
        # the runs' mode, not the criterion: converge and no-saturation sweeps share a store
        out = dict(resolution=self.resolution, max_hops=self.max_hops, design=self.design,
                   runs=run_mode(self.criterion), params=[list(p) for p in self.params],
                   coarse_factor=coarse_factor, stop_after=stop_after)
        if self.engine_options:
            out["engine_options"] = [list(o) for o in self.engine_options]
        return out


# Designs (data) are shared by every thread of a process; the objects that step or keep
# per-hop state are not: each thread strides on its own engine, and each run gets its own
# copy of the controller.
_local = threading.local()


@functools.lru_cache(maxsize=8)
def _design(engine: str, params: tuple, inputs: tuple):
    from ..controllers import design_model
    return design_model(engine, Params(**dict(params)), inputs)[0]


@functools.lru_cache(maxsize=32)
def _controller(name: str, design: str, engine: str, params: tuple):
    from ..controllers import build
    from ..errors import ThesisDesignWarning
    source = engine if design == "same" else design
    with warnings.catch_warnings():
        # --design thesis on another hopper: the tools' own header says it ("hopper: ...,
        # not the thesis's"), and the runs regulate about the plant's own fixed point
        warnings.simplefilter("ignore", ThesisDesignWarning)
        return build(name, source, Params(**dict(params)))


def plant(engine: str, params: tuple, inputs: tuple, options: tuple = ()):
    """(design, return map) of the plant engine about its own fixed point; the return map's
    engine, built with the engine `options`, belongs to the calling thread.  The design is
    the no-slip map's on the engine's defaults; where the plant's own gait differs (a finite
    mu, where the foot slides, or engine options), its setpoint is moved there."""
    if options or "mu" in dict(params):
        design = _setpoint(engine, params, inputs, options)
    else:
        design = _design(engine, params, inputs)
    maps = _local.__dict__.setdefault("maps", {})
    key = (engine, params, inputs, options)
    if key not in maps:
        maps[key] = _plant_map(engine, params, inputs, options)
    return design, maps[key]


def _plant_map(engine: str, params: tuple, inputs: tuple, options: tuple):
    """A return map over a new engine of the plant (its Params and engine options)."""
    from ..analysis import ReturnMap
    from ..engines import make_engine
    from ..stride import Inputs
    from ..thesis import NOMINAL_DS
    return ReturnMap(make_engine(engine, Params(**dict(params)), **dict(options)), inputs, Inputs(ds=NOMINAL_DS))


@functools.lru_cache(maxsize=8)
def _setpoint(engine: str, params: tuple, inputs: tuple, options: tuple):
    """The engine's default design (no slip, default options) moved to the fixed point of
    the plant itself: a finite mu changes the map (below the no-slip gait's need the foot
    slides at every landing), and so do the engine's options.  The controllers keep their gains
    and regulate about the plant's own gait; where the plant has none, the default stays."""
    import dataclasses

    from ..analysis import FixedPointError, fixed_point
    default = _design(engine, params, inputs)
    try:
        fp = fixed_point(_plant_map(engine, params, inputs, options), default.u_bar, x0=default.x_bar)
    except FixedPointError:
        return default
    return dataclasses.replace(default, x_bar=fp.x, source=f"{default.source}, at the plant's own fixed point")


def controller(name: str, design: str, engine: str, params: tuple):
    """A fresh copy of the designed controller (the design is computed once a process)."""
    return copy.deepcopy(_controller(name, design, engine, params))


def warm(spec: RunSpec) -> None:
    """Design the plant and the controller of `spec` now, and stride the plant once (which
    loads a compiled stride: 0.3 s for the reference engine's, which a design read from the
    disk cache no longer loads on the way), so that forked workers inherit them all."""
    from ..controllers import PLANT_INPUTS
    from ..stride import SimulationError
    design, rmap = plant(spec.engine, spec.params, PLANT_INPUTS[spec.controller], spec.engine_options)
    _controller(spec.controller, spec.design, spec.engine, spec.params)
    try:
        rmap.stride(design.x_bar, design.u_bar)
    except SimulationError:     # the run itself will report it
        pass


def _first_foot_height(res) -> float | None:
    """The foot's height above the take-off ground when the first stride's phase 2 ends."""
    if not res.records:
        return None
    h = res.records[0].stride.foot_height_end_phase2 + res.records[0].ground
    return float(h) if np.isfinite(h) else None


def _json_number(v: float) -> float | None:
    return float(v) if math.isfinite(v) else None


def run_one(spec: RunSpec) -> dict:
    """Run one closed loop; returns a JSON-able record."""
    from ..closed_loop import PERFECT, Sensor, run
    from ..controllers import PLANT_INPUTS
    t0 = time.perf_counter()
    plant_design, rmap = plant(spec.engine, spec.params, PLANT_INPUTS[spec.controller], spec.engine_options)
    ctrl = controller(spec.controller, spec.design, spec.engine, spec.params)
    ctrl.at_setpoint(plant_design.x_bar, plant_design.u_bar)
    x0 = None
    if spec.dx0:   # a deviation of theta, ldot, thetadot (w_r, where the plant has it, at 0)
        dx0 = np.zeros(plant_design.n)
        dx0[: len(spec.dx0)] = spec.dx0
        x0 = plant_design.x_bar + dx0
    terrain: Terrain | RoughTerrain
    if spec.terrain:
        model, sigma, seed, max_step = spec.terrain
        terrain = RoughTerrain(sigma, seed, model, max_step)
    else:
        terrain = Terrain(spec.disturbance, spec.height)
    sensor = Sensor(tuple(spec.sensor[0]), spec.sensor[1], spec.sensor[2]) if spec.sensor else PERFECT
    trial = bool(spec.terrain or spec.sensor) or spec.criterion == "survive"
    res = run(rmap, ctrl, plant_design.x_bar, terrain, x0=x0, max_hops=spec.max_hops,
              until_converged=not trial, sensor=sensor)
    within_limits = bool(not res.clipped.any() and res.extra.get("w_r_limit_exceeded", 0) == 0)
    # a survival trial: standing after max_hops; else converged (each criterion's verdict, the
    # limits included, is `verdict` over this record)
    survived = res.status != "fell" if trial else res.converged
    # the spec as JSON gives it back, so a fresh record equals the one read from a store
    return dict(key=spec.key, spec=json.loads(json.dumps(asdict(spec))), status=res.status, survived=survived,
                within_limits=within_limits,
                hops=res.hops, converged_at=res.converged_at, reason=res.reason,
                fail_hop=res.fail_hop, clipped=int(res.clipped.sum()),
                first_foot_height=_first_foot_height(res),
                w_r_limit_exceeded=res.extra.get("w_r_limit_exceeded", 0),
                friction_needed=_json_number(res.friction_peak), total_slip=res.total_slip,
                wall_s=time.perf_counter() - t0, version=__version__)
