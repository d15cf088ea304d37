"""The report's finite-friction tables (in "rigid and compliant"): the basins of lqr and
wheel-lqr with a foot friction mu, on every engine (the rigid engines' stick-slip foot and
MuJoCo's sliding contact), each cell beside the reference's with the difference; and the
gait that slides at every landing, its slip per stride and fixed point on each engine.

The no-slip gait's landing needs |P_x / P_y| = 1.06, so below mu of about 1 every landing
slides.  The basins run from the basin tool's resumable store, one per mu, in the output
folder (`basins-mu-<mu>.jsonl`); the controllers keep the no-slip design's gains and
regulate about the plant's own slipping gait (`basin.runs.plant`)."""
from __future__ import annotations

import os

import numpy as np

from .rows import Table

MUS = (0.3, 0.6)                   # the basins' frictions (the benchmark adds 0.8, 1.0, 1.2)
GAIT_MUS = (0.2, 0.3, 0.6, 1.0)    # the slipping gait's
CONTROLLERS = ("lqr", "wheel-lqr")
RESOLUTION = 5e-3                  # m: the basins' resolution here
REFERENCE = "reference"


def plan(quick: bool) -> tuple:
    """(mus, controllers, disturbances) the tables cover: with `quick`, lqr against UAN at 0.6."""
    from ..terrain import DISTURBANCES
    return ((0.6,), ("lqr",), ("UAN",)) if quick else (MUS, CONTROLLERS, DISTURBANCES)


def basins(engines, workers: int, out: str, quick: bool, progress: bool = False,
           scheduler: str | None = None) -> dict:
    """{(mu, controller, disturbance, engine): the basin's row} from the stores in `out`."""
    from ..basin.executors import executing, warm_designs
    from ..basin.runs import SweepSettings
    from ..basin.cell import COARSE_FACTOR, STOP_AFTER
    from ..basin.search import search
    from .basins import open_basin_store
    from ..progress import Progress
    mus, ctrls, dists = plan(quick)
    found: dict = {}
    for mu in mus:
        settings = SweepSettings(resolution=RESOLUTION, params=(("mu", float(mu)),))
        store = open_basin_store(out, settings.config(COARSE_FACTOR, STOP_AFTER), f"basins-mu-{mu:g}.jsonl")
        bar = Progress(progress, f"runs (mu = {mu:g})")
        try:
            with executing(workers, scheduler, warm=warm_designs(settings, ctrls, engines)) as executor:
                rows = search([(c, d, e) for c in ctrls for d in dists for e in engines], settings, executor,
                              store, bar)
        finally:
            bar.close()
            store.close()
        for r in rows:
            found[mu, r["controller"], r["disturbance"], r["engine"]] = r
    return found


def basin_table(found: dict, engines) -> Table:
    others = [e for e in engines if e != REFERENCE]
    columns = list(engines) + [f"{e} - {REFERENCE}" for e in others if REFERENCE in engines]
    ctrls = [c for c in CONTROLLERS if any(k[1] == c for k in found)]
    t = Table(f"Finite friction: the largest step H (m) from which {' and '.join(ctrls)} converge, at "
              f"{RESOLUTION * 1e3:g} mm, with the foot's friction mu (the rigid engines' foot sticks or slides "
              "by Coulomb's law; mujoco-contact's slides on MuJoCo's cone)", columns)
    for mu, c, d in sorted({k[:3] for k in found}, key=lambda k: (k[0], CONTROLLERS.index(k[1]), k[2])):
        values = {e: found[mu, c, d, e]["height"] for e in engines if (mu, c, d, e) in found}
        ref = values.get(REFERENCE)
        for e in others:
            if ref is not None and values.get(e) is not None:
                values[f"{e} - {REFERENCE}"] = values[e] - ref
        t.add(f"mu = {mu:g}: {c}, {d}", None, values, {})
    return t


def gait_table(engines, quick: bool) -> Table:
    """The gait with mu below the no-slip need: its fixed point on each engine (the largest
    |x - x_reference|) and its slip per stride."""
    from ..analysis import FixedPointError, nominal_fixed_point
    from ..params import Params
    cols = [f"slip per stride, {e}" for e in engines] + \
           [f"|x - x_{REFERENCE}|, {e}" for e in engines if e != REFERENCE and REFERENCE in engines]
    t = Table("The gait that slides at every landing (Delta s = 0.05 m): its slip per stride (m) on each engine, "
              "and how far its fixed point lies from the reference's", cols)
    starts = {e: nominal_fixed_point(e)[1].x for e in engines}     # each from its no-slip gait
    for mu in ((0.6,) if quick else GAIT_MUS):
        fps, slips = {}, {}
        for e in engines:
            try:
                rmap, fp = nominal_fixed_point(e, Params(mu=mu), x0=starts[e])
            except FixedPointError:
                continue
            fps[e], slips[e] = fp.x, rmap.stride(fp.x, fp.u).slip
        values = {f"slip per stride, {e}": v for e, v in slips.items()}
        for e in fps:
            if e != REFERENCE and REFERENCE in fps:
                values[f"|x - x_{REFERENCE}|, {e}"] = float(np.max(np.abs(fps[e] - fps[REFERENCE])))
        t.add(f"mu = {mu:g}", None, values, {})
    return t
