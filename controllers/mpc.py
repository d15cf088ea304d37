"""A controller that respects its actuators' limits by design (thesis recommendation 6.2.5):
receding-horizon control on the linear return map with the inputs' box constraints.

Each hop it solves

    min_U  sum_{i=0}^{N-1} (x_i' Q x_i + u_i' R u_i) + x_N' P x_N
    s.t.   x_{i+1} = A x_i + B u_i,   lo <= u_bar + u_i <= hi

(x, u: deviations from the fixed point; P: the LQR's Riccati solution, so that without
active constraints the law is the LQR exactly, for any horizon N), as a bounded linear
least-squares problem (scipy.optimize.lsq_linear), and applies u_0.  The box is the
actuators': 0 <= Delta s <= ds_max, |tau| <= tau_max.
"""
from __future__ import annotations

import numpy as np

from .base import Controller, ControllerDesignError, Design, require_controllable
from .linear import lqr_gain


class RecedingHorizon(Controller):
    """u(k) = u_bar + u_0 of the box-constrained N-step problem above."""

    def __init__(self, design: Design, Q, R, lo, hi, horizon: int = 5, name: str = "mpc"):
        super().__init__(design)
        if isinstance(horizon, bool) or not isinstance(horizon, int) or horizon < 1:
            raise ControllerDesignError(f"horizon {horizon!r}: must be a whole number of hops >= 1")
        A, B = design.A, design.B
        n, m = design.n, design.m
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        R = np.atleast_2d(np.asarray(R, dtype=float))
        require_controllable(A, B)
        self.K_lqr = lqr_gain(A, B, Q, R)
        import scipy.linalg      # here, not with the registry: scipy's solvers take 0.3 s to import
        P = scipy.linalg.solve_discrete_are(A, B, Q, R)
        self.lo, self.hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
        self.N, self.name = horizon, name
        # x_i = A^i x_0 + sum_j A^(i-1-j) B u_j, stacked for i = 1..N
        Phi = np.vstack([np.linalg.matrix_power(A, i) for i in range(1, horizon + 1)])
        Gam = np.zeros((n * horizon, m * horizon))
        for i in range(1, horizon + 1):
            for j in range(i):
                Gam[(i - 1) * n:i * n, j * m:(j + 1) * m] = np.linalg.matrix_power(A, i - 1 - j) @ B
        W = [np.linalg.cholesky(_sym(Q) + 1e-15 * np.eye(n)).T] * (horizon - 1) + \
            [np.linalg.cholesky(_sym(P)).T]
        Wx = scipy.linalg.block_diag(*W)
        Wu = scipy.linalg.block_diag(*[np.linalg.cholesky(_sym(R)).T] * horizon)
        # cost - x_0' Q x_0 = |Wx (Phi x_0 + Gam U)|^2 + |Wu U|^2: least squares in U
        self._M = np.vstack([Wx @ Gam, Wu])
        self._Fx = np.vstack([Wx @ Phi, np.zeros((m * horizon, n))])
        self.last_status = None

    def __call__(self, x, k):
        dx = self.dx(x)
        lb = np.tile(self.lo - self.u_bar, self.N)
        ub = np.tile(self.hi - self.u_bar, self.N)
        from scipy.optimize import lsq_linear
        sol = lsq_linear(self._M, -self._Fx @ dx, bounds=(lb, ub), method="bvls", tol=1e-12)
        self.last_status = sol.status
        u0 = np.clip(sol.x[: self.design.m], lb[: self.design.m], ub[: self.design.m])
        return self.u_bar + u0


def _sym(M):
    return 0.5 * (M + M.T)
