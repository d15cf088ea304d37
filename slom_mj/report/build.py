"""The report's computations: each section of the thesis as tables of rows, each row the
thesis's number, every column's number, the difference, the tolerance and the status."""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import platform
import sys
import time

import numpy as np

from .. import __version__, thesis
from ..cli import CLIError, Parser, check_output_folder, entry, negative_values, user_errors
from ..engines import ENGINES
from ..params import Params
from ..tolerances import KNOWN, TOL, Tol, basin_known, basin_tol
from .page import write_html, write_markdown

PASS, KNOWN_, FAIL = "PASS", "KNOWN", "FAIL"
PRINTED = "printed (A, B)"          # the column of designs computed from the thesis's own model
QUICK_CONTROLLERS = ("lqr", "wheel-lqr", "dual-pole")


@dataclasses.dataclass
class Table:
    caption: str
    columns: list[str]               # "engine" columns, in order
    rows: list[dict] = dataclasses.field(default_factory=list)
    note: str = ""

    def add(self, item: str, expected, values: dict, tols: dict, known: dict | None = None) -> None:
        """One row: `values` and `tols` by column; `known` by column: the KNOWN reason
        (a key of tolerances.KNOWN) that applies where the value is out of tolerance."""
        known = known or {}
        row = dict(item=item, thesis=_num(expected), cells={})
        for col in self.columns:
            if col not in values:
                continue
            if values[col] is None:    # the column has no value: a failure to compute it
                row["cells"][col] = dict(value=None, diff=None, tol=None, known=None, status=FAIL)
                continue
            v, tol = _num(values[col]), tols.get(col)
            cell = dict(value=v, diff=None if expected is None else v - _num(expected),
                        tol=None if tol is None else float(tol.bound(expected)), known=None)
            if expected is None or tol is None:
                cell["status"] = "-"
            elif tol.ok(v, expected):
                cell["status"] = PASS
            elif known.get(col):
                cell["status"], cell["known"] = KNOWN_, known[col]
            else:
                cell["status"] = FAIL
            row["cells"][col] = cell
        self.rows.append(row)


@dataclasses.dataclass
class Section:
    anchor: str
    title: str
    tables: list[Table] = dataclasses.field(default_factory=list)
    figures: list[tuple[str, str]] = dataclasses.field(default_factory=list)   # (file, caption)
    text: str = ""


def _num(v):
    return None if v is None else float(v)


# --- chapter 2 ---------------------------------------------------------------------------

def chapter2(engines, quick: bool) -> Section:
    from ..analysis import FixedPointError, linearize, nominal_fixed_point
    from ..validate import checks, engine_report
    sec = Section("ch2", "Chapter 2: the model, the Poincare map, the fixed points")
    ds_values = sorted(thesis.FIXED_POINTS)
    if quick:
        ds_values = ds_values[::7]
    sweeps = {e: {} for e in engines}
    for e in engines:
        for ds in ds_values:   # each from the thesis's point: a failure stays one row's
            try:
                rmap, fp = nominal_fixed_point(e, ds=ds, x0=thesis.FIXED_POINTS[ds])
            except FixedPointError as exc:
                sweeps[e][ds] = None
                sec.text += f"{e}, Delta s = {ds:.2f} m: {exc}. "
                continue
            ev = np.sort(linearize(rmap, fp.x, fp.u).eigenvalues.real)
            sweeps[e][ds] = dict(zip(("theta", "ldot", "thetadot"), fp.x), eig=ev)
    t23 = Table("Table 2.3: fixed points (theta rad, ldot m/s, thetadot rad/s)", list(engines))
    t27 = Table("Table 2.7: open-loop eigenvalues", list(engines))
    for ds in ds_values:
        for i, n in enumerate(("theta", "ldot", "thetadot")):
            t23.add(f"Delta s = {ds:.2f} m, {n}", thesis.FIXED_POINTS[ds][i],
                    {e: sweeps[e][ds] and sweeps[e][ds][n] for e in engines},
                    {e: TOL["table_2_3"][e] for e in engines})
        th = sorted(thesis.EIGENVALUES[ds])
        for i in range(3):
            vals = {e: sweeps[e][ds] and sweeps[e][ds]["eig"][i] for e in engines}
            t27.add(f"Delta s = {ds:.2f} m, lambda (sorted) {i + 1}", th[i], vals,
                    {e: TOL["table_2_7"][e] for e in engines})
    t220 = Table("(2.20): the linear return map at Delta s = 0.05 m (band of Table 2.4: "
                 f"x {thesis.LINEAR_BAND_X}, Delta s {thesis.LINEAR_BAND_U} m on the reference engine)",
                 list(engines))
    lins = {}
    for e in engines:
        rmap, fp = nominal_fixed_point(e)
        lins[e] = linearize(rmap, fp.x, fp.u)
    for i in range(3):
        for j in range(3):
            t220.add(f"A[{i + 1},{j + 1}]", thesis.LINEAR_A[i, j], {e: lins[e].A[i, j] for e in engines},
                     {e: TOL["linear_220"][e] for e in engines})
    for i in range(3):
        t220.add(f"B[{i + 1}]", thesis.LINEAR_B[i, 0], {e: lins[e].B[i, 0] for e in engines},
                 {e: TOL["linear_220"][e] for e in engines})
    tests = Table("Section 2.3, Tests 1-6, and the impact losses at the fixed point (python -m slom_mj.validate)",
                  list(engines))
    per_engine = {e: checks(e, engine_report(e, Params())) for e in engines}
    for k, (name, _, _, _) in enumerate(per_engine[engines[0]]):
        expected = {e: per_engine[e][k][2] for e in engines}
        vals = {e: per_engine[e][k][1] for e in engines}
        tols = {e: Tol(abs=per_engine[e][k][3]) for e in engines}
        if len(set(expected.values())) == 1:
            tests.add(name, expected[engines[0]], vals, tols)
        else:   # against a closed form of the engine's own run: one row each
            for e in engines:
                tests.add(f"{name} [{e}]", expected[e], {e: vals[e]}, {e: tols[e]})
    sec.tables = [t23, t27, t220, tests]
    return sec


