"""The controller registry: every named controller of chapters 3-5, declared once.

A recipe registers itself with the inputs it drives (hence which return map is its plant:
("ds",) chapter 3; ("tau",) with the augmented state [x, w_r] of (4.9), chapter 4;
("ds", "tau") chapter 5), in the style of dm_control's ``SUITE.add``::

    @register("lqr", inputs=("ds",), chapter=3)
    def lqr(ctx: DesignContext) -> Controller:
        return StateFeedback.lqr(ctx.design, thesis.LQR_Q, thesis.LQR_R, name="lqr")

`build(name, source, params)` designs controller `name` on the design model `source`
("reference", "mujoco", "mujoco-contact": that engine's own fixed point and linearization; "thesis": the
printed (A, B) of (2.20), (4.12)-(4.13), (5.3)).  Nonlinear ingredients (the Taylor model's
D1, D2 and the saturation law's gamma) come from the return map of the design engine
("thesis" uses the reference engine for them).
"""
from __future__ import annotations

import functools
import math
import threading
import warnings
from dataclasses import dataclass
from typing import Callable

import numpy as np

from slom_mj import thesis
from slom_mj.errors import InputError, ThesisDesignWarning
from slom_mj.params import Params, check_params, overrides_text

from .base import Controller, ControllerDesignError, Design
from .sliding import disturbance_bound
from .taylor import TAYLOR_BAND_U, TAYLOR_BAND_X, TaylorModel

SOURCES = ("reference", "mujoco", "mujoco-contact", "thesis", "reference-scipy")


@dataclass(frozen=True)
class ControllerSpec:
    """A registered controller: its name, the plant inputs it drives, the chapter that
    designs it, and the recipe that builds it from a `DesignContext`."""

    name: str
    inputs: tuple
    chapter: int
    recipe: Callable[["DesignContext"], Controller]
    doc: str = ""
    variant_of: str | None = None     # this project's own variant of the thesis's controller of that name


REGISTRY: dict[str, ControllerSpec] = {}
# Designs are computed once a process and cached with the design engine's return map,
# which they stride on: one design at a time, so threads never share a stepping engine.
_DESIGN_LOCK = threading.RLock()


def register(name: str, inputs: tuple, chapter: int, variant_of: str | None = None):
    """Decorator: add the recipe to the registry under `name` (`variant_of`: the thesis's
    controller this project's own design varies)."""
    def add(recipe):
        if name in REGISTRY:
            raise InputError(f"controller {name!r} is registered twice")
        REGISTRY[name] = ControllerSpec(name, tuple(inputs), chapter, recipe,
                                        (recipe.__doc__ or "").strip(), variant_of)
        return recipe
    return add


def spec(name: str) -> ControllerSpec:
    """The registered controller `name`, or one error listing the known names."""
    if name not in REGISTRY:
        raise ControllerDesignError(f"unknown controller {name!r}; choose one of {', '.join(REGISTRY)}")
    return REGISTRY[name]


@functools.lru_cache(maxsize=None)
def _engine_design(source: str, params: Params, inputs: tuple):
    """(Design, return map) of the engine `source` about its own fixed point: computed
    once a process, and kept on disk between runs (`slom_mj.cache`: the same numbers, read
    back to the bit, where the same code made them for the same request)."""
    from slom_mj import cache
    from slom_mj.analysis import ReturnMap, nominal_fixed_point
    from slom_mj.engines import make_engine
    from slom_mj.linearization import linearize
    from slom_mj.stride import Inputs
    request = dict(source=source, params=repr(sorted(params.as_dict().items())), inputs=list(inputs))
    stored = cache.load("design", request)
    if stored is not None:
        rmap = ReturnMap(make_engine(source, params), inputs, Inputs(ds=thesis.NOMINAL_DS))
        design = _stored_design(stored, rmap, source)
        if design is not None:
            return design, rmap
    rmap, fp = nominal_fixed_point(source, params, inputs, ds=thesis.NOMINAL_DS)
    lin = linearize(rmap, fp.x, fp.u)
    design = Design(lin.A, lin.B, fp.x, fp.u, inputs, source)
    cache.store("design", request, dict(A=design.A.tolist(), B=design.B.tolist(), x_bar=design.x_bar.tolist(),
                                        u_bar=design.u_bar.tolist()))
    return design, rmap


def _stored_design(value: dict, rmap, source: str) -> Design | None:
    """The Design a cache entry holds for the return map `rmap`, or None where it holds
    none of the map's shapes (rmap.n states, rmap.m inputs)."""
    try:
        design = Design(np.array(value["A"], dtype=float), np.array(value["B"], dtype=float),
                        np.array(value["x_bar"], dtype=float), np.array(value["u_bar"], dtype=float),
                        rmap.inputs, source)
    except (KeyError, TypeError, ValueError, ControllerDesignError):
        return None
    n = rmap.n
    if design.A.shape != (n, n) or design.B.shape != (n, rmap.m) or not (
            np.all(np.isfinite(design.x_bar)) and np.all(np.isfinite(design.u_bar))):
        return None
    return design


def design_model(source: str, params: Params | None = None, inputs: tuple = ("ds",)):
    """(Design, return map of the design engine) for the given inputs.  With the torque
    among the inputs the state is [theta, ldot, thetadot, w_r] (4.9)."""
    # Friction bounds the map's domain and changes nothing inside it: every design is made
    # on the no-slip map (mu = inf), so a plant with a finite mu keeps its controllers.
    check_params(params)
    params = (params or Params()).replace(mu=math.inf)
    inputs = tuple(inputs)
    if source not in SOURCES:
        raise ControllerDesignError(f"unknown design source {source!r}; choose one of {', '.join(SOURCES)}")
    with _DESIGN_LOCK:
        return _design_model(source, params, inputs)


