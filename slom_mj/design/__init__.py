"""Mechanical design by optimisation (thesis recommendation 6.2.6): chosen `Params` fields
within bounds, scored by a controller's basin or the open-loop spectral radius, every
evaluation kept in a resumable store (`python -m slom_mj.design`)."""
from .objectives import KINDS, NO_GAIT, Objective
from .search import METHODS, Bound, Evaluator, basins, check_bounds, optimise, parse_vary

__all__ = ["Bound", "Evaluator", "KINDS", "METHODS", "NO_GAIT", "Objective", "basins", "check_bounds",
           "optimise", "parse_vary"]
