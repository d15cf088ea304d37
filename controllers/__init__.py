"""Hop-to-hop controllers of the SLOM hopper (thesis chapters 3-5), installed as
``slom_mj.controllers``.  Each sees the standard-position state once per hop and returns the
inputs; `build(name, source, params)` designs a registered one by name."""
from . import catalog  # noqa: F401  (fills the registry)
from .base import Controller, ControllerDesignError, Design
from .registry import REGISTRY, ControllerSpec, build, design_model, register, spec

CONTROLLERS = tuple(REGISTRY)
PLANT_INPUTS = {name: entry.inputs for name, entry in REGISTRY.items()}

__all__ = ["CONTROLLERS", "PLANT_INPUTS", "REGISTRY", "Controller", "ControllerDesignError",
           "ControllerSpec", "Design", "build", "design_model", "register", "spec"]
