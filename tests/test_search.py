"""The basin search spends runs only where the answer is: the geometric up-step limit,
the bound on chattering controllers, and the runs and strides each row reports.  These
use a synthetic plant (each height's outcome is a known function), so the search logic is
checked exactly, without simulating."""
from __future__ import annotations

from slom_mj.basin.executors import SerialExecutor
from slom_mj.basin.runs import SweepSettings
from slom_mj.basin.cell import STOP_AFTER
from slom_mj.basin.search import search


class Synthetic(SerialExecutor):
    """Runs `outcome(spec)` instead of a closed loop; remembers every height asked for."""

    def __init__(self, outcome):
        super().__init__()
        self.outcome, self.asked = outcome, []

    def submit(self, fn, spec):
        self.asked.append(spec.height)
        status, hops, h1 = self.outcome(spec)
        rec = dict(key=spec.key, status=status, survived=status == "converged", within_limits=True, hops=hops,
                   converged_at=hops if status == "converged" else None, clipped=0,
                   w_r_limit_exceeded=0, first_foot_height=h1)
        return super().submit(lambda _: rec, spec)


SETTINGS = SweepSettings(resolution=0.002)


def test_heights_at_or_above_the_first_strides_foot_are_not_run():
    # survives every step below the foot's height 0.0213 m at the end of phase 2, which
    # the hopper cannot step onto: the rows ends there, no run is spent above it
    foot = 0.0213
    ex = Synthetic(lambda s: ("converged", 7, foot) if s.height < foot else ("fell", 1, foot))
    [row] = search([("lqr", "UAN", "reference")], SETTINGS, ex)
    assert max(ex.asked) < foot
    assert row["height"] == 0.020 and row["up_step_limit"] == foot
    assert row["strides"] == 7 * len(ex.asked) and row["runs"] == len(ex.asked)


def test_a_chattering_controller_is_bounded():
    ex = Synthetic(lambda s: ("max_hops", 200, 0.3))
    [row] = search([("dual-dsmc-gao", "DAN", "reference")], SETTINGS, ex)
    assert row["chattering"] and row["all_max_hops"] and row["height"] == 0.0
    coarse = 5 * SETTINGS.resolution
    assert all(abs(H) >= coarse - 1e-12 for H in ex.asked)        # no fine heights below
    assert len(ex.asked) <= STOP_AFTER + 2                          # + what was in flight
    # the row counts the runs the search needed (those in flight beyond them are not)
    assert row["runs"] == STOP_AFTER and row["strides"] == 200 * STOP_AFTER


def test_a_rows_runs_and_strides_do_not_depend_on_how_many_ran_at_once():
    """A wider executor runs more heights ahead (speculatively); the row counts the runs the
    search needs, one height at a time, so it reads the same at every width (it once read
    52, 51 and 54 runs for one cell across --workers 1, 2 and a fresh store)."""
    def outcome(s):
        return ("converged", 9, 0.3) if abs(s.height) < 0.037 or 0.05 < abs(s.height) < 0.061 else ("fell", 2, 0.3)
    rows, asked = [], []
    for width in (1, 2, 5, 16):
        ex = Synthetic(outcome)
        ex.width = width
        rows.append(search([("lqr", "UAN", "reference"), ("lqr", "DAN", "reference")], SETTINGS, ex))
        asked.append(len(ex.asked))
    assert all(r == rows[0] for r in rows[1:])
    assert len(set(asked)) > 1                      # the widths did run different numbers of heights
    assert rows[0][0]["gaps"] and rows[0][0]["runs"] < max(asked) / 2


def test_a_controller_that_converges_somewhere_is_not_called_chattering():
    # max_hops at the smallest heights, converging further out: a basin, not chattering
    def outcome(s):
        return ("max_hops", 200, 0.3) if abs(s.height) < 0.015 else (("converged", 9, 0.3) if abs(s.height) < 0.05
                                                                 else ("fell", 2, 0.3))
    ex = Synthetic(outcome)
    [row] = search([("lqr", "DAN", "reference")], SETTINGS, ex)
    assert not row["chattering"] and row["height"] == -0.048


def test_the_basin_tool_and_the_report_give_one_reason():
    """One rule says why a basin differs (`tolerances.at_up_step_limit`): a 0.340 m basin
    under a 0.3449 m limit was silent in the tool and "up-step limit" in the report."""
    from slom_mj.basin import SweepSettings
    from slom_mj.basin.search import explain
    from slom_mj.tolerances import basin_known
    settings = SweepSettings(resolution=0.005)
    base = dict(height=0.340, up_step_limit=0.3449, all_max_hops=False, search_limit_reached=False,
                best_clipped=False, no_gait=None)
    for thesis_value, at_limit in ((0.33, True), (0.29, False)):
        row = dict(base, thesis=thesis_value)
        tool = explain(row, settings)
        report = basin_known(row, thesis_value, "converge", 0.005)
        assert tool.startswith("geometric up-step limit") is at_limit, tool
        assert (report == "up_step_limit") is at_limit, report


