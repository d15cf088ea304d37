"""One cell's basin search: the heights it runs, one outcome at a time, and what it finds
(`Cell`); the same search replayed on the outcomes a parallel search found, for the runs
a row needed (`needed`); and the runs a cell is expected to need, for progress (`priors`,
`Cell.expected_runs`).  The sweep over many cells at once is `search.py`."""
from __future__ import annotations

import math

from .runs import verdict
from ..terrain import Terrain

COARSE_FACTOR = 5
STOP_AFTER = 3                   # consecutive coarse failures that end the outward scan
H_LIMIT = {1: 0.40, -1: 1.00}    # no search beyond these |H| (m); rows that reach them say so


class Cell:
    """The search of one cell: coarse heights k * coarse outward until STOP_AFTER in a row
    fail, then the fine heights above the largest coarse success, outermost first, until
    one succeeds.  Up to `ahead` coarse or fine heights are in flight at once
    (speculatively)."""

    def __init__(self, key, sign: int, coarse: float, resolution: float, ahead: int,
                 criterion: str = "converge"):
        self.key, self.sign, self.coarse, self.resolution, self.ahead = key, sign, coarse, resolution, ahead
        self.criterion = criterion
        self.outcomes: dict[float, bool] = {}
        self.statuses: dict[float, str] = {}
        self.next_k = 1          # next coarse index to submit
        self.resolved_k = 0      # coarse indices 1..resolved_k are known, in order
        self.fails_in_row = 0
        self.coarse_ok: list[float] = []
        self.coarse_fail: list[float] = []
        self.fine: list[float] | None = None
        self.stopped = False
        self.limit_reached = False
        self.up_limit: float | None = None    # foot height when phase 2 ends (up steps)
        self.chattering = False
        self.max_hops_in_row = 0              # coarse heights from the first, all at max_hops

    def coarse_h(self, k: int) -> float:
        return round(self.sign * self.coarse * k, 9)

    def _beyond_limit(self, H: float) -> bool:
        if self.up_limit is not None and self.sign > 0 and H >= self.up_limit:
            return True
        return abs(H) > H_LIMIT[self.sign] + 1e-12

    def wanted(self) -> list[float]:
        """Heights to run now."""
        out = []
        if not self.stopped and self._beyond_limit(self.coarse_h(self.resolved_k + 1)):
            self.stopped = self.limit_reached = True   # the scan has reached the search limit
        if not self.stopped:
            while self.next_k - self.resolved_k <= self.ahead:
                H = self.coarse_h(self.next_k)
                if self._beyond_limit(H):
                    break
                out.append(H)
                self.next_k += 1
        else:
            if self.fine is None:
                base = max(self.coarse_ok, key=abs) if self.coarse_ok else 0.0
                fine = (round(base + self.sign * self.resolution * k, 9) for k in range(COARSE_FACTOR - 1, 0, -1))
                self.fine = [H for H in fine if not self._beyond_limit(H)]     # outermost first
            if self._fine_best() is None:
                out += [H for H in self.fine if H not in self.outcomes][:self.ahead]
        return out

    def _fine_best(self):
        """The outermost fine success once every fine height outside it has failed; False
        when all failed; None while that is not known yet."""
        for H in self.fine or ():
            if H not in self.outcomes:
                return None
            if self.outcomes[H]:
                return H
        return False

    def record(self, H: float, rec: dict) -> None:
        self.outcomes[H] = verdict(rec, self.criterion)
        self.statuses[H] = rec["status"]
        h1 = rec.get("first_foot_height")
        if self.sign > 0 and h1 is not None and math.isfinite(h1):
            self.up_limit = h1
        while not self.stopped:
            k = self.resolved_k + 1
            H_k = self.coarse_h(k)
            if self._beyond_limit(H_k):
                self.stopped = self.limit_reached = True
                break
            if H_k not in self.outcomes:
                break
            self.resolved_k = k
            okk = self.outcomes[H_k]
            (self.coarse_ok if okk else self.coarse_fail).append(H_k)
            self.fails_in_row = 0 if okk else self.fails_in_row + 1
            if self.max_hops_in_row == k - 1 and self.statuses.get(H_k) == "max_hops":
                self.max_hops_in_row = k
            if self.fails_in_row >= STOP_AFTER:
                self.stopped = True
                if self.max_hops_in_row >= STOP_AFTER:
                    self.chattering = True
                    self.fine = []        # below a chattering start: not run

    def expected_runs(self, prior: float) -> int:
        """The runs this cell's search, one height at a time, is expected to need in all: the
        coarse heights out to |prior| (a basin's size expected beforehand) and STOP_AFTER
        beyond, or STOP_AFTER past the last success where the scan has gone further, within
        the search's limits; then the fine heights (two, half of them, until they are
        known); never fewer than it has run.  An estimate for progress, which sharpens as
        the cell resolves."""
        if self.done:
            return len(self.outcomes)
        coarse_run = sum(1 for H in self.outcomes if abs(H / self.coarse - round(H / self.coarse)) < 1e-6)
        if self.stopped:
            coarse = coarse_run
        else:
            limit = math.floor((H_LIMIT[self.sign] + 1e-12) / self.coarse + 1e-9)
            if self.up_limit is not None and self.sign > 0:
                limit = min(limit, math.ceil(self.up_limit / self.coarse - 1e-9) - 1)
            ahead = max(round(abs(prior) / self.coarse) + STOP_AFTER,
                        self.resolved_k + STOP_AFTER - self.fails_in_row)
            coarse = max(coarse_run, min(ahead, limit))
        if self.fine is None:
            fine = 0 if self.chattering else (COARSE_FACTOR - 1) // 2
        else:
            fine = sum(1 for H in self.fine if H in self.outcomes) + (self._fine_best() is None)
        return max(len(self.outcomes), coarse + fine)

    @property
    def done(self) -> bool:
        return self.stopped and self.fine is not None and self._fine_best() is not None

    def row(self) -> tuple[float, list[float]]:
        ok = self.coarse_ok + [H for H in self.fine or () if self.outcomes.get(H)]
        best = max(ok, key=abs) if ok else 0.0
        gaps = sorted((H for H in self.coarse_fail if abs(H) < abs(best)), key=abs)
        return best, gaps


