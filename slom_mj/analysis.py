"""Return map, fixed points and linearization, written once against the engine seam.

`ReturnMap(engine, inputs=("ds",))` is P(x, u) of (2.12): x = [theta, ldot, thetadot]
(and w_r when the rotor torque is an input, the augmented state of (4.9)); u the chosen
inputs, the others held at their nominal values.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import optimize

from . import thesis
from .errors import InputError, is_number
from .params import Params
from .stride import ROTOR_BAND_W, Engine, Inputs, State, StateError, StrideFailed, StrideResult

INPUT_NAMES = ("ds", "tau")
# Singular values of a controllability or observability matrix below this fraction of the
# largest count as zero.  A linearization by central differences is accurate to about 1e-6
# relative on the reference engine and on MuJoCo (1e-5 with its soft-contact stance); the
# nominal hopper's smallest ratio is 3.4e-3, an uncontrollable one (d = 0) gives 1e-15.
RANK_RTOL = 1e-6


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
        self.engine, self.inputs, self.nominal = engine, tuple(inputs), nominal
        self.n = 4 if "tau" in self.inputs else 3
        self.m = len(self.inputs)

    def __repr__(self) -> str:
        return f"ReturnMap({self.engine!r}, inputs={self.inputs!r}, nominal={self.nominal!r})"

    @property
    def u_nominal(self) -> np.ndarray:
        """The nominal inputs as a vector in the order of `inputs`."""
        return np.array([self.nominal.ds if n == "ds" else self.nominal.tau for n in self.inputs])

    def make_inputs(self, u) -> Inputs:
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
        v = [state.theta, state.ldot, state.thetadot, state.w_r]
        return np.array(v[: self.n])

    def stride(self, x, u, landing_height: float = 0.0, trajectory: bool = False) -> StrideResult:
        """One stride with inputs u from x: a `State`, or a state vector (foot at the origin).
        Every stride above the engines goes through here."""
        state = x if isinstance(x, State) else State.from_vector(x)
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
    x0 : array_like, optional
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
    if not is_number(ds):
        raise InputError(f"ds={ds!r}: must be a number of metres")
    eng.params.check_ds(ds)
    rmap = ReturnMap(eng, tuple(inputs), Inputs(ds=ds))
    u = [ds if name == "ds" else 0.0 for name in rmap.inputs]
    return rmap, fixed_point(rmap, u, x0=x0)


def _vector(v, size, what: str) -> np.ndarray:
    """`v` as a vector of finite numbers of the given size (a size or a tuple of sizes)."""
    sizes = tuple(dict.fromkeys(size)) if isinstance(size, tuple) else (size,)
    try:
        out = np.atleast_1d(np.asarray(v, dtype=float)).ravel()
    except (TypeError, ValueError):
        raise InputError(f"{what}={v!r}: expected {' or '.join(map(str, sizes))} numbers") from None
    if out.size not in sizes:
        raise InputError(f"{what} of length {out.size}: expected {' or '.join(map(str, sizes))} numbers")
    if not np.all(np.isfinite(out)):
        raise InputError(f"{what}={out.tolist()}: every entry must be a finite number")
    return out


def initial_guess(ds: float) -> np.ndarray:
    """A rough fit of Table 2.3 to start the fixed-point search."""
    return np.array([1.42 - 0.6 * ds, 60.0 * ds - 30.0 * ds * ds, 0.05 + 2.0 * ds])


@dataclass
class FixedPoint:
    """x (state at the standard position), u (inputs), residual ``max|x - P(x, u)|``."""

    x: np.ndarray
    u: np.ndarray
    residual: float
    evaluations: int = 0


def fixed_point(rmap: ReturnMap, u, x0=None, tol: float | None = None) -> FixedPoint:
    """Solve F(x) = x - P(x, u) = 0 (2.14) with a hybrid Powell method (scipy.optimize.root).
    `tol`: the residual ``max|F|`` to reach; by default the engine's `fixed_point_tol` (1e-11 on
    the smooth maps; the compliant contact's map has a floor near 1e-5, see its engine).

    With the rotor in the state (w_r), the fixed point has w_r = 0 and tau = 0: w_r is then
    held at 0 and only the first three components are searched."""
    _check_map(rmap)
    u = _vector(u, rmap.m, "u")
    if tol is None:
        tol = getattr(rmap.engine, "fixed_point_tol", 1e-11)
    if not (is_number(tol) and 0 < tol < 1):
        raise InputError(f"fixed_point tol={tol!r}: must be a number in (0, 1) (the residual to reach)")
    inputs = rmap.make_inputs(u)
    inputs.check(rmap.engine.params)
    ds = inputs.ds
    x0 = initial_guess(ds) if x0 is None else _vector(x0, (3, rmap.n), "x0")[:3]
    count = [0]
    failed: list[str] = []     # why the strides outside the map's domain failed, the last one

    def F(x3):
        x = np.concatenate([x3, [0.0]]) if rmap.n == 4 else x3
        count[0] += 1
        try:
            return (x - rmap(x, u))[:3]
        except (StrideFailed, StateError) as exc:
            failed[:] = [str(exc)]
            return np.full(3, 1e3)  # outside the map's domain: push the solver back

    sol = optimize.root(F, x0, method="hybr", options=dict(xtol=1e-13))
    resid = float(np.max(np.abs(F(sol.x))))
    if not math.isfinite(resid) or resid > tol:
        why = (f"; the stride fails there ({failed[0]})" if failed and resid >= 1e3 else "")
        raise FixedPointError(
            f"no fixed point found at u={u.tolist()}: residual {resid:.3g} (tolerance {tol:g}) "
            f"after {count[0]} strides ({' '.join(str(sol.message).split())}){why}", resid, sol.x)
    x = np.concatenate([sol.x, [0.0]]) if rmap.n == 4 else sol.x
    return FixedPoint(x=x, u=u, residual=resid, evaluations=count[0])


@dataclass
class Linearization:
    """Delta x(k+1) = A Delta x(k) + B Delta u(k) (2.16) about (x, u), by central
    differences with the band (dx, du)."""

    A: np.ndarray
    B: np.ndarray
    x: np.ndarray
    u: np.ndarray
    dx: np.ndarray
    du: np.ndarray
    eigenvalues: np.ndarray = field(init=False)

    def __post_init__(self):
        self.eigenvalues = np.linalg.eigvals(self.A)

    def __repr__(self) -> str:
        return (f"Linearization(n={self.A.shape[0]}, m={self.B.shape[1]}, eigenvalues="
                f"{np.round(self.eigenvalues, 5).tolist()}, about x={np.round(self.x, 6).tolist()}, "
                f"u={np.round(self.u, 6).tolist()})")

    def to_statespace(self):
        """The deviational model as a python-control discrete-time system with one hop as its
        time step: x(k+1) = A x(k) + B u(k), the whole state as output (C = I, D = 0)."""
        import control
        n, m = self.B.shape
        return control.ss(self.A, self.B, np.eye(n), np.zeros((n, m)), dt=1)

    @property
    def controllability_rank(self) -> int:
        import control
        return numerical_rank(control.ctrb(self.A, self.B))


def numerical_rank(M, rtol: float = RANK_RTOL) -> int:
    """The number of singular values of M above rtol times the largest (see RANK_RTOL)."""
    S = np.linalg.svd(np.atleast_2d(np.asarray(M, dtype=float)), compute_uv=False)
    return int(np.sum(S > rtol * S[0])) if S.size and S[0] > 0 else 0


def default_band(rmap: ReturnMap):
    """Table 2.4's band for the state; the engine's `input_band` for the inputs."""
    dx = list(thesis.LINEAR_BAND_X) + ([ROTOR_BAND_W] if rmap.n == 4 else [])
    band_ds, band_tau = rmap.engine.input_band
    du = [band_ds if n == "ds" else band_tau for n in rmap.inputs]
    return np.array(dx), np.array(du)


class BandError(InputError):
    """A linearization band the engine's accuracy does not support."""


