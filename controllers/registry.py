"""Named controllers of chapters 3-5, their design recipes and the thesis's basins.

`build(name, source, params)` designs controller `name` on the design model `source`
("reference", "mujoco": that engine's own fixed point and linearization; "thesis": the
printed (A, B) of (2.20), (4.13), (5.3)).  Nonlinear ingredients (the Taylor model's D1, D2
and the saturation law's gamma) come from the return map of the design engine ("thesis"
uses the reference engine for them).  `PLANT_INPUTS[name]` says which inputs the
controller drives, hence which return map is its plant: ("ds",) chapter 3, ("tau",) with
the augmented state [x, w_r] chapter 4, ("ds", "tau") chapter 5.
"""
from __future__ import annotations

import functools

import numpy as np

from slom_mj.params import Params

from .base import ControllerDesignError, Design
from .linear import ObserverFeedback, StateFeedback, lqr_gain, placement_gain
from .sliding import GaoDSMC, SaturationDSMC, disturbance_bound, switching_matrix, switching_vector
from .taylor import TAYLOR_BAND_U, TAYLOR_BAND_X, OptimalFeedback, TaylorModel

DS_BAR = 0.05
Q_37, R_37 = np.diag([1.0, 1.0, 10.0]), 200.0
OBSERVER_POLES = (0.05, 0.01, 0.10)          # Table 3.1
W_323 = np.diag([1.0, 1e-5, 0.022])          # (3.23)
U_OPTIMAL = (-0.05, 0.10)                    # [U_l, U_u] of 3.4.3, m
GAO = dict(eps=1e-4, q=0.7, tau=1.0)         # 3.5.3, 4.5
SAT_EPS = 1e-3
Q_415, R_415 = np.diag([100.0, 1.0, 5.0, 1.0]), 5000.0
W_416 = np.diag([10.0, 0.005, 0.05])         # (4.16)
U_WHEEL = (-4.0, 4.0)                        # N m
W_R_BOUND = 40.0                             # rad/s: the constrained variant's rotor-speed bound
POLES_59 = (0.5, 0.6, 0.2)                   # 5.3
K_59 = np.array([[0.1560, 0.0234, -0.0073], [6.8880, -0.2222, 6.0421]])   # (5.9), printed
GAO_5 = dict(eps=(0.01, 0.001), q=(0.3, 0.7), tau=1.0)
SAT_5 = dict(K=(0.3120, 0.3120), phi=(0.6, 0.6))
P_RD_5 = 0.6

# The thesis's printed models (Delta s = 0.05 m).
THESIS_A = np.array([[1.7115, -0.0325, 0.9007], [0.9110, 0.7947, 0.2425], [6.2283, -0.0661, 3.0436]])
THESIS_B = np.array([[0.3743], [11.6734], [3.0052]])
THESIS_B_TAU = np.array([[0.1509], [0.0312], [0.4813]])          # (4.12), step torque
THESIS_B_DUAL = np.array([[0.3743, 0.1509], [11.6735, 0.0312], [3.0053, 0.4813]])  # (5.3)
THESIS_X = np.array([1.39924, 2.91937, 0.14544])
K_R = 52.0                                   # T_a / I_r of (4.13)

