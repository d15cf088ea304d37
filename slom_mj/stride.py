"""The engine seam: one stride from a standard-position state with given inputs over given
terrain.  Every engine (`reference.ReferenceEngine`, `mujoco_engine.MuJoCoEngine`,
`mujoco_engine.MuJoCoContactEngine`) returns a `StrideResult`; everything above them (return maps, fixed points, controllers, basins,
plots) is written once against this seam, through `analysis.ReturnMap.stride`.

Coordinates: q = [x_b, y_b, l, theta] (body CG, leg length, leg angle from the horizontal),
q' their rates; the Poincare state x = [theta, ldot, thetadot] (and w_r, chapter 4).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from . import lagrangian as lg
from .errors import InputError, check_flag, finite_vector, is_number
from .params import Params, ParameterError
from .trajectory import Trajectory

STATE_NAMES = ("theta", "ldot", "thetadot", "w_r")   # the return map's state, in order
INPUT_NAMES = ("ds", "tau")                          # its inputs, in order


class StateError(InputError):
    """A state or input is not admissible (non-finite, foot below ground, ...)."""


@dataclass(frozen=True)
class State:
    """A standard position (2.13): stance, l = L_to reached from below, just before take-off.

    Parameters
    ----------
    theta : float
        The leg's angle from the horizontal, rad (0 < theta < pi).
    ldot : float
        The leg's extension rate, m/s.
    thetadot : float
        The leg's angular rate, rad/s.
    w_r : float
        The rotor's absolute speed, rad/s (chapter 4; default 0).
    x_foot, y_ground : float
        Where the foot stands, m (default the origin).
    foot_vx : float
        The foot's horizontal speed, m/s (default 0: it sticks).  A foot that slides with a
        finite friction (Params.mu) may still slide at the take-off; its speed is part of
        the standard position, and the next stride starts from it.

    Notes
    -----
    ``(theta, ldot, thetadot)`` is the Poincare state x of (2.12); ``State.from_vector(x)``
    makes one from a vector of 3 (or 4, with w_r) numbers.
    """

    theta: float
    ldot: float
    thetadot: float
    w_r: float = 0.0
    x_foot: float = 0.0
    y_ground: float = 0.0
    foot_vx: float = 0.0

    def __post_init__(self) -> None:
        for name in ("theta", "ldot", "thetadot", "w_r", "x_foot", "y_ground", "foot_vx"):
            v = getattr(self, name)
            if not is_number(v) or not math.isfinite(v):
                raise StateError(f"state {name}={v!r}: must be a finite number")
        if not 0.0 < self.theta < math.pi:
            raise StateError(f"state theta={self.theta!r} rad: the leg must point up, 0 < theta < pi")

    @property
    def x(self) -> np.ndarray:
        """The return map's state vector [theta, ldot, thetadot] (rad, m/s, rad/s)."""
        return np.array([self.theta, self.ldot, self.thetadot])

    @classmethod
    def from_vector(cls, x, **extra) -> "State":
        """The state of a return map's vector.

        Parameters
        ----------
        x : array_like
            ``[theta, ldot, thetadot]`` (rad, m/s, rad/s), or with ``w_r`` (rad/s) fourth.
        **extra
            The other fields (``w_r``, ``x_foot``, ``y_ground``, ``foot_vx``).

        Returns
        -------
        State

        Raises
        ------
        StateError
            For a vector that is not 3 or 4 numbers, or ``w_r`` given twice.
        """
        try:
            if x is None:
                raise TypeError
            x = np.asarray(x, dtype=float).ravel()
        except (TypeError, ValueError):
            raise StateError(f"state vector {x!r}: expected 3 or 4 numbers") from None
        if x.size not in (3, 4):
            raise StateError(f"state vector of length {x.size}: expected 3 or 4 (with w_r)")
        if x.size == 4:
            if "w_r" in extra:
                raise StateError(f"state vector of length 4 and w_r={extra['w_r']!r}: the vector's fourth entry "
                                 "is w_r; give it once")
            extra = {**extra, "w_r": float(x[3])}
        return cls(float(x[0]), float(x[1]), float(x[2]), **extra)


