"""A stride's dense trajectory (`Trajectory`), one stride's or a run's on one clock; the
engines record it on the way, the seam (`stride.py`) carries it in a `StrideResult`."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

Q_NAMES = ("x_b", "y_b", "l", "theta")               # columns of Trajectory.q and .qd
RATE_NAMES = {"x_b": "x_bdot", "y_b": "y_bdot", "l": "ldot", "theta": "thetadot"}   # as STATE_NAMES


@dataclass
class Trajectory:
    """Dense trajectory of one stride (its clock starts at 0) or of several on one clock
    (`Trajectory.chain`, `ClosedLoopResult.trajectory()`): t (N,) s; q (N, 4) with columns
    [x_b, y_b, l, theta] (m, m, m, rad) and qd (N, 4) their rates; phase (N,) labels
    ('flight1', 'flight2', 'flight3', 'stance', MuJoCo also 'takeoff'); w_r (N,) the rotor's
    absolute speed, rad/s; hop (N,) the hop index k of every sample, where the trajectory is
    a run's (None for one stride).  `columns()` names them, with the hop table's names for
    the rates (`ldot`, `thetadot`; `x_bdot`, `y_bdot`)."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    phase: np.ndarray
    w_r: np.ndarray
    hop: np.ndarray | None = None

    def __repr__(self) -> str:
        span = f"{self.t[0]:.4g}..{self.t[-1]:.4g} s" if self.t.size else "empty"
        return f"Trajectory({self.t.size} samples, t {span}, phases {list(dict.fromkeys(self.phase.tolist()))})"

    def columns(self) -> dict[str, np.ndarray]:
        """Named columns: hop (a run's), t, x_b, y_b, l, theta, their rates (x_bdot, y_bdot,
        ldot, thetadot), phase, w_r."""
        out = {} if self.hop is None else {"hop": self.hop}
        out["t"] = self.t
        out.update({n: self.q[:, i] for i, n in enumerate(Q_NAMES)})
        out.update({RATE_NAMES[n]: self.qd[:, i] for i, n in enumerate(Q_NAMES)})
        out.update(phase=self.phase, w_r=self.w_r)
        return out

    def to_dataframe(self):
        """`columns()` as a pandas DataFrame (needs slom_mj[data]), the units in
        `df.attrs["units"]`."""
        from .tables import to_frame
        return to_frame(self.columns())

    @classmethod
    def concat(cls, parts: list["Trajectory"]) -> "Trajectory":
        """The parts' samples one after another, as they are (their clocks unchanged; `chain`
        puts strides on one clock)."""
        def cat(f: str) -> np.ndarray:
            return np.concatenate([getattr(p, f) for p in parts])
        hops = [p.hop for p in parts if p.hop is not None]
        hop = np.concatenate(hops) if len(hops) == len(parts) else None
        return cls(cat("t"), cat("q"), cat("qd"), cat("phase"), cat("w_r"), hop=hop)

    @classmethod
    def chain(cls, strides: list["Trajectory"], durations: list[float]) -> tuple["Trajectory", np.ndarray]:
        """Strides one after another on one clock (each stride's own clock starts at 0), each
        sample with its hop index (also returned)."""
        parts, t0 = [], 0.0
        for k, (tr, T) in enumerate(zip(strides, durations)):
            parts.append(cls(tr.t + t0, tr.q, tr.qd, tr.phase, tr.w_r, np.full(tr.t.size, k)))
            t0 += T
        out = cls.concat(parts)
        assert out.hop is not None        # every part has its hop
        return out, out.hop
