"""The hop-to-hop loops: the closed loop of section 3.1.1, and open-loop sequences.

Each hop the controller sees the standard-position state (or its measurement), returns the
input; the input is clipped to the actuator limits (0 <= Delta s <= ds_max, |tau| <= tau_max)
and every clip is recorded; the engine runs the stride over the terrain.  A run ends:
* "converged": max |x(k) - xbar| < tol (3.6, tol = 1e-4) at a hop after the disturbance;
  for a controller that chatters by design (Gao's reaching law) the criterion is
  |x(k) - xbar| < 5e-3 in theta, ldot, thetadot (and 5e-2 rad/s in w_r) held for 10
  consecutive hops, or within the controller's own `chatter_band` where that is wider (the
  scale of the state its quasi-sliding band admits: see `GaoDSMC`);
* "fell": a stride failed, or the simulation broke (the reason and the hop are kept);
* "max_hops": neither within max_hops.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .analysis import ReturnMap
from .errors import InputError, check_flag, finite_vector
from .signals import PERFECT, Sensor, clip_inputs
from .hops import ClosedLoopResult, Hop, chain  # noqa: F401  (the records of a run, here for callers)
from .stride import STATE_NAMES, SimulationError, State, StrideFailed, StrideResult, Trajectory, failure
from .terrain import FLAT, RoughTerrain, Terrain

CONVERGENCE_TOL = 1e-4
CHATTER_BAND = np.array([5e-3, 5e-3, 5e-3, 5e-2])   # theta, ldot, thetadot; w_r (rad/s)
CHATTER_HOLD = 10


MAX_HOPS_LIMIT = 100_000   # hops one run may ask for: its history is kept in memory


def check_run_arguments(max_hops, tol) -> None:
    """`run`'s numbers, by the rules the tools apply: max_hops a whole number in [1,
    MAX_HOPS_LIMIT], tol a finite positive number."""
    if isinstance(max_hops, bool) or not isinstance(max_hops, (int, np.integer)) or \
            not 1 <= max_hops <= MAX_HOPS_LIMIT:
        raise InputError(f"max_hops={max_hops!r}: must be a whole number of hops in [1, {MAX_HOPS_LIMIT}]")
    if isinstance(tol, bool) or not isinstance(tol, (int, float, np.floating)) or \
            not (math.isfinite(tol) and tol > 0):
        raise InputError(f"tol={tol!r}: must be a finite positive number (the convergence band 3.6)")


def _check_plant(rmap, terrain) -> None:
    if not isinstance(rmap, ReturnMap):
        raise InputError(f"rmap={rmap!r}: must be a ReturnMap (slom_mj.nominal_fixed_point gives one)")
    if not isinstance(terrain, (Terrain, RoughTerrain)):
        raise InputError(f"terrain={terrain!r}: must be a Terrain (e.g. Terrain('UAN', 0.03)) or a "
                         "RoughTerrain")


def _stride(rmap: ReturnMap, state, u, H: float, trajectory: bool) -> StrideResult:
    try:
        return rmap.stride(state, u, landing_height=H, trajectory=trajectory)
    except SimulationError as exc:  # the simulation broke: the run ends, named
        return failure("simulation_error", math.nan, str(exc))


def gain_feedback(rmap: ReturnMap, K, x_bar, tol: float = CONVERGENCE_TOL):
    """State feedback u = u_bar - K (x - x_bar) (3.3) with a gain matrix K of shape (m, n)
    (a vector of n for one input): u_bar the map's nominal inputs, the design the map's own
    linearization about (x_bar, u_bar) (so the controller's closed_loop_poles mean what they
    say).  x_bar must be the map's fixed point at u_bar within `tol` (a loop about another
    point settles elsewhere and never meets the convergence threshold): InputError if not."""
    from .linearization import linearize
    from .controllers.base import Design
    from .controllers.linear import StateFeedback
    try:
        gain = np.atleast_2d(np.asarray(K, dtype=float))
    except (TypeError, ValueError):
        raise InputError(f"controller={K!r}: a gain matrix must hold numbers") from None
    x_bar = finite_vector(x_bar, "x_bar", (3, 4))
    if gain.shape != (rmap.m, x_bar.size) or not np.all(np.isfinite(gain)):
        raise InputError(f"gain matrix of shape {gain.shape}: expected {(rmap.m, x_bar.size)} finite "
                         f"numbers (one row per input {list(rmap.inputs)}, one column per state)")
    u_bar = rmap.u_nominal
    try:
        residual = float(np.max(np.abs(rmap(x_bar, u_bar) - x_bar)))
    except StrideFailed as exc:
        raise InputError(f"x_bar={x_bar.tolist()}: not a fixed point of the map at u_bar={u_bar.tolist()} "
                         f"(the stride from it fails: {exc.result.status})") from None
    if not residual <= tol:
        raise InputError(f"x_bar={x_bar.tolist()}: not a fixed point of the map at u_bar={u_bar.tolist()}: "
                         f"max|P(x_bar, u_bar) - x_bar| = {residual:.3g} > {tol:g}, the run's convergence "
                         "threshold (slom_mj.fixed_point(rmap, u_bar) finds the fixed point)")
    lin = linearize(rmap, x_bar, u_bar)
    design = Design(lin.A, lin.B, x_bar, u_bar, rmap.inputs, source=f"{rmap.engine.name} engine")
    return StateFeedback(design, gain, name="gain")


def run(rmap: ReturnMap, controller, x_bar, terrain: Terrain | RoughTerrain = FLAT, x0=None,
        max_hops: int = 200, tol: float = CONVERGENCE_TOL, trajectory: bool = False,
        until_converged: bool = True, sensor: Sensor = PERFECT) -> ClosedLoopResult:
    """The hop-to-hop closed loop of section 3.1.1.

    Each hop the controller sees the state (or its measurement), its input is clipped to the
    actuators' limits (every clip recorded), and the plant strides over the terrain.

    Parameters
    ----------
    rmap : ReturnMap
        The plant.
    controller : Controller or array_like
        A controller (`build_controller`, or a subclass of `controllers.Controller`), or a
        gain matrix K of shape (inputs, states) for u = u_bar - K (x - x_bar) about the
        map's nominal inputs (`gain_feedback`).
    x_bar : array_like
        The fixed point to regulate to.
    terrain : Terrain or RoughTerrain
        The ground (default flat).
    x0 : array_like, optional
        The start (default x_bar).
    max_hops : int
        Hops at most (default 200).
    tol : float
        The convergence threshold of (3.6) on ``max|x(k) - x_bar|`` (default 1e-4).
    trajectory : bool
        Keep each stride's dense trajectory (for renders and ``result.trajectory()``).
    until_converged : bool
        Stop at convergence (default); False runs all max_hops unless it falls.
    sensor : Sensor
        Noise on what the controller measures, and a one-hop delay (default: perfect).

    Returns
    -------
    ClosedLoopResult
        ``status`` (``"converged"``, ``"fell"`` or ``"max_hops"``), ``reason``,
        ``converged_at``, ``fail_hop``; the states ``x``, inputs ``u`` and clips hop by
        hop; ``to_dataframe()``.  A fall is a result, not an exception.

    Raises
    ------
    InputError
        For a bad controller, terrain, state or setting.

    Examples
    --------
    >>> from slom_mj import Terrain, build_controller, nominal_fixed_point, run
    >>> rmap, fp = nominal_fixed_point("reference")
    >>> res = run(rmap, build_controller("lqr"), fp.x, Terrain("UAN", 0.03))
    >>> res.status, res.converged_at
    ('converged', 16)
    """
    check_run_arguments(max_hops, tol)
    check_flag(trajectory, "run trajectory")
    check_flag(until_converged, "run until_converged")
    _check_plant(rmap, terrain)
    if not isinstance(sensor, Sensor):
        raise InputError(f"sensor={sensor!r}: must be a Sensor (slom_mj.closed_loop.Sensor(noise=..., delay=...))")
    if any(sensor.noise[rmap.n:]):
        raise InputError(f"sensor noise {sensor.noise!r}: the plant's state has {rmap.n} entries "
                         f"({', '.join(STATE_NAMES[: rmap.n])}); noise on more would be dropped")
    if isinstance(controller, (np.ndarray, list, tuple)):
        controller = gain_feedback(rmap, controller, x_bar, tol)
    if not all(callable(getattr(controller, m, None)) for m in ("reset", "observe", "applied", "__call__")):
        raise InputError(f"controller={controller!r}: must be a controller (slom_mj.build_controller, "
                         "or a subclass of slom_mj.controllers.Controller) or a gain matrix K of "
                         "shape (inputs, states) for u = u_bar - K (x - x_bar)")
    x_bar = finite_vector(x_bar, "x_bar")
    x = x_bar.copy() if x0 is None else finite_vector(x0, "x0")
    if x.shape != x_bar.shape:
        raise InputError(f"initial state of length {x.size}: the plant's state has {x_bar.size}")
    design = getattr(controller, "design", None)
    if design is not None and tuple(design.inputs) != tuple(rmap.inputs):
        raise InputError(f"controller {getattr(controller, 'name', '')!r} drives {tuple(design.inputs)!r}; "
                         f"the plant's map has the inputs {tuple(rmap.inputs)!r} (make it with "
                         f"nominal_fixed_point(..., inputs={tuple(design.inputs)!r}))")
    rng = np.random.default_rng(sensor.seed)
    pending = None                      # the delayed input
    x_meas = sensor.measure(x, rng)     # what the controller sees (x itself without noise)
    controller.reset(x_meas)
    state = State.from_vector(x)
    out = ClosedLoopResult(status="max_hops", reason="", converged_at=None, fail_hop=None,
                           x0=x.copy(), estimate0=controller.estimate(), x_foot0=state.x_foot,
                           records=[], input_names=tuple(rmap.inputs))
    # convergence on the states the controller regulates (a design without w_r leaves the
    # rotor speed free, chapter 5)
    n_reg = min(x_bar.size, controller.regulated_states)
    first_check = terrain.last_disturbed_hop + 1
    held = 0
    band = np.maximum(CHATTER_BAND[:n_reg], controller.chatter_band)
    for k in range(max_hops):
        u_new = np.atleast_1d(controller(x_meas, k))
        if sensor.delay:
            u_cmd = np.atleast_1d(np.asarray(controller.u_bar, dtype=float)) if pending is None else pending
            pending = u_new
        else:
            u_cmd = u_new
        u, clipped = clip_inputs(rmap, u_cmd)
        controller.applied(u)
        H = terrain.landing_height(k)
        res = _stride(rmap, state, u, H, trajectory)
        hop = dict(k=k, u_cmd=u_cmd, u=u, clipped=clipped, ground=H, stride=res, s=controller.sliding())
        if not res.ok or res.state is None:
            out.records.append(Hop(**hop))
            out.status, out.reason, out.fail_hop = "fell", f"{res.status}: {res.reason}", k
            break
        state = res.state
        x = rmap.vector(state)
        x_meas = sensor.measure(x, rng)
        controller.observe(x_meas)
        out.records.append(Hop(**hop, x_next=x.copy(), estimate=controller.estimate()))
        dev = np.abs((x - x_bar)[:n_reg])
        if k + 1 >= first_check and out.converged_at is None:
            if controller.chatters:
                held = held + 1 if np.all(dev < band) else 0
                done = held >= CHATTER_HOLD
            else:
                done = float(np.max(dev)) < tol
            if done:
                out.status, out.converged_at = "converged", k + 1
                if until_converged:
                    break
    out.extra["w_r_limit_exceeded"] = int(np.sum(out.w_r_peak > rmap.engine.params.w_r_max))
    if trajectory:
        out.extra["trajectories"] = [h.stride.trajectory for h in out.records]
    return out


@dataclass
class OpenLoopResult:
    """Strides run with constant inputs: one StrideResult per hop (the last may have failed)
    and the landing heights."""

    strides: list[StrideResult]
    ground: list[float]

    @property
    def x_foot(self) -> list[float]:
        """The foot's x at each standard position, m (the start, 0, first)."""
        return [0.0] + [r.state.x_foot for r in self.strides if r.state is not None]

    def trajectory(self) -> Trajectory:
        """The whole sequence on one clock (needs trajectory=True): see `Trajectory`."""
        return chain(self.strides)


