"""The Taylor-series nonlinear approximate map (section 3.4, appendix C) and the optimal
state feedback of 3.4.3 / 4.4.

f(x, u) = f(xbar, ubar) + A dx + B du + 1/2 D1 f1(dx, du) + 1/6 D2 f2(dx, du)   (3.16)

with z = (dx, du) the deviations of the n states and the inputs, D1 the second and D2 the
third partial derivatives, all by central differences about the fixed point.  Ordering
(appendix C, as far as the printed text shows it): D1's columns are the squares z_i^2, then
the mixed z_i z_j (i < j, lexicographic), with f1 = [z_i^2..., 2 z_i z_j...]; D2's columns
the cubes, then z_i^2 z_j (i != j, by i then j), then z_i z_j z_k (i < j < k), with f2 =
[z_i^3..., 3 z_i^2 z_j..., 6 z_i z_j z_k...].  So 1/2 D1 f1 and 1/6 D2 f2 are exactly the
second- and third-order terms of the Taylor polynomial.
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from .base import Controller, ControllerDesignError, Design

# Band for the second and third derivatives.  The thesis's linear band (Table 2.4) is far
# too narrow for third differences (noise / h^3); these are about 20x wider.
TAYLOR_BAND_X = (2.5e-3, 5e-3, 2e-2, 0.5)
TAYLOR_BAND_U = {"ds": 5e-4, "tau": 0.05}


def second_order_terms(nz: int):
    return [(i, i) for i in range(nz)] + list(itertools.combinations(range(nz), 2))


def third_order_terms(nz: int):
    cubes = [(i, i, i) for i in range(nz)]
    sq = [(i, i, j) for i in range(nz) for j in range(nz) if j != i]
    triple = list(itertools.combinations(range(nz), 3))
    return cubes + sq + triple


def _term_indices(nz: int):
    """Index arrays and multiplicities of f1's and f2's entries (cached by nz)."""
    if nz not in _TERMS:
        t1, t2 = second_order_terms(nz), third_order_terms(nz)
        _TERMS[nz] = (np.array([i for i, _ in t1]), np.array([j for _, j in t1]),
                      np.array([1.0 if i == j else 2.0 for i, j in t1]),
                      np.array(t2).T, np.array([{1: 1.0, 2: 3.0, 3: 6.0}[len(set(t))] for t in t2]))
    return _TERMS[nz]


_TERMS: dict = {}
_IN_INPUT: dict = {}


def _input_powers(n: int):
    """For one input (nz = n + 1): f1's and f2's index arrays with the input's index
    pointing at a 1 (index n of [dx..., 1]), their multiplicities, and one-hot matrices
    (terms x 4) of each term's power of the input (cached by n)."""
    if n not in _IN_INPUT:
        i, j, m1, (a, b, c), m2 = _term_indices(n + 1)
        S1 = np.zeros((i.size, 4))
        S1[np.arange(i.size), (i == n).astype(int) + (j == n)] = 1.0
        S2 = np.zeros((a.size, 4))
        S2[np.arange(a.size), (a == n).astype(int) + (b == n) + (c == n)] = 1.0
        _IN_INPUT[n] = (i, j, m1, a, b, c, m2, S1, S2)
    return _IN_INPUT[n]


def f1_vector(z):
    """[z_i^2..., 2 z_i z_j...] (rows of z: one vector each)."""
    z = np.asarray(z, dtype=float)
    i, j, mult, _, _ = _term_indices(z.shape[-1])
    return z[..., i] * z[..., j] * mult


def f2_vector(z):
    """[z_i^3..., 3 z_i^2 z_j..., 6 z_i z_j z_k...] (rows of z: one vector each)."""
    z = np.asarray(z, dtype=float)
    _, _, _, (a, b, c), mult = _term_indices(z.shape[-1])
    return z[..., a] * z[..., b] * z[..., c] * mult


