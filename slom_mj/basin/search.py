"""The basin search: for each (controller, disturbance, engine) cell, the largest |H| from
which the controlled hopper, started at the fixed point, survives and converges.

Heights are scanned at a coarse spacing (5 x the resolution) outward until three coarse
heights in a row fail; then the fine heights above the largest coarse success, from the
outermost inward, until one succeeds (those below it cannot change the row); the coarse
heights below the largest success that failed are reported as gaps (the survivable set is
not assumed to be an interval).

Runs are spent only where the answer is:

* the geometric up-step limit: every run of a cell starts with the same stride (from the
  fixed point, with the same first input), so the first run tells where the foot is when
  phase 2 ends; a step at least that high fails at the first landing (`step_too_high`),
  and those heights are not run (the row gives the limit);
* a chattering controller (one that neither converges nor falls, running every run to
  max_hops) is stopped once its first STOP_AFTER coarse heights all ran to max_hops: the
  row says `chattering`, and the fine heights below them are not run.

Each row reports the runs and the strides its search needed, one height at a time (the
heights a parallel search runs ahead of the answer are not counted: a row reads the same
at any --workers).
"""
from __future__ import annotations

import math

from .executors import Executor, SerialExecutor
from .runs import SweepSettings, run_one, verdict
from .store import Store
from ..progress import Progress
from ..terrain import Terrain
from ..tolerances import at_up_step_limit

COARSE_FACTOR = 5
STOP_AFTER = 3                   # consecutive coarse failures that end the outward scan
H_LIMIT = {1: 0.40, -1: 1.00}    # no search beyond these |H| (m); rows that reach them say so


class _Cell:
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


