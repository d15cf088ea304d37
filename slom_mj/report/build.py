"""The report as a whole: its sections (chapters.py, basins.py), the figures and the
render, the summary, the page (page.py) and the command line."""
from __future__ import annotations

import argparse
import dataclasses
import glob
import math
import os
import platform
import sys
import time

from .. import __version__
from ..progress import stage
from ..cli import (CLIError, Parser, add_workers, check_output_folder, entry, negative_values, user_errors,
                   workers_from)
from ..engines import ENGINES
from ..outputs import json_text, replacing
from ..params import Params
from ..tolerances import KNOWN, OPEN
from .basins import BASIN_TABLES, OWN_VARIANTS, basin_tables, basins
from .chapters import chapter2, designs
from .rows import FAIL, KNOWN_, PASS, Section
from .page import write_html, write_markdown
QUICK_CONTROLLERS = ("lqr", "wheel-lqr", "dual-pole")
DESCRIPTION = """\
Every table of the thesis this project reproduces (the fixed points and eigenvalues of
chapter 2, the designs of chapters 3-5 and their basins of attraction under both criteria),
computed on each engine beside the thesis's number, with the difference, the tolerance and
a status: PASS, KNOWN (a documented cause, linked) or FAIL (with what is known of it).
Writes index.html, report.md and report.json into --out, with the figures and a rendered
frame.

How long: the full report (1 mm basins, three engines) makes about 19,000 closed-loop runs,
10-25 minutes on two cores from an empty folder; --quick (1 cm basins of three controllers)
takes about a minute.  The basin runs are kept in --out/basins.jsonl, so a second run, or
one resumed after an interruption, only runs what is missing."""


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


def failing_rows(sections: list[Section]) -> dict[str, list[list[str]]]:
    """Each row label ("controller, disturbance" in the basin tables) that has a FAIL cell,
    with where it fails: [engine, criterion] pairs (criterion "" outside the basin tables),
    in the page's order."""
    out: dict[str, list[list[str]]] = {}
    for s in sections:
        for t in s.tables:
            criterion = t.caption.split("criterion ")[1].split(" ")[0] if "criterion " in t.caption else ""
            for r in t.rows:
                for col, cell in r["cells"].items():
                    if cell["status"] == FAIL:
                        out.setdefault(r["item"], []).append([col, criterion])
    return out


def known_used(sections: list[Section]) -> set[str]:
    """The KNOWN reasons some cell of this report is marked with (the page lists those)."""
    return {cell["known"] for s in sections for t in s.tables for r in t.rows
            for cell in r["cells"].values() if cell.get("known")}


def open_groups(sections: list[Section]) -> dict[str, dict]:
    """The unexplained FAIL groups (`explained.OPEN`) that this report has FAILs of: each
    with only its rows that fail here, and where; a group with none is left out, so the
    page's headings agree with its summary."""
    failing = failing_rows(sections)
    out = {}
    for key, group in OPEN.items():
        rows = [r for r in group.rows if r in failing]
        if rows:
            out[key] = dict(dataclasses.asdict(group), rows=rows, where={r: failing[r] for r in rows})
    grouped = {r for group in OPEN.values() for r in group.rows}
    rest = [r for r in failing if r not in grouped]
    if rest:
        out["ungrouped"] = dict(rows=rest, where={r: failing[r] for r in rest}, title="rows no group covers",
                                text="These FAIL rows have no account in slom_mj/explained.py yet.")
    return out


def build_report(out: str, engines=ENGINES, resolution: float = 0.001, workers: int = 2,
                 quick: bool = False, say=None, scheduler: str | None = None) -> dict:
    """The report into the folder `out`; `say(text)` hears each stage as it starts (the
    tool prints them on stderr, with the time so far).  Its basin runs go to `workers`
    local processes, or to the workers of the Dask scheduler at `scheduler` (the stores
    stay here, in `out`).  Its meta holds each stage's wall
    time (`stages_s`) and what the basin runs cost per engine (`basin_cost`)."""
    t0 = time.time()
    quiet = say is None
    tell = say or (lambda text: None)
    starts: list[tuple[str, float]] = []      # (stage, its start), in order

    def stage(key: str, text: str) -> None:
        starts.append((key, time.time() if starts else t0))     # the stages cover the whole
        tell(text)

    engines = list(engines)
    from .basins import check_stores
    check_stores(out, resolution)
    stage("designs", f"chapter 2 and the designs on {', '.join(engines)}")
    sections = [chapter2(engines, quick)] + designs(engines)
    controllers = QUICK_CONTROLLERS if quick else (tuple(c for _, _, cs in BASIN_TABLES for c in cs)
                                                   + tuple(c for cs in OWN_VARIANTS.values() for c in cs))
    stage("basins", f"basin tables: {len(controllers)} controllers x {len(engines)} engines x 4 steps "
          f"at {resolution:g} m (the longest stage; its runs are kept in {out}/basins.jsonl)")
    cost: dict = {}
    rows = basins(engines, controllers, resolution, workers, out, progress=not quiet, cost=cost,
                  scheduler=scheduler)
    by_anchor = {s.anchor: s for s in sections}
    for anchor, tables in basin_tables(rows, engines, resolution).items():
        by_anchor[anchor].tables.extend(tables)
    stage("figures", "figures")
    for anchor, path, caption in figures(out, quick):
        by_anchor[anchor].figures.append((path, caption))
    from .compliant import section as compliant_section
    stage("compliant", "the rigid and compliant MuJoCo engines side by side")
    compliant = compliant_section(sections, out, quick)
    if compliant is not None:
        from . import friction
        mus, ctrls, dists = friction.plan(quick)
        stage("friction", f"finite friction: {', '.join(ctrls)} basins against {', '.join(dists)} at mu = "
              f"{', '.join(f'{m:g}' for m in mus)} on {', '.join(engines)} (kept in {out}/basins-mu-*.jsonl)")
        found = friction.basins(engines, workers, out, quick, progress=not quiet, scheduler=scheduler)
        compliant.tables += [friction.basin_table(found, engines), friction.gait_table(engines, quick)]
        sections.append(compliant)
    stage("render", "a rendered frame")
    frame, frame_caption = render_frame(out)
    end = time.time()
    wall = end - t0
    stages = {k: b - a for (k, a), (_, b) in zip(starts, starts[1:] + [("end", end)])}
    meta = dict(version=__version__, engines=engines, resolution=resolution, workers=workers, quick=quick,
                scheduler=scheduler,
                params={f.name: getattr(Params(), f.name) for f in dataclasses.fields(Params)},
                machine=dict(platform=platform.platform(), python=sys.version.split()[0],
                             cpus=os.cpu_count(), processor=platform.processor() or platform.machine()),
                software=_versions(), wall_s=wall, stages_s=stages, basin_cost=cost,
                render=frame, render_caption=frame_caption)
    counts = summary(sections)
    report = dict(meta=meta, summary=counts, sections=[dataclasses.asdict(s) for s in sections],
                  known={k: dataclasses.asdict(v) for k, v in KNOWN.items() if k in known_used(sections)},
                  open=open_groups(sections))
    with replacing(os.path.join(out, "report.json")) as fh:
        fh.write(json_text(report, indent=1, default=float))
    write_html(report, os.path.join(out, "index.html"))
    write_markdown(report, os.path.join(out, "report.md"))
    return report


