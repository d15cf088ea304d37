"""What passes between the hopper and its controller each hop: the state the controller
measures (`Sensor`: noise and a one-hop delay) and the inputs the actuators apply
(`clip_inputs`: their limits and digital grids)."""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from .analysis import ReturnMap
from .errors import InputError
from .params import Params


def clip_inputs(rmap: ReturnMap, u) -> tuple[np.ndarray, np.ndarray]:
    """The inputs the actuators apply: clipped to their limits, then rounded to their grids
    (Params.ds_quantum, tau_quantum: digital inputs) within the limits.  Returns (u,
    clipped)."""
    lo, hi, q, digital = _limits(rmap.engine.params, rmap.inputs)
    u = np.asarray(u, dtype=float)
    uc = np.clip(u, lo, hi)
    clipped = uc != u
    if digital:
        grid = np.where(q > 0, q, 1.0)
        rounded = np.round(uc / grid) * grid
        # the nearest grid point inside the limits
        rounded = np.where(rounded > hi, rounded - grid, np.where(rounded < lo, rounded + grid, rounded))
        uc = np.where(q > 0, rounded, uc)
    return uc, clipped


@functools.lru_cache(maxsize=64)
def _limits(p: Params, inputs: tuple) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """(lower limits, upper limits, grid steps, whether any input is digital) of the inputs,
    once per hopper (read-only arrays: every hop of every run shares them)."""
    lo = np.array([0.0 if n == "ds" else -p.tau_max for n in inputs])
    hi = np.array([p.ds_max if n == "ds" else p.tau_max for n in inputs])
    q = np.array([p.ds_quantum if n == "ds" else p.tau_quantum for n in inputs])
    for a in (lo, hi, q):
        a.flags.writeable = False
    return lo, hi, q, bool(np.any(q > 0))


@dataclass(frozen=True)
class Sensor:
    """What the controller measures: the state plus Gaussian noise of standard deviation
    `noise` per component (theta, ldot, thetadot, w_r; missing ones 0), drawn from `seed`;
    and, with delay = 1, the input computed from hop k's measurement is applied at hop k+1
    (the nominal input at hop 0)."""

    noise: tuple = ()
    delay: int = 0
    seed: int = 0

    def __post_init__(self):
        if not isinstance(self.noise, (tuple, list)):
            raise InputError(f"sensor noise {self.noise!r}: give a tuple of up to 4 standard deviations "
                             "(theta, ldot, thetadot, w_r), e.g. (0.001, 0.01, 0.01)")
        bad = [v for v in self.noise if isinstance(v, bool)
               or not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0)]
        if bad or len(self.noise) > 4:
            raise InputError(f"sensor noise {self.noise!r}: up to 4 standard deviations >= 0 "
                             "(theta, ldot, thetadot, w_r)")
        if isinstance(self.delay, bool) or self.delay not in (0, 1):
            raise InputError(f"input delay {self.delay!r}: 0 or 1 hop")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise InputError(f"sensor seed={self.seed!r}: must be a whole number >= 0")

    def measure(self, x: np.ndarray, rng) -> np.ndarray:
        if not any(self.noise):
            return x
        sd = np.zeros(x.size)
        sd[: min(len(self.noise), x.size)] = self.noise[: x.size]
        return x + sd * rng.standard_normal(x.size)


PERFECT = Sensor()
