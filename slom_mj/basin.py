"""python -m slom_mj.basin: basins of attraction against step disturbances (Tables 3.2-3.4).

For each controller, disturbance and engine: the largest |H| from which the controlled
hopper, started at the fixed point, survives and converges.  The search scans heights at a
coarse spacing (5 x --resolution) outward until three coarse heights in a row fail, refines
at --resolution above the largest coarse success, and reports as gaps the coarse heights
below it that failed (the survivable set is not assumed to be an interval).

The unit of work is one closed-loop run.  Runs spread over processes (--workers) or over a
Dask cluster (--scheduler ADDRESS); every finished run is appended to --out (JSON lines,
with its inputs, outcome and the software version), and a rerun with the same --out skips
what is recorded: an interrupted sweep loses only the runs in flight.

    python -m slom_mj.basin                         # LQR, all disturbances, MuJoCo and reference
    python -m slom_mj.basin --controller all --engine reference --out basin.jsonl
"""
from __future__ import annotations

import argparse
import functools
import json
import math
import os
import sys
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import asdict, dataclass

import numpy as np

from . import __version__
from .cli import CLIError, user_errors
from .engines import ENGINES
from .params import Params, parse_set
from .terrain import DISTURBANCES, Terrain

COARSE_FACTOR = 5
STOP_AFTER = 3           # consecutive coarse failures that end the outward scan
H_LIMIT = {1: 0.40, -1: 1.00}   # no search beyond these |H| (m); rows that reach them say so


@dataclass(frozen=True)
class RunSpec:
    """One closed-loop run: the unit of work."""

    controller: str
    design: str          # design model: "same" (the plant engine), "reference", "mujoco", "thesis"
    engine: str          # the plant
    disturbance: str
    H: float
    max_hops: int
    params: tuple        # sorted (name, value) overrides of Params
    dx0: tuple = ()      # initial deviation from the fixed point (basin maps)
    criterion: str = "converge"   # or "no-saturation": a run that reaches an actuator limit fails

    @property
    def key(self) -> str:
        return json.dumps([self.controller, self.design, self.engine, self.disturbance,
                           round(self.H, 9), self.max_hops, list(self.params),
                           [round(v, 12) for v in self.dx0], self.criterion])


@functools.lru_cache(maxsize=8)
def _plant(engine: str, params: tuple, inputs: tuple):
    from controllers import design_model
    return design_model(engine, Params(**dict(params)), inputs)


@functools.lru_cache(maxsize=32)
def _controller(name: str, design: str, engine: str, params: tuple):
    from controllers import build
    source = engine if design == "same" else design
    return build(name, source, Params(**dict(params)))


def run_one(spec: RunSpec) -> dict:
    """Run one closed loop; returns a JSON-able record.  Top level, so workers can pickle it."""
    from .closed_loop import run
    t0 = time.perf_counter()
    from controllers import PLANT_INPUTS
    plant_design, rmap = _plant(spec.engine, spec.params, PLANT_INPUTS[spec.controller])
    ctrl = _controller(spec.controller, spec.design, spec.engine, spec.params)
    ctrl.at_setpoint(plant_design.x_bar, plant_design.u_bar)
    x0 = None
    if spec.dx0:
        x0 = plant_design.x_bar + np.asarray(spec.dx0, dtype=float)
    res = run(rmap, ctrl, plant_design.x_bar, Terrain(spec.disturbance, spec.H), x0=x0,
              max_hops=spec.max_hops)
    within_limits = not res.clipped.any() and res.extra.get("w_r_limit_exceeded", 0) == 0
    survived = res.converged and (spec.criterion != "no-saturation" or within_limits)
    return dict(key=spec.key, spec=asdict(spec), status=res.status, converged=survived,
                hops=res.hops, converged_at=res.converged_at, reason=res.reason,
                fail_hop=res.fail_hop, clipped=int(res.clipped.sum()),
                w_r_limit_exceeded=res.extra.get("w_r_limit_exceeded", 0),
                wall_s=time.perf_counter() - t0, version=__version__)


