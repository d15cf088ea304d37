"""The data of a branch: the `Problem` (a one-parameter map), its points, its special
points, and the test functions that find them (see `branch`)."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..linearization import ctrb

TESTS = ("fold", "period_doubling", "zero_eigenvalue", "neimark_sacker", "controllability")
CROSSING = {"fold": 1.0, "period_doubling": -1.0, "zero_eigenvalue": 0.0}


class BranchError(RuntimeError):
    """The branch could not be started."""


class Problem:
    """A one-parameter map.  Subclasses give `map(x, lam)` (raising on a point outside
    the map's domain), the state band `dx`, the parameter band `dlam(lam)`, and where the
    map has a control input, `control(x, lam)`: its column b = dP/du."""

    n = 3
    dx: np.ndarray
    tol = 1e-10            # residual |x - P(x; lam)|_inf at which a point is on the branch
    evaluations = 0        # maps evaluated (by `evaluate`)
    last_error = ""        # why the last evaluation outside the map's domain failed

    def map(self, x: np.ndarray, lam: float) -> np.ndarray:
        raise NotImplementedError

    def dlam(self, lam: float) -> float:
        raise NotImplementedError

    def evaluate(self, x, lam) -> np.ndarray:
        self.evaluations += 1
        try:
            return np.asarray(self.map(np.asarray(x, dtype=float), float(lam)), dtype=float)
        except Exception as exc:
            self.last_error = str(exc)
            raise

    def dP_dlam(self, x, lam) -> np.ndarray:
        """dP/dlam by central differences with the band dlam(lam)."""
        h = self.dlam(lam)
        return (self.evaluate(x, lam + h) - self.evaluate(x, lam - h)) / (2 * h)

    def control(self, x: np.ndarray, lam: float) -> np.ndarray | None:
        return None


@dataclass
class Point:
    """A fixed point on the branch: x, lam, the arclength s (scaled), A = dP/dx there,
    its eigenvalues (largest modulus first), the controllability rank (None without a
    control input), the test function values, and whether it was landed on a mark."""

    x: np.ndarray
    lam: float
    s: float
    A: np.ndarray
    residual: float
    eigenvalues: np.ndarray = field(init=False)
    b: np.ndarray | None = None
    tangent: np.ndarray | None = None
    mark: bool = False

    def __post_init__(self):
        ev = np.linalg.eigvals(self.A)
        self.eigenvalues = ev[np.argsort(-np.abs(ev), kind="stable")]

    @property
    def spectral_radius(self) -> float:
        return float(np.max(np.abs(self.eigenvalues)))

    @property
    def stable(self) -> bool:
        return self.spectral_radius < 1.0

    @property
    def controllability_rank(self) -> int | None:
        if self.b is None:
            return None
        from ..linearization import numerical_rank
        return numerical_rank(ctrb(self.A, self.b))

    def tests(self) -> dict[str, float]:
        n = len(self.x)
        ev = self.eigenvalues
        out = dict(fold=float(np.linalg.det(self.A - np.eye(n))),
                   period_doubling=float(np.linalg.det(self.A + np.eye(n))),
                   zero_eigenvalue=float(np.linalg.det(self.A)),
                   neimark_sacker=float(np.real(np.prod([ev[i] * ev[j] - 1.0 for i in range(n)
                                                         for j in range(i + 1, n)]))))
        if self.b is not None:
            out["controllability"] = float(np.linalg.det(ctrb(self.A, self.b)))
        return out

    def as_dict(self) -> dict:
        out = dict(lam=self.lam, x=self.x.tolist(), s=self.s, residual=self.residual,
                   eigenvalues=[[float(z.real), float(z.imag)] for z in self.eigenvalues],
                   spectral_radius=self.spectral_radius, stable=self.stable, mark=self.mark)
        if self.b is not None:
            out["controllability_rank"] = self.controllability_rank
        return out


@dataclass
class SpecialPoint:
    """Where a test function changes sign along the branch, refined by bisection: the kind,
    the point, the eigenvalue that crosses (or the controllability determinant), and the
    width in lam of the final bracket."""

    kind: str
    point: Point
    value: complex
    bracket: float
    note: str = ""

    def as_dict(self) -> dict:
        return dict(kind=self.kind, lam=self.point.lam, x=self.point.x.tolist(),
                    value=[float(np.real(self.value)), float(np.imag(self.value))],
                    bracket=self.bracket, note=self.note,
                    eigenvalues=[[float(z.real), float(z.imag)] for z in self.point.eigenvalues])


@dataclass
class Branch:
    """The points in order of arclength, the special points, and why each end stopped."""

    points: list[Point]
    special: list[SpecialPoint]
    ends: tuple[str, str]
    evaluations: int

    def marks(self) -> list[Point]:
        return [p for p in self.points if p.mark]

    def as_dict(self) -> dict:
        return dict(points=[p.as_dict() for p in self.points],
                    special=[s.as_dict() for s in self.special], ends=list(self.ends),
                    evaluations=self.evaluations)