@dataclass
class TaylorModel:
    """f_hat(dx, du) of (3.19): A, B (the design's), D1 (n x 10 for one input), D2."""

    A: np.ndarray
    B: np.ndarray
    D1: np.ndarray
    D2: np.ndarray
    band: np.ndarray | None = None     # the differences' band; None for a printed model

    def __call__(self, dx, du) -> np.ndarray:
        z = np.concatenate([np.asarray(dx, dtype=float), np.atleast_1d(du)])
        return self.batch(z[None, :])[0]

    def batch(self, z) -> np.ndarray:
        """f_hat for every row of z = [dx, du] (G, n + m), in one array operation: (G, n)."""
        n = self.A.shape[0]
        return (z[:, :n] @ self.A.T + z[:, n:] @ self.B.T
                + 0.5 * f1_vector(z) @ self.D1.T + f2_vector(z) @ self.D2.T / 6.0)

    def in_input(self, dx) -> np.ndarray:
        """For one input and the state deviation dx: f_hat(dx, du) as the cubic in du it is,
        its coefficients C (4, n): f_hat = C[0] + C[1] du + C[2] du^2 + C[3] du^3.  Each
        term of f1 and f2 gives its product of the dx entries, times its multiplicity, to
        the power of du it carries."""
        n = self.A.shape[0]
        if self.B.shape[1] != 1:
            raise ControllerDesignError(f"the cubic in the input is written for one input, not {self.B.shape[1]}")
        dx = np.asarray(dx, dtype=float)
        if dx.shape != (n,):
            raise ControllerDesignError(f"dx of shape {dx.shape}: the Taylor model has {n} states")
        i, j, m1, a, b, c, m2, S1, S2 = _input_powers(n)
        zp = np.empty(n + 1)
        zp[:n] = dx
        zp[n] = 1.0
        second = (self.D1 * (zp[i] * zp[j] * m1)) @ S1        # (n, 4): by the power of du
        third = (self.D2 * (zp[a] * zp[b] * zp[c] * m2)) @ S2
        C = (0.5 * second + third / 6.0).T
        C[0] += self.A @ zp[:n]
        C[1] += self.B[:, 0]
        return C

    @classmethod
    def printed(cls, design: Design, D1_T, D2_T) -> "TaylorModel":
        """The design's A, B with D1, D2 as a table prints them, transposed (one row per
        term of f1, f2 in the order above)."""
        D1, D2 = np.asarray(D1_T, dtype=float).T, np.asarray(D2_T, dtype=float).T
        nz = design.n + design.m
        want = ((design.n, len(second_order_terms(nz))), (design.n, len(third_order_terms(nz))))
        if (D1.shape, D2.shape) != want:
            raise ControllerDesignError(f"printed D1, D2 of shapes {D1.shape}, {D2.shape}: expected "
                                        f"{want[0]}, {want[1]} for {design.n} states and {design.m} input(s)")
        return cls(A=design.A, B=design.B, D1=D1, D2=D2)

    @classmethod
    def from_map(cls, rmap, design: Design, band=None) -> "TaylorModel":
        """D1, D2 by central differences of the return map about the design's fixed point."""
        n, m = design.n, design.m
        if band is None:
            band = list(TAYLOR_BAND_X[:n]) + [TAYLOR_BAND_U[name] for name in design.inputs]
        h = np.asarray(band, dtype=float)
        nz = n + m
        z0 = np.concatenate([design.x_bar, design.u_bar])
        cache: dict = {}

        def f(offsets):
            key = tuple(offsets)
            if key not in cache:
                z = z0 + np.array(offsets) * h
                cache[key] = rmap(z[:n], z[n:])
            return cache[key]

        def e(*pairs):
            o = [0] * nz
            for i, s in pairs:
                o[i] += s
            return tuple(o)

        D1 = np.zeros((n, len(second_order_terms(nz))))
        for c, (i, j) in enumerate(second_order_terms(nz)):
            if i == j:
                D1[:, c] = (f(e((i, 1))) - 2 * f(e()) + f(e((i, -1)))) / h[i] ** 2
            else:
                D1[:, c] = (f(e((i, 1), (j, 1))) - f(e((i, 1), (j, -1))) - f(e((i, -1), (j, 1)))
                            + f(e((i, -1), (j, -1)))) / (4 * h[i] * h[j])
        D2 = np.zeros((n, len(third_order_terms(nz))))
        for c, t in enumerate(third_order_terms(nz)):
            if len(set(t)) == 1:
                i = t[0]
                D2[:, c] = (f(e((i, 2))) - 2 * f(e((i, 1))) + 2 * f(e((i, -1))) - f(e((i, -2)))) / (2 * h[i] ** 3)
            elif len(set(t)) == 2:
                i, j = t[0], t[2]
                D2[:, c] = (f(e((i, 1), (j, 1))) - 2 * f(e((j, 1))) + f(e((i, -1), (j, 1)))
                            - f(e((i, 1), (j, -1))) + 2 * f(e((j, -1))) - f(e((i, -1), (j, -1)))) \
                    / (2 * h[i] ** 2 * h[j])
            else:
                i, j, k = t
                acc = 0.0
                for si, sj, sk in itertools.product((1, -1), repeat=3):
                    acc = acc + si * sj * sk * f(e((i, si), (j, sj), (k, sk)))
                D2[:, c] = acc / (8 * h[i] * h[j] * h[k])
        return cls(A=design.A, B=design.B, D1=D1, D2=D2, band=h)


