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

from .cell import COARSE_FACTOR, H_LIMIT, Cell, needed, priors
from .executors import Executor, SerialExecutor
from .runs import SweepSettings, run_one
from .store import Store
from ..progress import Progress
from ..terrain import Terrain
from ..tolerances import at_up_step_limit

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
    state = {cell: Cell(cell, Terrain.sign(cell[1]), coarse, settings.resolution, 1, settings.criterion)
             for cell in cells}
    # progress: the runs resolved (made or read from the store) against the cells' expected
    # total, which sharpens as each cell resolves (`Cell.expected_runs`), the cells beside
    prior = priors(cells)
    expected = {cell: st.expected_runs(prior[cell]) for cell, st in state.items()}
    counts = dict(expected=sum(expected.values()), resolved=0)    # resolved: the outcomes recorded, in all
    finished: set = set()          # the cells done
    progress.count(counts["expected"], progress.what, "run")

    def resolved(cell) -> None:
        now = state[cell].expected_runs(prior[cell])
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
        used, up_limit = needed(st, by_height)
        recs = [by_height[H] for H in used]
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
