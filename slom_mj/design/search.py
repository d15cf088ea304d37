"""The optimiser: chosen `Params` fields within bounds, scored by an `Objective`.

scipy's differential evolution (seeded, the whole population scored at once, in parallel)
or its bounded Nelder-Mead.  Every evaluation goes through `Evaluator`, which reads it from
the record store when it is there and appends it when it is new: the optimiser is
deterministic for a seed, so a killed run, started again on the same store, replays the
evaluations it had and continues where it stopped.
"""
from __future__ import annotations

import itertools
import math
from dataclasses import asdict, dataclass

import numpy as np
from scipy import optimize

from ..basin.executors import Executor
from ..basin.store import VALID, Store
from ..progress import Progress
from ..errors import ArgumentError, is_number
from ..params import ParameterError, Params, check_params, field_names, overrides
from ..terrain import DISTURBANCES
from .objectives import Objective, evaluate_one, key

METHODS = ("de", "nelder-mead")


@dataclass(frozen=True)
class Bound:
    """One varied field: its bounds and its nominal (base) value."""

    name: str
    lo: float
    hi: float
    nominal: float


def parse_vary(items: list[str], span: float, base: Params) -> list[Bound]:
    """`NAME` (nominal times 1 -+ span) or `NAME:LOW:HIGH`, each a numeric Params field."""
    if not (isinstance(span, (int, float)) and not isinstance(span, bool) and math.isfinite(span) and 0 < span < 1):
        raise ArgumentError("span", span, "must be a fraction in (0, 1)")
    check_params(base, "base", optional=False)
    if isinstance(items, str) or not isinstance(items, (list, tuple)):
        raise ArgumentError("items", items, "give a list of NAME or NAME:LOW:HIGH strings (['K_s'], not 'K_s')")
    out = []
    for item in items:
        if not isinstance(item, str):
            raise ArgumentError("items", item, "expected NAME or NAME:LOW:HIGH, a string")
        parts = item.split(":")
        name = parts[0].strip()
        _check_name(name, item)
        v = float(getattr(base, name))
        if len(parts) == 1:
            lo, hi = v * (1 - span), v * (1 + span)
        elif len(parts) == 3:
            try:
                lo, hi = float(parts[1]), float(parts[2])
            except ValueError:
                raise ArgumentError("items", item, "expected NAME or NAME:LOW:HIGH with numbers") from None
        else:
            raise ArgumentError("items", item, "expected NAME or NAME:LOW:HIGH")
        out.append(Bound(name, lo, hi, v))
    if not out:
        raise ArgumentError("items", items, "give at least one parameter to vary", shown="")
    validate_bounds(out, base, [str(i) for i in items])
    return out


VARIED = tuple(f for f in field_names() if f != "torque_profile")   # the numeric fields


def _check_name(name, item) -> None:
    if name == "torque_profile":
        raise ArgumentError("items", item, "torque_profile is a text field (the torque's shape): it cannot be "
                            f"varied; the numeric fields are {', '.join(VARIED)}")
    if name not in VARIED:
        raise ArgumentError("items", item, f"unknown parameter {name!r}; known: {', '.join(VARIED)}")


def validate_bounds(bounds: list[Bound], base: Params, shown: list[str] | None = None) -> None:
    """Every bound checked as the tool checks --vary: a numeric field, varied once, finite
    LOW < HIGH around the base hopper's own value (its nominal), and every corner of the
    box a valid hopper.  `shown`: how the user wrote each (default NAME:LOW:HIGH)."""
    seen = set()
    for k, b in enumerate(bounds):
        item = shown[k] if shown else f"{b.name}:{b.lo!r}:{b.hi!r}"
        _check_name(b.name, item)
        if b.name in seen:
            raise ArgumentError("items", item, f"{b.name} is varied twice")
        seen.add(b.name)
        v = float(getattr(base, b.name))
        if not math.isfinite(v):
            raise ArgumentError("items", item, f"{b.name} is {v:g} on the base hopper (mu: the no-slip foot), "
                                "so the search has no start: give the base hopper a value of "
                                f"{b.name} inside the bounds")
        lo, hi = b.lo, b.hi
        if not all(is_number(x) and math.isfinite(x) for x in (lo, hi)):
            raise ArgumentError("items", item, f"the bounds {lo:g}:{hi:g} must be finite numbers" if all(
                is_number(x) for x in (lo, hi)) else f"the bounds {lo!r}:{hi!r} must be finite numbers")
        if not lo < hi:
            raise ArgumentError("items", item, f"the bounds {lo:g}:{hi:g} are empty (LOW < HIGH)")
        if not lo <= v <= hi:
            raise ArgumentError("items", item, f"the base hopper's {b.name} = {v:g} lies outside {lo:g}:{hi:g}; "
                                "the search starts from the base and compares with it: give bounds "
                                f"around it, or move the base hopper's {b.name}")
        if not (is_number(b.nominal) and b.nominal == v):
            raise ArgumentError("items", item, f"the nominal {b.nominal!r} is not the base hopper's {b.name} = {v:g}: "
                                "the search compares with the base hopper (parse_vary makes the bounds)")
    check_bounds(bounds, base)


