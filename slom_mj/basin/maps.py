"""Basin maps: the outcome of every (step height, initial deviation of one state) pair."""
from __future__ import annotations

import numpy as np

from ..outputs import save_figure
from .executors import Executor
from .runs import SweepSettings, run_one, verdict
from .store import Store
from ..progress import Progress

MAP_STATES = ("theta", "ldot", "thetadot")
MAX_CELLS = 100_000    # runs one map may ask for (its grid and records are held in memory)
STATE_LABELS = {"theta": r"$\theta$ (rad)", "ldot": r"$\dot{l}$ (m/s)", "thetadot": r"$\dot{\theta}$ (rad/s)"}


def _words(reason: str) -> str:
    """A run's end in words: 'no_flight' -> 'fell: the body has no upward velocity ...'."""
    from ..stride import FAILURES
    if reason in FAILURES:
        return f"fell: {FAILURES[reason]}"
    if reason == OUTSIDE_LIMITS:
        return "converged, but an input reached its limit or the rotor its speed limit"
    return "not converged within max_hops" if reason in ("", "max_hops") else reason


OUTSIDE_LIMITS = "outside the limits"   # a run that stood but broke the no-saturation criterion


def cell(rec: dict, H: float, dev: float, criterion: str = "converge") -> dict:
    """A map cell from its run record: the verdict is the criterion's (`runs.verdict`:
    converged under 3.6, still hopping under survive, and within the actuator limits too
    under no-saturation), never the bare status.  status: "converged", or
    "survived" (survive: standing after max_hops without meeting 3.6), or why it failed:
    the stride's failure ("fell"), "max_hops", or OUTSIDE_LIMITS."""
    ok = verdict(rec, criterion)
    if ok:
        status = "converged" if rec["status"] == "converged" else "survived"
    else:
        status = "fell" if rec["status"] == "fell" else \
            OUTSIDE_LIMITS if rec["status"] == "converged" else rec["status"]
    reason = rec["reason"].split(":")[0] if status == "fell" else status if not ok else ""
    hops = rec["converged_at"] if rec["converged_at"] is not None or not ok else rec["hops"]
    return dict(height=H, dev=dev, status=status, survived=ok, hops=hops, reason=reason)


def basin_map(controller: str, disturbance: str, engine: str, heights, state: str, devs,
              settings: SweepSettings, executor: Executor, store: Store, progress: Progress):
    """Outcome of every (H, initial deviation of `state`) pair: converged (hops) or fell."""
    i = MAP_STATES.index(state)

    def spec(H, v):
        dx0 = [0.0, 0.0, 0.0]
        dx0[i] = float(v)
        return settings.spec(controller, engine, disturbance, float(round(H, 9)), tuple(dx0))

    store.run_missing([(sp.key, sp) for sp in (spec(H, v) for H in heights for v in devs)], run_one,
                      executor, lambda rec: progress.tick(0))
    grid = []
    for H in heights:
        row = []
        for v in devs:
            rec = store.records[spec(H, v).key]
            row.append(cell(rec, float(H), float(v), settings.criterion))
        grid.append(row)
    return grid


def map_dataset(grid, state: str):
    """A basin map (`basin_map`'s grid) as an xarray Dataset on the coordinates height (m) and the
    initial deviation of `state`: `survived` (bool), `hops` (to convergence, or to the fall;
    nan where none), `status` and `reason` (text); the units in each variable's attrs.
    Needs xarray (pip install xarray)."""
    try:
        import xarray as xr
    except ImportError:  # pragma: no cover - the optional extra
        raise ImportError("a basin map as a Dataset needs xarray: pip install 'slom_mj[data]'") from None
    from ..tables import UNITS
    H = [row[0]["height"] for row in grid]
    dev = [c["dev"] for c in grid[0]]
    dims = ("height", state)

    def field(name, fill):
        return [[fill(c.get(name)) for c in row] for row in grid]
    ds = xr.Dataset(
        {"survived": (dims, np.array(field("survived", bool))),
         "hops": (dims, np.array(field("hops", lambda v: np.nan if v is None else float(v)))),
         "status": (dims, np.array(field("status", str))),
         "reason": (dims, np.array(field("reason", lambda v: v or "")))},
        coords={"height": ("height", np.array(H, dtype=float), {"units": "m", "long_name": "step height"}),
                state: (state, np.array(dev, dtype=float),
                        {"units": UNITS.get(state, ""), "long_name": f"initial deviation of {state}"})})
    ds["hops"].attrs["units"] = "1"
    return ds


def pyplot():
    """matplotlib's pyplot on the Agg backend.  The map tool loads it before its runs start,
    so that an interrupt (Ctrl-C) never lands inside this import, where it would surface
    as an ImportError instead of an interruption."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.colors  # noqa: F401
    import matplotlib.pyplot as plt
    return plt


def write_map_png(grid, state, title, path):
    plt = pyplot()
    from matplotlib.colors import ListedColormap
    H = np.array([r[0]["height"] for r in grid])
    dev = np.array([c["dev"] for c in grid[0]])
    hops = np.array([[c["hops"] if c["survived"] else np.nan for c in r] for r in grid], dtype=float)
    reasons = sorted({c["reason"] for r in grid for c in r if not c["survived"]})
    fell = np.array([[reasons.index(c["reason"]) if not c["survived"] else np.nan for c in r]
                     for r in grid], dtype=float)
    fig, ax = plt.subplots(figsize=(7, 4.5), dpi=110)

    def half(v):   # each cell centred on its value
        return (v[1] - v[0]) / 2 if v.size > 1 else max(abs(v[0]) * 0.05, 1e-3)
    ext = [dev[0] - half(dev), dev[-1] + half(dev), H[0] - half(H), H[-1] + half(H)]
    im = ax.imshow(hops, origin="lower", aspect="auto", extent=ext, cmap="viridis", interpolation="nearest")
    if reasons:
        cm = ListedColormap(plt.cm.Greys(np.linspace(0.35, 0.85, max(len(reasons), 2)))[: len(reasons)])
        ax.imshow(fell, origin="lower", aspect="auto", extent=ext, cmap=cm, interpolation="nearest",
                  vmin=-0.5, vmax=len(reasons) - 0.5)
        handles = [plt.Rectangle((0, 0), 1, 1, color=cm(k)) for k in range(len(reasons))]
        ax.legend(handles, [_words(r) for r in reasons], fontsize=7, loc="upper left",
                  bbox_to_anchor=(0.0, -0.16), ncol=2, frameon=False)
    fig.colorbar(im, ax=ax, label="hops to converge")
    ax.set_xlabel(f"initial deviation of {STATE_LABELS[state]}")
    ax.set_ylabel("step height H (m)")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    save_figure(fig, path, bbox_inches="tight")
    plt.close(fig)
