"""Discrete-time sliding mode control (section 3.5, 4.5, 5.4).

Switching surface s = G dx: the canonical transformation T (x = T zeta) to controllable
canonical form (3.26)-(3.28), F1 by pole placement on (A11, A12) (3.31), G = [F1 1] T^-1
(3.32).  Reaching laws: Gao's (3.35)-(3.36), which chatters by design, and the saturation
law (3.38)-(3.41) with gamma (3.42) found by the algorithm of 3.5.3.
"""
from __future__ import annotations

import numpy as np

from .base import Controller, ControllerDesignError, Design, ctrb, require_controllable, require_stable_poles


def canonical_transform(A, B):
    """T with T^-1 A T in controllable canonical form and T^-1 B = e_n (one input):
    T = ctrb(A, B) ctrb(Ac, Bc)^-1."""
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float).reshape(-1, 1)
    n = A.shape[0]
    require_controllable(A, B)
    a = np.poly(np.linalg.eigvals(A)).real  # [1, a_{n-1}, ..., a_0]
    Ac = np.zeros((n, n))
    Ac[:-1, 1:] = np.eye(n - 1)
    Ac[-1, :] = -a[::-1][:-1]
    Bc = np.zeros((n, 1))
    Bc[-1, 0] = 1.0
    T = ctrb(A, B) @ np.linalg.inv(ctrb(Ac, Bc))
    return T, Ac, Bc


def switching_vector(A, B, poles):
    """(G, T, F1): the sliding surface whose reduced dynamics A11 - A12 F1 have `poles`."""
    A = np.asarray(A, dtype=float)
    n = A.shape[0]
    poles = require_stable_poles(poles, "sliding-surface poles")
    if len(poles) != n - 1:
        raise ControllerDesignError(f"{len(poles)} sliding-surface poles given: need n - m = {n - 1}")
    T, Ac, _ = canonical_transform(A, B)
    A11, A12 = Ac[:-1, :-1], Ac[:-1, -1:]
    import control       # python-control's Ackermann placement (imported where it is used)
    F1 = np.asarray(control.acker(A11, A12, poles)).real.reshape(1, -1)
    G = np.hstack([F1, [[1.0]]]) @ np.linalg.inv(T)
    return G.ravel(), T, F1.ravel()


def switching_matrix(A, B, pole: float):
    """G (m x n) for m = n - 1 inputs (chapter 5): regular form by an orthogonal T (QR of
    B, T^-1 B = [0; B2]), then the one sliding pole: A11 - A12 F1 = pole.  With m > n - m the
    F1 that does it is not unique; the minimum-norm one, F1 = A12^+ (A11 - pole), is the
    robust choice for a single eigenvalue (it keeps the sliding dynamics least sensitive to
    changes of F1).  G = B2^-1 [F1 I] T^T, so that G B = I."""
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    n, m = B.shape
    if m != n - 1:
        raise ControllerDesignError(f"switching_matrix is for n - m = 1 (got n={n}, m={m})")
    require_controllable(A, B)
    require_stable_poles([pole], "sliding-surface pole")
    Q, _ = np.linalg.qr(B, mode="complete")
    T = np.hstack([Q[:, m:], Q[:, :m]])          # x = T z, z = [z1 (1), z2 (m)]
    At, Bt = T.T @ A @ T, T.T @ B
    A11, A12, B2 = At[:1, :1], At[:1, 1:], Bt[1:, :]
    F1 = np.linalg.pinv(A12) @ (A11 - pole)       # m x 1
    G = np.linalg.inv(B2) @ np.hstack([F1, np.eye(m)]) @ T.T
    return G, T, F1.ravel()


def disturbance_bound(rmap, x_bar, u_bar, G, heights=None):
    """gamma of (3.42) by the algorithm of 3.5.3: one stride from the fixed point at the
    nominal input onto each step height H in -0.75:0.01:0.33; gamma = max |G dx(k+1)| over
    the strides that complete.  Returns (gamma, H at the max, number of strides used)."""
    heights = np.round(np.arange(-0.75, 0.3301, 0.01), 10) if heights is None else np.asarray(heights)
    G = np.atleast_2d(np.asarray(G, dtype=float))
    best, where, used = 0.0, None, 0
    for H in heights:
        res = rmap.stride(x_bar, u_bar, landing_height=float(H))
        if not res.ok:
            continue
        used += 1
        xb = np.concatenate([x_bar, np.zeros(rmap.n - len(x_bar))])  # w_r's fixed point is 0
        dx = (rmap.vector(res.state) - xb)[: G.shape[1]]
        g = float(np.max(np.abs(G @ dx)))
        if g > best:
            best, where = g, float(H)
    return best, where, used


