"""Step disturbances of section 3.1.2, as the landing height of each hop.

Heights are of the landing ground relative to the ground the hopper takes off from at the
fixed point (hop 0):
* UAN  (upside as normal):   every landing from the first on is H > 0 higher;
* DAN  (downside as normal): the same with H < 0;
* UDTN (upside down to normal): the first landing is on a block of height H > 0, the
  next back on the normal ground;
* DUTN (downside up to normal): the first landing is in a pit of depth |H|, the next
  back on the normal ground.
Both engines take the landing height per stride; the MuJoCo engine moves its terrain geom
there, under the predicted landing point.
"""
from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

from .errors import InputError, is_number

DISTURBANCES = ("UAN", "DAN", "UDTN", "DUTN")
SIGMA_MAX = 1.0   # m: the roughest ground a rough terrain draws (its standard deviation)
H_MAX = 5.0   # m: no step beyond this (the hopper's flight apex is under 1 m above its take-off)
_SIGN = {"UAN": 1, "DAN": -1, "UDTN": 1, "DUTN": -1}


class TerrainError(InputError):
    pass


@dataclass(frozen=True)
class Terrain:
    """A step disturbance of section 3.1.2, met from the fixed point.

    Parameters
    ----------
    kind : str
        ``"UAN"`` (every landing ``H > 0`` higher: a step up that stays), ``"DAN"`` (the same
        with ``H < 0``), ``"UDTN"`` (the first landing on a block of height ``H > 0``, the
        next back on the normal ground) or ``"DUTN"`` (the first in a pit of depth ``|H|``).
    H : float
        The step height, m (its sign as the kind needs; ``|H| <= 5``, `H_MAX`).

    Examples
    --------
    >>> from slom_mj import Terrain
    >>> t = Terrain("UDTN", 0.03)
    >>> t.landing_height(0), t.landing_height(1)
    (0.03, 0.0)
    """

    kind: str = "UAN"
    H: float = 0.0

    def __post_init__(self):
        if self.kind not in DISTURBANCES:
            raise TerrainError(f"unknown disturbance {self.kind!r}; choose one of {', '.join(DISTURBANCES)}")
        if not (is_number(self.H) and math.isfinite(self.H) and abs(self.H) <= H_MAX):
            raise TerrainError(f"step height H={self.H!r}: must be a number of metres with |H| <= {H_MAX:g}")
        object.__setattr__(self, "H", float(self.H))      # numpy's numbers too, as a float
        if self.H * _SIGN[self.kind] < 0:
            raise TerrainError(f"step height H={self.H!r} m: {self.kind} needs "
                               f"{'H >= 0' if _SIGN[self.kind] > 0 else 'H <= 0'}")

    def landing_height(self, k: int) -> float:
        """Ground height (m, relative to the start) where landing k (k = 0, 1, ...) happens."""
        _check_landing(k)
        if self.kind in ("UAN", "DAN"):
            return self.H
        return self.H if k == 0 else 0.0

    @property
    def last_disturbed_hop(self) -> int:
        """Index of the last stride whose landing differs from the one before it."""
        return 0 if self.kind in ("UAN", "DAN") else 1

    @staticmethod
    def sign(kind: str) -> int:
        """+1 for the disturbances that step up (UAN, UDTN), -1 for those that step down
        (DAN, DUTN).  Raises TerrainError for an unknown name."""
        if kind not in DISTURBANCES:
            raise TerrainError(f"unknown disturbance {kind!r}; choose one of {', '.join(DISTURBANCES)}")
        return _SIGN[kind]


FLAT = Terrain("UAN", 0.0)


def _check_landing(k) -> None:
    if isinstance(k, bool) or not isinstance(k, numbers.Integral) or k < 0:
        raise TerrainError(f"landing k={k!r}: must be a whole number >= 0 (the first landing is 0)")


# --- random rough terrain (thesis recommendation 6.2.3: a ground with unevenness) -----------
ROUGH_MODELS = ("gaussian", "walk")
_ROUGH_BLOCK = 256          # heights are drawn in blocks of this many landings
ROUGH_LANDINGS_MAX = 10 ** 7   # 80 MB of heights; a closed loop runs at most 100,000 hops