# --- chapters 3-5: designs -----------------------------------------------------------------

def designs(engines) -> list[Section]:
    from ..controllers import design_model
    from ..controllers.catalog import dominant, dsmc_switching
    from ..controllers.linear import lqr_gain, measurement_row, observer_gain, placement_gain
    from ..controllers.registry import DesignContext
    from ..controllers.sliding import canonical_transform, disturbance_bound, switching_vector
    from ..analysis import ReturnMap, fixed_point, linearize
    from ..engines import make_engine
    from ..stride import Inputs
    cols = [PRINTED] + list(engines)
    ch3 = Section("ch3", "Chapter 3: the linear actuator")
    t37 = Table("(3.7): the LQR gain K_p for Q = diag(1, 1, 10), R = 200, and its closed-loop poles", cols)
    d3 = {src: design_model(src)[0] for src in ["thesis"] + list(engines)}
    col = lambda src: PRINTED if src == "thesis" else src  # noqa: E731
    K = {col(s): lqr_gain(d.A, d.B, thesis.LQR_Q, thesis.LQR_R).ravel() for s, d in d3.items()}
    poles = {col(s): np.sort(np.linalg.eigvals(d.A - d.B @ K[col(s)][None]).real) for s, d in d3.items()}
    tol37 = {col(s): TOL["lqr_37"][s] for s in d3}
    for i in range(3):
        t37.add(f"K_p[{i + 1}]", thesis.LQR_GAIN[i], {c: K[c][i] for c in K}, tol37)
    for i, p in enumerate(np.sort(thesis.LQR_POLES)):
        t37.add(f"pole {i + 1}", p, {c: poles[c][i] for c in poles}, tol37)
    t31 = Table("Table 3.1: observer gains K_e (poles 0.05, 0.01, 0.10) from the printed (A, C)", [PRINTED])
    A, B = thesis.LINEAR_A, thesis.LINEAR_B
    for kind, m, expected in [("predictor", "theta", thesis.PREDICTOR_GAIN_THETA)] + \
            [("current", m, g) for m, g in thesis.CURRENT_GAINS.items()]:
        Ke = observer_gain(A, measurement_row(m, 3), thesis.OBSERVER_POLES, kind).ravel()
        for i in range(3):
            t31.add(f"{kind} observer, {m} measured, K_e[{i + 1}]", expected[i], {PRINTED: Ke[i]},
                    {PRINTED: TOL["table_3_1"]["thesis"]})
    t353 = Table("3.5.3: the canonical transformation T, the switching vector G and the disturbance "
                 "bound gamma", [PRINTED] + list(engines))
    T, _, _ = canonical_transform(A, B)
    for i in range(3):
        for j in range(3):
            t353.add(f"T[{i + 1},{j + 1}]", thesis.CANONICAL_T[i, j], {PRINTED: T[i, j]},
                     {PRINTED: TOL["canonical_353"]["thesis"]})
    G, _, F1 = switching_vector(A, B, list(thesis.SWITCHING_POLES))
    for i in range(3):
        t353.add(f"G[{i + 1}]", thesis.SWITCHING_VECTOR[i], {PRINTED: G[i]}, {PRINTED: TOL["canonical_353"]["thesis"]})
    for e in engines:
        d, rmap = design_model(e)
        Ge = dsmc_switching(DesignContext("dsmc-sat", e, Params(), d), thesis.LQR_Q, thesis.LQR_R, 2)
        gamma, _, _ = disturbance_bound(rmap, d.x_bar, d.u_bar, Ge)
        t353.add(f"gamma ({e} map)", thesis.DISTURBANCE_BOUND, {e: gamma},
                 {e: TOL["gamma_353"][e]}, {e: "gamma"})
    ch3.tables = [t37, t31, t353]
    ch4 = Section("ch4", "Chapter 4: the reaction wheel")
    t41 = Table("Table 4.1: B of the rotor torque, per torque profile", list(engines))
    Bs = {}
    for e in engines:
        for prof in thesis.TORQUE_B:
            rm = ReturnMap(make_engine(e, Params(torque_profile=prof)), ("tau",), Inputs(thesis.NOMINAL_DS))
            fp = fixed_point(rm, [0.0])
            Bs[e, prof] = linearize(rm, fp.x, fp.u).B[:3, 0]
    for prof, expected in thesis.TORQUE_B.items():
        for i, n in enumerate(("theta", "ldot", "thetadot")):
            t41.add(f"{prof}, {n}", expected[i], {e: Bs[e, prof][i] for e in engines},
                    {e: TOL["table_4_1"][e] for e in engines},
                    {e: "square_wave" for e in engines} if prof == "square" else None)
    t415 = Table("(4.15): the wheel LQR gain for Q = diag(100, 1, 5, 1), R = 5000, from the printed "
                 "(A_e, B_e), and 4.5's switching vector", [PRINTED])
    de = design_model("thesis", inputs=("tau",))[0]
    Kw = lqr_gain(de.A, de.B, thesis.WHEEL_LQR_Q, thesis.WHEEL_LQR_R).ravel()
    for i in range(4):
        t415.add(f"K_p[{i + 1}]", thesis.WHEEL_LQR_GAIN[i], {PRINTED: Kw[i]}, {PRINTED: TOL["lqr_415"]["thesis"]})
    pw = np.sort(np.linalg.eigvals(de.A - de.B @ Kw[None]).real)
    for i, p in enumerate(np.sort(thesis.WHEEL_LQR_POLES)):
        t415.add(f"pole {i + 1}", p, {PRINTED: pw[i]}, {PRINTED: TOL["lqr_415_poles"]["thesis"]})
    Gw, _, _ = switching_vector(de.A, de.B, dominant(np.linalg.eigvals(de.A - de.B @ Kw[None]), 3))
    for i in range(4):
        t415.add(f"G[{i + 1}] (4.5)", thesis.WHEEL_SWITCHING_VECTOR[i], {PRINTED: np.ravel(Gw)[i]},
                 {PRINTED: TOL["switching_45"]["thesis"]})
    ch4.tables = [t41, t415]
    ch5 = Section("ch5", "Chapter 5: both actuators")
    t59 = Table("(5.9): a gain placing 0.5, 0.6, 0.2 with both inputs: the printed gain and ours "
                "(scipy's robust placement), their closed-loop poles", [PRINTED, "ours"])
    ours = placement_gain(A, thesis.DUAL_B, thesis.DUAL_POLES)
    for i in range(2):
        for j in range(3):
            t59.add(f"K[{i + 1},{j + 1}]", thesis.DUAL_GAIN[i, j], {"ours": ours[i, j]},
                    {"ours": TOL["dual_59_gain"]["ours"]}, {"ours": "non_unique"})
    for name, Kd in ((PRINTED, thesis.DUAL_GAIN), ("ours", ours)):
        ev = np.sort(np.linalg.eigvals(A - thesis.DUAL_B @ Kd).real)
        for i, p in enumerate(np.sort(thesis.DUAL_POLES)):
            t59.add(f"closed-loop pole {i + 1} [{name}]", p, {name: ev[i]}, {name: TOL["dual_59_poles"]["thesis"]})
    ch5.tables = [t59]
    return [ch3, ch4, ch5]


