"""The closed-loop runner of section 3.1.1.

Each hop the controller sees the standard-position state (or its measurement), returns the
input; the input is clipped to the actuator limits (0 <= Delta s <= ds_max, |tau| <= tau_max)
and every clip is recorded; the engine runs the stride over the terrain.  A run ends:
* "converged": max |x(k) - xbar| < tol (3.6, tol = 1e-4) at a hop after the disturbance;
  for a controller that chatters by design (Gao's reaching law) the criterion is
  |x(k) - xbar| < 5e-3 in theta, ldot, thetadot (and 5e-2 rad/s in w_r) held for 10
  consecutive hops;
* "fell": a stride failed, or the simulation broke (the reason and the hop are kept);
* "max_hops": neither within max_hops.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .analysis import ReturnMap
from .stride import SimulationError, State, failure
from .terrain import FLAT, Terrain

CONVERGENCE_TOL = 1e-4
CHATTER_BAND = np.array([5e-3, 5e-3, 5e-3, 5e-2])   # theta, ldot, thetadot; w_r (rad/s)
CHATTER_HOLD = 10


@dataclass
class ClosedLoopResult:
    """History of a closed-loop run.

    status: "converged", "fell" or "max_hops"; reason: why it fell; hops: strides run;
    converged_at: hop index k of convergence (or None); x: (hops+1, n) states at the
    standard positions; u: (hops, m) inputs applied; u_cmd: (hops, m) inputs asked;
    clipped: (hops, m) bool; estimate: (hops+1, n) observer estimates (absolute) or None;
    s: (hops,) sliding variable or None; energy: (hops, 4) take-off before/after, landing
    before/after (J); w_r_peak: (hops,) rotor speed peaks (rad/s); ground: (hops,) landing
    heights (m); x_foot: (hops+1,) foot positions (m)."""

    status: str
    reason: str
    hops: int
    converged_at: int | None
    x: np.ndarray
    u: np.ndarray
    u_cmd: np.ndarray
    clipped: np.ndarray
    estimate: np.ndarray | None
    s: np.ndarray | None
    energy: np.ndarray
    w_r_peak: np.ndarray
    ground: np.ndarray
    x_foot: np.ndarray
    fail_hop: int | None = None
    extra: dict = field(default_factory=dict)

    @property
    def converged(self) -> bool:
        return self.status == "converged"


def clip_inputs(rmap: ReturnMap, u) -> tuple[np.ndarray, np.ndarray]:
    p = rmap.engine.params
    lo = np.array([0.0 if n == "ds" else -p.tau_max for n in rmap.inputs])
    hi = np.array([p.ds_max if n == "ds" else p.tau_max for n in rmap.inputs])
    u = np.asarray(u, dtype=float)
    uc = np.clip(u, lo, hi)
    return uc, uc != u


def run(rmap: ReturnMap, controller, x_bar, terrain: Terrain = FLAT, x0=None,
        max_hops: int = 200, tol: float = CONVERGENCE_TOL, trajectory: bool = False
        ) -> ClosedLoopResult:
    """Run `controller` on the plant `rmap` from x0 (default: the fixed point x_bar)."""
    x_bar = np.asarray(x_bar, dtype=float)
    x = x_bar.copy() if x0 is None else np.asarray(x0, dtype=float)
    if x.shape != x_bar.shape:
        raise ValueError(f"initial state of length {x.size}: the plant's state has {x_bar.size}")
    controller.reset(x)
    state = State.from_vector(x)
    xs, us, ucs, clips, est, ss, en, wp, gr, xf = [x.copy()], [], [], [], [], [], [], [], [], [state.x_foot]
    est.append(controller.estimate())
    status, reason, conv, fail_hop = "max_hops", "", None, None
    chat = getattr(controller, "chatters", False)
    n_reg = min(x_bar.size, getattr(getattr(controller, "design", None), "n", x_bar.size))
    first_check = terrain.last_disturbed_hop + 1
    held = 0
    trajs = []
    for k in range(max_hops):
        u_cmd = np.atleast_1d(controller(x, k))
        u, clipped = clip_inputs(rmap, u_cmd)
        controller.applied(u)
        H = terrain.landing_height(k)
        try:
            res = rmap.engine.stride(state, rmap.make_inputs(u), landing_height=H, trajectory=trajectory)
        except SimulationError as exc:  # the simulation broke: the run ends, named
            res = failure("simulation_error", math.nan, str(exc))
        us.append(u)
        ucs.append(u_cmd)
        clips.append(clipped)
        ss.append(controller.sliding())
        en.append([res.energies.get(key, math.nan) for key in
                   ("takeoff_before", "takeoff_after", "landing_before", "landing_after")])
        wp.append(res.w_r_peak)
        gr.append(H)
        if trajectory:
            trajs.append(res.trajectory)
        if not res.ok:
            status, reason, fail_hop = "fell", f"{res.status}: {res.reason}", k
            break
        state = res.state
        x = rmap.vector(state)
        xs.append(x.copy())
        xf.append(state.x_foot)
        controller.observe(x)
        est.append(controller.estimate())
        # convergence on the states the controller regulates (a design without w_r leaves
        # the rotor speed free, chapter 5)
        dev = float(np.max(np.abs((x - x_bar)[:n_reg])))
        if k + 1 >= first_check:
            if not chat and dev < tol:
                status, conv = "converged", k + 1
                break
            if chat:
                within = np.all(np.abs((x - x_bar)[:n_reg]) < CHATTER_BAND[:n_reg])
                held = held + 1 if within else 0
                if held >= CHATTER_HOLD:
                    status, conv = "converged", k + 1
                    break
    n_hops = len(us)
    s = np.array([np.nan if v is None else v for v in ss]) if any(v is not None for v in ss) else None
    e = None if all(v is None for v in est) else np.array([np.full(x_bar.size, np.nan) if v is None else v for v in est])
    out = ClosedLoopResult(status=status, reason=reason, hops=n_hops, converged_at=conv,
                           x=np.array(xs), u=np.array(us).reshape(n_hops, -1),
                           u_cmd=np.array(ucs).reshape(n_hops, -1),
                           clipped=np.array(clips).reshape(n_hops, -1), estimate=e, s=s,
                           energy=np.array(en).reshape(n_hops, 4), w_r_peak=np.array(wp),
                           ground=np.array(gr), x_foot=np.array(xf), fail_hop=fail_hop)
    out.extra["w_r_limit_exceeded"] = int(np.sum(out.w_r_peak > rmap.engine.params.w_r_max))
    if trajectory:
        out.extra["trajectories"] = trajs
    return out
