"""The report's basin tables: every controller the thesis tabulates, on each engine, under
both criteria, from the basin tool's resumable stores in the output folder; and, in tables of
their own without thesis values, this project's variants of those controllers."""
from __future__ import annotations

import os

from .. import thesis
from ..controllers import REGISTRY
from ..tolerances import basin_known, basin_tol
from .rows import Table


# --- basins ------------------------------------------------------------------------------

CAPTIONS = {3: "Tables 3.2-3.4: chapter 3's basins", 4: "Tables 4.3-4.4: chapter 4's basins",
            5: "Table 5.1 and section 5.3: chapter 5's basins"}
# From the controller registry's chapter tags: each chapter's table holds the registered
# controllers the thesis prints basins for, in the registry's order; this project's own
# variants of them (no thesis value: the thesis ran the controllers above) have tables of
# their own in the same section.
BASIN_TABLES = [(f"ch{c}", caption, tuple(n for n, s in REGISTRY.items()
                                          if s.chapter == c and thesis.BASINS.get(n) is not None))
                for c, caption in CAPTIONS.items()]
OWN_VARIANTS = {f"ch{c}": tuple(n for n, s in REGISTRY.items() if s.chapter == c and s.variant_of is not None)
                for c in CAPTIONS}


def open_basin_store(out: str, config: dict, name: str = "basins.jsonl"):
    """The report's store `name` in the folder `out`; one left there by a report of another
    configuration (another --resolution) is named as the folder's, with what to do."""
    from ..basin.store import Store
    from ..errors import ArgumentError, InputError
    path = os.path.join(out, name)
    try:
        return Store(path, config)
    except ArgumentError as exc:
        if "different configuration" not in str(exc):
            raise
        held = exc.rule.split("configuration (", 1)[-1].split("); use another file")[0]
        raise InputError(f"--out {out!r} holds in {name} the basin runs of a report of another configuration "
                         f"({held}): give the same --resolution as that report, another --out folder, or "
                         "delete that file") from None


def check_stores(out: str, resolution: float) -> None:
    """Before any work: the basin store in `out` is this report's (or new)."""
    from ..basin.runs import SweepSettings
    from ..basin.cell import COARSE_FACTOR, STOP_AFTER
    open_basin_store(out, SweepSettings(resolution=resolution).config(COARSE_FACTOR, STOP_AFTER)).close()


def basins(engines, controllers, resolution: float, workers: int, out: str, progress: bool = False,
           scheduler: str | None = None,
           cost: dict | None = None) -> dict:
    """Basin rows per criterion, from the basin tool's store in `out` (resumable): the
    converge and no-saturation searches share its runs (a run is the same under both; the
    criterion is a verdict over its record), so the second runs only the heights the first
    did not; `progress`: a bar of the runs on stderr.  `cost`, where given, is filled with
    what the runs of these controllers cost on each engine, made now or read from the
    store (`run_cost`)."""
    from ..basin.executors import executing, warm_designs
    from ..basin.runs import SweepSettings
    from ..basin.cell import COARSE_FACTOR, STOP_AFTER
    from ..basin.search import explain, search
    from ..progress import Progress
    from ..terrain import DISTURBANCES
    rows = {}
    criteria = ("converge", "no-saturation")
    first = SweepSettings(resolution=resolution, criterion=criteria[0])
    store = open_basin_store(out, first.config(COARSE_FACTOR, STOP_AFTER))
    stored = set(store.records)          # what an earlier run of the report left
    try:
        with executing(workers, scheduler, warm=warm_designs(first, controllers, engines)) as executor:
            for criterion in criteria:
                settings = SweepSettings(resolution=resolution, criterion=criterion)
                bar = Progress(progress, f"runs ({criterion})")
                try:
                    found = search([(c, d, e) for c in controllers for e in engines for d in DISTURBANCES],
                                   settings, executor, store, bar)
                finally:
                    bar.close()       # its last line ends before anything said after it
                for r in found:
                    th = thesis.BASINS.get(r["controller"])
                    r["thesis"] = None if th is None else th[r["disturbance"]]
                    r["why"] = explain(r, settings)
                rows[criterion] = found
        if cost is not None:
            cost.update(run_cost((r for r in store.records.values()
                                  if r["spec"]["controller"] in controllers and r["spec"]["engine"] in engines),
                                 stored))
    finally:
        store.close()
    return rows


def run_cost(records, stored=frozenset()) -> dict:
    """Per plant engine: the runs made now (those whose key is not in `stored`, the keys
    an earlier run left in the store), their hops and the seconds the workers spent on
    them (each run's own wall time); and `reused`, the runs read from the store instead."""
    out: dict[str, dict] = {}
    for rec in records:
        c = out.setdefault(rec["spec"]["engine"], dict(runs=0, hops=0, worker_s=0.0, reused=0))
        if rec["key"] in stored:
            c["reused"] += 1
            continue
        c["runs"] += 1
        c["hops"] += rec.get("hops", 0)
        c["worker_s"] += rec.get("wall_s", 0.0)
    return out


def basin_tables(rows: dict, engines, resolution: float) -> dict[str, list[Table]]:
    out: dict[str, list[Table]] = {}
    twins = {(r["controller"], r["disturbance"], r["engine"]): r for r in rows.get("no-saturation", [])}
    for anchor, caption, ctrls in BASIN_TABLES:
        for criterion, found in rows.items():
            by = {(r["controller"], r["disturbance"], r["engine"]): r for r in found}
            present = [c for c in ctrls if any(k[0] == c for k in by)]
            if not present:
                continue
            t = Table(f"{caption}, criterion {criterion} (largest surviving step H, m)", list(engines))
            for c in present:
                for d in ("UAN", "DAN", "UDTN", "DUTN"):
                    cells = {e: by.get((c, d, e)) for e in engines}
                    th = next((r["thesis"] for r in cells.values() if r), None)
                    if th is None:
                        continue
                    known = {e: basin_known(r, th, criterion, resolution, twins.get((c, d, e)))
                             for e, r in cells.items() if r}
                    t.add(f"{c}, {d}", th, {e: r["height"] for e, r in cells.items() if r},
                          {e: basin_tol(th, resolution) for e in engines}, known)
            out.setdefault(anchor, []).append(t)
    for anchor, ctrls in OWN_VARIANTS.items():
        for criterion, found in rows.items():
            by = {(r["controller"], r["disturbance"], r["engine"]): r for r in found}
            present = [c for c in ctrls if any(k[0] == c for k in by)]
            if not present:
                continue
            t = Table(f"This project's own variants (no thesis value), criterion {criterion} "
                      "(largest surviving step H, m)", list(engines))
            for c in present:
                for d in ("UAN", "DAN", "UDTN", "DUTN"):
                    values = {e: by[c, d, e]["height"] for e in engines if (c, d, e) in by}
                    if values:
                        t.add(f"{c}, {d}", None, values, {})
            out.setdefault(anchor, []).append(t)
    return out