# --- basins ------------------------------------------------------------------------------

BASIN_TABLES = [("ch3", "Tables 3.2-3.4: chapter 3's basins", ("lqr", "pole", "current-theta", "current-ldot",
                                                                "current-thetadot", "optimal", "dsmc-gao",
                                                                "dsmc-sat")),
                ("ch4", "Tables 4.3-4.4: chapter 4's basins", ("wheel-lqr", "wheel-optimal", "wheel-dsmc-gao",
                                                                "wheel-dsmc-sat")),
                ("ch5", "Table 5.1 and section 5.3: chapter 5's basins", ("dual-pole", "dual-pole-thesis",
                                                                          "dual-dsmc-gao", "dual-dsmc-sat"))]


def basins(engines, controllers, resolution: float, workers: int, out: str) -> dict:
    """Basin rows per criterion, from the basin tool's stores in `out` (resumable)."""
    from ..basin.executors import PoolExecutor, SerialExecutor
    from ..basin.runs import SweepSettings, warm
    from ..basin.search import COARSE_FACTOR, STOP_AFTER, explain, search
    from ..basin.store import Progress, Store
    from ..terrain import DISTURBANCES
    rows = {}
    for criterion in ("converge", "no-saturation"):
        settings = SweepSettings(resolution=resolution, criterion=criterion)
        store = Store(os.path.join(out, f"basins-{criterion}.jsonl"), settings.config(COARSE_FACTOR, STOP_AFTER))
        if workers > 1:
            for c in controllers:
                for e in engines:
                    warm(settings.spec(c, e, "UAN", 0.0))
            executor = PoolExecutor(workers)
        else:
            executor = SerialExecutor()
        try:
            found = search([(c, d, e) for c in controllers for e in engines for d in DISTURBANCES],
                           settings, executor, store, Progress(False))
        finally:
            executor.close()
            store.close()
        for r in found:
            th = thesis.BASINS.get(r["controller"])
            r["thesis"] = None if th is None else th[r["disturbance"]]
            r["why"] = explain(r, settings)
        rows[criterion] = found
    return rows