def _work():
    """run_one by its importable name: under `python -m` this module is __main__, whose
    functions would travel to Dask workers by value and miss their module's globals."""
    import importlib
    return importlib.import_module("slom_mj.basin").run_one


# --- executors -------------------------------------------------------------------------

class _Executor:
    """What the search needs of an executor: submit one run, wait for any to finish."""

    width = 1

    def map_unordered(self, fn, items):
        handles = {self.submit(fn, it) for it in items}
        while handles:
            for h in self.wait_any(handles):
                handles.discard(h)
                yield h.result()

    def close(self):
        pass


class SerialExecutor(_Executor):
    """Runs each unit of work when it is submitted."""

    def submit(self, fn, item):
        return _Done(fn(item))

    def wait_any(self, handles):
        return list(handles)


class _Done:
    def __init__(self, value):
        self.value = value

    def result(self):
        return self.value


class PoolExecutor(_Executor):
    def __init__(self, workers: int):
        import multiprocessing as mp
        self.width = workers
        self.pool = ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("fork"))

    def submit(self, fn, item):
        return self.pool.submit(fn, item)

    def wait_any(self, handles):
        done, _ = wait(handles, return_when=FIRST_COMPLETED)
        return list(done)

    def close(self):
        self.pool.shutdown(cancel_futures=True)


class DaskExecutor(_Executor):
    def __init__(self, address: str, timeout: float = 10.0):
        try:
            from distributed import Client
        except ImportError:  # pragma: no cover
            raise CLIError("--scheduler needs dask.distributed (pip install 'dask[distributed]')") from None
        try:
            self.client = Client(address, timeout=timeout)
            self.client.wait_for_workers(1, timeout=timeout)
        except Exception as exc:
            raise CLIError(f"cannot reach the Dask scheduler at {address!r}: {exc}") from None
        self.width = max(1, sum(self.client.nthreads().values()))

    def submit(self, fn, item):
        return self.client.submit(fn, item, pure=False)

    def wait_any(self, handles):
        from distributed import wait as dwait
        done, _ = dwait(list(handles), return_when="FIRST_COMPLETED")
        return list(done)

    def close(self):
        self.client.close()


# --- the record store ----------------------------------------------------------------------

class Store:
    """Append-only JSON-lines file of finished runs; its first line is the configuration."""

    def __init__(self, path: str | None, config: dict):
        self.path, self.records = path, {}
        self.config = config
        if path is None:
            return
        if os.path.exists(path) and os.path.getsize(path) > 0:
            with open(path) as fh:
                lines = fh.read().splitlines()
            try:
                head = json.loads(lines[0])
            except (json.JSONDecodeError, IndexError):
                raise CLIError(f"--out {path!r} is not a basin record file (its first line is not JSON)") from None
            if head.get("basin_config") != config:
                raise CLIError(f"--out {path!r} holds runs of a different configuration "
                               f"({head.get('basin_config')}); use another file")
            for line in lines[1:]:
                try:
                    rec = json.loads(line)
                except json.JSONDecodeError:
                    continue  # a line cut by an interruption: that run is redone
                self.records[rec["key"]] = rec
        else:
            with open(path, "w") as fh:
                fh.write(json.dumps({"basin_config": config, "version": __version__}) + "\n")

    def add(self, rec: dict) -> None:
        self.records[rec["key"]] = rec
        if self.path is not None:
            with open(self.path, "a") as fh:
                fh.write(json.dumps(rec) + "\n")
                fh.flush()
                os.fsync(fh.fileno())


class Progress:
    def __init__(self, enabled: bool):
        self.enabled, self.done, self.t0 = enabled, 0, time.time()

    def tick(self, pending: int) -> None:
        self.done += 1
        if not self.enabled:
            return
        dt = time.time() - self.t0
        rate = self.done / dt if dt > 0 else 0.0
        left = pending / rate if rate > 0 else float("nan")
        sys.stderr.write(f"\r  runs done {self.done:5d}  {rate:5.2f} runs/s  about {left:6.0f} s left   ")
        sys.stderr.flush()

    def close(self):
        if self.enabled:
            sys.stderr.write("\n")


