"""Return map and fixed points, written once against the engine seam (the linearization
about them is `linearization.py`).

`ReturnMap(engine, inputs=("ds",))` is P(x, u) of (2.12): x = [theta, ldot, thetadot]
(and w_r when the rotor torque is an input, the augmented state of (4.9)); u the chosen
inputs, the others held at their nominal values.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import thesis
from .errors import InputError, finite_vector, is_number
from .params import Params
from .stride import INPUT_NAMES, Engine, Inputs, SimulationError, State, StateError, StrideFailed, StrideResult


class FixedPointError(RuntimeError):
    """No fixed point found; carries the residual reached."""

    def __init__(self, message: str, residual: float, x: np.ndarray):
        super().__init__(message)
        self.residual, self.x = residual, x


class ReturnMap:
    """The Poincare return map P(x, u) of (2.12) over one engine.

    Parameters
    ----------
    engine : Engine
        Where the strides run (`make_engine`).
    inputs : tuple of str
        The inputs u holds, in order: ``("ds",)`` (the spring retraction Delta s, m; chapter
        3), ``("tau",)`` (the rotor torque, N m; chapter 4, with w_r in the state) or
        ``("ds", "tau")`` (chapter 5).
    nominal : Inputs
        The values of the inputs not in u (default Delta s = 0.05 m, tau = 0).

    Notes
    -----
    The state x is ``[theta, ldot, thetadot]`` at the standard position (rad, m/s, rad/s),
    and ``w_r`` (rad/s) after them when tau is an input.  ``rmap(x, u)`` returns the next
    state (or raises `StrideFailed`); ``rmap.stride(x, u, landing_height)`` returns the
    whole `StrideResult`.

    A state vector stands for a standard position with the foot at the origin, sliding at
    `foot_vx` (m/s; 0, the thesis's foot, unless a finite mu lets the foot slide up to the
    take-off: `fixed_point` sets it to its periodic gait's, so that the gait is a fixed point
    of the map).
    """

    def __init__(self, engine: Engine, inputs: tuple[str, ...] = ("ds",),
                 nominal: Inputs = Inputs(ds=0.05, tau=0.0)):
        if not callable(getattr(engine, "stride", None)) or not isinstance(getattr(engine, "params", None), Params):
            raise InputError(f"engine={engine!r}: must be an engine (slom_mj.make_engine('reference'), ...)")
        if isinstance(inputs, str) or not isinstance(inputs, (tuple, list)):
            raise InputError(f"inputs {inputs!r}: give a tuple of input names, e.g. ('ds',)")
        bad = [n for n in inputs if n not in INPUT_NAMES]
        if bad or not inputs:
            raise InputError(f"inputs {inputs!r}: each must be one of {INPUT_NAMES}")
        if len(set(inputs)) < len(inputs):
            raise InputError(f"inputs {tuple(inputs)!r}: name each input once")
        if not isinstance(nominal, Inputs):
            raise InputError(f"nominal={nominal!r}: must be an Inputs (Inputs(ds=..., tau=...)), the inputs "
                             "of the map's held entries")
        nominal.check(engine.params)
        self.engine, self.inputs, self.nominal = engine, tuple(inputs), nominal
        self.n = 4 if "tau" in self.inputs else 3
        self.m = len(self.inputs)
        self.foot_vx = 0.0

    def __repr__(self) -> str:
        return f"ReturnMap({self.engine!r}, inputs={self.inputs!r}, nominal={self.nominal!r})"

    @property
    def u_nominal(self) -> np.ndarray:
        """The nominal inputs as a vector in the order of `inputs`."""
        return np.array([self.nominal.ds if n == "ds" else self.nominal.tau for n in self.inputs])

    def make_inputs(self, u) -> Inputs:
        """The stride's `Inputs` of an input vector u (its entries by `inputs`, the others
        at `nominal`; an `Inputs` is taken as it is where the inputs the map does not vary
        are at their nominal values).  Raises InputError for a vector of the wrong length or
        not numbers."""
        if isinstance(u, Inputs):
            fixed = [n for n in ("ds", "tau") if n not in self.inputs and getattr(u, n) != getattr(self.nominal, n)]
            if fixed:
                n = fixed[0]
                raise InputError(f"u={u!r}: its {n} {getattr(u, n)!r} is not an input of this map (inputs "
                                 f"{', '.join(self.inputs)}; its {n} is the nominal {getattr(self.nominal, n)!r}): "
                                 "give the map's input vector, or a map with that input")
            return u
        try:
            u = np.atleast_1d(np.asarray(u, dtype=float))
        except (TypeError, ValueError):
            raise InputError(f"input vector {u!r}: expected {self.m} numbers ({', '.join(self.inputs)})") from None
        if u.size != self.m:
            raise InputError(f"input vector of length {u.size}: expected {self.m} ({', '.join(self.inputs)})")
        values = {"ds": self.nominal.ds, "tau": self.nominal.tau}
        values.update({name: float(v) for name, v in zip(self.inputs, u)})
        return Inputs(**values)

    def vector(self, state: State) -> np.ndarray:
        """The map's state vector of a `State`: [theta, ldot, thetadot], with w_r where the
        map's state holds it (n = 4)."""
        v = [state.theta, state.ldot, state.thetadot, state.w_r]
        return np.array(v[: self.n])

    def stride(self, x, u, landing_height: float = 0.0, trajectory: bool = False) -> StrideResult:
        """One stride with inputs u from x: a `State`, or a state vector (foot at the origin).
        Every stride above the engines goes through here."""
        state = x if isinstance(x, State) else State.from_vector(x, foot_vx=self.foot_vx)
        return self.engine.stride(state, self.make_inputs(u), landing_height=landing_height,
                                  trajectory=trajectory)

    def __call__(self, x, u) -> np.ndarray:
        res = self.stride(x, u)
        if not res.ok or res.state is None:
            raise StrideFailed(res)
        return self.vector(res.state)