def basin_tables(rows: dict, engines, resolution: float) -> dict[str, list[Table]]:
    out: dict[str, list[Table]] = {}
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
                    known = {e: basin_known(r, th, criterion, resolution) for e, r in cells.items() if r}
                    t.add(f"{c}, {d}", th, {e: r["height"] for e, r in cells.items() if r},
                          {e: basin_tol(th, resolution) for e in engines}, known)
            out.setdefault(anchor, []).append(t)
    return out


# --- figures and the render ---------------------------------------------------------------

def figures(out: str, quick: bool) -> list[tuple[str, str, str]]:
    """(section anchor, file, caption) of each figure written into out/figures."""
    from .. import figures as F
    folder = os.path.join(out, "figures")
    os.makedirs(folder, exist_ok=True)
    wanted = [("ch2", "fixed_point_sequence", "Figs. 2.15-2.18: six fixed-point strides"),
              ("ch2", "in_place_energy", "Figs. 2.8, 2.9: in-place hopping, energy and angular momentum"),
              ("ch3", "lqr_initial_response", "Figs. 3.6-3.9: the LQR from a deviation, R = 50 ... 250"),
              ("ch3", "lqr_step_disturbances", "Fig. 3.10: the LQR after each step at the thesis's basin"),
              ("ch3", "observer_response", "Fig. 3.11: observer-based feedback after a 0.1 mm UAN step"),
              ("ch3", "dsmc_response", "Fig. 3.21: the sliding-mode laws after a 0.052 m UAN step"),
              ("ch4", "wheel_response", "Chapter 4: the wheel controllers after a 0.29 m UAN step"),
              ("ch5", "dual_response", "Chapter 5: both actuators after a -0.5 m DAN step")]
    if quick:
        wanted = wanted[:1]
    done = []
    for anchor, name, caption in wanted:
        path = os.path.join(folder, f"{name}.png")
        F.FIGURES[name](path)
        done.append((anchor, f"figures/{name}.png", caption))
    return done


