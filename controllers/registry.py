"""Named controllers of chapters 3-5, their design recipes and the thesis's basins.

`build(name, source, params)` designs controller `name` on the design model `source`
("reference", "mujoco": that engine's own fixed point and linearization; "thesis": the
printed (A, B) of (2.20)).  Nonlinear ingredients (the Taylor model's D1, D2 and the
saturation law's gamma) come from the return map of the design engine ("thesis" uses the
reference engine for them).
"""
from __future__ import annotations

import functools

import numpy as np

from slom_mj.params import Params

from .base import ControllerDesignError, Design
from .linear import ObserverFeedback, StateFeedback, lqr_gain
from .sliding import GaoDSMC, SaturationDSMC, disturbance_bound, switching_vector
from .taylor import OptimalFeedback, TaylorModel

DS_BAR = 0.05
Q_37 = np.diag([1.0, 1.0, 10.0])
R_37 = 200.0
OBSERVER_POLES = (0.05, 0.01, 0.10)          # Table 3.1
W_323 = np.diag([1.0, 1e-5, 0.022])          # (3.23)
U_OPTIMAL = (-0.05, 0.10)                    # [U_l, U_u] of 3.4.3, m
GAO = dict(eps=1e-4, q=0.7, tau=1.0)         # 3.5.3
SAT_EPS = 1e-3

# The thesis's printed (A, B) at Delta s = 0.05 m, (2.20), and its fixed point (Table 2.3).
THESIS_A = np.array([[1.7115, -0.0325, 0.9007], [0.9110, 0.7947, 0.2425], [6.2283, -0.0661, 3.0436]])
THESIS_B = np.array([[0.3743], [11.6734], [3.0052]])
THESIS_X = np.array([1.39924, 2.91937, 0.14544])

# Basins of attraction printed by the thesis (largest surviving H, m): Tables 3.2-3.4.
THESIS_BASINS = {
    "lqr": dict(UAN=0.043, DAN=-0.058, UDTN=0.030, DUTN=-0.065),
    "pole": dict(UAN=0.043, DAN=-0.058, UDTN=0.030, DUTN=-0.065),   # same gain (3.2.1)
    "current-theta": dict(UAN=0.0030, DAN=-0.0037, UDTN=0.0024, DUTN=-0.0021),
    "current-ldot": dict(UAN=2e-7, DAN=-4e-7, UDTN=2e-7, DUTN=-2e-7),
    "current-thetadot": dict(UAN=0.0018, DAN=-0.0032, UDTN=0.0018, DUTN=-0.0015),
    "predictor-theta": None,
    "optimal": dict(UAN=0.22, DAN=-0.06, UDTN=0.05, DUTN=-0.08),
    "dsmc-gao": dict(UAN=0.052, DAN=-0.052, UDTN=0.035, DUTN=-0.070),
    "dsmc-sat": dict(UAN=0.066, DAN=-0.048, UDTN=0.044, DUTN=-0.075),
}
CHAPTER3 = tuple(THESIS_BASINS)
CONTROLLERS = CHAPTER3
SOURCES = ("reference", "mujoco", "thesis")


@functools.lru_cache(maxsize=None)
def _engine_design(source: str, params: Params):
    from slom_mj.analysis import ReturnMap, fixed_point, linearize
    from slom_mj.engines import make_engine
    from slom_mj.stride import Inputs
    rmap = ReturnMap(make_engine(source, params), ("ds",), Inputs(ds=DS_BAR))
    fp = fixed_point(rmap, [DS_BAR])
    lin = linearize(rmap, fp.x, fp.u)
    return Design(lin.A, lin.B, fp.x, fp.u, ("ds",), source), rmap


def design_model(source: str, params: Params | None = None):
    """(Design, return map of the design engine)."""
    params = params or Params()
    if source not in SOURCES:
        raise ControllerDesignError(f"unknown design source {source!r}; choose one of {', '.join(SOURCES)}")
    if source == "thesis":
        _, rmap = _engine_design("reference", params)
        return Design(THESIS_A, THESIS_B, THESIS_X, [DS_BAR], ("ds",), "thesis"), rmap
    return _engine_design(source, params)


@functools.lru_cache(maxsize=None)
def _taylor(source: str, params: Params) -> TaylorModel:
    design, rmap = design_model(source, params)
    return TaylorModel.from_map(rmap, design)


@functools.lru_cache(maxsize=None)
def _gamma(source: str, params: Params):
    design, rmap = design_model(source, params)
    G, _, _ = switching_vector(design.A, design.B, _dominant_poles(design))
    x_bar = design.x_bar if source != "thesis" else _engine_design("reference", params)[0].x_bar
    return disturbance_bound(rmap, x_bar, design.u_bar, G)


def _lqr_poles(design: Design) -> np.ndarray:
    K = lqr_gain(design.A, design.B, Q_37, R_37)
    return np.linalg.eigvals(design.A - design.B @ K)


def _dominant_poles(design: Design) -> np.ndarray:
    """The two largest closed-loop poles of the LQR (3.7) (0.2068, 0.4158 in the thesis)."""
    p = _lqr_poles(design)
    return np.sort(p[np.argsort(-np.abs(p))[:2]].real)


def build(name: str, source: str = "reference", params: Params | None = None):
    """Design the named controller on the design model `source`."""
    params = params or Params()
    design, _ = design_model(source, params)
    if name == "lqr":
        return StateFeedback.lqr(design, Q_37, R_37, name="lqr")
    if name == "pole":
        return StateFeedback.pole_placement(design, _lqr_poles(design), name="pole")
    if name.startswith(("current-", "predictor-")):
        kind, measured = name.split("-", 1)
        K = lqr_gain(design.A, design.B, Q_37, R_37)
        return ObserverFeedback(design, K, measured, OBSERVER_POLES, kind=kind, name=name)
    if name == "optimal":
        return OptimalFeedback(design, _taylor(source, params), W_323, U_OPTIMAL, name="optimal")
    if name in ("dsmc-gao", "dsmc-sat"):
        G, _, _ = switching_vector(design.A, design.B, _dominant_poles(design))
        if name == "dsmc-gao":
            return GaoDSMC(design, G, **GAO)
        gamma, _, _ = _gamma(source, params)
        return SaturationDSMC(design, G, gamma, eps=SAT_EPS)
    raise ControllerDesignError(f"unknown controller {name!r}; choose one of {', '.join(CONTROLLERS)}")