def _band(given, default, n: int, floor: float, what: str, engine: str) -> np.ndarray:
    if given is None:
        return default
    try:
        band = np.broadcast_to(np.asarray(given, dtype=float), (n,))
    except ValueError:
        raise BandError(f"{what} band {given!r}: expected {n} numbers") from None
    if not np.all(np.isfinite(band)) or np.any(band <= 0):
        raise BandError(f"{what} band {np.asarray(given).tolist()!r}: each entry must be a finite "
                        "positive number")
    bad = [float(b) for b in band if not b >= floor]
    if bad:
        raise BandError(f"{what} band {bad[0]!r} is below what the {engine} engine's accuracy supports "
                        f"(each must be >= {floor:g}: a narrower central difference measures the "
                        "engine's error, not the map)")
    return band


def _check_map(rmap) -> None:
    if not isinstance(rmap, ReturnMap):
        raise InputError(f"rmap={rmap!r}: must be a ReturnMap (slom_mj.nominal_fixed_point(...) returns one)")


def linearize(rmap: ReturnMap, x, u, dx=None, du=None) -> Linearization:
    """The linear deviational model Delta x(k+1) = A Delta x(k) + B Delta u(k) of (2.16),
    by central differences (2.19) of P about (x, u).

    Parameters
    ----------
    rmap : ReturnMap
        The map.
    x, u : array_like
        The operating point (a fixed point, usually).
    dx, du : array_like, optional
        The half-widths of the differences: default Table 2.4's band for the state and the
        engine's ``input_band`` for the inputs.

    Returns
    -------
    Linearization
        ``A``, ``B``, ``eigenvalues``, ``controllability_rank``; ``to_statespace()`` for
        python-control.

    Raises
    ------
    BandError
        For a band below what the engine's accuracy supports (its ``min_band``), or one that
        leaves the map's domain.

    Examples
    --------
    >>> from slom_mj import linearize, nominal_fixed_point
    >>> rmap, fp = nominal_fixed_point("reference")
    >>> lin = linearize(rmap, fp.x, fp.u)
    >>> round(float(max(abs(lin.eigenvalues))), 3)      # (2.20): lambda_1 = 4.8274 in the thesis
    4.826
    """
    _check_map(rmap)
    x = _vector(x, rmap.n, "x")
    u = _vector(u, rmap.m, "u")
    ddx, ddu = default_band(rmap)
    floor_x, floor_u = rmap.engine.min_band
    dx = _band(dx, ddx, rmap.n, floor_x, "state", rmap.engine.name)
    du = _band(du, ddu, rmap.m, floor_u, "input", rmap.engine.name)
    states = ("theta", "ldot", "thetadot", "w_r")[: rmap.n]

    def side(xs, us, what, name, step, default):
        try:
            return rmap(xs, us)
        except (StrideFailed, StateError) as exc:
            raise BandError(f"{what} band {name}={step:g}: the stride from {name} {'+-'} {step:g} about the "
                            f"operating point fails ({exc}); a band must stay where the return map is "
                            f"defined (the default is {default:g})") from None

    A = np.zeros((rmap.n, rmap.n))
    B = np.zeros((rmap.n, rmap.m))
    for i in range(rmap.n):
        e = np.zeros(rmap.n)
        e[i] = dx[i]
        A[:, i] = (side(x + e, u, "state", states[i], dx[i], ddx[i])
                   - side(x - e, u, "state", states[i], dx[i], ddx[i])) / (2 * dx[i])
    for j in range(rmap.m):
        e = np.zeros(rmap.m)
        e[j] = du[j]
        B[:, j] = (side(x, u + e, "input", rmap.inputs[j], du[j], ddu[j])
                   - side(x, u - e, "input", rmap.inputs[j], du[j], ddu[j])) / (2 * du[j])
    return Linearization(A=A, B=B, x=x, u=u, dx=np.array(dx), du=np.array(du))


