"""The single source of truth for every number of the hopper.

`Params` holds Table 2.1 (the hopper), Table 4.2 (the rotor) and the stride
schedule of section 2.4.2.  It is frozen; `Params().replace(K_s=2500)` makes a
variant.  Every field carries its unit and its rule; building a `Params` that
breaks a rule raises `ParameterError` naming the field, the value and the rule.
Derived lengths (`L_0`, `L_to`, `S_0`) are properties, never stored twice.
"""
from __future__ import annotations

import dataclasses
import decimal
import math
from dataclasses import dataclass, field
from typing import Any, Callable

from .errors import InputError, is_number


class ParameterError(InputError):
    """A parameter value breaks its documented rule."""


def _spec(doc: str, unit: str, rule: str, check: Callable[[float], bool]) -> Any:
    return dict(doc=doc, unit=unit, rule=rule, check=check)


_POS = (lambda v: v > 0, "> 0")
_NONNEG = (lambda v: v >= 0, ">= 0")
_FRACTION = (lambda v: 0 < v < 1, "in (0, 1)")
_CAP = (lambda v: 0 < v < 1 or v == math.inf, "in (0, 1), or inf (no cap)")

TORQUE_PROFILES = ("step", "quadratic", "square", "triangle")
INFINITE_OK = ("mu", "T_a_max_fraction")   # fields that may be +inf
# How far a field may move from the thesis's value: a factor of RANGE_FACTOR either way
# (for a field that may be 0, from 0 up).  Far beyond, no stride's physics survives in
# double precision (1e300 kg overflows the first product; 1e-300 N/m leaves no spring),
# and the integrators would only spin: such a value is refused here, with its field.
RANGE_FACTOR = 1e6
# The capped schedule's fraction (`Params.capped`): phase 2 lasts at most 0.7 T_est, which
# leaves the shortest hop of Table 2.3 (Delta s = 0.01 m) time to finish its retraction before
# it lands; its fixed points move by less than 1e-3 relative against other such fractions.
CAP_FRACTION = 0.7
QUANTUM_MIN = 1e-9    # the finest input grid, as a fraction of the input's limit (ds_max, tau_max)
NOT_SCALED = ("mu", "ds_quantum", "tau_quantum", "T_a_max_fraction")   # inf allowed; bounded by their limits


def _f(default: float, doc: str, unit: str, rule=_POS) -> Any:
    check, text = rule
    return field(default=default, metadata=_spec(doc, unit, text, check))


