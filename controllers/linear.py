"""Classical state feedback (section 3.2, 4.3, 5.3) and full-order observers (section 3.3)."""
from __future__ import annotations

import numpy as np

from slom_mj.linearization import numerical_rank
from slom_mj.stride import STATE_NAMES

from .base import (Controller, ControllerDesignError, Design, dlqr, require_controllable,
                   require_stable_poles)


def lqr_gain(A, B, Q, R) -> np.ndarray:
    """K of the discrete LQR (python-control's dlqr) for Delta u = -K Delta x."""
    R = np.atleast_2d(np.asarray(R, dtype=float))
    if not np.all(np.linalg.eigvalsh((R + R.T) / 2) > 0):
        raise ControllerDesignError(f"R={R.tolist()} must be positive definite (R > 0)")
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    if np.any(np.linalg.eigvalsh((Q + Q.T) / 2) < 0):
        raise ControllerDesignError(f"Q={Q.tolist()} must be positive semidefinite")
    require_controllable(A, B)
    return np.atleast_2d(dlqr(A, B, Q, R))


def placement_gain(A, B, poles) -> np.ndarray:
    """K with eig(A - B K) = poles (Ackermann for one input, scipy's robust YT method for
    several: multi-input placement is not unique)."""
    import control
    poles = require_stable_poles(poles)
    require_controllable(A, B)
    if B.shape[1] == 1:
        return np.atleast_2d(np.asarray(control.acker(A, B, poles)).real)
    return np.atleast_2d(np.asarray(control.place(A, B, poles)))


class StateFeedback(Controller):
    """Delta u(k) = -K Delta x(k) (3.3)."""

    def __init__(self, design: Design, K, name: str = "state-feedback"):
        super().__init__(design)
        self.K = np.atleast_2d(np.asarray(K, dtype=float))
        if self.K.shape != (design.m, design.n):
            raise ControllerDesignError(f"gain of shape {self.K.shape}: expected {(design.m, design.n)}")
        self.name = name

    @classmethod
    def lqr(cls, design: Design, Q, R, name="lqr"):
        """The discrete LQR (3.4) on `design`: K minimising the sum of dx' Q dx + du' R du
        (python-control's dlqr).  Raises ControllerDesignError for a Q that is not positive
        semi-definite, an R that is not positive definite, or a closed loop that is not
        stable."""
        return cls(design, lqr_gain(design.A, design.B, Q, R), name).require_stable()

    @classmethod
    def pole_placement(cls, design: Design, poles, name="pole"):
        """The gain placing eig(A - B K) at `poles` (3.5): Ackermann's formula for one input,
        python-control's place for several.  Raises ControllerDesignError for poles outside
        the unit circle or an uncontrollable design."""
        return cls(design, placement_gain(design.A, design.B, poles), name).require_stable()

    @property
    def closed_loop_poles(self) -> np.ndarray:
        """The eigenvalues of the designed closed loop A - B K."""
        return np.linalg.eigvals(self.design.A - self.design.B @ self.K)

    def require_stable(self) -> "StateFeedback":
        """The controller itself, if its designed closed loop A - B K is stable."""
        poles = self.closed_loop_poles
        if not np.max(np.abs(poles)) < 1.0:
            raise ControllerDesignError(
                f"{self.name}: the designed closed loop is unstable, poles {np.round(poles, 5).tolist()} "
                "(every |p| < 1 needed; is the design model controllable?)")
        return self

    def __call__(self, x, k):
        return self.u_bar - self.K @ self.dx(x)


def measurement_row(name: str, n: int) -> np.ndarray:
    names = STATE_NAMES[:n]
    if name not in names:
        raise ControllerDesignError(f"unknown measured variable {name!r}; choose one of {', '.join(names)}")
    C = np.zeros((1, n))
    C[0, names.index(name)] = 1.0
    return C


def observer_gain(A, C, poles, kind: str) -> np.ndarray:
    """K_e placing the observer poles, by duality: on (A^T, C^T) for the predictor
    observer (3.10), on (A^T, (C A)^T) for the current observer (3.11)."""
    import control
    poles = require_stable_poles(poles, "observer poles")
    if kind not in ("predictor", "current"):
        raise ControllerDesignError(f"observer kind {kind!r}: 'predictor' or 'current'")
    Cx = C if kind == "predictor" else C @ A
    rank = numerical_rank(control.obsv(A, Cx))
    if rank < A.shape[0]:
        what = "(A, C)" if kind == "predictor" else "(A, CA)"
        raise ControllerDesignError(f"{what} is not observable: observability rank {rank} < {A.shape[0]}")
    return np.asarray(control.acker(A.T, Cx.T, poles)).real.reshape(-1, 1)


class ObserverFeedback(Controller):
    """Delta u(k) = -K_p Delta x~(k) with a full-order predictor or current observer fed
    by one measured variable (Observers 1-3 of section 3.3)."""

    def __init__(self, design: Design, K, measured: str, poles, kind: str = "current", name=None):
        super().__init__(design)
        self.K = np.atleast_2d(np.asarray(K, dtype=float))
        self.C = measurement_row(measured, design.n)
        self.kind = kind
        self.measured = measured
        self.Ke = observer_gain(design.A, self.C, poles, kind)
        self.name = name or f"{kind}-{measured}"
        self.reset(None)

    def reset(self, x0) -> None:
        # the hopper starts at the fixed point, the estimate with it (section 3.3.3)
        self.dx_est = np.zeros(self.design.n)
        self.y_prev = None
        self.du = np.zeros(self.design.m)

    def __call__(self, x, k):
        if self.kind == "predictor":
            self.y_prev = self.C @ self.dx(x)
        return self.u_bar - self.K @ self.dx_est

    def applied(self, u) -> None:
        self.du = np.asarray(u) - self.u_bar

    def observe(self, x_next) -> None:
        A, B = self.design.A, self.design.B
        y = self.C @ self.dx(x_next)
        if self.kind == "current":
            z = A @ self.dx_est + B @ self.du
            self.dx_est = z + (self.Ke @ (y - self.C @ z)).ravel()
        else:
            self.dx_est = A @ self.dx_est + B @ self.du + (self.Ke @ (self.y_prev - self.C @ self.dx_est)).ravel()

    def estimate(self):
        return self.x_bar + self.dx_est