def render_frame(out: str) -> tuple[str | None, str]:
    """One rendered frame (the LQR crossing a 4 cm UAN step on MuJoCo), or why not."""
    try:
        from PIL import Image

        from ..render import render, simulate
        res, label = simulate(3, "lqr", "UAN", 0.04, Params())
        frames = render(res, 480, 360, fps=10, label=label)
        Image.fromarray(frames[len(frames) // 2]).save(os.path.join(out, "render.png"))
        return "render.png", f"MuJoCo, offscreen: {label}"
    except (ImportError, OSError, RuntimeError) as exc:   # no GL (RenderError), no Pillow: said on the page
        return None, f"no render: {type(exc).__name__}: {str(exc)[:200]}"


# --- the whole report ---------------------------------------------------------------------

def summary(sections: list[Section]) -> dict[str, dict[str, int]]:
    counts: dict[str, dict[str, int]] = {}
    for s in sections:
        for t in s.tables:
            for r in t.rows:
                for col, cell in r["cells"].items():
                    if cell["status"] in (PASS, KNOWN_, FAIL):
                        c = counts.setdefault(col, {PASS: 0, KNOWN_: 0, FAIL: 0})
                        c[cell["status"]] += 1
    return counts


def build_report(out: str, engines=ENGINES, resolution: float = 0.001, workers: int = 2,
                 quick: bool = False) -> dict:
    t0 = time.time()
    engines = list(engines)
    sections = [chapter2(engines, quick)] + designs(engines)
    controllers = QUICK_CONTROLLERS if quick else tuple(c for _, _, cs in BASIN_TABLES for c in cs)
    rows = basins(engines, controllers, resolution, workers, out)
    by_anchor = {s.anchor: s for s in sections}
    for anchor, tables in basin_tables(rows, engines, resolution).items():
        by_anchor[anchor].tables.extend(tables)
    for anchor, path, caption in figures(out, quick):
        by_anchor[anchor].figures.append((path, caption))
    frame, frame_caption = render_frame(out)
    wall = time.time() - t0
    meta = dict(version=__version__, engines=engines, resolution=resolution, workers=workers, quick=quick,
                params={f.name: getattr(Params(), f.name) for f in dataclasses.fields(Params)},
                machine=dict(platform=platform.platform(), python=sys.version.split()[0],
                             cpus=os.cpu_count(), processor=platform.processor() or platform.machine()),
                software=_versions(), wall_s=wall, render=frame, render_caption=frame_caption)
    counts = summary(sections)
    report = dict(meta=meta, summary=counts, sections=[dataclasses.asdict(s) for s in sections],
                  known={k: dataclasses.asdict(v) for k, v in KNOWN.items()})
    with open(os.path.join(out, "report.json"), "w") as fh:
        json.dump(report, fh, indent=1, default=float)
    write_html(report, os.path.join(out, "index.html"))
    write_markdown(report, os.path.join(out, "report.md"))
    return report


def _versions() -> dict:
    import importlib.metadata as md
    out = {}
    for name in ("mujoco", "numpy", "scipy", "control", "numba"):
        try:
            out[name] = md.version(name)
        except md.PackageNotFoundError:
            out[name] = None
    return out


def summary_line(counts: dict) -> str:
    return "; ".join(f"{col}: {c[PASS]} PASS, {c[KNOWN_]} KNOWN, {c[FAIL]} FAIL" for col, c in counts.items())


def main(argv=None) -> int:
    ap = Parser(prog="python -m slom_mj.report", description=__doc__,
                formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="report", help="output folder (default report; made if missing)")
    ap.add_argument("--engines", default=",".join(ENGINES), help="comma-separated (default reference,mujoco)")
    ap.add_argument("--resolution", type=float, default=None,
                    help="basin resolution, m (default 0.001; 0.01 with --quick)")
    ap.add_argument("--workers", type=int, default=None, help="processes for the basins (default: the CPUs)")
    ap.add_argument("--quick", action="store_true", help="1 cm basins of three controllers, fewer rows: CI's check")
    args = ap.parse_args(negative_values(argv))
    os.environ.setdefault("MUJOCO_GL", "egl")    # before MuJoCo is loaded: the render needs it
    with user_errors(ap.prog):
        engines = [e.strip() for e in args.engines.split(",") if e.strip()]
        bad = [e for e in engines if e not in ENGINES]
        if not engines or bad:
            raise CLIError(f"--engines {args.engines!r}: choose from {', '.join(ENGINES)}")
        resolution = args.resolution if args.resolution is not None else (0.01 if args.quick else 0.001)
        if not (math.isfinite(resolution) and 0 < resolution <= 0.05):
            raise CLIError(f"--resolution {resolution!r}: must be in (0, 0.05] m")
        workers = args.workers if args.workers is not None else (os.cpu_count() or 1)
        if workers < 1:
            raise CLIError(f"--workers {workers}: must be at least 1")
        check_output_folder(args.out, "--out")
        report = build_report(args.out, engines, resolution, workers, args.quick)
    print(f"report: {summary_line(report['summary'])}; wall time {report['meta']['wall_s']:.0f} s; "
          f"wrote {os.path.join(args.out, 'index.html')} and report.md")
    return 0


def run() -> int:
    return entry(main)
