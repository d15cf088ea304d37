"""The hopper as a one-parameter map: the chapter 2 return map (input Delta s, tau = 0)
along Delta s, a `Params` field, or a non-dimensional group (the others held fixed), and
`branch`, its continuation from the nominal hopper."""
from __future__ import annotations

from typing import Callable

import math
from collections import OrderedDict

import numpy as np

from .. import nondim, thesis
from ..analysis import FixedPointError, ReturnMap, fixed_point, initial_guess
from ..errors import ArgumentError, InputError, check_flag, is_number
from ..engines import make_engine
from ..params import ParameterError, Params, check_params, field_names
from ..stride import Inputs
from .branch import follow
from .points import Branch, BranchError, Problem

DS_RANGE = (0.005, 0.2)
DEFAULT_SPAN = (0.5, 1.5)      # a Params field or a group: this times its nominal value
REL_BAND = 0.1                 # parameter band: this times the engine's relative Delta s band


class HopperFamily(Problem):
    """P(x; lam): one stride of `engine` from the standard position x, with Delta s and the
    parameters given by lam.  `param` is "ds", a `Params` field, or a non-dimensional group
    (its canonical name or alias; the other groups held at base's values)."""

    def __init__(self, engine: str, param: str = "ds", base: Params | None = None,
                 ds: float = thesis.NOMINAL_DS):
        self.engine_name, self.base, self.ds = engine, base or Params(), float(ds)
        self.base.check_ds(self.ds)
        self.kind = _kind(param)
        self.param = nondim.canonical(param) if self.kind == "group" else param
        self.dx = np.array(thesis.LINEAR_BAND_X)
        self._maps: OrderedDict = OrderedDict()
        probe = self._rmap(self.base)
        self.input_band = probe.engine.input_band[0]
        self.tol = 1e-10

    @property
    def nominal(self) -> float:
        if self.kind == "ds":
            return self.ds
        if self.kind == "field":
            return float(getattr(self.base, self.param))
        return nondim.groups(self.base)[self.param]

    def params_at(self, lam: float) -> Params:
        if self.kind == "ds":
            return self.base
        if self.kind == "field":
            return self.base.replace(**{self.param: float(lam)})
        return nondim.from_groups({self.param: float(lam)}, self.base)

    def ds_at(self, lam: float) -> float:
        return float(lam) if self.kind == "ds" else self.ds

    def _rmap(self, params: Params) -> ReturnMap:
        key = tuple(sorted(params.as_dict().items()))
        if key not in self._maps:
            self._maps[key] = ReturnMap(make_engine(self.engine_name, params), ("ds",), Inputs(ds=self.ds))
            if len(self._maps) > 8:
                self._maps.popitem(last=False)
        self._maps.move_to_end(key)
        return self._maps[key]

    def map(self, x, lam):
        params = self.params_at(lam)
        return self._rmap(params)(x, [params.check_ds(self.ds_at(lam))])

    def dlam(self, lam: float) -> float:
        if self.kind == "ds":
            return self.input_band
        rel = REL_BAND * self.input_band / thesis.NOMINAL_DS
        return rel * max(abs(lam), abs(self.nominal))

    def _valid(self, lam: float) -> bool:
        try:
            self.params_at(lam).check_ds(self.ds_at(lam))
            return True
        except ParameterError:
            return False

    def dP_dlam(self, x, lam):
        """Central differences; one-sided at the edge of the parameter's domain (the spring
        cavity for Delta s, d = 0, a Params rule)."""
        h = self.dlam(lam)
        up, down = self._valid(lam + h), self._valid(lam - h)
        if up and down:
            return super().dP_dlam(x, lam)
        if up:
            return (self.evaluate(x, lam + h) - self.evaluate(x, lam)) / h
        return (self.evaluate(x, lam) - self.evaluate(x, lam - h)) / h

    def control(self, x, lam):
        """b = dP/dDelta s at lam (one-sided at the cavity's edges)."""
        params, ds = self.params_at(lam), self.ds_at(lam)
        h = self.input_band
        rmap = self._rmap(params)
        lo, hi = max(ds - h, 0.0), min(ds + h, params.ds_max)
        self.evaluations += 2
        return (rmap(x, [hi]) - rmap(x, [lo])) / (hi - lo)