def _scan_row(ok, sign: int, coarse: float, fine: float):
    """The row by the search's definition, from every height's outcome: the coarse heights
    outward until STOP_AFTER fail in a row, every fine height above the largest coarse
    success; the largest success of all, and the coarse failures below it."""
    coarse_ok, coarse_fail, k, in_row = [], [], 0, 0
    while in_row < STOP_AFTER:
        k += 1
        H = round(sign * coarse * k, 9)
        (coarse_ok if ok(H) else coarse_fail).append(H)
        in_row = 0 if ok(H) else in_row + 1
    base = max(coarse_ok, key=abs) if coarse_ok else 0.0
    fine_ok = [H for H in (round(base + sign * fine * j, 9) for j in range(1, 5)) if ok(H)]
    best = max(coarse_ok + fine_ok, key=abs) if coarse_ok + fine_ok else 0.0
    return best, sorted((H for H in coarse_fail if abs(H) < abs(best)), key=abs)


def test_the_fine_heights_run_from_the_outermost_until_one_succeeds():
    """The row (height, gaps, the best run's hops) is the one every fine height would give,
    with fewer runs: over 200 random survivable sets, with holes (seeded), each row equals
    the definition's, and the fine heights run are the outermost ones down to the first
    success, and at most one more (one cell searched alone has two runs in flight)."""
    import random
    rng = random.Random(5)
    res = SETTINGS.resolution
    saved = 0
    for trial in range(200):
        sign = rng.choice((1, -1))
        edge = rng.uniform(0.0, 0.08)
        holes = {round(sign * res * rng.randrange(1, 45), 9) for _ in range(rng.randrange(0, 6))}
        ok = lambda H: abs(H) < edge and H not in holes      # noqa: E731
        hops = lambda H: 5 + int(round(abs(H) / res))        # noqa: E731
        ex = Synthetic(lambda s: ("converged", hops(s.height), 0.5) if ok(s.height) else ("fell", 1, 0.5))
        dist = "UAN" if sign > 0 else "DAN"
        [row] = search([("lqr", dist, "reference")], SETTINGS, ex)
        best, gaps = _scan_row(ok, sign, 5 * res, res)
        assert (row["height"], row["gaps"]) == (best, gaps), (trial, edge, sorted(holes))
        assert row["hops"] == (hops(best) if best else None)
        fine_run = sorted((H for H in ex.asked if round(abs(H) / res) % 5), key=abs, reverse=True)
        base = max((H for H in ex.asked if not round(abs(H) / res) % 5 and ok(H)), key=abs, default=0.0)
        fine = [round(base + sign * res * j, 9) for j in range(4, 0, -1)]
        needed = next((i + 1 for i, H in enumerate(fine) if ok(H)), 4)
        assert fine_run == fine[:len(fine_run)] and needed <= len(fine_run) <= needed + 1, (trial, fine_run)
        saved += 4 - len(fine_run)
    assert saved >= 150        # fine heights the outward order did not run (measured: 168 of 800)


class _Bar:
    """A progress bar that keeps every (done, total) it is shown."""

    what = "runs"

    def __init__(self):
        self.total, self.shown = None, []

    def count(self, total, what, unit):
        self.total = total

    def total_to(self, total):
        self.total = max(total, self.shown[-1][0] if self.shown else 0)

    def advance_to(self, done):
        self.shown.append((done, self.total))

    def note(self, text):
        pass


def test_progress_counts_runs_against_the_cells_expected_total():
    """The bar counts runs against the cells' expected total: over random survivable sets
    (with holes, seeded) it never shows more done than its total, and it ends on the runs
    the search made; a cell whose basin is the thesis's starts within the fine heights of
    its runs (lqr UAN: 0.043 m, here 7 coarse heights and 4 fine against 7 and 2 expected)."""
    import random
    rng = random.Random(7)
    res = SETTINGS.resolution
    for trial in range(100):
        sign = rng.choice((1, -1))
        edge = rng.uniform(0.0, 0.3)
        holes = {round(sign * res * rng.randrange(1, 150), 9) for _ in range(rng.randrange(0, 6))}
        ex = Synthetic(lambda s: ("converged", 9, 0.5) if abs(s.height) < edge and s.height not in holes
                       else ("fell", 1, 0.5))
        bar = _Bar()
        search([("lqr", "UAN" if sign > 0 else "DAN", "reference"), ("wheel-lqr", "DUTN", "reference")],
               SETTINGS, ex, progress=bar)
        assert all(done <= total for done, total in bar.shown), (trial, bar.shown)
        assert bar.shown[-1] == (len(ex.asked), len(ex.asked)), (trial, bar.shown[-1], len(ex.asked))
    ex = Synthetic(lambda s: ("converged", 9, 0.5) if s.height < 0.043 else ("fell", 1, 0.5))
    bar = _Bar()
    [row] = search([("lqr", "UAN", "reference")], SETTINGS, ex, progress=bar)
    assert bar.shown[0][1] == 9 and row["runs"] == 11       # (and one coarse height run ahead)