@dataclass(frozen=True)
class RoughTerrain:
    """A landing height that changes every hop, drawn from a seeded distribution:
    "gaussian", i.i.d. N(0, sigma^2) about the take-off ground; or "walk", a random walk
    whose steps are N(0, sigma^2).  max_step (m, or None) caps the change between two
    landings (and between the take-off ground and the first).  The heights are a fixed
    function of (model, sigma, seed, max_step): a run replays exactly."""

    sigma: float
    seed: int = 0
    model: str = "gaussian"
    max_step: float | None = None

    kind = "rough"
    last_disturbed_hop = 10 ** 9      # every landing is disturbed: a run never "converges"

    def __post_init__(self):
        if not (is_number(self.sigma) and math.isfinite(self.sigma) and 0 <= self.sigma <= SIGMA_MAX):
            raise TerrainError(f"rough terrain sigma={self.sigma!r}: must be a number of metres in "
                               f"[0, {SIGMA_MAX:g}] (a step of {SIGMA_MAX:g} m is three times the "
                               "hopper's flight height)")
        if isinstance(self.seed, bool) or not isinstance(self.seed, numbers.Integral) or self.seed < 0:
            raise TerrainError(f"rough terrain seed={self.seed!r}: must be a whole number >= 0")
        object.__setattr__(self, "seed", int(self.seed))      # numpy's integers too, as a plain int
        if self.model not in ROUGH_MODELS:
            raise TerrainError(f"unknown rough terrain model {self.model!r}; choose one of "
                               f"{', '.join(ROUGH_MODELS)}")
        if self.max_step is not None and not (is_number(self.max_step) and math.isfinite(self.max_step)
                                              and self.max_step > 0):
            raise TerrainError(f"rough terrain max_step={self.max_step!r}: must be a number of metres > 0")
        object.__setattr__(self, "sigma", float(self.sigma))
        if self.max_step is not None:
            object.__setattr__(self, "max_step", float(self.max_step))

    def heights(self, n: int):
        """The first n landing heights (m, relative to the take-off ground of hop 0); n at
        most ROUGH_LANDINGS_MAX (a run's hops are bounded far below it)."""
        if isinstance(n, bool) or not isinstance(n, numbers.Integral) or not 0 <= n <= ROUGH_LANDINGS_MAX:
            raise TerrainError(f"rough terrain heights(n={n!r}): n must be a whole number in "
                               f"[0, {ROUGH_LANDINGS_MAX}] (landings; each is 8 bytes, drawn at once)")
        blocks = -(-max(n, 1) // _ROUGH_BLOCK)
        return _rough_heights(self.sigma, self.seed, self.model, self.max_step, blocks)[:n]

    def landing_height(self, k: int) -> float:
        _check_landing(k)
        return float(self.heights(k + 1)[k])

    @property
    def H(self) -> float:
        return self.sigma

    def as_tuple(self) -> tuple:
        return (self.model, float(self.sigma), int(self.seed), self.max_step)


def _rough_heights(sigma: float, seed: int, model: str, max_step, blocks: int):
    import numpy as np
    key = (sigma, seed, model, max_step)
    have = _ROUGH_CACHE.get(key)
    if have is None or have.size < blocks * _ROUGH_BLOCK:
        # the generator's draws are a fixed sequence: a longer draw extends a shorter one
        z = np.random.default_rng(seed).standard_normal(blocks * _ROUGH_BLOCK) * sigma
        heights = np.empty_like(z)
        prev = 0.0
        for i, v in enumerate(z):
            target = v if model == "gaussian" else prev + v
            if max_step is not None:
                target = min(max(target, prev - max_step), prev + max_step)
            heights[i] = prev = target
        if len(_ROUGH_CACHE) > 4096:
            _ROUGH_CACHE.clear()
        _ROUGH_CACHE[key] = have = heights
    return have


_ROUGH_CACHE: dict = {}


def make_terrain(kind: str, H: float = 0.0, sigma: float | None = None, seed: int = 0,
                 model: str = "gaussian", max_step: float | None = None):
    """A step disturbance (kind UAN, DAN, UDTN, DUTN with its height H) or rough terrain
    (kind "rough" with sigma, seed, model, max_step)."""
    if kind == "rough":
        if sigma is None:
            raise TerrainError("rough terrain needs its sigma (m)")
        return RoughTerrain(sigma, seed, model, max_step)
    return Terrain(kind, H)