FOLLOW_OPTIONS = ("h0", "h_min", "h_max", "max_points", "xtol")   # branch.follow's keywords, passed on


# Fields that are numbers but no smooth parameter of the gait: the map jumps with them, so the
# continuation's derivatives (by differences) are meaningless there (its SVD failed on them).
NOT_CONTINUOUS = {
    "ds_quantum": "rounds the applied Delta s to a grid (the map is a staircase in it)",
    "tau_quantum": "rounds the applied torque to a grid (the map is a staircase in it)",
    "T_a_max_fraction": "caps phase 2 at this fraction of T_est only on hops where that is shorter "
                        "than T_a (a kink in the map; inf, no cap, is its default)",
}


def _kind(param: str) -> str:
    if param == "ds":
        return "ds"
    if param in field_names():
        if param == "torque_profile":
            raise ParameterError("parameter torque_profile is not a number: it cannot be continued")
        if param in NOT_CONTINUOUS:
            raise ParameterError(f"parameter {param} {NOT_CONTINUOUS[param]}: it cannot be continued")
        return "field"
    try:
        nondim.canonical(param)
    except ParameterError:
        raise ParameterError(f"unknown parameter {param!r}: choose ds, a Params field "
                             f"({', '.join(f for f in field_names() if f != 'torque_profile' and f not in NOT_CONTINUOUS)}) "
                             f"or a group ({', '.join(nondim.GROUPS)})") from None
    return "group"


def default_range(family: HopperFamily) -> tuple[float, float]:
    if family.kind == "ds":
        return DS_RANGE
    v = family.nominal
    if not math.isfinite(v):
        raise ArgumentError("param", family.param, f"{family.param} is {v:g} on this hopper (mu: the no-slip "
                            "foot), so it has no default range around it: give the range's ends "
                            f"(or the hopper a finite {family.param})", shown=family.param)
    return (DEFAULT_SPAN[0] * v, DEFAULT_SPAN[1] * v) if v > 0 else (0.0, 1.0)


def check_range(family: HopperFamily, lo: float, hi: float) -> None:
    """Refuse, in one line, a range that is empty or whose ends break a parameter rule."""
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ArgumentError("lo, hi", (lo, hi), "both ends must be finite numbers (a branch is followed "
                            "step by step between them)", shown=f"{lo:g}:{hi:g}")
    if not lo < hi:
        raise ArgumentError("lo, hi", (lo, hi), "the range is empty: give LOW < HIGH", shown=f"{lo:g}:{hi:g}")
    for end in (lo, hi):
        try:
            family.params_at(end).check_ds(family.ds_at(end))
        except ParameterError as exc:
            raise ArgumentError("lo, hi", (lo, hi), f"the end {family.param} = {end:g}: {exc}",
                                shown=f"{lo:g}:{hi:g}") from None