def check_bounds(bounds: list[Bound], base: Params) -> None:
    """Every corner of the box must be a valid hopper (the rules are linear in the fields,
    so the whole box is then valid)."""
    for corner in itertools.product(*[(b.lo, b.hi) for b in bounds]):
        values = {b.name: v for b, v in zip(bounds, corner)}
        try:
            base.replace(**values)
        except ParameterError as exc:
            where = ", ".join(f"{n}={v:g}" for n, v in values.items())
            raise ArgumentError("items", [f"{b.name}:{b.lo:g}:{b.hi:g}" for b in bounds],
                                f"the corner {where} breaks a rule: {exc}", shown="bounds") from None


class Evaluator:
    """Scored evaluations by key: from the store where recorded, else run (in parallel on
    the executor) and appended to it.  `computed` and `reused` count them."""

    def __init__(self, base: Params, store: Store, executor: Executor, progress: Progress):
        self.base, self.store, self.executor, self.progress = base, store, executor, progress
        self.computed = self.reused = 0     # evaluations run now; found in the store at the start
        self.initial = set(store.records)
        self.order: list[str] = []          # the keys this run asked for, first ask first

    def many(self, tag: str, objective: Objective, values: list[dict]) -> list[dict]:
        keys = [key(tag, v) for v in values]
        for k in keys:
            if k not in self.order:
                self.order.append(k)
                self.reused += k in self.initial
        self.computed += self.store.run_missing(
            [(k, (tag, objective, self.base, v)) for k, v in zip(keys, values)], evaluate_one,
            self.executor, lambda rec: self.progress.tick(0))
        return [self.store.records[k] for k in keys]


def optimise(objective: Objective, bounds: list[Bound], base: Params, evaluator: Evaluator,
             method: str = "de", seed: int = 0, maxiter: int = 10, popsize: int = 5) -> dict:
    """Run the optimiser; returns the nominal and the best evaluation (the lowest
    objective; the earliest of equals) and the number of evaluations."""
    from ..errors import InputError
    if not isinstance(objective, Objective):
        raise InputError(f"objective={objective!r}: must be a design.Objective")
    if not isinstance(bounds, (list, tuple)) or not bounds or not all(isinstance(b, Bound) for b in bounds):
        raise InputError(f"bounds={bounds!r}: give a list of design.Bound (parse_vary makes them)")
    check_params(base, "base", optional=False)
    validate_bounds(list(bounds), base)
    if not isinstance(evaluator, Evaluator):
        raise InputError(f"evaluator={evaluator!r}: must be a design.Evaluator")
    if evaluator.base != base:
        raise InputError("evaluator: built on another base hopper than base (give Evaluator(base, ...) the same)")
    if method not in METHODS:
        raise ArgumentError("method", method, f"choose one of {', '.join(METHODS)}")
    check_budget(maxiter, popsize, len(bounds))
    names = [b.name for b in bounds]
    as_values = lambda x: {n: float(v) for n, v in zip(names, x)}
    score = lambda xs: [r["objective"] for r in evaluator.many("search", objective, [as_values(x) for x in xs])]
    x0 = np.array([start(bounds)[b.name] for b in bounds])
    nominal = evaluator.many("search", objective, [as_values(x0)])[0]
    box = [(b.lo, b.hi) for b in bounds]
    if method == "de":
        optimize.differential_evolution(
            lambda x: score([x])[0], box, seed=seed, maxiter=maxiter, popsize=popsize, tol=0.0,
            polish=False, updating="deferred", init="latinhypercube", x0=x0,
            workers=lambda func, population: score(list(population)))
    else:
        width = np.array([b.hi - b.lo for b in bounds])
        optimize.minimize(lambda x: score([x])[0], x0, method="Nelder-Mead", bounds=box,
                          options=dict(maxfev=maxiter * popsize * len(bounds), xatol=1e-4 * width.min(),
                                       fatol=1e-9, initial_simplex=_simplex(x0, bounds)))
    runs = [evaluator.store.records[k] for k in evaluator.order if k.startswith('["search"')]
    # only designs inside the bounds are candidates (an optimiser may probe outside)
    inside = [r for r in runs if within(r["values"], bounds)]
    best = min(inside, key=lambda r: r["objective"])    # min is stable: the earliest of equals
    return dict(nominal=nominal, best=best, evaluations=len(runs))