def priors(cells) -> dict:
    """Each cell's basin expected beforehand (m): the thesis's where it has one (or has one
    for the law this one varies: wheel-optimal for wheel-optimal-own), else the median of
    the thesis's for steps of the same sign among these cells (5 cm without)."""
    from ..thesis import BASINS

    def thesis(name: str, disturbance: str):
        while name:
            if (BASINS.get(name) or {}).get(disturbance) is not None:
                return BASINS[name][disturbance]
            name = name.rpartition("-")[0]
        return None
    known = {cell: thesis(cell[0], cell[1]) for cell in cells}
    out = {}
    for cell, H in known.items():
        if H is None:
            same = sorted(abs(v) for c, v in known.items() if v is not None and Terrain.sign(c[1]) == Terrain.sign(cell[1]))
            H = same[len(same) // 2] if same else 0.05
        out[cell] = float(H)
    return out


def needed(st: Cell, by_height: dict) -> tuple[list[float], float | None]:
    """The heights the search of a cell needs, one at a time, and the up-step limit as that
    search reads it: the same search replayed on the outcomes found (`by_height`: the
    records by height).  A parallel search also runs heights ahead of the answer, more or
    fewer with the workers and what the store held, and takes the limit from whichever
    run came back last (each run's first stride gives it, differing in the last digit with
    the landing height it is measured from); the row counts and reads only these, so it is
    the same however it ran."""
    replay = Cell(st.key, st.sign, st.coarse, st.resolution, 1, st.criterion)
    used: list[float] = []
    while not replay.done:
        wanted = replay.wanted()
        if not wanted or any(H not in by_height for H in wanted):
            return list(by_height), st.up_limit    # (not reached: a search runs every height its replay wants)
        for H in wanted:
            replay.record(H, by_height[H])
            used.append(H)
    return used, replay.up_limit