def _versions() -> dict:
    import importlib.metadata as md
    out: dict[str, str | None] = {}
    for name in ("mujoco", "numpy", "scipy", "control", "numba"):
        try:
            out[name] = md.version(name)
        except md.PackageNotFoundError:
            out[name] = None
    return out


def summary_line(counts: dict) -> str:
    return "; ".join(f"{col}: {c[PASS]} PASS, {c[KNOWN_]} KNOWN, {c[FAIL]} FAIL" for col, c in counts.items())


def main(argv=None) -> int:
    ap = Parser(prog="python -m slom_mj.report", description=DESCRIPTION,
                formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=os.path.join("out", "report"),
                    help="output folder (default out/report, beside the other tools' outputs; made if missing)")
    ap.add_argument("--engines", default=",".join(ENGINES), help="comma-separated (default reference,mujoco,mujoco-contact)")
    ap.add_argument("--resolution", type=float, default=None,
                    help="basin resolution, m, in [0.0001, 0.04] (default 0.001; 0.01 with --quick)")
    add_workers(ap, "basins")
    ap.add_argument("--scheduler", default=None, metavar="ADDRESS",
                    help="a Dask scheduler to spread the basin runs over (the stores stay in --out)")
    ap.add_argument("--quick", action="store_true", help="1 cm basins of three controllers, fewer rows: CI's check")
    args = ap.parse_args(negative_values(argv))
    os.environ.setdefault("MUJOCO_GL", "egl")    # before MuJoCo is loaded: the render needs it
    with user_errors(ap.prog, {"path": "store", "address": "--scheduler"}):   # its stores are files in --out
        engines = [e.strip() for e in args.engines.split(",")]
        bad = [e for e in engines if e not in ENGINES]
        if not engines or bad:
            raise CLIError(f"--engines {args.engines!r}: choose from {', '.join(ENGINES)} (a comma-separated list)")
        if len(set(engines)) < len(engines):
            raise CLIError(f"--engines {args.engines!r}: name each engine once")
        resolution = args.resolution if args.resolution is not None else (0.01 if args.quick else 0.001)
        from ..basin.runs import RESOLUTION_RANGE      # the basin tool's own rule, checked before any work
        lo, hi = RESOLUTION_RANGE
        if not (math.isfinite(resolution) and lo <= resolution <= hi):
            raise CLIError(f"--resolution {resolution!r}: must be a number of metres in [{lo:g}, {hi:g}] "
                           "(the basin tool's range)")
        if args.scheduler is not None and not args.scheduler.strip():     # before any work
            raise CLIError(f"--scheduler {args.scheduler!r}: give the scheduler's address, e.g. tcp://host:8786")
        workers = workers_from(args, ap.prog)
        check_output_folder(args.out, "--out")
        t0 = time.time()
        try:
            report = build_report(args.out, engines, resolution, workers, args.quick,
                                  say=lambda text: stage("report", f"[{time.time() - t0:5.0f} s] {text}"),
                                  scheduler=args.scheduler)
        except KeyboardInterrupt:
            kept = sorted(glob.glob(os.path.join(args.out, "basins*.jsonl")))
            what = (f"the basin runs made so far are kept in {', '.join(kept)}: the same command goes on "
                    "from them" if kept else "no basin run had finished")
            print(f"report: interrupted after {time.time() - t0:.0f} s; {what} (the page is written at the end)",
                  file=sys.stderr)
            raise SystemExit(130) from None
    print(f"report: {summary_line(report['summary'])}; wall time {report['meta']['wall_s']:.0f} s; "
          f"wrote {os.path.join(args.out, 'index.html')} and report.md")
    return 0


def run() -> int:
    return entry(main, files=True)