@dataclass(frozen=True)
class Params:
    """Hopper, rotor and stride-schedule parameters: the single source of every number.

    Tables 2.1 (the hopper) and 4.2 (the rotor) of the thesis, the actuator limits, the
    stride schedule of section 2.4.2 as this project reads it (see `schedule.py`), the
    digital-input grids and the foot's friction.  Frozen; every field has its unit and rule
    in its metadata (`describe()`), and a value that breaks its rule raises
    `ParameterError` naming the field, the value and the rule.

    Examples
    --------
    >>> from slom_mj import Params
    >>> p = Params().replace(K_s=2500.0)
    >>> p.K_s, round(p.L_to, 3)
    (2500.0, 0.65)
    """

    # --- Table 2.1: the hopper -------------------------------------------------
    m_b: float = _f(3.0, "body mass (includes the rotary actuator, section 4.2)", "kg")
    m_l: float = _f(0.3, "leg mass", "kg")
    I_b: float = _f(0.8, "body inertia about its CG (includes the non-spinning actuator)", "kg m^2")
    I_l: float = _f(0.008, "leg inertia about its CG", "kg m^2")
    d: float = _f(0.1, "mass offset of the body CG from the leg axis", "m", _NONNEG)
    h: float = _f(0.25, "leg CG measured from the foot tip", "m")
    K_s: float = _f(2000.0, "leg spring stiffness", "N/m")
    L_UB: float = _f(0.25, "upper body length, top of the hopper to point D", "m")
    L_LB: float = _f(0.15, "lower body length, mechanical stop to point D", "m")
    L_L: float = _f(0.5, "rigid leg length, lower spring end to the foot tip", "m")
    delta: float = _f(0.002, "pre-compression of the leg spring", "m")
    g: float = _f(9.81, "acceleration of gravity", "m/s^2")
    # --- Table 4.2: the rotor --------------------------------------------------
    I_r: float = _f(0.005, "rotor (flywheel) inertia about its axis", "kg m^2")
    m_r: float = _f(0.5, "rotor mass, part of m_b (MuJoCo model only)", "kg")
    tau_max: float = _f(4.0, "rotor torque limit", "N m")
    w_r_max: float = _f(1080.0 * 2.0 * math.pi / 60.0, "rotor speed limit (1080 rpm)", "rad/s")
    # --- actuator limits (section 3.2.1) ---------------------------------------
    ds_max: float = _f(0.2, "largest spring retraction (the spring cavity)", "m")
    # --- stride schedule (section 2.4.2; the durations are this project's reading) -
    phase1_fraction: float = _f(
        0.2, "flight phase 1 lasts this fraction of T_est = 2 vy_b+ / g", "1", _FRACTION)
    T_a: float = _f(0.26, "flight phase 2 (actuation) duration, fixed during each hop (section 4.2.1)", "s")
    T_a_max_fraction: float = _f(
        math.inf, "flight phase 2 lasts min(T_a, this * T_est): inf (the default) is the thesis's fixed "
        "T_a; Params.capped() sets CAP_FRACTION, so that short hops land after the retraction", "1", _CAP)
    # --- digital inputs (thesis recommendation 6.2.4) --------------------------------
    ds_quantum: float = _f(0.0, "grid of the applied spring retraction: every Delta s is rounded "
                           "to a multiple of it (0: continuous)", "m", _NONNEG)
    tau_quantum: float = _f(0.0, "grid of the applied rotor torque: every tau is rounded to a "
                            "multiple of it (0: continuous)", "N m", _NONNEG)
    # --- the ground (thesis recommendation 6.2.3) ------------------------------------
    mu: float = _f(math.inf, "foot-ground friction coefficient: a landing impulse or stance force "
                   "outside |R_x / R_y| <= mu slips (inf: the thesis's no-slip foot)", "1")
    torque_profile: str = field(default="step", metadata=dict(
        doc="rotor torque profile over flight phase 2", unit="",
        rule="one of " + ", ".join(TORQUE_PROFILES), check=lambda v: isinstance(v, str) and v in TORQUE_PROFILES))

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.name != "torque_profile":
                if isinstance(value, decimal.Decimal) and not value.is_snan():
                    value = float(value)     # a Decimal is a number too (numbers.Real leaves it out)
                if not is_number(value):
                    raise ParameterError(
                        f"parameter {f.name}={value!r}: must be a number ({f.metadata['doc']})")
                if not math.isfinite(value) and not (f.name in INFINITE_OK and value == math.inf):
                    allowed = " (or inf)" if f.name in INFINITE_OK else ""
                    raise ParameterError(f"parameter {f.name}={value!r}: must be finite{allowed}")
                object.__setattr__(self, f.name, float(value))
            if not f.metadata["check"](getattr(self, f.name)):
                raise ParameterError(
                    f"parameter {f.name}={value!r} breaks the rule {f.name} "
                    f"{f.metadata['rule']} ({f.metadata['doc']}" + (f", {f.metadata['unit']})" if f.metadata['unit'] else ")"))
        for f in dataclasses.fields(self):
            self._check_scale(f)
        for name, limit in (("ds_quantum", self.ds_max), ("tau_quantum", self.tau_max)):
            q = getattr(self, name)
            if 0 < q < QUANTUM_MIN * limit:
                raise ParameterError(
                    f"parameter {name}={q!r} breaks the rule {name} = 0 or {name} >= {QUANTUM_MIN:g} x its "
                    f"limit ({QUANTUM_MIN * limit:g}): a finer grid moves no input by more than the engines' "
                    "own precision, and one near 1e-320 overflows the rounding")
        if not self.ds_quantum <= self.ds_max:
            raise ParameterError(f"parameter ds_quantum={self.ds_quantum!r} breaks the rule "
                                 f"ds_quantum <= ds_max={self.ds_max!r} (a coarser grid leaves no input)")
        if not self.tau_quantum <= self.tau_max:
            raise ParameterError(f"parameter tau_quantum={self.tau_quantum!r} breaks the rule "
                                 f"tau_quantum <= tau_max={self.tau_max!r} (a coarser grid leaves no input)")
        if not self.h < self.L_L:
            raise ParameterError(
                f"parameter h={self.h!r} breaks the rule h < L_L={self.L_L!r} "
                "(the leg CG lies on the rigid leg)")
        if not self.L_to < self.L_0:
            raise ParameterError(
                f"L_to={self.L_to!r} breaks the rule L_to < L_0={self.L_0!r} "
                "(the spring is pre-compressed at the stop)")
        if not self.m_r < self.m_b:
            raise ParameterError(
                f"parameter m_r={self.m_r!r} breaks the rule m_r < m_b={self.m_b!r} "
                "(the rotor is part of the body)")
        if not self.ds_max < self.L_to - self.h:
            raise ParameterError(
                f"parameter ds_max={self.ds_max!r} breaks the rule ds_max < L_to - h")

    def _check_scale(self, f) -> None:
        """The field within RANGE_FACTOR of its default (see RANGE_FACTOR)."""
        v0 = f.default
        if f.name in NOT_SCALED or f.name == "torque_profile" or not v0 > 0 or \
                f.metadata["rule"] == _FRACTION[1]:
            return
        v = getattr(self, f.name)
        lo = 0.0 if f.metadata["check"](0.0) else v0 / RANGE_FACTOR
        hi = v0 * RANGE_FACTOR
        if not lo * (1 - 1e-12) <= v <= hi * (1 + 1e-12):    # the ends as printed are inside
            raise ParameterError(
                f"parameter {f.name}={v!r} breaks the rule {lo:g} <= {f.name} <= {hi:g} {f.metadata['unit']} "
                f"(within a factor {RANGE_FACTOR:g} of the thesis's {v0:g}: beyond it no stride's "
                f"physics survives in double precision)")

    # --- derived lengths (Table 2.2) ---------------------------------------------
    @property
    def S_0(self) -> float:
        """Free length of the spring, m."""
        return self.L_UB + self.L_LB + self.delta

    @property
    def L_0(self) -> float:
        """Leg length l at which the spring force is zero, m."""
        return self.L_LB + self.delta + self.L_L

    @property
    def L_to(self) -> float:
        """Leg length l at the mechanical stop (take-off), m."""
        return self.L_LB + self.L_L

    @property
    def M(self) -> float:
        """The hopper's whole mass m_b + m_l, kg."""
        return self.m_b + self.m_l

    def capped(self, fraction: float | None = None) -> "Params":
        """This hopper on the capped schedule: flight phase 2 lasts min(T_a, fraction * T_est)
        (default CAP_FRACTION), so that a hop too short for the thesis's fixed T_a (Delta s
        <= 0.02 m, or a passive hop in place) lands after its retraction.  The thesis's schedule
        (the default, T_a_max_fraction = inf) keeps phase 2 at T_a on every hop."""
        return self.replace(T_a_max_fraction=CAP_FRACTION if fraction is None else fraction)

    def replace(self, **changes: Any) -> "Params":
        """A copy with some fields changed, checked as a new `Params` is.

        Parameters
        ----------
        **changes
            Field names and their new values (``K_s=2500.0``).

        Returns
        -------
        Params

        Raises
        ------
        ParameterError
            For a name that is not a field, or a value that breaks a field's rule.
        """
        unknown = sorted(set(changes) - set(field_names()))
        if unknown:
            raise ParameterError(
                f"unknown parameter {unknown[0]!r}; known: {', '.join(field_names())}")
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict[str, Any]:
        """Every field by name, as a plain dict (``Params(**p.as_dict()) == p``)."""
        return dataclasses.asdict(self)

    def check_ds(self, ds: float) -> float:
        """Validate a spring retraction Delta s (m) against the spring cavity."""
        if not (is_number(ds) and math.isfinite(ds)):
            raise ParameterError(f"Delta s={ds!r}: must be a finite number of metres")
        if not 0.0 <= ds <= self.ds_max:
            raise ParameterError(
                f"Delta s={ds!r} m is outside [0, {self.ds_max}] m (the spring cavity)")
        return float(ds)