def fixed_point_sweep(engine: Engine | str, ds_values, params: Params | None = None) -> list[dict]:
    """Table 2.3 and 2.7 for any Delta s values: one row per ds with the fixed point, its
    residual, the eigenvalues of A (sorted by modulus, largest first; an imaginary part, where
    there is one, in lambda_i_imag) and the controllability rank.  Each fixed point starts
    from the previous one."""
    rows, x0 = [], None
    if is_number(ds_values) or isinstance(ds_values, str):
        raise InputError(f"ds_values={ds_values!r}: give a list of Delta s values (e.g. [0.05])")
    for ds in ds_values:
        if not is_number(ds):
            raise InputError(f"ds_values: {ds!r} is not a number of metres")
        rmap, fp = nominal_fixed_point(engine, params, ds=float(ds), x0=x0)
        engine = rmap.engine
        lin = linearize(rmap, fp.x, fp.u)
        ev = sorted(lin.eigenvalues, key=lambda z: -abs(z))
        row = dict(ds=float(ds), **{n: float(v) for n, v in zip(("theta", "ldot", "thetadot"), fp.x)},
                   residual=fp.residual, controllability_rank=lin.controllability_rank)
        for i, z in enumerate(ev):
            row[f"lambda_{i + 1}"] = float(z.real)
            if abs(z.imag) > 0:
                row[f"lambda_{i + 1}_imag"] = float(z.imag)
        rows.append(row)
        x0 = fp.x
    return rows