# Basins printed by the thesis (largest surviving H, m): Tables 3.2-3.4, 4.3, 4.4, 5.1 and
# the text of 5.3.  Table 4.3's columns disagree with the text of 4.3 (which gives the
# classical controller -0.46 m DAN, -0.73 m DUTN): the table is used here.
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
    "wheel-lqr": dict(UAN=0.29, DAN=-0.44, UDTN=0.33, DUTN=-0.67),
    "wheel-optimal": dict(UAN=0.29, DAN=-0.46, UDTN=0.33, DUTN=-0.73),
    "wheel-optimal-wr": None,
    "wheel-dsmc-gao": dict(UAN=0.29, DAN=-0.50, UDTN=0.33, DUTN=-0.77),
    "wheel-dsmc-sat": dict(UAN=0.29, DAN=-0.50, UDTN=0.33, DUTN=-0.81),
    "dual-pole": dict(UAN=0.31, DAN=-0.80, UDTN=0.33, DUTN=-0.75),
    "dual-pole-thesis": dict(UAN=0.31, DAN=-0.80, UDTN=0.33, DUTN=-0.75),
    "dual-dsmc-gao": dict(UAN=0.30, DAN=-0.85, UDTN=0.33, DUTN=-0.54),
    "dual-dsmc-sat": dict(UAN=0.29, DAN=-0.81, UDTN=0.29, DUTN=-0.50),
}
CONTROLLERS = tuple(THESIS_BASINS)
PLANT_INPUTS = {name: ("tau",) if name.startswith("wheel") else ("ds", "tau") if name.startswith("dual")
                else ("ds",) for name in CONTROLLERS}
SOURCES = ("reference", "mujoco", "thesis")


@functools.lru_cache(maxsize=None)
def _engine_design(source: str, params: Params, inputs: tuple):
    from slom_mj.analysis import ReturnMap, fixed_point, linearize
    from slom_mj.engines import make_engine
    from slom_mj.stride import Inputs
    rmap = ReturnMap(make_engine(source, params), inputs, Inputs(ds=DS_BAR))
    u = [DS_BAR if n == "ds" else 0.0 for n in inputs]
    fp = fixed_point(rmap, u)
    lin = linearize(rmap, fp.x, fp.u)
    return Design(lin.A, lin.B, fp.x, fp.u, inputs, source), rmap


def design_model(source: str, params: Params | None = None, inputs: tuple = ("ds",)):
    """(Design, return map of the design engine) for the given inputs.  With the torque
    among the inputs the state is [theta, ldot, thetadot, w_r] (4.9)."""
    params = params or Params()
    inputs = tuple(inputs)
    if source not in SOURCES:
        raise ControllerDesignError(f"unknown design source {source!r}; choose one of {', '.join(SOURCES)}")
    if source != "thesis":
        return _engine_design(source, params, inputs)
    _, rmap = _engine_design("reference", params, inputs)
    if inputs == ("ds",):
        return Design(THESIS_A, THESIS_B, THESIS_X, [DS_BAR], inputs, "thesis"), rmap
    Ae = np.block([[THESIS_A, np.zeros((3, 1))], [np.zeros((1, 3)), np.ones((1, 1))]])
    if inputs == ("tau",):
        Be = np.vstack([THESIS_B_TAU, [[-K_R]]])
        return Design(Ae, Be, np.append(THESIS_X, 0.0), [0.0], inputs, "thesis"), rmap
    Be = np.vstack([THESIS_B_DUAL, [[0.0, -K_R]]])
    return Design(Ae, Be, np.append(THESIS_X, 0.0), [DS_BAR, 0.0], inputs, "thesis"), rmap


def reduced(design: Design, n: int = 3) -> Design:
    """The design on the first n states only (chapter 5's (A, B), chapter 4's optimal)."""
    return Design(design.A[:n, :n], design.B[:n], design.x_bar[:n], design.u_bar, design.inputs,
                  design.source + f" (first {n} states)")


@functools.lru_cache(maxsize=None)
def _taylor(source: str, params: Params, inputs: tuple) -> TaylorModel:
    design, rmap = design_model(source, params, inputs)
    d3 = reduced(design)
    scale = getattr(rmap.engine, "taylor_band_scale", 1.0)
    band = [b * scale for b in TAYLOR_BAND_X[:3]] + [TAYLOR_BAND_U[n] * scale for n in d3.inputs]
    return TaylorModel.from_map(_ThreeStateMap(rmap), d3, band)