# --- the search ------------------------------------------------------------------------------

class _Cell:
    """The search of one (controller, disturbance, engine): coarse heights k * coarse
    outward until STOP_AFTER in a row fail, then the fine heights above the largest coarse
    success.  Up to `ahead` coarse heights are in flight at once (speculatively)."""

    def __init__(self, key, sign: int, coarse: float, resolution: float, ahead: int):
        self.key, self.sign, self.coarse, self.res, self.ahead = key, sign, coarse, resolution, ahead
        self.outcomes: dict[float, bool] = {}
        self.next_k = 1          # next coarse index to submit
        self.resolved_k = 0      # coarse indices 1..resolved_k are known, in order
        self.fails_in_row = 0
        self.coarse_ok: list[float] = []
        self.coarse_fail: list[float] = []
        self.fine: list[float] | None = None
        self.stopped = False
        self.limit_reached = False

    def coarse_h(self, k: int) -> float:
        return round(self.sign * self.coarse * k, 9)

    def wanted(self) -> list[float]:
        """Heights to run now."""
        out = []
        if not self.stopped:
            while self.next_k - self.resolved_k <= self.ahead:
                H = self.coarse_h(self.next_k)
                if abs(H) > H_LIMIT[self.sign] + 1e-12:
                    break
                out.append(H)
                self.next_k += 1
        elif self.fine is None:
            base = max(self.coarse_ok, key=abs) if self.coarse_ok else 0.0
            self.fine = [H for H in (round(base + self.sign * self.res * k, 9) for k in range(1, COARSE_FACTOR))
                         if abs(H) <= H_LIMIT[self.sign] + 1e-12]
            out += self.fine
        return out

    def record(self, H: float, ok: bool) -> None:
        self.outcomes[H] = ok
        while not self.stopped:
            k = self.resolved_k + 1
            H_k = self.coarse_h(k)
            if abs(H_k) > H_LIMIT[self.sign] + 1e-12:
                self.stopped = self.limit_reached = True
                break
            if H_k not in self.outcomes:
                break
            self.resolved_k = k
            okk = self.outcomes[H_k]
            (self.coarse_ok if okk else self.coarse_fail).append(H_k)
            self.fails_in_row = 0 if okk else self.fails_in_row + 1
            if self.fails_in_row >= STOP_AFTER:
                self.stopped = True

    @property
    def done(self) -> bool:
        return self.stopped and self.fine is not None and all(H in self.outcomes for H in self.fine)

    def row(self) -> tuple[float, list[float]]:
        ok = self.coarse_ok + [H for H in self.fine if self.outcomes[H]]
        best = max(ok, key=abs) if ok else 0.0
        gaps = sorted((H for H in self.coarse_fail if abs(H) < abs(best)), key=abs)
        return best, gaps


