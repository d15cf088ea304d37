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
from dataclasses import dataclass

DISTURBANCES = ("UAN", "DAN", "UDTN", "DUTN")
H_MAX = 5.0   # m: no step beyond this (the hopper's flight apex is under 1 m above its take-off)
_SIGN = {"UAN": 1, "DAN": -1, "UDTN": 1, "DUTN": -1}


class TerrainError(ValueError):
    pass


@dataclass(frozen=True)
class Terrain:
    kind: str = "UAN"
    H: float = 0.0

    def __post_init__(self):
        if self.kind not in DISTURBANCES:
            raise TerrainError(f"unknown disturbance {self.kind!r}; choose one of {', '.join(DISTURBANCES)}")
        if not (isinstance(self.H, (int, float)) and math.isfinite(self.H) and abs(self.H) <= H_MAX):
            raise TerrainError(f"step height H={self.H!r}: must be a number of metres with |H| <= {H_MAX:g}")
        if self.H * _SIGN[self.kind] < 0:
            raise TerrainError(f"step height H={self.H!r} m: {self.kind} needs "
                               f"{'H >= 0' if _SIGN[self.kind] > 0 else 'H <= 0'}")

    def landing_height(self, k: int) -> float:
        """Ground height (m, relative to the start) where landing k (k = 0, 1, ...) happens."""
        if self.kind in ("UAN", "DAN"):
            return self.H
        return self.H if k == 0 else 0.0

    @property
    def last_disturbed_hop(self) -> int:
        """Index of the last stride whose landing differs from the one before it."""
        return 0 if self.kind in ("UAN", "DAN") else 1

    @staticmethod
    def sign(kind: str) -> int:
        if kind not in DISTURBANCES:
            raise TerrainError(f"unknown disturbance {kind!r}; choose one of {', '.join(DISTURBANCES)}")
        return _SIGN[kind]


FLAT = Terrain("UAN", 0.0)