class _SlidingMode(Controller):
    def __init__(self, design: Design, G):
        super().__init__(design)
        G = np.atleast_2d(np.asarray(G, dtype=float))
        if G.shape != (design.m, design.n):
            raise ControllerDesignError(f"switching matrix of shape {G.shape}: expected {(design.m, design.n)}")
        GB = G @ design.B
        if abs(np.linalg.det(GB)) < 1e-12:
            raise ControllerDesignError("G B is singular: the switching surface cannot be reached")
        self.G, self.GBinv = G, np.linalg.inv(GB)
        self._s = None

    def sliding(self):
        return None if self._s is None else float(self._s[0]) if self._s.size == 1 else self._s.tolist()

    def _law(self, dx, s):
        raise NotImplementedError

    def __call__(self, x, k):
        dx = self.dx(x)
        s = self.G @ dx
        self._s = s
        return self.u_bar + self._law(dx, s)


class GaoDSMC(_SlidingMode):
    """Gao's reaching law s(k+1) = s - q tau s - eps tau sgn(s) (3.35), control (3.36).

    The law keeps s_i in its quasi-sliding band |s_i| <= 2 eps_i tau / (2 - q_i tau) (3.5.2's
    QSMB) and chatters there; a state with |G_i dx| at that bound lies QSMB_i / |G_i| from
    the fixed point along G_i.  `chatter_band` is the largest of these: the scale of the
    deviation the chatter itself needs (about 1e-2 for chapter 5's eps = 0.01 on the printed
    G of (5.4); 2.5e-4 for chapter 3's law, far inside the runner's own band)."""

    chatters = True

    def __init__(self, design, G, eps=1e-4, q=0.7, tau=1.0, name="dsmc-gao"):
        super().__init__(design, G)
        eps = np.broadcast_to(np.asarray(eps, dtype=float), (design.m,))
        q = np.broadcast_to(np.asarray(q, dtype=float), (design.m,))
        if not (np.all(eps > 0) and np.all(q > 0) and np.all(1 - q * tau > 0)):
            raise ControllerDesignError(f"eps={eps.tolist()}, q={q.tolist()}, tau={tau}: need eps > 0, q > 0, 1 - q tau > 0 (3.37)")
        self.eps, self.q, self.tau, self.name = eps, q, tau, name
        qsmb = 2 * eps * tau / (2 - q * tau)
        self.chatter_band = float(np.max(qsmb / np.linalg.norm(self.G, axis=1)))

    def _law(self, dx, s):
        A = self.design.A
        return -self.GBinv @ (self.G @ A @ dx - (1 - self.q * self.tau) * s + self.eps * self.tau * np.sign(s))


class SaturationDSMC(_SlidingMode):
    """Saturation reaching law s(k+1) - s(k) = -K sat(s / phi) (3.38), control (3.41);
    K = gamma + 2 dt eps, phi = gamma + dt eps (3.43)."""

    def __init__(self, design, G, gamma, eps=1e-3, dt=1.0, name="dsmc-sat", K=None, phi=None):
        super().__init__(design, G)
        if not gamma >= 0:
            raise ControllerDesignError(f"gamma={gamma}: must be >= 0")
        self.gamma = float(gamma)
        # (3.43); K and phi may also be given (the thesis's chapter 5 prints its own)
        self.K = np.broadcast_to(np.asarray(self.gamma + 2 * dt * eps if K is None else K, dtype=float), (design.m,))
        self.phi = np.broadcast_to(np.asarray(self.gamma + dt * eps if phi is None else phi, dtype=float), (design.m,))
        if np.any(self.phi <= 0):
            raise ControllerDesignError(f"boundary layer phi={self.phi.tolist()}: must be > 0")
        self.name = name

    def _law(self, dx, s):
        sat = np.clip(s / self.phi, -1.0, 1.0)
        return -self.GBinv @ (self.G @ self.design.A @ dx - s + self.K * sat)