class _ThreeStateMap:
    """The return map seen on its first three states (w_r held at 0)."""

    def __init__(self, rmap):
        self.rmap = rmap

    def __call__(self, x, u):
        x = np.asarray(x, dtype=float)
        if self.rmap.n == 4:
            x = np.append(x[:3], 0.0)
        return self.rmap(x, u)[:3]


def _lqr_poles(design: Design, Q, R) -> np.ndarray:
    K = lqr_gain(design.A, design.B, Q, R)
    return np.linalg.eigvals(design.A - design.B @ K)


def _dominant(poles, k: int) -> np.ndarray:
    return np.sort(np.asarray(poles)[np.argsort(-np.abs(poles))[:k]].real)


@functools.lru_cache(maxsize=None)
def _gamma(source: str, params: Params, inputs: tuple, G: tuple):
    design, rmap = design_model(source, params, inputs)
    x_bar = design.x_bar if source != "thesis" else _engine_design("reference", params, inputs)[0].x_bar
    return disturbance_bound(rmap, x_bar, design.u_bar, np.array(G).reshape(len(inputs), -1))


def switching_for(name: str, design: Design) -> np.ndarray:
    if name.startswith("dsmc"):
        G, _, _ = switching_vector(design.A, design.B, _dominant(_lqr_poles(design, Q_37, R_37), 2))
        return G.reshape(1, -1)
    if name.startswith("wheel-dsmc"):
        G, _, _ = switching_vector(design.A, design.B, _dominant(_lqr_poles(design, Q_415, R_415), 3))
        return G.reshape(1, -1)
    G, _, _ = switching_matrix(reduced(design).A, reduced(design).B, P_RD_5)
    return G


def build(name: str, source: str = "reference", params: Params | None = None):
    """Design the named controller on the design model `source`."""
    params = params or Params()
    if name not in CONTROLLERS:
        raise ControllerDesignError(f"unknown controller {name!r}; choose one of {', '.join(CONTROLLERS)}")
    inputs = PLANT_INPUTS[name]
    design, _ = design_model(source, params, inputs)
    if name == "lqr":
        return StateFeedback.lqr(design, Q_37, R_37, name="lqr")
    if name == "pole":
        return StateFeedback.pole_placement(design, _lqr_poles(design, Q_37, R_37), name="pole")
    if name.startswith(("current-", "predictor-")):
        kind, measured = name.split("-", 1)
        K = lqr_gain(design.A, design.B, Q_37, R_37)
        return ObserverFeedback(design, K, measured, OBSERVER_POLES, kind=kind, name=name)
    if name == "optimal":
        return OptimalFeedback(design, _taylor(source, params, inputs), W_323, U_OPTIMAL, name="optimal")
    if name == "wheel-lqr":
        return StateFeedback.lqr(design, Q_415, R_415, name=name)
    if name in ("wheel-optimal", "wheel-optimal-wr"):
        # (4.16): the optimal feedback on the 3-state model; "-wr" adds the rotor speed
        # to the cost so it cannot drift (4.17)
        extra = dict(w_r_bound=W_R_BOUND, w_r_gain=float(design.B[3, 0])) if name.endswith("wr") else {}
        return OptimalFeedback(reduced(design), _taylor(source, params, inputs), W_416, U_WHEEL, name=name, **extra)
    if name == "dual-pole":
        d3 = reduced(design)
        return StateFeedback(d3, placement_gain(d3.A, d3.B, POLES_59), name=name)
    if name == "dual-pole-thesis":
        return StateFeedback(reduced(design), K_59, name=name)
    G = switching_for(name, design)
    target = design if not name.startswith("dual") else reduced(design)
    if name.endswith("gao"):
        return GaoDSMC(target, G, **(GAO_5 if name.startswith("dual") else GAO), name=name)
    if name.startswith("dual"):
        return SaturationDSMC(target, G, 0.31, name=name, **SAT_5)
    gamma, _, _ = _gamma(source, params, inputs, tuple(G.ravel()))
    return SaturationDSMC(target, G, gamma, eps=SAT_EPS, name=name)