@dataclass(frozen=True)
class Inputs:
    """Per-stride inputs.

    Parameters
    ----------
    ds : float
        The spring retraction Delta s of flight phase 2, m (0 to ``Params.ds_max``).
    tau : float
        The rotor torque's amplitude over flight phase 2, N m (``|tau| <= Params.tau_max``;
        its profile is ``Params.torque_profile``).
    """

    ds: float
    tau: float = 0.0

    def __post_init__(self) -> None:
        for name, unit in (("ds", "m"), ("tau", "N m")):
            v = getattr(self, name)
            if not is_number(v) or not math.isfinite(v):
                raise StateError(f"input {name}={v!r}: must be a finite number of {unit}")

    def check(self, p: Params) -> "Inputs":
        """These inputs, checked against the hopper `p`: Delta s within its spring cavity and
        the torque a finite number (an engine clips it to tau_max).  Raises ParameterError."""
        p.check_ds(self.ds)
        if not (is_number(self.tau) and math.isfinite(self.tau)):
            raise ParameterError(f"tau={self.tau!r}: must be a finite number of N m")
        if abs(self.tau) > p.tau_max * (1 + 1e-12):
            raise ParameterError(f"tau={self.tau!r} N m is outside [-{p.tau_max}, {p.tau_max}] N m")
        return self


# Bands of the linearization for the rotor speed and the torque, on every engine (not in the
# thesis; the map is linear in both).  Table 2.4 gives those of the state and of Delta s.
ROTOR_BAND_W = 1e-2
ROTOR_BAND_TAU = 1e-2

# Outcomes of a stride.  "ok" reaches the next standard position; the others are results,
# not exceptions: the hopper fell (or could not go on), with the reason and the time.
OK = "ok"
FAILURES = {
    "no_flight": "the body has no upward velocity after take-off",
    "takeoff_into_ground": "the foot would move into the ground after the take-off impact",
    "foot_hit_ground": "the foot came back to the take-off ground in flight phase 1 or 2, before "
                       "the retraction and the torque ended (a hop shorter than phase 1 + T_a)",
    "step_too_high": "the foot is below the landing ground when the retraction ends (it would "
                     "have landed during the retraction, or the step is above its reach)",
    "no_landing": "the foot did not land",
    "foot_lifted": "the foot would have to pull on the ground in stance (R_y < 0)",
    "fell": "the hopper fell over (theta left (0, pi))",
    "stance_timeout": "stance never ended (l did not reach L_to)",
    "landing_bounce": "the landing impulse would pull the foot",
    "simulation_error": "the simulation broke (a MuJoCo warning or a non-finite state)",
    "no_progress": "the integrator made no progress",
}