def nominal_fixed_point(engine: Engine | str, params: Params | None = None, inputs: tuple = ("ds",),
                        ds: float = thesis.NOMINAL_DS, x0=None) -> tuple[ReturnMap, "FixedPoint"]:
    """The nominal gait: the return map and its fixed point at Delta s = ds (torque 0).

    Parameters
    ----------
    engine : Engine or str
        An engine, or its name (`make_engine`) to build with `params`.
    params : Params, optional
        The hopper, where `engine` is a name (default ``Params()``).
    inputs : tuple of str
        The map's inputs (see `ReturnMap`).
    ds : float
        The spring retraction, m (default 0.05: Table 2.3's middle row).
    x0 : array_like or State, optional
        Where the fixed-point search starts (default: a fit of Table 2.3).

    Returns
    -------
    (ReturnMap, FixedPoint)
        The map, and its fixed point (``fp.x``, ``fp.u``, ``fp.residual``).

    Raises
    ------
    InputError
        For a bad engine, parameters or Delta s.
    FixedPointError
        When no fixed point is found (it carries the residual reached).

    Examples
    --------
    >>> from slom_mj import nominal_fixed_point
    >>> rmap, fp = nominal_fixed_point("reference")
    >>> fp.x.round(4).tolist()
    [1.3992, 2.9193, 0.1455]
    """
    if isinstance(engine, str):
        from .engines import make_engine
        eng: Engine = make_engine(engine, params)
    else:
        if params is not None and params != getattr(engine, "params", None):
            raise InputError("nominal_fixed_point(engine, params=...): an engine brings its own parameters; "
                             "give params with an engine's name, or make the engine with them")
        eng = engine
    if not callable(getattr(eng, "stride", None)):
        raise InputError(f"engine={engine!r}: must be an engine or an engine's name (slom_mj.make_engine)")
    if isinstance(inputs, str) or not isinstance(inputs, (tuple, list)):
        raise InputError(f"inputs {inputs!r}: give a tuple of input names, e.g. ('ds',)")
    if not is_number(ds):
        raise InputError(f"ds={ds!r}: must be a number of metres")
    eng.params.check_ds(ds)
    rmap = ReturnMap(eng, tuple(inputs), Inputs(ds=ds))
    u = [ds if name == "ds" else 0.0 for name in rmap.inputs]
    return rmap, fixed_point(rmap, u, x0=x0)


def initial_guess(ds: float) -> np.ndarray:
    """A rough fit of Table 2.3 to start the fixed-point search."""
    return np.array([1.42 - 0.6 * ds, 60.0 * ds - 30.0 * ds * ds, 0.05 + 2.0 * ds])


@dataclass
class FixedPoint:
    """x (state at the standard position: 3 numbers, or 4 with w_r), u (inputs: 1 or 2),
    residual ``max|x - P(x, u)|`` (>= 0), evaluations (the map's, >= 0); checked where made."""

    x: np.ndarray
    u: np.ndarray
    residual: float
    evaluations: int = 0

    def __post_init__(self) -> None:
        self.x = finite_vector(self.x, "FixedPoint x", (3, 4))
        self.u = finite_vector(self.u, "FixedPoint u", (1, 2))
        if not (is_number(self.residual) and 0 <= self.residual < math.inf):
            raise InputError(f"FixedPoint residual={self.residual!r}: must be a finite number >= 0")
        if isinstance(self.evaluations, bool) or not isinstance(self.evaluations, (int, np.integer)) \
                or self.evaluations < 0:
            raise InputError(f"FixedPoint evaluations={self.evaluations!r}: must be a whole number >= 0")


