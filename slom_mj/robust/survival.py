"""Survival on rough terrain: seeded trials per controller and setting, and their statistics.

A trial is one closed loop from the fixed point over `RoughTerrain` (a new landing height
every hop) for a fixed number of hops, with the sensor's noise and delay; it survives if it
is still hopping at the end.  Trials are the basin tool's unit of work (`RunSpec` with its
terrain and sensor), so they share its record store and executors.
"""
from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass

import numpy as np

from ..basin.runs import RunSpec, SweepSettings, run_mode, verdict
from ..errors import ArgumentError, InputError
from ..terrain import ROUGH_MODELS, RoughTerrain, TerrainError

SENSOR_SEED_OFFSET = 1_000_003  # a trial's sensor noise is drawn from its seed plus this
MAX_TRIALS = 100_000            # trials a study runs at most (their records are held in memory)
MAX_HOPS = 10_000               # hops a trial runs at most (a run's history is held in memory)


def wilson(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion k / n (95 % by default), as scipy
    computes it (`scipy.stats.binomtest(k, n).proportion_ci(method="wilson")`); (nan, nan)
    for no trials."""
    if n <= 0:
        return (math.nan, math.nan)
    from scipy.stats import binomtest
    ci = binomtest(int(k), int(n)).proportion_ci(confidence_level=confidence, method="wilson")
    return (float(ci.low), float(ci.high))


@dataclass(frozen=True)
class Study:
    """The trials of one sweep: controllers x engines x sigmas, `trials` seeds each
    (seed0, seed0 + 1, ...), `hops` hops a trial, on terrain `model` (capped at max_step),
    with sensor noise (per component) and an input delay of 0 or 1 hop."""

    controllers: tuple
    engines: tuple
    sigmas: tuple
    trials: int = 200
    hops: int = 200
    model: str = "gaussian"
    max_step: float | None = None
    noise: tuple = ()
    delay: int = 0
    seed0: int = 0
    params: tuple = ()
    criterion: str = "converge"

    def __post_init__(self):
        # a setting given twice is one setting (its trials are the same seeds): counted once
        for name in ("controllers", "engines", "sigmas"):
            object.__setattr__(self, name, tuple(dict.fromkeys(getattr(self, name))))
        for s in self.sigmas:
            try:
                RoughTerrain(s)
            except TerrainError as exc:
                raise ArgumentError("sigmas", s, str(exc)) from None
        if not self.sigmas:
            raise ArgumentError("sigmas", self.sigmas, "give at least one", shown="")
        for name, most in (("trials", MAX_TRIALS), ("hops", MAX_HOPS)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ArgumentError(name, v, "must be a whole number >= 1")
            if v > most:
                raise ArgumentError(name, v, f"at most {most} (every {name[:-1]} is kept in memory)")
        total = len(self.controllers) * len(self.engines) * len(self.sigmas) * self.trials
        if total > MAX_TRIALS:
            raise InputError(f"{total} trials (controllers x engines x sigmas x trials): at most "
                           f"{MAX_TRIALS} a study (every trial's record is kept in memory)")
        if self.model not in ROUGH_MODELS:
            raise ArgumentError("model", self.model, f"choose one of {', '.join(ROUGH_MODELS)}")
        try:
            RoughTerrain(0.0, 0, self.model, self.max_step)
        except TerrainError as exc:
            raise ArgumentError("max_step", self.max_step, str(exc)) from None
        bad = [v for v in self.noise if not (math.isfinite(v) and v >= 0)]
        if bad or len(self.noise) > 4:
            raise ArgumentError("noise", list(self.noise), "up to 4 standard deviations >= 0 "
                           "(theta rad, ldot m/s, thetadot rad/s, w_r rad/s)")
        if self.delay not in (0, 1):
            raise ArgumentError("delay", self.delay, "0 or 1 hop")
        if isinstance(self.seed0, bool) or not isinstance(self.seed0, int) or self.seed0 < 0:
            raise ArgumentError("seed0", self.seed0, "must be a whole number >= 0")

    @property
    def settings(self) -> SweepSettings:
        return SweepSettings(max_hops=self.hops, params=self.params, criterion=self.criterion)

    def spec(self, controller: str, engine: str, sigma: float, i: int) -> RunSpec:
        seed = self.seed0 + i
        sensor = (tuple(float(v) for v in self.noise), self.delay, seed + SENSOR_SEED_OFFSET) \
            if (any(self.noise) or self.delay) else ()
        return RunSpec(controller, "same", engine, "rough", 0.0, self.hops, self.params,   # no step: sigma is the terrain's
                       criterion=run_mode(self.criterion), terrain=(self.model, float(sigma), seed, self.max_step),
                       sensor=sensor)

    def specs(self):
        for c in self.controllers:
            for e in self.engines:
                for s in self.sigmas:
                    for i in range(self.trials):
                        yield (c, e, s), self.spec(c, e, s, i)

    def config(self) -> dict:
        """The record store's header: trials of another study do not mix."""
        return dict(hops=self.hops, model=self.model, max_step=self.max_step, noise=list(self.noise),
                    delay=self.delay, params=[list(p) for p in self.params], runs=run_mode(self.criterion))


def summarise(study: Study, records: dict) -> list[dict]:
    """One row per (controller, engine, sigma): trials, survivors, the fraction with its
    Wilson 95 % interval, the median hops to fall of those that fell, the fall reasons, and
    the most friction a surviving trial needed."""
    groups: dict = {}
    for cell, spec in study.specs():
        rec = records.get(spec.key)
        if rec is not None:
            groups.setdefault(cell, []).append(rec)
    rows = []
    for c in study.controllers:
        for e in study.engines:
            for s in study.sigmas:
                recs = groups.get((c, e, s), [])
                n = len(recs)
                ok = [verdict(r, study.criterion) for r in recs]
                k = sum(ok)
                fell = [r for r, v in zip(recs, ok) if not v]
                lo, hi = wilson(k, n)
                reasons = Counter(_reason(r) for r in fell)
                rows.append(dict(controller=c, engine=e, sigma=float(s), trials=n, survived=k,
                                 fraction=k / n if n else math.nan, wilson_lo=lo, wilson_hi=hi,
                                 median_hops_to_fall=float(np.median([r["hops"] for r in fell])) if fell else None,
                                 reasons=dict(reasons.most_common()),
                                 friction_needed=_max([r.get("friction_needed") for r, v in zip(recs, ok) if v])))
    return rows


def _reason(rec: dict) -> str:
    """What ended a trial that did not survive: the stride's failure, or (criterion
    no-saturation) a run that stood but reached an actuator or rotor-speed limit."""
    if rec["status"] == "fell":
        return rec["reason"].split(":", 1)[0]
    return "outside the limits"


def _max(values):
    v = [x for x in values if x is not None]
    return max(v) if v else None
