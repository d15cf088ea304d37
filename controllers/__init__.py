"""Hop-to-hop controllers of the SLOM hopper (thesis chapters 3-5), written against the
return-map seam: each sees the standard-position state once per hop and returns the inputs."""
from .base import Controller, ControllerDesignError, Design
from .registry import CONTROLLERS, PLANT_INPUTS, THESIS_BASINS, build, design_model

__all__ = ["Controller", "ControllerDesignError", "Design", "CONTROLLERS", "PLANT_INPUTS", "THESIS_BASINS", "build",
           "design_model"]