TOL_MIN = 1e-15     # the smallest residual a fixed-point solve may be asked for: ulps of the state


def fixed_point(rmap: ReturnMap, u, x0=None, tol: float | None = None) -> FixedPoint:
    """Solve F(x) = x - P(x, u) = 0 (2.14) with a hybrid Powell method (scipy.optimize.root).
    `tol`: the residual ``max|F|`` to reach; by default the engine's `fixed_point_tol` (1e-11 on
    the smooth maps; the compliant contact's map has a floor near 1e-5, see its engine).

    With the rotor in the state (w_r), the fixed point has w_r = 0 and tau = 0: w_r is then
    held at 0 and only the first three components are searched.  With a finite mu the foot
    may still slide at the take-off: its speed there is searched with the state (the gait
    repeats it too), and the map's `foot_vx` is set to it."""
    _check_map(rmap)
    u = finite_vector(u, "u", rmap.m)
    if tol is None:
        tol = getattr(rmap.engine, "fixed_point_tol", 1e-11)
    if not (is_number(tol) and TOL_MIN <= tol < 1):
        raise InputError(f"fixed_point tol={tol!r}: must be a number in [{TOL_MIN:g}, 1) (the residual to "
                         "reach; below it, a few ulps of the state, no solve can go)")
    inputs = rmap.make_inputs(u)
    inputs.check(rmap.engine.params)
    ds = inputs.ds
    if isinstance(x0, State):        # a standard position: its map vector
        x0 = x0.x
    x0 = initial_guess(ds) if x0 is None else finite_vector(x0, "x0", (3, rmap.n))[:3]
    count = [0]
    failed: list[str] = []     # why the strides outside the map's domain failed, the last one

    sliding = math.isfinite(rmap.engine.params.mu)     # the foot's speed at the take-off: a fourth unknown

    def F(y):
        x = np.concatenate([y[:3], [0.0]]) if rmap.n == 4 else y[:3]
        count[0] += 1
        try:
            if not sliding:
                return (x - rmap(x, u))[:3]
            res = rmap.engine.stride(State.from_vector(x, foot_vx=float(y[3])), rmap.make_inputs(u))
            if not res.ok or res.state is None:
                raise StrideFailed(res)
            return np.r_[(x - rmap.vector(res.state))[:3], y[3] - res.state.foot_vx]
        except (StrideFailed, StateError, SimulationError) as exc:
            failed[:] = [str(exc)]     # a trial far outside the gaits (a simulation that broke there too)
            return np.full(len(y), 1e3)  # outside the map's domain: push the solver back

    from scipy import optimize      # here: 0.3 s to import, and a cached design needs none
    y0 = np.r_[x0, rmap.foot_vx] if sliding else x0
    sol = optimize.root(F, y0, method="hybr", options=dict(xtol=1e-13))
    resid = float(np.max(np.abs(F(sol.x))))
    if sliding:
        if math.isfinite(resid) and resid <= tol:
            rmap.foot_vx = float(sol.x[3])
        sol.x = sol.x[:3]
    if not math.isfinite(resid) or resid > tol:
        why = (f"; the stride fails there ({failed[0]})" if failed and resid >= 1e3 else "")
        if why and "foot_hit_ground" in why and "phase 2" in why and math.isinf(rmap.engine.params.T_a_max_fraction):
            why += ("; this hop is too short for flight phase 2's fixed T_a = "
                    f"{rmap.engine.params.T_a:g} s: Params().capped() ends phase 2 at 0.7 T_est instead")
        raise FixedPointError(
            f"no fixed point found at u={u.tolist()}: residual {resid:.3g} (tolerance {tol:g}) "
            f"after {count[0]} strides ({' '.join(str(sol.message).split())}){why}", resid, sol.x)
    x = np.concatenate([sol.x, [0.0]]) if rmap.n == 4 else sol.x
    return FixedPoint(x=x, u=u, residual=resid, evaluations=count[0])


def _check_map(rmap) -> None:
    if not isinstance(rmap, ReturnMap):
        raise InputError(f"rmap={rmap!r}: must be a ReturnMap (slom_mj.nominal_fixed_point(...) returns one)")