def overrides(p: Params) -> tuple:
    """The (name, value) pairs of the fields `p` changes from the thesis's hopper, sorted by
    name: how the stores and the tools' settings name a hopper."""
    default = Params()
    return tuple(sorted((k, v) for k, v in p.as_dict().items() if v != getattr(default, k)))


def overrides_text(changes) -> str:
    """The fields a hopper changes from the thesis's, as text ("K_s = 2500, mu = 0.8"; ""
    for the thesis's own): a `Params`, or (name, value) pairs."""
    if isinstance(changes, Params):
        changes = overrides(changes)
    return ", ".join(f"{k} = {_exact(v)}" if isinstance(v, float) else f"{k} = {v}" for k, v in changes)


def _exact(v: float) -> str:
    """A float as few digits as name it exactly: 2500, 3.3, 2000.0000000000002 (a value
    that differs from the thesis's in its 14th digit must not read as the thesis's)."""
    short = f"{v:g}"
    return short if float(short) == v else repr(v)


def hopper_note(changes) -> str:
    """ "hopper: K_s = 2500, not the thesis's" for a hopper that is not the thesis's ("" for
    the thesis's own): the line a tool's output carries with its results."""
    changed = overrides_text(changes)
    return f"hopper: {changed}, not the thesis's" if changed else ""