def start(bounds: list[Bound]) -> dict:
    """The nominal design clipped into the bounds: where the search starts."""
    return {b.name: min(max(b.nominal, b.lo), b.hi) for b in bounds}


def within(values: dict, bounds: list[Bound]) -> bool:
    """Every varied field of `values` inside its bounds."""
    return all(b.lo <= values.get(b.name, math.nan) <= b.hi for b in bounds)


MAX_POPULATION = 1_000      # designs one generation scores at most (popsize x fields)
MAX_EVALUATIONS = 100_000   # designs one search scores at most (maxiter x population)


def check_budget(maxiter: int, popsize: int, fields: int) -> None:
    """--maxiter and --popsize: whole numbers >= 1 whose population and search stay within
    MAX_POPULATION and MAX_EVALUATIONS."""
    for name, v in (("maxiter", maxiter), ("popsize", popsize)):
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise ArgumentError(name, v, "must be a whole number >= 1")
    population = popsize * fields
    if population > MAX_POPULATION:
        raise ArgumentError("popsize", popsize, f"a population of {population} ({popsize} x {fields} fields) "
                       f"is over the {MAX_POPULATION} a generation scores")
    if maxiter * population > MAX_EVALUATIONS:
        raise ArgumentError("maxiter", maxiter, f"x a population of {population}: {maxiter * population} "
                       f"designs, over the {MAX_EVALUATIONS} a search scores")


def _simplex(x0, bounds) -> np.ndarray:
    """A start simplex of 10 % of each range about x0, inside the box."""
    pts = [x0]
    for i, b in enumerate(bounds):
        x = x0.copy()
        step = 0.1 * (b.hi - b.lo)
        x[i] = x[i] + step if x[i] + step <= b.hi else x[i] - step
        pts.append(x)
    return np.array(pts)


def basins(objective: Objective, evaluator: Evaluator, designs: dict[str, dict],
           engines: list[str]) -> dict:
    """The controller's four basins for each design (name -> varied values) on each engine,
    through the store."""
    base = objective if objective.kind == "basin" else Objective(engine=objective.engine)
    out: dict = {}
    for engine in engines:
        for dist in DISTURBANCES:
            obj = base.with_engine(engine, dist)
            names = list(designs)
            recs = evaluator.many(f"basin {engine} {dist}", obj, [designs[n] for n in names])
            for n, rec in zip(names, recs):
                out.setdefault(engine, {}).setdefault(n, {})[dist] = dict(
                    height=rec["value"], reason=rec.get("reason", ""))
    return out


def config(objective: Objective, bounds: list[Bound], base: Params, method: str, seed: int,
           maxiter: int, popsize: int) -> dict:
    """The store's header: evaluations of another design problem do not mix."""
    return dict(objective=asdict(objective), bounds=[[b.name, b.lo, b.hi] for b in bounds],
                params=[list(p) for p in overrides(base)], method=method, seed=seed, maxiter=maxiter,
                popsize=popsize)


def open_store(path: str | None, cfg: dict, any_version: bool = False) -> Store:
    return Store(path, cfg, any_version=any_version, kind="design", valid=VALID["design"])