ZOOM_POINTS = 41      # points of each zoom grid: each narrows the bracket 20 times
ZOOM_XTOL = 1e-10     # the input's resolution, in its units (m or N m)
_ZOOM_FRACTIONS = np.linspace(0.0, 1.0, ZOOM_POINTS)


class OptimalFeedback(Controller):
    """Delta u*(k) = argmin over [U_l, U_u] of f_hat^T W f_hat (3.13): a grid over the
    interval, then finer grids around the best point until they are ZOOM_XTOL apart (one
    input).  Each grid is one array operation (`costs`)."""

    def __init__(self, design: Design, model: TaylorModel, W, bounds, name="optimal", grid: int = 301,
                 w_r_bound: float | None = None, w_r_gain: float = 0.0):
        super().__init__(design)
        W = np.atleast_2d(np.asarray(W, dtype=float))
        if W.shape != (design.n, design.n) or np.any(np.linalg.eigvalsh((W + W.T) / 2) <= 0):
            raise ControllerDesignError(f"W={W.tolist()} must be a symmetric positive definite {design.n}x{design.n}")
        lo, hi = float(bounds[0]), float(bounds[1])
        if not lo < hi:
            raise ControllerDesignError(f"bounds [U_l, U_u] = [{lo}, {hi}]: need U_l < U_u")
        if design.m != 1:
            raise ControllerDesignError("the optimal feedback is written for one input")
        self.model, self.W, self.bounds, self.name = model, W, (lo, hi), name
        self.grid = np.linspace(lo, hi, grid)
        # Optional constraint (chapter 4's constrained variant): with w_r(k+1) = w_r(k) +
        # w_r_gain du (4.8), only inputs with |w_r(k+1)| <= max(|w_r(k)|, w_r_bound) are
        # admitted, so the rotor speed stays bounded by max(|w_r(0)|, w_r_bound).
        self.w_r_bound, self.w_r_gain = w_r_bound, float(w_r_gain)
        self._w_r = 0.0

    def cost(self, dx, du) -> float:
        f = self.model(dx, du)
        return float(f @ self.W @ f)

    def costs(self, dx, grid, C=None) -> np.ndarray:
        """The cost of every input of `grid`, in one array operation: f_hat at each input
        from its cubic in the input (`TaylorModel.in_input`; C, that cubic's coefficients
        for this dx, if known), then f_hat^T W f_hat."""
        C = self.model.in_input(dx) if C is None else C
        F = C[0] + grid[:, None] * (C[1] + grid[:, None] * (C[2] + grid[:, None] * C[3]))
        return np.einsum("gi,ij,gj->g", F, self.W, F)

    def _interval(self) -> tuple[float, float]:
        lo, hi = self.bounds
        if self.w_r_bound is None or self.w_r_gain == 0.0:
            return lo, hi
        r = max(abs(self._w_r), self.w_r_bound)
        a, b = sorted(((-r - self._w_r) / self.w_r_gain, (r - self._w_r) / self.w_r_gain))
        return max(lo, a), min(hi, b)

    def __call__(self, x, k):
        x = np.asarray(x, dtype=float)
        self._w_r = float(x[3]) if x.size > 3 else 0.0
        dx = self.dx(x)
        lo, hi = self._interval()
        grid = np.linspace(lo, hi, self.grid.size) if (lo, hi) != self.bounds else self.grid
        C = self.model.in_input(dx)     # once a hop: every grid below is a cubic's values
        costs = self.costs(dx, grid, C)
        i = int(np.argmin(costs))
        du, best = grid[i], costs[i]
        # zoom: finer grids over the best point's neighbours until they are ZOOM_XTOL apart
        a, b = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
        while b - a > ZOOM_XTOL:
            pts = a + (b - a) * _ZOOM_FRACTIONS
            cs = self.costs(dx, pts, C)
            j = int(np.argmin(cs))
            if cs[j] < best:
                du, best = pts[j], cs[j]
            a, b = pts[max(j - 1, 0)], pts[min(j + 1, ZOOM_POINTS - 1)]
        return self.u_bar + du