def _design_model(source: str, params: Params, inputs: tuple):
    if source != "thesis":
        return _engine_design(source, params, inputs)
    _, rmap = _engine_design("reference", params, inputs)
    if inputs == ("ds",):
        return Design(thesis.LINEAR_A, thesis.LINEAR_B, thesis.LINEAR_X, np.array([thesis.NOMINAL_DS]), inputs,
                      "thesis"), rmap
    Ae = np.block([[thesis.LINEAR_A, np.zeros((3, 1))], [np.zeros((1, 3)), np.ones((1, 1))]])
    x_bar = np.append(thesis.LINEAR_X, 0.0)
    if inputs == ("tau",):
        Be = np.vstack([thesis.WHEEL_B, [[-thesis.ROTOR_GAIN]]])
        return Design(Ae, Be, x_bar, np.array([0.0]), inputs, "thesis"), rmap
    Be = np.vstack([thesis.DUAL_B, [[0.0, -thesis.ROTOR_GAIN]]])
    return Design(Ae, Be, x_bar, np.array([thesis.NOMINAL_DS, 0.0]), inputs, "thesis"), rmap


def reduced(design: Design, n: int = 3) -> Design:
    """The design on the first n states only (chapter 5's (A, B), chapter 4's optimal)."""
    return Design(design.A[:n, :n], design.B[:n], design.x_bar[:n], design.u_bar, design.inputs,
                  design.source + f" (first {n} states)")


@functools.lru_cache(maxsize=None)
def _taylor(source: str, params: Params, inputs: tuple) -> TaylorModel:
    design, rmap = design_model(source, params, inputs)
    d3 = reduced(design)
    scale = rmap.engine.taylor_band_scale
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


@functools.lru_cache(maxsize=None)
def _gamma(source: str, params: Params, inputs: tuple, G: tuple):
    design, rmap = design_model(source, params, inputs)
    x_bar = design.x_bar if source != "thesis" else _engine_design("reference", params, inputs)[0].x_bar
    return disturbance_bound(rmap, x_bar, design.u_bar, np.array(G).reshape(len(inputs), -1))


@dataclass(frozen=True)
class DesignContext:
    """What a recipe designs from: the design model of its inputs on `source`, and the
    nonlinear ingredients that need the design engine's return map (cached per source)."""

    name: str
    source: str
    params: Params
    design: Design

    @property
    def design3(self) -> Design:
        """The design on theta, ldot, thetadot only."""
        return reduced(self.design)

    def taylor(self) -> TaylorModel:
        """The Taylor model (3.16) of the first three states about the design's fixed point."""
        return _taylor(self.source, self.params, self.design.inputs)

    def gamma(self, G) -> float:
        """gamma of (3.42) for the switching vector G, by the algorithm of 3.5.3."""
        return _gamma(self.source, self.params, self.design.inputs, tuple(np.ravel(G)))[0]


def build(name: str, source: str = "reference", params: Params | None = None) -> Controller:
    """Design a registered controller of the thesis (or one of this project's variants).

    Parameters
    ----------
    name : str
        A registered name (``slom_mj.CONTROLLERS``; ``python -m slom_mj.basin
        --list-controllers`` describes each): ``"lqr"`` (3.7), ``"dsmc-sat"`` (3.5.3),
        ``"wheel-lqr"`` (4.15), ``"dual-pole-thesis"`` (5.9), ...
    source : str
        The design model: an engine name (its own linearization at its fixed point) or
        ``"thesis"`` (the printed (A, B) and fixed point, which are the thesis's hopper's).
    params : Params, optional
        The hopper it is designed for (default ``Params()``).  With ``source="thesis"``
        the gains and the setpoint stay the printed ones whatever `params` say; only the
        nonlinear ingredients (the Taylor-series laws' map, the sliding-mode laws' gamma)
        are this hopper's, on the reference engine.  A hopper other than the thesis's
        (mu aside) then gets a `ThesisDesignWarning` saying so: the thesis's gains on
        another hopper is a study of their robustness, not a design for it.

    Returns
    -------
    Controller
        The caller's own (its per-hop state is shared with no one), designed on the no-slip
        map (mu = inf), as `design_model` says.

    Raises
    ------
    ControllerDesignError
        For an unknown name, or a design that cannot be made as asked.

    Warns
    -----
    ThesisDesignWarning
        ``source="thesis"`` with a hopper other than the thesis's.

    Examples
    --------
    >>> from slom_mj import build_controller
    >>> build_controller("lqr", "thesis").K.round(4).tolist()      # (3.7): [2.9847, -0.0537, 1.5013]
    [[2.9847, -0.0537, 1.5013]]
    """
    check_params(params)
    params = (params or Params()).replace(mu=math.inf)
    entry = spec(name)
    if source == "thesis" and params != Params().replace(mu=math.inf):
        warnings.warn(ThesisDesignWarning(
            f"build_controller({name!r}, source='thesis'): the thesis's printed (A, B) and fixed point "
            f"are its own hopper's, not this one's ({overrides_text(params)}); the gains and setpoint "
            "are the printed ones (give an engine as the source to design on this hopper)"), stacklevel=2)
    with _DESIGN_LOCK:
        design, _ = design_model(source, params, entry.inputs)
        return entry.recipe(DesignContext(name, source, params, design))
