"""What a mechanical design is scored by, and one scored evaluation (the unit of work).

* "basin": the controller's basin against one step disturbance (thesis Tables 3.2-5.1):
  the controller is designed anew on each candidate hopper (its own fixed point and
  linearization at Delta s = 0.05 m), and the basin is searched as `python -m
  slom_mj.basin` does; larger is better.
* "spectral-radius": the open-loop spectral radius of A at the candidate's fixed point;
  smaller is better (below 1 the gait is stable without control).

A candidate on which the controller cannot be designed (no fixed point, an uncontrollable
linearization) is a result: basin 0, or spectral radius `NO_GAIT`, with the reason.
"""
from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, dataclass

from .. import __version__, thesis
from ..basin.runs import CRITERIA, RESOLUTION_RANGE, SweepSettings
from ..errors import ArgumentError
from ..engines import ENGINE_CHOICES
from ..params import Params
from ..terrain import DISTURBANCES

KINDS = ("basin", "spectral-radius")
NO_GAIT = 1e3        # the spectral radius scored where no fixed point exists


@dataclass(frozen=True)
class Objective:
    """The score of a design; `evaluate` returns a number to minimise."""

    kind: str = "basin"
    controller: str = "lqr"
    disturbance: str = "UAN"
    engine: str = "reference"
    resolution: float = 1e-3
    criterion: str = "converge"
    max_hops: int = 200
    ds: float = thesis.NOMINAL_DS

    def __post_init__(self):
        if self.kind == "survival":
            raise ArgumentError("kind", self.kind, "the design search has no survival objective (it "
                                "scores a candidate by a basin or by the spectral radius: choose basin or "
                                "spectral-radius); survival on rough terrain is its own study, "
                                "python -m slom_mj.robust, which runs a hopper and controller as given")
        if self.kind not in KINDS:
            raise ArgumentError("kind", self.kind, f"choose one of {', '.join(KINDS)}")
        if self.engine not in ENGINE_CHOICES:
            raise ArgumentError("engine", self.engine, f"choose one of {', '.join(ENGINE_CHOICES)}")
        if self.kind == "basin":
            from ..controllers import REGISTRY
            if self.controller not in REGISTRY:
                raise ArgumentError("controller", self.controller, f"choose one of {', '.join(REGISTRY)}")
            if self.disturbance not in DISTURBANCES:
                raise ArgumentError("disturbance", self.disturbance, f"choose one of {', '.join(DISTURBANCES)}")
            if self.criterion not in CRITERIA:
                raise ArgumentError("criterion", self.criterion, f"choose one of {', '.join(CRITERIA)}")
            lo, hi = RESOLUTION_RANGE
            if not (isinstance(self.resolution, (int, float)) and lo <= self.resolution <= hi):
                raise ArgumentError("resolution", self.resolution, f"must be in [{lo:g}, {hi:g}] m")
        Params().check_ds(self.ds)

    def describe(self) -> str:
        if self.kind == "basin":
            return (f"maximise the {self.controller} {self.disturbance} basin ({self.engine} engine, "
                    f"{self.resolution * 1000:g} mm, criterion {self.criterion})")
        return f"minimise the open-loop spectral radius at Delta s = {self.ds:g} m ({self.engine} engine)"

    def with_engine(self, engine: str, disturbance: str | None = None) -> "Objective":
        return Objective(**{**asdict(self), "engine": engine,
                            "disturbance": disturbance or self.disturbance})

    def evaluate(self, params: Params) -> dict:
        """{objective: the number minimised, value: the score in its own units, reason}."""
        from ..analysis import FixedPointError
        from ..controllers import ControllerDesignError
        from ..stride import StrideFailed
        try:
            if self.kind == "spectral-radius":
                from ..analysis import nominal_fixed_point
                from ..linearization import linearize
                rmap, fp = nominal_fixed_point(self.engine, params, ds=self.ds)
                rho = float(max(abs(linearize(rmap, fp.x, fp.u).eigenvalues)))
                return dict(objective=rho, value=rho, reason="")
            from ..basin.search import search
            settings = SweepSettings.overriding(params, resolution=self.resolution, max_hops=self.max_hops,
                                                criterion=self.criterion)
            row = search([(self.controller, self.disturbance, self.engine)], settings)[0]
            return dict(objective=-abs(row["height"]), value=row["height"], reason="",
                        runs=row["runs"], strides=row["strides"])
        except (FixedPointError, ControllerDesignError, StrideFailed, ArithmeticError) as exc:
            worst = NO_GAIT if self.kind == "spectral-radius" else 0.0
            return dict(objective=worst, value=worst if worst else 0.0,
                        reason=f"{type(exc).__name__}: {' '.join(str(exc).split())[:200]}")


def key(tag: str, values: dict) -> str:
    """The store key of an evaluation: exact (floats round-trip through JSON)."""
    return json.dumps([tag, sorted(values.items())])


def evaluate_one(item) -> dict:
    """(tag, objective, base params, values of the varied fields) -> a JSON-able record."""
    tag, objective, base, values = item
    t0 = time.perf_counter()
    out = objective.evaluate(base.replace(**values))
    if not math.isfinite(out["objective"]):
        out.update(objective=NO_GAIT, reason=out.get("reason") or "not finite")
    return dict(key=key(tag, values), tag=tag, values=values, **out,
                wall_s=time.perf_counter() - t0, version=__version__)