def open_loop(rmap: ReturnMap, x0, u, hops: int, terrain: Terrain = FLAT,
              trajectory: bool = True) -> OpenLoopResult:
    """Open-loop strides with the inputs held constant (Fig. 2.19's unstable gait).

    Parameters
    ----------
    rmap : ReturnMap
        The plant.
    x0 : State or array_like
        The start (a state vector stands on the origin).
    u : array_like
        The inputs, in the order of ``rmap.inputs``.
    hops : int
        Strides to run; it stops at the first that fails.
    terrain : Terrain or RoughTerrain
        The ground (default flat).
    trajectory : bool
        Keep each stride's trajectory (default True: for renders).

    Returns
    -------
    OpenLoopResult
        ``strides`` (each a `StrideResult`), ``ground``, ``x_foot``.
    """
    _check_plant(rmap, terrain)
    if isinstance(hops, bool) or not isinstance(hops, (int, np.integer)) or not 1 <= hops <= MAX_HOPS_LIMIT:
        raise InputError(f"hops={hops!r}: must be a whole number of hops in [1, {MAX_HOPS_LIMIT}]")
    state = x0 if isinstance(x0, State) else State.from_vector(x0)
    out = OpenLoopResult([], [])
    for k in range(hops):
        H = terrain.landing_height(k)
        res = rmap.stride(state, u, landing_height=H, trajectory=trajectory)
        out.strides.append(res)
        out.ground.append(H)
        if not res.ok or res.state is None:
            break
        state = res.state
    return out
