"""What a closed loop records: one `Hop` per stride, and the run's `ClosedLoopResult` (its
outcome, the states, inputs and clips hop by hop, rows and tables, the trajectory)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .errors import InputError
from .stride import STATE_NAMES, StrideResult, Trajectory

ENERGY_KEYS = ("takeoff_before", "takeoff_after", "landing_before", "landing_after")
HTML_ROWS = 20   # hops a notebook's table of a run shows (the first and the last half)


@dataclass(frozen=True)
class Hop:
    """One hop of a closed loop: the input asked (u_cmd) and applied (u), which entries were
    clipped, the landing height, the stride's result, the sliding variable the controller
    reported, and after the hop the state (None if the stride failed) and the estimate."""

    k: int
    u_cmd: np.ndarray
    u: np.ndarray
    clipped: np.ndarray
    ground: float
    stride: StrideResult
    s: object = None
    x_next: np.ndarray | None = None
    estimate: np.ndarray | None = None

    def __repr__(self) -> str:
        after = f", x_next={np.round(self.x_next, 6).tolist()}" if self.x_next is not None else ""
        clip = ", clipped" if np.any(self.clipped) else ""
        return (f"Hop(k={self.k}, u={np.round(self.u, 6).tolist()}{clip}, ground={self.ground:g} m, "
                f"stride={self.stride.status!r}{after})")


def chain(strides: list[StrideResult]) -> Trajectory:
    """The trajectories of consecutive strides on one clock (each stride's clock starts at 0)."""
    trajs = [r.trajectory for r in strides if r.trajectory is not None]
    if not trajs:
        raise InputError("no stride has a trajectory: run with trajectory=True")
    return Trajectory.chain(trajs, [tr.t[-1] for tr in trajs])[0]


@dataclass
class ClosedLoopResult:
    """History of a closed-loop run: one `Hop` per stride, and arrays derived from them.

    status: "converged", "fell" or "max_hops"; reason: why it fell; hops: strides run;
    converged_at: hop index k of convergence (or None); fail_hop: the hop that fell (or None);
    x: (hops+1, n) states at the standard positions (fewer after a fall); u: (hops, m)
    inputs applied; u_cmd: (hops, m) inputs asked; clipped: (hops, m) bool; estimate:
    (hops+1, n) observer estimates (absolute) or None; s: (hops,) sliding variable or None;
    energy: (hops, 4) take-off before/after, landing before/after (J); w_r_peak: (hops,)
    rotor speed peaks (rad/s); ground: (hops,) landing heights (m); x_foot: (hops+1,) foot
    positions (m); friction_ratio: (hops,) the friction each stride needed, friction_peak
    the run's largest; slip: (hops,) each stride's foot travel in stance (m, signed; 0 with
    mu = inf on the rigid engines), total_slip the sum of its magnitudes.  extra: w_r_limit_exceeded (strides over the rotor's speed limit) and,
    when run with trajectory=True, trajectories (one per stride)."""

    status: str
    reason: str
    converged_at: int | None
    fail_hop: int | None
    x0: np.ndarray
    estimate0: np.ndarray | None
    x_foot0: float
    records: list[Hop]
    extra: dict = field(default_factory=dict)
    input_names: tuple = ()      # the plant's inputs, in the order of u's columns

    @property
    def converged(self) -> bool:
        """Whether the run converged (``status == "converged"``)."""
        return self.status == "converged"

    def __repr__(self) -> str:
        # short (a run of 200 hops would print its every record): the records are in .records,
        # the table in rows() or to_dataframe()
        if self.status == "converged":
            outcome = f"converged at hop {self.converged_at}"
        elif self.status == "fell":
            outcome = f"fell at hop {self.fail_hop} ({self.reason})"
        else:
            outcome = f"neither converged nor fell in {self.hops} hops"
        clips = int(np.sum(np.any(self.clipped, axis=1))) if self.hops else 0
        return (f"ClosedLoopResult({outcome}; {self.hops} hops, inputs {list(self.input_names)}, "
                f"{clips} with an input clipped; x[-1]={np.round(self.x[-1], 6).tolist()})")

    def _repr_html_(self) -> str:
        """In a notebook: the outcome and the hop table (the first and last hops of a long run)."""
        import html
        rows = self.rows()
        keys = ["hop", "ground", *self.input_names, "status", *STATE_NAMES[: self.x0.size]]
        shown = rows if len(rows) <= HTML_ROWS else rows[: HTML_ROWS // 2] + [None] + rows[-HTML_ROWS // 2:]
        head = "".join(f"<th>{html.escape(k)}</th>" for k in keys)
        body = []
        for r in shown:
            if r is None:
                body.append(f"<tr><td colspan='{len(keys)}'>... {len(rows) - HTML_ROWS} hops ...</td></tr>")
                continue
            cells = (f"{r[k]:.6g}" if isinstance(r[k], float) else str(r[k]) for k in keys)
            body.append("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in cells) + "</tr>")
        return (f"<p>{html.escape(repr(self))}</p><table><thead><tr>{head}</tr></thead>"
                f"<tbody>{''.join(body)}</tbody></table>")

    @property
    def hops(self) -> int:
        """The hops the run took (its records)."""
        return len(self.records)

    def _stack(self, name: str) -> np.ndarray:
        return np.array([getattr(h, name) for h in self.records]).reshape(self.hops, -1)

    @property
    def x(self) -> np.ndarray:
        """(hops + 1, n) the states: x(0) = `x0`, then the state after each hop that completed."""
        return np.array([self.x0] + [h.x_next for h in self.records if h.x_next is not None])

    @property
    def u(self) -> np.ndarray:
        """(hops, m) the inputs applied each hop (after clipping to the actuators' limits)."""
        return self._stack("u")

    @property
    def u_cmd(self) -> np.ndarray:
        """(hops, m) the inputs the controller asked for each hop, before clipping."""
        return self._stack("u_cmd")

    @property
    def clipped(self) -> np.ndarray:
        """(hops, m) whether each hop's input was clipped, by input."""
        return self._stack("clipped")

    @property
    def estimate(self) -> np.ndarray | None:
        """(hops + 1, n) the observer's estimates, or None for a law without one."""
        est = [self.estimate0] + [h.estimate for h in self.records if h.x_next is not None]
        if all(v is None for v in est):
            return None
        return np.array([np.full(self.x0.size, np.nan) if v is None else v for v in est])

    @property
    def s(self) -> np.ndarray | None:
        """(hops + 1,) the sliding variable of a sliding-mode law, or None for another law."""
        ss = [h.s for h in self.records]
        if all(v is None for v in ss):
            return None
        return np.array([np.nan if v is None else v for v in ss])

    @property
    def energy(self) -> np.ndarray:
        """(hops, 4) each stride's total energy (J) before and after its take-off and its landing impacts."""
        return np.array([[h.stride.energies.get(key, math.nan) for key in ENERGY_KEYS]
                         for h in self.records]).reshape(self.hops, 4)

    @property
    def w_r_peak(self) -> np.ndarray:
        """(hops,) each stride's peak rotor speed (the largest magnitude of w_r) over flight phase 2, rad/s."""
        return np.array([h.stride.w_r_peak for h in self.records])

    @property
    def ground(self) -> np.ndarray:
        """(hops,) each hop's landing height, m."""
        return np.array([h.ground for h in self.records])

    @property
    def friction_ratio(self) -> np.ndarray:
        """(hops,) the friction each stride used (landing impulse or stance; with mu = inf,
        what the no-slip foot needs)."""
        return np.array([h.stride.friction_ratio for h in self.records])

    @property
    def friction_peak(self) -> float:
        """The most friction any completed stride of the run used (nan before any): a
        stride that ended otherwise (the foot lifting, where R_y reaches 0) tells nothing
        about friction."""
        fr = np.array([h.stride.friction_ratio for h in self.records if h.stride.ok])
        fr = fr[np.isfinite(fr)]
        return float(fr.max()) if fr.size else math.nan

    @property
    def slip(self) -> np.ndarray:
        """(hops,) each stride's foot travel from touchdown to take-off (m, signed)."""
        return np.array([h.stride.slip for h in self.records])

    @property
    def total_slip(self) -> float:
        """The run's total slip: the sum of every stride's |slip| (m)."""
        return float(np.sum(np.abs(self.slip))) if self.records else 0.0

    @property
    def x_foot(self) -> np.ndarray:
        """(hops + 1,) the foot's x at each standard position, m (the start's first)."""
        return np.array([self.x_foot0] + [h.stride.state.x_foot for h in self.records
                                          if h.stride.state is not None])

    def trajectory(self) -> Trajectory:
        """The whole run on one clock (needs trajectory=True): t (s), q columns
        [x_b, y_b, l, theta], q', phase labels and w_r."""
        return chain([h.stride for h in self.records])

    def rows(self) -> list[dict]:
        """One row per hop: hop (k, from 0), the inputs asked and applied (by input name), clipped, the
        landing height, the stride's status, the state after the hop (by state name), the
        estimate, the sliding variable, the four impact energies and the rotor speed peak."""
        names = self.input_names
        out = []
        for h in self.records:
            row = dict(hop=h.k, ground=h.ground, status=h.stride.status)
            for j, n in enumerate(names):
                row[n] = float(h.u[j])
                row[f"{n}_asked"] = float(h.u_cmd[j])
                row[f"{n}_clipped"] = bool(h.clipped[j])
            for j, n in enumerate(STATE_NAMES[: self.x0.size]):
                row[n] = float(h.x_next[j]) if h.x_next is not None else float("nan")
                if h.estimate is not None:
                    row[f"{n}_estimate"] = float(h.estimate[j])
            if h.s is not None:
                row["s"] = h.s
            row.update({f"energy_{key}": h.stride.energies.get(key, math.nan) for key in ENERGY_KEYS})
            row["w_r_peak"] = h.stride.w_r_peak
            row["friction_ratio"] = h.stride.friction_ratio
            row["slip"] = h.stride.slip
            row["x_foot"] = h.stride.state.x_foot if h.stride.state is not None else float("nan")
            out.append(row)
        return out

    def to_dataframe(self):
        """`rows()` as a pandas DataFrame (needs slom_mj[data]): row k is hop k (column `hop`),
        its inputs and the state after it, x(k+1) (the run's start, x(0), is `x0`); every
        column's unit in `df.attrs["units"]` ("1" a ratio or a count, "" text or a flag).  The trajectory table (`trajectory().to_dataframe()`) shares
        the column names and joins on its `hop` column."""
        from .tables import to_dataframe
        df = to_dataframe(self.rows())
        df.attrs["rows"] = "row k: hop k's inputs and landing height, and the state after it, x(k+1)"
        return df