@dataclass(frozen=True)
class StrideResult:
    """What one stride did.

    status: "ok" or a key of FAILURES; reason: words; state: the next standard position
    (None on failure); t_end: time of the end or of the failure, s from the take-off;
    phase_times: durations (s) of flight1, flight2, flight3, stance; energies (J): total
    mechanical energy before/after the take-off and the landing impacts; touchdown: (x, y)
    of the foot at landing; w_r_peak: largest ``|w_r|`` (absolute, rad/s) over the stride;
    friction_ratio: the friction the stride used: the largest of the landing impulse's
    ``|P_x / P_y|`` and the stance force's ``|R_x / R_y|`` (each part its own field:
    landing_impulse_ratio, stance_friction_ratio; with mu = inf, what the no-slip foot
    needs; with a finite mu at most mu, which a sliding foot uses); on "mujoco-contact" the
    largest ``|tangential / normal|`` force of MuJoCo's foot contact over the landing impact
    (its impulse) and the stance; foot_height_end_phase2: foot height above the landing
    ground when the latch engages.

    The foot's friction (`friction.py`; 0 and nan with mu = inf, where it never slides):
    slip, the foot's horizontal travel from touchdown to take-off (m, signed; the next
    state's x_foot includes it).  The rigid engines' stick-slip foot also reports slip_time,
    when it first slid (s from the take-off; nan if it never did); slide_time, how long it
    slid in all (s); friction_work, the work friction did on it (J, <= 0 to rounding: the
    stance's mechanical energy falls by that much); and the next state's foot_vx, the speed
    it still slides with at the take-off.  On mujoco-contact these stay nan and 0, and its
    next state starts with the foot at rest: its foot's speed at the take-off is mostly the
    contact's creep (0.2 mm/s with mu = inf), and a real slide there is dropped (0.26 m/s
    at mu = 0.01, under 0.2 mm/s from mu = 0.2 up).

    What only a compliant contact has (0 on the rigid engines): penetration, the deepest the
    foot went into the ground in the landing and stance (m); impact_steps, the steps from
    touchdown until the foot's vertical speed fell below 1 % of its touchdown speed (the
    landing impact's duration); constraint_rows, per phase, the most constraint rows MuJoCo
    had active in one step (its stop, contact, latch), where the phase was stepped singly.

    Where the stride reached them (None or nan otherwise): landing_state, the Lagrangian
    (q, q') just before the landing impact (what an impact law is checked on); touchdown_time,
    s from the take-off; stance_end, (l, theta, ...) where a stance ended without a take-off
    (a natural take-off's leg length is its first entry).

    The compliant stance's own (0 on the rigid engines): stance_hop_peak, the highest the
    foot rose above its touchdown height from the touchdown to the take-off (m: the sliding
    contact's micro-hops, up to about 3 mm after a hard sliding landing); stance_air_time,
    the stance's time without foot contact in all (s), and stance_air_longest, its longest
    stretch, all counted at every step.  A foot off the ground for more than 25 ms in one
    stretch has left it for real ("foot_lifted": `mujoco_engine.landing.LIFT_TIME` says how
    that was measured).

    Frozen: an engine builds it whole (`dataclasses.replace` for a changed copy)."""

    status: str
    reason: str = ""
    state: State | None = None
    t_end: float = float("nan")
    phase_times: dict = field(default_factory=dict)
    energies: dict = field(default_factory=dict)
    touchdown: tuple = (float("nan"), float("nan"))
    w_r_peak: float = 0.0
    friction_ratio: float = float("nan")
    foot_height_end_phase2: float = float("nan")
    slip: float = 0.0
    penetration: float = 0.0
    impact_steps: int = 0
    constraint_rows: dict = field(default_factory=dict)
    trajectory: Trajectory | None = None
    landing_state: tuple | None = None
    touchdown_time: float = float("nan")
    stance_end: np.ndarray | None = None
    landing_impulse_ratio: float = float("nan")
    stance_friction_ratio: float = float("nan")
    slip_time: float = float("nan")
    stance_hop_peak: float = 0.0
    stance_air_time: float = 0.0
    stance_air_longest: float = 0.0
    slide_time: float = 0.0
    friction_work: float = 0.0

    @property
    def ok(self) -> bool:
        """Whether the stride completed (``status == "ok"``): its `state` is the next
        standard position."""
        return self.status == OK

    def __repr__(self) -> str:
        # short: the full record (trajectory, energies, the landing facts) is in the attributes
        what = f"state={self.state!r}" if self.ok else f"reason={self.reason!r}"
        traj = f", trajectory={self.trajectory.t.size} samples" if self.trajectory is not None else ""
        return f"StrideResult(status={self.status!r}, {what}, t_end={self.t_end:.4g} s{traj})"


class SimulationError(RuntimeError):
    """An engine could not simulate the stride at all (a MuJoCo warning, a non-finite
    state): not a fall of the hopper, a failure of the simulation, named in the message."""


class StrideFailed(RuntimeError):
    """Raised by helpers that need a completed stride (return maps), carrying the result."""

    def __init__(self, result: StrideResult):
        super().__init__(f"stride failed: {result.status} ({result.reason}) at t={result.t_end:.4f} s")
        self.result = result


class Engine(Protocol):
    """What every engine answers, and what the code above it may read.

    name: "reference", "reference-scipy", "mujoco" or "mujoco-contact"; params: the `Params` it simulates;
    input_band: the default central-difference band for (Delta s, tau) of `linearize`;
    taylor_band_scale: how much wider than the reference's the Taylor model's band must be
    (the second and third differences of a map with a step jitter need a wider one);
    min_band: the narrowest (state, input) band the engine's accuracy supports."""

    name: str
    params: Params
    input_band: tuple[float, float]
    taylor_band_scale: float
    min_band: tuple[float, float]

    def stride(self, state: State, inputs: Inputs, landing_height: float = 0.0,
               trajectory: bool = False) -> StrideResult:
        """One stride from `state` with `inputs`, landing on ground `landing_height` (m) above
        the take-off ground (the engine seam; every engine's stride does this).

        Parameters
        ----------
        state : State
            The standard position the stride starts from.
        inputs : Inputs
            Delta s (m) and the wheel torque tau (N m) of flight phase 2.
        landing_height : float
            The landing ground's height relative to the take-off ground, m.
        trajectory : bool
            Record the whole stride (`StrideResult.trajectory`).

        Returns
        -------
        StrideResult
            ``status`` "ok" with the next standard position, or the way the hopper fell.

        Raises
        ------
        StateError, ParameterError
            For a state or inputs that are not admissible.
        SimulationError
            Where the simulation itself failed (not a fall: a fall is a result).
        """
        ...

    def drop(self, q, qd, landing_height: float = 0.0, trajectory: bool = False) -> StrideResult:
        """Flight from (q, q') with the leg latched at l = q[2], then landing and stance."""
        ...


