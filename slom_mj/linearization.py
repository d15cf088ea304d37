"""The linear deviational model (2.16) of a return map by central differences (2.19), its
band, its controllability rank, and Tables 2.3 and 2.7 for any Delta s (`fixed_point_sweep`)."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import thesis
from .analysis import ReturnMap, _check_map, nominal_fixed_point
from .errors import InputError, finite_vector, is_number
from .params import ParameterError, Params
from .stride import INPUT_NAMES, ROTOR_BAND_W, STATE_NAMES, Engine, StateError, StrideFailed
from .tables import UNITS

# Singular values of a controllability or observability matrix below this fraction of the
# largest count as zero.  A linearization by central differences is accurate to about 1e-6
# relative on the reference engine and on MuJoCo; the nominal hopper's smallest ratio is
# 3.4e-3, an uncontrollable one (d = 0) gives 1e-15.
RANK_RTOL = 1e-6


_KINDS = {"b": "booleans", "c": "complex numbers", "U": "text", "S": "bytes", "M": "dates", "m": "time spans",
          "O": "objects", "V": "records"}
_FIELDS = ("A", "B", "x", "u", "dx", "du")


def _real_array(name: str, value, ndmin: int) -> tuple[np.ndarray, tuple]:
    """(the field as floats with at least ndmin dimensions, its shape as given), or
    InputError naming the field and what it holds instead of real numbers."""
    if np.ma.isMaskedArray(value):
        raise InputError(f"Linearization: {name} is a masked array: give plain numbers (a mask would be dropped)")
    shown = " ".join(repr(value).split())
    shown = shown if len(shown) <= 80 else shown[:77] + "..."
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError):
        raise InputError(f"Linearization: {name}={shown}: must be an array of real numbers") from None
    if _holds_a_bool(value):      # a list mixing numbers and a bool makes a float array
        raise InputError(f"Linearization: {name}={shown}: must be an array of real numbers, not booleans")
    if value is None or raw.dtype.kind not in "iuf":
        kind = "" if value is None else f", not {_KINDS.get(raw.dtype.kind, raw.dtype.name)}"
        raise InputError(f"Linearization: {name}={shown}: must be an array of real numbers{kind}")
    return np.array(raw, dtype=float, ndmin=ndmin), raw.shape


def _holds_a_bool(value) -> bool:
    if isinstance(value, (bool, np.bool_)):
        return True
    if isinstance(value, (list, tuple)):
        return any(_holds_a_bool(v) for v in value)
    return False


@dataclass(frozen=True, eq=False)
class Linearization:
    """Delta x(k+1) = A Delta x(k) + B Delta u(k) (2.16) about (x, u), by central
    differences with the band (dx, du).  `states` and `inputs` name x's and u's entries
    (``theta``, ``ldot``, ``thetadot``, ``w_r``; ``ds``, ``tau``): n is 1 to 4 states, m
    1 or 2 inputs, each named once (by default the first n states and m inputs in that
    order).  Every entry a finite real number, the bands positive.  Frozen, its arrays
    read-only (in its copies too): the eigenvalues are always A's.  Two are equal where
    every array and name is."""

    A: np.ndarray
    B: np.ndarray
    x: np.ndarray
    u: np.ndarray
    dx: np.ndarray
    du: np.ndarray
    states: tuple = ()
    inputs: tuple = ()
    eigenvalues: np.ndarray = field(init=False)

    def __post_init__(self):
        arrays, given = {}, {}
        for name in _FIELDS:
            arrays[name], given[name] = _real_array(name, getattr(self, name), 2 if name in ("A", "B") else 1)
        A, B = arrays["A"], arrays["B"]
        n, m = A.shape[0], B.shape[-1]
        if (A.shape != (n, n) or B.shape != (n, m) or arrays["x"].shape != (n,) or arrays["u"].shape != (m,)
                or arrays["dx"].shape != (n,) or arrays["du"].shape != (m,)):
            raise InputError("Linearization: " + ", ".join(f"{k} {given[k]}" for k in _FIELDS)
                             + ": expected A (n, n), B (n, m), x and dx (n,), u and du (m,)")
        if not 1 <= n <= len(STATE_NAMES) or not 1 <= m <= len(INPUT_NAMES):
            raise InputError(f"Linearization: {n} states and {m} inputs; the return map has 1 to "
                             f"{len(STATE_NAMES)} states ({', '.join(STATE_NAMES)}) and 1 or 2 inputs (ds, tau)")
        bad = [k for k in _FIELDS if not np.all(np.isfinite(arrays[k]))]
        if bad:
            raise InputError(f"Linearization: {', '.join(bad)} must be finite numbers (not NaN or inf)")
        bad = [k for k in ("dx", "du") if not np.all(arrays[k] > 0)]
        if bad:
            raise InputError(f"Linearization: {', '.join(f'{k}={arrays[k].tolist()}' for k in bad)}: a band of "
                             "central differences is positive")
        for what, names_given, names, count in (("states", self.states, STATE_NAMES, n),
                                                ("inputs", self.inputs, INPUT_NAMES, m)):
            if isinstance(names_given, str) or not isinstance(names_given, (tuple, list)):
                raise InputError(f"Linearization: {what}={names_given!r}: give a tuple of names from "
                                 f"{', '.join(names)}")
            unknown = [s for s in names_given if s not in names]
            if unknown:
                raise InputError(f"Linearization: unknown name {unknown[0]!r} among the {what}; {what} are "
                                 f"{', '.join(names)}")
            if names_given and (len(names_given) != count or len(set(names_given)) != count):
                raise InputError(f"Linearization: {what}={tuple(names_given)!r} for {count} {what}: name each of "
                                 f"them once")
        with np.errstate(all="ignore"):
            eigenvalues = np.linalg.eigvals(A)
        if not np.all(np.isfinite(eigenvalues)):
            raise InputError(f"Linearization: A's eigenvalues are not finite (A's largest entry is "
                             f"{np.abs(A).max():g}: its arithmetic overflows)")
        arrays["eigenvalues"] = eigenvalues
        arrays["states"] = tuple(self.states) or STATE_NAMES[:n]
        arrays["inputs"] = tuple(self.inputs) or INPUT_NAMES[:m]
        for name, value in arrays.items():
            if isinstance(value, np.ndarray):
                value.setflags(write=False)
            object.__setattr__(self, name, value)

    def _key(self) -> tuple:
        # + 0.0: -0.0 and 0.0 are equal numbers with different bytes
        return (*((getattr(self, k) + 0.0).tobytes() for k in _FIELDS), *(getattr(self, k).shape for k in ("A", "B")),
                self.states, self.inputs)

    def __eq__(self, other) -> bool:
        return isinstance(other, Linearization) and self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    def __reduce__(self):
        # a copy or an unpickled one is built anew, so its arrays are read-only too
        return (type(self), tuple(getattr(self, k) for k in (*_FIELDS, "states", "inputs")))

    def __repr__(self) -> str:
        return (f"Linearization(n={self.A.shape[0]}, m={self.B.shape[1]}, eigenvalues="
                f"{np.round(self.eigenvalues, 5).tolist()}, about x={np.round(self.x, 6).tolist()}, "
                f"u={np.round(self.u, 6).tolist()})")

    def to_statespace(self):
        """The deviational model as a python-control discrete-time system with one hop as its
        time step: x(k+1) = A x(k) + B u(k), the whole state as output (C = I, D = 0).  Its
        states, inputs and outputs are labelled with the map's names and units
        (``theta [rad]``, ``ds [m]``, ...; python-control's ``sys.state_labels``)."""
        import control
        n, m = self.B.shape
        states = [f"{s} [{UNITS[s]}]" for s in self.states]
        return control.ss(self.A, self.B, np.eye(n), np.zeros((n, m)), dt=1, states=states,
                          inputs=[f"{u} [{UNITS[u]}]" for u in self.inputs], outputs=states)

    @property
    def controllability_rank(self) -> int:
        """The numerical rank of the controllability matrix [B, AB, A^2 B, ...]
        (`ctrb`): n where every state can be steered (2.21)."""
        return numerical_rank(ctrb(self.A, self.B))


def ctrb(A, B) -> np.ndarray:
    """The controllability matrix [B, A B, ..., A^(n-1) B], as python-control's `ctrb` (to
    the bit: a test holds it).  Written here because importing python-control (scipy.signal,
    matplotlib: 1.2 s) takes a third of the main job; the laws that need its own
    algorithms (pole placement) import it when they are designed."""
    A, B = np.atleast_2d(np.asarray(A, dtype=float)), np.asarray(B, dtype=float)
    B = B.reshape(-1, 1) if B.ndim == 1 else np.atleast_2d(B)
    blocks = [B]
    for _ in range(A.shape[0] - 1):
        blocks.append(A @ blocks[-1])
    return np.hstack(blocks)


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
        if isinstance(given, (str, bytes, dict, set)) or np.asarray(given).dtype.kind not in "iuf":
            raise TypeError      # True read as 1.0 was a band of 1
        band = np.broadcast_to(np.asarray(given, dtype=float), (n,))
    except (TypeError, ValueError):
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
    x = finite_vector(x, "x", rmap.n)
    u = finite_vector(u, "u", rmap.m)
    ddx, ddu = default_band(rmap)
    floor_x, floor_u = rmap.engine.min_band
    dx = _band(dx, ddx, rmap.n, floor_x, "state", rmap.engine.name)
    du = _band(du, ddu, rmap.m, floor_u, "input", rmap.engine.name)
    states = ("theta", "ldot", "thetadot", "w_r")[: rmap.n]

    def side(xs, us, what, name, step, default):
        try:
            return rmap(xs, us)
        except (StrideFailed, StateError, ParameterError) as exc:     # ParameterError: an input outside its range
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
    return Linearization(A=A, B=B, x=x, u=u, dx=np.array(dx), du=np.array(du), states=states,
                         inputs=tuple(rmap.inputs))


def fixed_point_sweep(engine: Engine | str, ds_values, params: Params | None = None) -> list[dict]:
    """Table 2.3 and 2.7 for any Delta s values: one row per ds with the fixed point, its
    residual, the eigenvalues of A (sorted by modulus, largest first; an imaginary part, where
    there is one, in lambda_i_imag) and the controllability rank.  Each fixed point starts
    from the previous one."""
    rows, x0 = [], None
    if not isinstance(ds_values, (list, tuple, np.ndarray, range)) or np.ndim(ds_values) != 1:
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