def search(cells, executor, store: Store, resolution: float, max_hops: int, design: str,
           params: tuple, progress: Progress, criterion: str = "converge") -> list[dict]:
    """Basin rows for every (controller, disturbance, engine) cell.  Runs are submitted as
    soon as a cell wants them, so every worker stays busy; results are recorded as they come."""
    coarse = COARSE_FACTOR * resolution
    width = getattr(executor, "width", 1)
    state = {cell: _Cell(cell, Terrain.sign(cell[1]), coarse, resolution, 1) for cell in cells}

    def spec(cell, H):
        c, dist, eng = cell
        return RunSpec(c, design, eng, dist, H, max_hops, params, criterion=criterion)

    work = _work()
    pending: dict = {}   # handle -> (cell, H)
    queued: set = set()

    def feed():
        # speculate just enough to keep the workers busy: ahead grows as cells finish
        active = sum(not st.done for st in state.values()) or 1
        for cell, st in state.items():
            st.ahead = max(1, -(-2 * width // active))
            for H in st.wanted():
                rec = store.records.get(spec(cell, H).key)
                if rec is not None:
                    st.record(H, rec["converged"])
                    continue
                if (cell, H) in queued:
                    continue
                queued.add((cell, H))
                pending[executor.submit(work, spec(cell, H))] = (cell, H)

    while True:
        # cells resolved from the store alone may want more at once
        before = -1
        while before != sum(len(st.outcomes) for st in state.values()):
            before = sum(len(st.outcomes) for st in state.values())
            feed()
        if not pending:
            if all(st.done for st in state.values()):
                break
            continue
        for h in executor.wait_any(list(pending)):
            cell, H = pending.pop(h)
            rec = h.result()
            store.add(rec)
            state[cell].record(H, rec["converged"])
            progress.tick(len(pending))
    rows = []
    for cell, st in state.items():
        c, dist, eng = cell
        best, gaps = st.row()
        rec = store.records.get(spec(cell, best).key) if best else None
        rows.append(dict(controller=c, disturbance=dist, engine=eng, design=design,
                         height=best, hops=None if rec is None else rec["converged_at"],
                         gaps=gaps, runs=len(st.outcomes),
                         search_limit_reached=st.limit_reached and abs(best) >= H_LIMIT[st.sign] - 1e-9))
    return rows


MAP_STATES = ("theta", "ldot", "thetadot")


def parse_range(text: str, what: str) -> np.ndarray:
    """'START:STOP:COUNT' -> COUNT values from START to STOP inclusive."""
    try:
        a, b, n = text.split(":")
        a, b, n = float(a), float(b), int(n)
    except ValueError:
        raise CLIError(f"{what} {text!r}: expected START:STOP:COUNT, e.g. 0:0.06:13") from None
    if n < 1 or not (math.isfinite(a) and math.isfinite(b)):
        raise CLIError(f"{what} {text!r}: COUNT must be >= 1 and the ends finite")
    return np.linspace(a, b, n)


def basin_map(controller, disturbance, engine, design, heights, state, devs, executor, store,
              max_hops, params, progress):
    """Outcome of every (H, initial deviation of one state) pair: converged (hops) or fell."""
    i = MAP_STATES.index(state)
    specs = {}
    for H in heights:
        for v in devs:
            dx0 = [0.0, 0.0, 0.0]
            dx0[i] = float(v)
            sp = RunSpec(controller, design, engine, disturbance, float(round(H, 9)), max_hops, params,
                         tuple(dx0))
            specs[sp.key] = sp
    todo = [sp for k, sp in specs.items() if k not in store.records]
    for rec in executor.map_unordered(_work(), todo):
        store.add(rec)
        progress.tick(0)
    grid = []
    for H in heights:
        row = []
        for v in devs:
            dx0 = [0.0, 0.0, 0.0]
            dx0[i] = float(v)
            rec = store.records[RunSpec(controller, design, engine, disturbance, float(round(H, 9)),
                                        max_hops, params, tuple(dx0)).key]
            row.append(dict(H=float(H), dev=float(v), status=rec["status"], hops=rec["converged_at"],
                            reason=rec["reason"].split(":")[0]))
        grid.append(row)
    return grid


def write_map_png(grid, state, title, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    H = np.array([r[0]["H"] for r in grid])
    dev = np.array([c["dev"] for c in grid[0]])
    hops = np.array([[c["hops"] if c["status"] == "converged" else np.nan for c in r] for r in grid], dtype=float)
    reasons = sorted({c["reason"] for r in grid for c in r if c["status"] != "converged"})
    fell = np.array([[reasons.index(c["reason"]) if c["status"] != "converged" else np.nan for c in r]
                     for r in grid], dtype=float)
    fig, ax = plt.subplots(figsize=(7, 4.5), dpi=110)
    ext = [dev[0], dev[-1], H[0], H[-1]]
    im = ax.imshow(hops, origin="lower", aspect="auto", extent=ext, cmap="viridis", interpolation="nearest")
    if reasons:
        cm = ListedColormap(plt.cm.Greys(np.linspace(0.35, 0.85, max(len(reasons), 2)))[: len(reasons)])
        ax.imshow(fell, origin="lower", aspect="auto", extent=ext, cmap=cm, interpolation="nearest",
                  vmin=-0.5, vmax=len(reasons) - 0.5)
        handles = [plt.Rectangle((0, 0), 1, 1, color=cm(k)) for k in range(len(reasons))]
        ax.legend(handles, [f"fell/not converged: {r}" for r in reasons], loc="upper right", fontsize=7)
    fig.colorbar(im, ax=ax, label="hops to converge")
    ax.set_xlabel(f"initial deviation of {state}")
    ax.set_ylabel("step height H (m)")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _fmt(v):
    return "   null " if v is None else f"{v:+.4f}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m slom_mj.basin", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--engine", action="append", choices=ENGINES,
                    help="plant engine (repeatable; default: mujoco and reference)")
    ap.add_argument("--controller", action="append", help="controller name (repeatable) or 'all' (default lqr)")
    ap.add_argument("--disturbance", action="append", help="UAN, DAN, UDTN, DUTN (repeatable) or 'all' (default all)")
    ap.add_argument("--design", default="same", choices=("same", "reference", "mujoco", "thesis"),
                    help="design model of the controllers (default: the plant engine itself)")
    ap.add_argument("--resolution", type=float, default=1e-3, help="height resolution, m (default 0.001)")
    ap.add_argument("--max-hops", type=int, default=200, help="hops before a run counts as not converged")
    ap.add_argument("--criterion", default="converge", choices=("converge", "no-saturation"),
                    help="what surviving a step means: converging (3.6), or converging without the "
                         "input ever reaching its limits or the rotor exceeding its speed limit "
                         "(reproduces Table 3.3)")
    ap.add_argument("--set", dest="sets", action="append", default=[], metavar="NAME=VALUE")
    ap.add_argument("--workers", type=int, default=None, help="processes (default: the machine's cores)")
    ap.add_argument("--scheduler", default=None, metavar="ADDRESS", help="a Dask scheduler to spread runs over")
    ap.add_argument("--out", default=None, metavar="FILE", help="JSON-lines record of every run (resumable)")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--map", default=None, metavar="START:STOP:COUNT",
                    help="basin map: step heights H to sweep (with --map-state)")
    ap.add_argument("--map-state", default="ldot=-0.2:0.2:9", metavar="NAME=START:STOP:COUNT",
                    help="basin map: initial deviation of one state (theta, ldot, thetadot)")
    ap.add_argument("--map-out", default="renders/basin_map", metavar="PREFIX",
                    help="basin map: writes PREFIX.json and PREFIX.png")
    args = ap.parse_args(argv)
    from controllers import CONTROLLERS, THESIS_BASINS
    with user_errors(ap.prog):
        params = parse_set(args.sets)
        overrides = tuple(sorted((k, v) for k, v in params.as_dict().items() if v != getattr(Params(), k)))
        ctrls = args.controller or ["lqr"]
        ctrls = list(CONTROLLERS) if "all" in ctrls else ctrls
        for c in ctrls:
            if c not in CONTROLLERS:
                raise CLIError(f"unknown controller {c!r}; choose from {', '.join(CONTROLLERS)} or all")
        dists = args.disturbance or ["all"]
        dists = list(DISTURBANCES) if "all" in dists else dists
        for d in dists:
            if d not in DISTURBANCES:
                raise CLIError(f"unknown disturbance {d!r}; choose from {', '.join(DISTURBANCES)} or all")
        if not (math.isfinite(args.resolution) and args.resolution > 0):
            raise CLIError(f"--resolution {args.resolution!r}: must be a positive number of metres")
        if args.max_hops < 1:
            raise CLIError(f"--max-hops {args.max_hops}: must be at least 1")
        engines = args.engine or ["mujoco", "reference"]
        workers = args.workers if args.workers is not None else (os.cpu_count() or 1)
        if workers < 1:
            raise CLIError(f"--workers {workers}: must be at least 1")
        config = dict(resolution=args.resolution, max_hops=args.max_hops, design=args.design,
                      criterion=args.criterion,
                      params=[list(p) for p in overrides], coarse_factor=COARSE_FACTOR,
                      stop_after=STOP_AFTER)
        store = Store(args.out, config)
        if args.scheduler:
            executor = DaskExecutor(args.scheduler)
        elif workers > 1:
            # design once here: the forked workers inherit the warm caches
            from controllers import PLANT_INPUTS
            for c, d, e in [(c, d, e) for c in ctrls for e in engines for d in dists[:1]]:
                _plant(e, overrides, PLANT_INPUTS[c])
                _controller(c, args.design, e, overrides)
            executor = PoolExecutor(workers)
        else:
            executor = SerialExecutor()
        cells = [(c, d, e) for c in ctrls for e in engines for d in dists]
        progress = Progress(sys.stderr.isatty() and not args.json)
        t0 = time.time()
        if args.map is not None:
            return _run_map(args, ctrls, dists, engines, executor, store, overrides, progress, ap.prog)
        try:
            rows = search(cells, executor, store, args.resolution, args.max_hops, args.design,
                          overrides, progress, args.criterion)
        except KeyboardInterrupt:
            progress.close()
            print(f"{ap.prog}: interrupted; {len(store.records)} runs recorded"
                  + (f" in {args.out}" if args.out else ""), file=sys.stderr)
            return 130
        finally:
            executor.close()
        progress.close()
        wall = time.time() - t0
    for r in rows:
        th = THESIS_BASINS.get(r["controller"])
        r["thesis"] = None if th is None else th[r["disturbance"]]
        r["difference"] = None if r["thesis"] is None else r["height"] - r["thesis"]
    if args.json:
        print(json.dumps(dict(rows=rows, wall_s=wall, resolution=args.resolution, criterion=args.criterion,
                              version=__version__)))
        return 0
    print(f"Basins of attraction (largest surviving step H, m; resolution {args.resolution:g} m; "
          f"design: {args.design}; criterion: {args.criterion}); wall time {wall:.1f} s")
    print(f"{'controller':18s} {'dist':5s} {'engine':10s} {'height':>10s} {'thesis':>8s} {'diff':>8s} {'hops':>5s}  gaps")
    for r in rows:
        gaps = ", ".join(f"{g:+.3f}" for g in r["gaps"]) or "-"
        mark = ">=" if r["search_limit_reached"] else "  "
        print(f"{r['controller']:18s} {r['disturbance']:5s} {r['engine']:10s} {mark}{r['height']:+8.4f} "
              f"{_fmt(r['thesis'])} {_fmt(r['difference'])} {str(r['hops']):>5s}  {gaps}")
    return 0


def _run_map(args, ctrls, dists, engines, executor, store, overrides, progress, prog) -> int:
    heights = parse_range(args.map, "--map")
    name, sep, rng = args.map_state.partition("=")
    if not sep or name not in MAP_STATES:
        raise CLIError(f"--map-state {args.map_state!r}: expected NAME=START:STOP:COUNT with NAME in {', '.join(MAP_STATES)}")
    devs = parse_range(rng, "--map-state")
    c, d, e = ctrls[0], dists[0], engines[0]
    for H in heights:
        Terrain(d, float(H))  # sign rules, before any work
    try:
        grid = basin_map(c, d, e, args.design, heights, name, devs, executor, store, args.max_hops,
                         overrides, progress)
    finally:
        executor.close()
        progress.close()
    os.makedirs(os.path.dirname(args.map_out) or ".", exist_ok=True)
    data = dict(controller=c, disturbance=d, engine=e, design=args.design, state=name,
                heights=heights.tolist(), deviations=devs.tolist(), grid=grid, version=__version__)
    with open(args.map_out + ".json", "w") as fh:
        json.dump(data, fh)
    write_map_png(grid, name, f"{c} on {e}, {d} step against initial {name} deviation", args.map_out + ".png")
    if args.json:
        print(json.dumps(dict(map=args.map_out + ".json", png=args.map_out + ".png",
                              converged=sum(cell["status"] == "converged" for r in grid for cell in r),
                              cells=len(heights) * len(devs))))
    else:
        conv = sum(cell["status"] == "converged" for r in grid for cell in r)
        print(f"basin map: {conv} of {len(heights) * len(devs)} runs converged; wrote "
              f"{args.map_out}.json and {args.map_out}.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