def search(cells, settings: SweepSettings = SweepSettings(), executor: Executor | None = None,
           store: Store | None = None, progress: Progress | None = None) -> list[dict]:
    """Basin rows for every (controller, disturbance, engine) cell.  Runs are submitted as
    soon as a cell wants them, so every worker stays busy; results are recorded as they
    come.  By default the runs execute here, into a store in memory, silently; `progress`
    counts the runs resolved (made, or read from the store) against the cells' expected
    total, with the cells done beside."""
    executor = executor or SerialExecutor()
    store = store or Store(None, {})
    progress = progress or Progress(False)
    coarse = COARSE_FACTOR * settings.resolution
    state = {cell: _Cell(cell, Terrain.sign(cell[1]), coarse, settings.resolution, 1, settings.criterion)
             for cell in cells}
    # progress: the runs resolved (made or read from the store) against the cells' expected
    # total, which sharpens as each cell resolves (`_Cell.expected_runs`), the cells beside
    priors = _priors(cells)
    expected = {cell: st.expected_runs(priors[cell]) for cell, st in state.items()}
    counts = dict(expected=sum(expected.values()), resolved=0)    # resolved: the outcomes recorded, in all
    finished: set = set()          # the cells done
    progress.count(counts["expected"], progress.what, "run")

    def resolved(cell) -> None:
        now = state[cell].expected_runs(priors[cell])
        counts["expected"] += now - expected[cell]
        counts["resolved"] += 1
        expected[cell] = now
        if state[cell].done:
            finished.add(cell)
        progress.total_to(counts["expected"])
        progress.advance_to(counts["resolved"])

    def spec(cell, H):
        c, dist, eng = cell
        return settings.spec(c, eng, dist, H)

    pending: dict = {}   # handle -> (cell, H)
    queued: set = set()
    ran = 0

    def feed():
        # speculate just enough to keep the workers busy: ahead grows as cells finish
        active = sum(not st.done for st in state.values()) or 1
        for cell, st in state.items():
            st.ahead = max(1, -(-2 * executor.width // active))
            for H in st.wanted():
                rec = store.records.get(spec(cell, H).key)
                if rec is not None:
                    st.record(H, rec)
                    resolved(cell)
                    continue
                if (cell, H) in queued:
                    continue
                queued.add((cell, H))
                pending[executor.submit(run_one, spec(cell, H))] = (cell, H)

    while True:
        # cells resolved from the store alone may want more at once
        before = -1
        while before != counts["resolved"]:
            before = counts["resolved"]
            feed()
        if not pending:
            if all(st.done for st in state.values()):
                break
            continue
        for h in executor.wait_any(list(pending)):
            cell, H = pending.pop(h)
            rec = h.result()
            store.add(rec)
            state[cell].record(H, rec)
            ran += 1
            resolved(cell)
            progress.note(f"{len(finished)}/{len(cells)} cells, {ran} runs made")
    progress.total_to(counts["resolved"])      # the runs it took
    progress.advance_to(counts["resolved"])
    rows = []
    for cell, st in state.items():
        c, dist, eng = cell
        best, gaps = st.row()
        no_gait = _no_gait(spec(cell, 0.0), store) if not best and st.outcomes else None
        rec = store.records.get(spec(cell, best).key) if best else None
        by_height = {H: store.records[spec(cell, H).key] for H in st.outcomes}
        needed, up_limit = _needed(st, by_height)
        recs = [by_height[H] for H in needed]
        rows.append(dict(controller=c, disturbance=dist, engine=eng, design=settings.design,
                         height=best, hops=None if rec is None else rec["converged_at"],
                         gaps=gaps, runs=len(recs), strides=sum(r.get("hops", 0) for r in recs),
                         up_step_limit=up_limit, chattering=st.chattering,
                         search_limit_reached=st.limit_reached and abs(best) >= H_LIMIT[st.sign] - 1e-9,
                         best_clipped=bool(rec and (rec["clipped"] or rec["w_r_limit_exceeded"])),
                         friction_needed=None if rec is None else rec.get("friction_needed"),
                         total_slip=None if rec is None else rec.get("total_slip"),
                         all_max_hops=bool(recs) and all(r["status"] == "max_hops" for r in recs),
                         no_gait=no_gait))
    return rows


def _priors(cells) -> dict:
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


def _needed(st: _Cell, by_height: dict) -> tuple[list[float], float | None]:
    """The heights the search of a cell needs, one at a time, and the up-step limit as that
    search reads it: the same search replayed on the outcomes found (`by_height`: the
    records by height).  A parallel search also runs heights ahead of the answer, more or
    fewer with the workers and what the store held, and takes the limit from whichever
    run came back last (each run's first stride gives it, differing in the last digit with
    the landing height it is measured from); the row counts and reads only these, so it is
    the same however it ran."""
    replay = _Cell(st.key, st.sign, st.coarse, st.resolution, 1, st.criterion)
    used: list[float] = []
    while not replay.done:
        wanted = replay.wanted()
        if not wanted or any(H not in by_height for H in wanted):
            return list(by_height), st.up_limit    # (not reached: a search runs every height its replay wants)
        for H in wanted:
            replay.record(H, by_height[H])
            used.append(H)
    return used, replay.up_limit


def _no_gait(spec, store: Store) -> str | None:
    """Why no step survives, when the gait itself does not: the run on flat ground (H = 0)
    from the fixed point falls (on a foot with too little friction, say).  One run,
    recorded in the store like the others; None when the undisturbed gait stands."""
    rec = store.records.get(spec.key)
    if rec is None:
        rec = run_one(spec)
        store.add(rec)
    return rec["reason"] if rec["status"] == "fell" else None


def explain(row: dict, settings: SweepSettings) -> str:
    """Why a basin row differs from the thesis's by more than the resolution ("" if it
    does not, or if nothing known explains it)."""
    if row.get("no_gait"):
        from ..params import overrides_text
        changed = overrides_text(settings.params)
        return (f"no gait at these parameters{f' ({changed})' if changed else ''}: the undisturbed hop from the "
                f"fixed point fails ({row['no_gait']})")
    th = row.get("thesis")
    if th is None or abs(row["height"] - th) <= settings.resolution + 1e-12:
        return ""
    if row["all_max_hops"]:
        return "every run hit max_hops" + (" (chattering)" if row.get("chattering") else "")
    if abs(th) < settings.resolution:
        return "below resolution"
    if row["search_limit_reached"]:
        return "search limit"
    if at_up_step_limit(row, th, settings.resolution):
        return f"geometric up-step limit (the foot is {row['up_step_limit']:.3f} m up when phase 2 ends)"
    if settings.criterion == "converge" and row["best_clipped"] and abs(row["height"]) > abs(th):
        return "criterion: its input clips (--criterion no-saturation tells whether that explains it)"
    return ""
