"""What every hop-to-hop controller shares: the design model and the per-hop hooks."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slom_mj.linearization import ctrb, numerical_rank   # noqa: F401 (ctrb: the controllers' too)
from slom_mj.errors import InputError


class ControllerDesignError(InputError):
    """A controller cannot be designed as asked (names the broken rule)."""


@dataclass(frozen=True)
class Design:
    """A linear deviational model Delta x(k+1) = A Delta x(k) + B Delta u(k) about the
    fixed point (x_bar, u_bar), its inputs' names and where it came from."""

    A: np.ndarray
    B: np.ndarray
    x_bar: np.ndarray
    u_bar: np.ndarray
    inputs: tuple = ("ds",)
    source: str = ""

    def __post_init__(self):
        A = np.atleast_2d(np.asarray(self.A, dtype=float))
        B = np.asarray(self.B, dtype=float).reshape(A.shape[0], -1)
        object.__setattr__(self, "A", A)
        object.__setattr__(self, "B", B)
        object.__setattr__(self, "x_bar", np.asarray(self.x_bar, dtype=float))
        object.__setattr__(self, "u_bar", np.atleast_1d(np.asarray(self.u_bar, dtype=float)))
        if A.shape[0] != A.shape[1] or self.x_bar.size != A.shape[0] or self.u_bar.size != B.shape[1]:
            raise ControllerDesignError(
                f"design shapes do not fit: A {A.shape}, B {B.shape}, x_bar {self.x_bar.shape}, u_bar {self.u_bar.shape}")
        if not (np.all(np.isfinite(A)) and np.all(np.isfinite(B))):
            raise ControllerDesignError("design (A, B) must be finite")

    @property
    def n(self) -> int:
        return self.A.shape[0]

    @property
    def m(self) -> int:
        return self.B.shape[1]


def dlqr(A, B, Q, R) -> np.ndarray:
    """The discrete LQR gain K of python-control's `dlqr`, by the same steps as its scipy
    method (the Riccati solution X of scipy's solve_discrete_are, then K = (B'XB + R)^-1
    B'XA), so the gain is the same to the last bit (a test holds it).  Written here because
    importing python-control (scipy.signal, matplotlib) takes longer than a whole basin job
    of the classical laws; the placement laws, which need python-control's own algorithms,
    import it when they are designed."""
    from scipy.linalg import solve, solve_discrete_are
    A, B = np.array(A, ndmin=2, dtype=float), np.array(B, ndmin=2, dtype=float)
    Q, R = np.array(Q, ndmin=2, dtype=float), np.array(R, ndmin=2, dtype=float)
    S = np.zeros((Q.shape[0], R.shape[1]))
    X = solve_discrete_are(A, B, Q, R, e=None, s=S)
    return solve(B.T @ X @ B + R, B.T @ X @ A + S.T)


def require_controllable(A, B, what: str = "(A, B)") -> None:
    rank = numerical_rank(ctrb(A, B))
    if rank < A.shape[0]:
        raise ControllerDesignError(f"{what} is not controllable: controllability rank {rank} < {A.shape[0]}")


def require_stable_poles(poles, what: str = "poles") -> np.ndarray:
    poles = np.asarray(poles, dtype=complex)
    bad = [p for p in poles if not abs(p) < 1.0]
    if bad:
        raise ControllerDesignError(f"{what} {np.round(bad, 6).tolist()} lie outside the unit circle (|p| < 1 needed)")
    return poles


class Controller:
    """The base of every hop-to-hop controller, and of your own: subclass it and define
    ``__call__(x, k)``, the input for hop k from the state x at its standard position.

    Parameters
    ----------
    design : Design
        The linear model and fixed point (x_bar, u_bar) the law is designed about.

    Notes
    -----
    Per-hop hooks the closed-loop runner calls: reset(x0) once; then each hop
    u = controller(x, k), applied(u) with the clipped input, observe(x_next).

    What the runner reads of every controller: `chatters` (a law that chatters by design
    is judged by a band held for some hops, not by (3.6)), `chatter_band` (the band such a
    law's own chatter needs, where it is wider than the runner's) and `regulated_states`
    (the number of leading states its design regulates: chapter 5's designs leave w_r free)."""

    name = "controller"
    chatters = False
    chatter_band = 0.0

    def __init__(self, design: Design):
        self.design = design
        self.x_bar = design.x_bar
        self.u_bar = design.u_bar

    def at_setpoint(self, x_bar, u_bar) -> "Controller":
        """Regulate about the plant's own fixed point (gains stay those of the design).
        A design on fewer states than the plant has (chapter 5's, without w_r) uses the
        first design.n of them."""
        self.x_bar = np.asarray(x_bar, dtype=float)[: self.design.n]
        self.u_bar = np.atleast_1d(np.asarray(u_bar, dtype=float))
        return self

    @property
    def regulated_states(self) -> int:
        """How many of the plant's leading states the design regulates (chapter 5's designs
        leave w_r free)."""
        return self.design.n

    def __repr__(self) -> str:
        src = f", design from {self.design.source}" if self.design.source else ""
        gain = getattr(self, "K", None)
        K = f", K={np.round(gain, 5).tolist()}" if isinstance(gain, np.ndarray) and gain.ndim == 2 else ""
        return (f"<{type(self).__name__} {self.name!r}: inputs {list(self.design.inputs)}, "
                f"states {self.design.n}{K}{src}>")

    def dx(self, x) -> np.ndarray:
        return np.asarray(x, dtype=float)[: self.design.n] - self.x_bar

    def reset(self, x0) -> None:
        """Called once before a run's first hop with its start x0 (an observer or a
        predictor initialises its estimate there); a memoryless law does nothing."""

    def __call__(self, x, k: int) -> np.ndarray:
        raise NotImplementedError

    def applied(self, u) -> None:
        """Called after each hop's input is clipped to the actuators' limits, with the
        input actually applied (an observer's model steps with it)."""

    def observe(self, x_next) -> None:
        """Called with the state the hop ended in (the next standard position), before the
        next call: a current or predictor observer corrects its estimate with it."""

    def estimate(self):
        return None

    def sliding(self):
        return None
