"""The stride schedule of section 2.4.2, in one place, for both engines.

Take-off impact; flight phase 1 with the leg at L_to for `phase1_fraction * T_est`
(T_est = 2 vy_b+ / g, vy_b+ the body's vertical velocity just after take-off); flight
phase 2, the quintic retraction (2.6)-(2.8) from L_to to L_to - Delta s with zero velocity
and acceleration at both ends, the rotor torque profile applied over the same interval,
lasting T_a = 0.26 s on every hop (section 4.2.1: the actuation time is "fixed during each
hop"; it also reproduces (2.20) best; the thesis gives no number for phase 1); flight phase 3
with the leg latched at L_d = L_to - Delta s until the foot lands; landing impact (latch
released); stance until l = L_to from below: the next standard position.

Where the thesis leaves a case open, the next landing coming before the retraction and the
torque end, this project reads the schedule as fixed: such a hop fails, as
"foot_hit_ground" (the foot back on the take-off ground during phase 2) or "step_too_high"
(the foot below a raised landing ground when phase 2 ends: it would have landed during the
retraction).  The other reading, phase 2 shortened to fit the flight, is the capped schedule
(`Params.capped()`: phase 2 lasts min(T_a, 0.7 T_est)); it is what the two shortest hops of
Table 2.3 and 2.7 (Delta s = 0.01 and 0.02 m, `CAPPED_ROWS`) need, whose flights are shorter
than phase 1 + T_a.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .params import Params
from .errors import InputError

# The longest flight and stance any engine integrates, s.  The nominal hop's flight lasts
# about 0.5 s and its stance 0.1 s; a flight whose estimate T_est exceeds FLIGHT_T_MAX
# (a take-off speed above 49 m/s) is refused before it is integrated, as the integrator
# would make no progress, and a stance still going at STANCE_T_MAX never ends.
FLIGHT_T_MAX = 10.0
STANCE_T_MAX = 5.0


@dataclass(frozen=True)
class FlightTimes:
    T_est: float   # estimated flight time 2 vy_b+ / g, s
    T1: float      # flight phase 1 duration, s
    T2: float      # flight phase 2 (actuation) duration, s


def long_flight(ft: FlightTimes) -> str:
    """Why a flight is not integrated ("" when it is): its estimate exceeds FLIGHT_T_MAX."""
    if ft.T_est <= FLIGHT_T_MAX:
        return ""
    return f"the flight would last {ft.T_est:.3g} s, beyond the {FLIGHT_T_MAX:g} s integrated"


# Table 2.3's rows whose hop is too short for phase 1 + T_a: on the thesis's schedule the foot is
# back on the ground 0.113 s (0.01 m) and 0.2 s (0.02 m) into a 0.26 s phase 2.  Every other row
# has its fixed point on the thesis's schedule (0.03 m lands 16 ms after phase 2 ends).
CAPPED_ROWS = (0.01, 0.02)


def row_params(ds: float, base: Params | None = None) -> Params:
    """The hopper a Table 2.3 / 2.7 row is computed on: `base` (default ``Params()``), on the
    capped schedule for the rows of `CAPPED_ROWS` (where its own schedule has no cap)."""
    p = Params() if base is None else base
    if any(abs(ds - r) < 1e-12 for r in CAPPED_ROWS) and p.T_a_max_fraction == float("inf"):
        return p.capped()
    return p


def flight_times(p: Params, vy_body_after_takeoff: float) -> FlightTimes:
    T_est = 2.0 * vy_body_after_takeoff / p.g
    return FlightTimes(T_est, p.phase1_fraction * T_est, min(p.T_a, p.T_a_max_fraction * T_est))


def quintic(L_start: float, ds: float, T: float, t: float) -> tuple[float, float, float]:
    """(l, l', l'') of the retraction from L_start by ds over [0, T] at time t in [0, T].

    l = L_start - ds (10 s^3 - 15 s^4 + 6 s^5), s = t / T: the quintic of (2.6) that meets
    the six boundary conditions of section 2.2.3."""
    s = np.clip(t / T, 0.0, 1.0) if isinstance(t, np.ndarray) else min(max(t / T, 0.0), 1.0)
    s2 = s * s
    return (L_start - ds * s2 * s * (10 - 15 * s + 6 * s2),
            -ds * 30 * s2 * (1 - s) ** 2 / T,
            -ds * 60 * s * (1 - s) * (1 - 2 * s) / (T * T))


# Torque profiles over phase 2, s = t / T_a in [0, 1], amplitude tau (N m).  The thesis
# gives no formulas for the quadratic and square profiles; these choices are documented in
# the README: quadratic 4 s (1 - s) (mean 2/3 tau, zero at both ends), square +tau then
# -tau (zero mean), triangle 0 -> +tau at s = 1/4 -> -tau at 3/4 -> 0 (zero mean).
def torque_shape(profile: str, s: float) -> float:
    if profile == "step":
        return 1.0
    if profile == "quadratic":
        return 4.0 * s * (1.0 - s)
    if profile == "square":
        return 1.0 if s < 0.5 else -1.0
    if profile == "triangle":
        if s < 0.25:
            return 4.0 * s
        if s < 0.75:
            return 2.0 - 4.0 * s
        return 4.0 * s - 4.0
    raise InputError(f"unknown torque profile {profile!r}")


def torque_shape_integral(profile: str, s):
    """Integral of torque_shape from 0 to s (in units of s); s a float or an array, one
    arithmetic for both (element by element)."""
    x = np.clip(np.asarray(s, dtype=float), 0.0, 1.0)
    if profile == "step":
        out = x
    elif profile == "quadratic":
        out = 2.0 * x * x - 4.0 * (x * x * x) / 3.0
    elif profile == "square":
        out = np.where(x < 0.5, x, 1.0 - x)
    elif profile == "triangle":
        out = np.where(x < 0.25, 2.0 * x * x,
                       np.where(x < 0.75, 2.0 * x - 2.0 * x * x - 0.25, 2.0 * x * x - 4.0 * x + 2.0))
    else:
        raise InputError(f"unknown torque profile {profile!r}")
    return out if isinstance(s, np.ndarray) else float(out)


def torque_breakpoints(profile: str) -> tuple[float, ...]:
    """Where the profile has a kink or jump (integration restarts there)."""
    return {"square": (0.5,), "triangle": (0.25, 0.75)}.get(profile, ())


def rotor_speed(p: Params, w_r0: float, tau: float, T2: float, t):
    """Absolute rotor speed during phase 2 from I_r w_r' = -tau (4.2); t a float or an array."""
    return w_r0 - tau * T2 * torque_shape_integral(p.torque_profile, t / T2) / p.I_r


def rotor_speed_peak(p: Params, w_r0: float, tau: float, T2: float) -> float:
    """Largest |w_r| (absolute, rad/s) over phase 2, sampled at 101 points."""
    if tau == 0.0:
        return abs(w_r0)     # every sample is w_r0 - 0
    return float(np.max(np.abs(rotor_speed(p, w_r0, tau, T2, np.arange(101) * T2 / 100.0))))
