"""Continuation of the gait: branches of the fixed point in Delta s, a `Params` field or a
non-dimensional group, their eigenvalues and special points (`python -m
slom_mj.continuation`).

    from slom_mj.continuation import branch
    family, br = branch("reference", "K_s", 1000, 4000)
    br.special          # folds, period doublings, zero eigenvalues, lost controllability
"""
from .branch import follow
from .hopper import HopperFamily, branch, default_range
from .points import Branch, BranchError, Point, Problem, SpecialPoint

__all__ = ["Branch", "BranchError", "HopperFamily", "Point", "Problem", "SpecialPoint", "branch",
           "default_range", "follow"]