def branch(engine: str = "reference", param: str = "ds", lo: float | None = None, hi: float | None = None,
           base: Params | None = None, ds: float = thesis.NOMINAL_DS, marks=None,
           progress: bool | Callable[[int], None] = False,
           **options) -> tuple[HopperFamily, Branch]:
    """The branch of the gait in `param` over [lo, hi] (default: Delta s 0.005 to 0.2 m, a
    field or group 0.5 to 1.5 times its nominal value), started from the nominal hopper
    (continued to the range first where the nominal value lies outside it).  `marks`:
    values to land on (default: Table 2.3's Delta s for the nominal hopper's Delta s
    branch, on either schedule, the nominal value otherwise).  On the thesis's schedule the
    Delta s branch ends near 0.028 m, where the hop becomes too short for phase 1 + T_a (the
    foot is back on the ground before the retraction ends); `base=Params().capped()` follows
    it down to 0.005 m.  `progress`: a bar of the share of the range covered on stderr (or a
    function told that share, in percent, at each point)."""
    check_params(base, "base")
    told = progress if callable(progress) else None
    shown = False if told is not None else check_flag(progress, "branch progress")
    if marks is not None and (isinstance(marks, (str, bytes)) or not isinstance(marks, (list, tuple, np.ndarray))
                              or not all(is_number(m) and math.isfinite(m) for m in marks)):
        raise ArgumentError("marks", marks, "must be a list of finite numbers (values of the parameter to land on)")
    for name, end in (("lo", lo), ("hi", hi)):
        if end is not None and not is_number(end):
            raise ArgumentError(name, end, "must be a number (an end of the range)")
    unknown = sorted(set(options) - set(FOLLOW_OPTIONS))
    if unknown:
        raise ArgumentError(unknown[0], options[unknown[0]], f"is no option of the continuation; its options are "
                            f"{', '.join(FOLLOW_OPTIONS)}")
    family = HopperFamily(engine, param, base, ds)
    if lo is None or hi is None:
        d_lo, d_hi = default_range(family)
        lo, hi = (d_lo if lo is None else lo), (d_hi if hi is None else hi)
    lo, hi = float(lo), float(hi)
    check_range(family, lo, hi)
    # the branch starts at the nominal value; an infinite one (mu = inf, the no-slip foot)
    # starts at the range's upper end instead
    lam0 = family.nominal if math.isfinite(family.nominal) else hi
    if marks is None:            # the defaults: those of them inside the range
        nominal = family.base in (Params(), Params().capped())     # either schedule
        marks = sorted(thesis.FIXED_POINTS) if family.kind == "ds" and nominal else [lam0]
    else:
        outside = [m for m in marks if not lo <= m <= hi]
        if outside:
            raise ArgumentError("marks", list(marks), f"{outside[0]:g} lies outside the range {lo:g}:{hi:g} (a "
                                "mark is a value of the parameter the branch lands on)")
    marks = [m for m in marks if lo <= m <= hi]
    x0 = start(family, lam0)
    wide_lo, wide_hi = min(lo, lam0), max(hi, lam0)
    wide = (wide_lo, wide_hi) != (lo, hi)
    from ..progress import Progress
    bar = Progress(shown, f"{family.param} on {engine}", "%", total=100)
    try:
        if wide:
            # outside its range, the nominal value starts the branch: followed to the range's
            # nearer end (landed on), and from that point over the range itself, at the steps a
            # start inside it takes
            near = lo if lam0 < lo else hi
            reach = follow(family, x0, lam0, wide_lo, wide_hi, marks=[near], **options)
            landed = [p for p in reach.points if p.mark and p.lam == near]
            if not landed:
                raise InputError(f"{family.param}: the branch from the nominal {family.param} = {lam0:g} does not "
                                 f"reach the range {lo:g}:{hi:g} ({'; '.join(reach.ends)})")
            x0, lam0 = landed[0].x, near
        br = follow(family, x0, lam0, lo, hi, marks=marks, progress=told or (bar.advance_to if shown else None),
                    **options)
        if wide:
            br.evaluations += reach.evaluations
    except BranchError as exc:
        raise InputError(f"{family.param}: {exc}") from None
    finally:
        bar.close()
    return family, br


def start(family: HopperFamily, lam: float) -> np.ndarray:
    """The fixed point at lam by the robust solver of `analysis.fixed_point`, from Table
    2.3's fit (from the in-place gait, theta = pi/2 and no rotation, where d = 0)."""
    params, ds = family.params_at(lam), family.ds_at(lam)
    rmap = family._rmap(params)
    guess = initial_guess(ds)
    if params.d == 0:
        guess = np.array([math.pi / 2, guess[1], 0.0])
    try:
        return fixed_point(rmap, [ds], x0=guess).x
    except FixedPointError:
        return guess                     # follow's own start says that it found none