def field_names() -> list[str]:
    return [f.name for f in dataclasses.fields(Params)]


def describe() -> list[dict[str, str]]:
    """Each field's name, default, unit, rule and doc (for READMEs and --help)."""
    return [dict(name=f.name, default=repr(f.default), unit=f.metadata["unit"],
                 rule=f.metadata["rule"], doc=f.metadata["doc"])
            for f in dataclasses.fields(Params)]


def check_params(value, what: str = "params", optional: bool = True) -> None:
    """The one check of a hopper argument: a `Params` (or None, where `optional`); else
    ParameterError naming the argument."""
    if isinstance(value, Params) or (optional and value is None):
        return
    raise ParameterError(f"{what}={value!r}: must be a Params (slom_mj.Params(...), or parse_set)")


def parse_set(assignments: list[str] | None, base: Params | None = None) -> Params:
    """Apply `NAME=VALUE` strings (the CLIs' --set) to `base`; each name at most once."""
    check_params(base, "base")
    params = base or Params()
    changes: dict[str, Any] = {}
    names = field_names()
    if isinstance(assignments, str):
        raise ParameterError(f"assignments {assignments!r}: expected a list of 'NAME=VALUE' strings, "
                             "not one string")
    for item in assignments or []:
        if not isinstance(item, str):
            raise ParameterError(f"--set {item!r}: expected a 'NAME=VALUE' string")
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep:
            raise ParameterError(f"--set {item!r}: expected NAME=VALUE")
        if name not in names:
            raise ParameterError(f"--set {item!r}: unknown parameter {name!r}; known: {', '.join(names)}")
        if name in changes:
            raise ParameterError(f"--set {item!r}: {name} is set twice; give each parameter once")
        if name == "torque_profile":
            changes[name] = text.strip()
        else:
            try:
                changes[name] = float(text)
            except ValueError:
                raise ParameterError(f"--set {item!r}: {text!r} is not a number") from None
    return params.replace(**changes)