# The largest |value| a state a stride starts from may hold.  The nominal gait has ldot about
# 2.9 m/s, thetadot about 0.15 rad/s and a rotor within Params.w_r_max (113 rad/s); these
# bounds are orders of magnitude beyond anything a stride reaches from it, and far below
# where the equations overflow (a state of 1e300 once hung the integrators).  A stride may
# end beyond them; it may not start there.
SPEED_MAX, RATE_MAX, ROTOR_MAX = 100.0, 1000.0, 1e5      # m/s, rad/s, rad/s
DISTANCE_MAX, HEIGHT_MAX = 1e6, 1e3                       # m (along the ground, vertical)
STATE_BOUNDS = {"ldot": (SPEED_MAX, "m/s"), "thetadot": (RATE_MAX, "rad/s"), "w_r": (ROTOR_MAX, "rad/s"),
                "x_foot": (DISTANCE_MAX, "m"), "y_ground": (HEIGHT_MAX, "m"), "foot_vx": (SPEED_MAX, "m/s")}


def _bounded(name: str, v: float, bound: float, unit: str, what: str = "state") -> None:
    if abs(v) > bound:
        raise StateError(f"{what} {name}={v!r} {unit}: |{name}| must be at most {bound:g} {unit} "
                         "(far beyond any hop of this hopper: no engine integrates it)")


def check_stride(p: Params, state: "State", inputs: "Inputs", landing_height: float,
                 trajectory: bool = False) -> None:
    """The arguments every engine's stride checks first."""
    check_flag(trajectory, "stride trajectory")
    if not isinstance(state, State):
        raise StateError(f"state={state!r}: must be a State (State.from_vector(x) makes one from a vector)")
    if not isinstance(inputs, Inputs):
        raise StateError(f"inputs={inputs!r}: must be an Inputs (Inputs(ds=..., tau=...))")
    for name, (bound, unit) in STATE_BOUNDS.items():
        _bounded(name, getattr(state, name), bound, unit)
    inputs.check(p)
    if not (is_number(landing_height) and math.isfinite(landing_height)):
        raise StateError(f"landing_height={landing_height!r}: must be a finite number of metres")
    _bounded("landing_height", landing_height, HEIGHT_MAX, "m", "stride")


def check_drop(p: Params, q, qd, ground: float, trajectory: bool = False) -> None:
    """A flight state for `drop`: finite, leg length within the latch range, foot above ground."""
    check_flag(trajectory, "drop trajectory")
    try:
        q = finite_vector(q, "flight state q", 4)
        qd = finite_vector(qd, "flight state qd", 4)
    except InputError as exc:
        raise StateError(f"{exc}: expected 4 finite numbers each (x_b, y_b, l, theta and their rates)") from None
    if not (is_number(ground) and math.isfinite(ground)):
        raise StateError(f"landing_height={ground!r}: must be a finite number of metres")
    _bounded("landing_height", ground, HEIGHT_MAX, "m", "drop")
    for name, v, bound, unit in zip(("x_b", "y_b"), q[:2], (DISTANCE_MAX, HEIGHT_MAX), ("m", "m")):
        _bounded(name, float(v), bound, unit, "flight state")
    for name, v, bound, unit in zip(("x_b'", "y_b'", "l'", "theta'"), qd, (SPEED_MAX,) * 3 + (RATE_MAX,),
                                    ("m/s",) * 3 + ("rad/s",)):
        _bounded(name, float(v), bound, unit, "flight state")
    if not p.L_to - p.ds_max <= q[2] <= p.L_to:
        raise StateError(f"leg length l={float(q[2]):g} m is outside [L_to - ds_max, L_to] = "
                         f"[{p.L_to - p.ds_max:g}, {p.L_to:g}] m of this hopper (L_to = L_LB + L_L)")
    y_foot = lg.foot_y(p, q[1], q[2], q[3])
    if y_foot < ground:
        raise StateError(f"foot at y={y_foot:.6g} m is below the ground at {ground:.6g} m")


def failure(status: str, t: float, detail: str = "", **kw) -> StrideResult:
    reason = FAILURES[status] + (f" ({detail})" if detail else "")
    return StrideResult(status=status, reason=reason, t_end=t, **kw)
