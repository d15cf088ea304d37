"""The basin tool's map mode (--map, --map-state, --map-out): its options checked before
any work, and the map written as PREFIX.json and PREFIX.png."""
from __future__ import annotations

import math
import os

import numpy as np

from .. import __version__
from ..cli import CLIError
from ..outputs import json_text, replacing
from ..terrain import H_MAX, Terrain
from .maps import MAP_STATES, MAX_CELLS, basin_map, pyplot, write_map_png

MAP_STATE_DEFAULT = "ldot=-0.2:0.2:9"
MAP_OUT_DEFAULT = "out/basin_map"


def parse_range(text: str, what: str) -> np.ndarray:
    """'START:STOP:COUNT' -> COUNT values from START to STOP inclusive."""
    try:
        ta, tb, tn = text.split(":")
        a, b, n = float(ta), float(tb), int(tn)
    except ValueError:
        raise CLIError(f"{what} {text!r}: expected START:STOP:COUNT, e.g. 0:0.06:13") from None
    if n < 1 or not (math.isfinite(a) and math.isfinite(b)):
        raise CLIError(f"{what} {text!r}: COUNT must be >= 1 and the ends finite")
    if n > MAX_CELLS:
        raise CLIError(f"{what} {text!r}: COUNT {n} is over {MAX_CELLS} (a map holds at most {MAX_CELLS} cells)")
    if n == 1 and a != b:
        raise CLIError(f"{what} {text!r}: COUNT 1 is one value: give START = STOP (or a COUNT of 2 or more)")
    values = np.linspace(a, b, n)
    if len({round(float(v), 9) for v in values}) < n:     # the runs' heights and states are kept to 1e-9
        raise CLIError(f"{what} {text!r}: gives the same value more than once (START = STOP, or "
                       "steps below 1e-9): each cell of a map is one run")
    return values


def parse_map_args(args, disturbance: str):
    """(heights, state name, deviations) of --map and --map-state, checked before any work."""
    heights = parse_range(args.map, "--map")
    name, sep, rng = args.map_state.partition("=")
    if not sep or name not in MAP_STATES:
        raise CLIError(f"--map-state {args.map_state!r}: expected NAME=START:STOP:COUNT with NAME in {', '.join(MAP_STATES)}")
    devs = parse_range(rng, "--map-state")
    if heights.size * devs.size > MAX_CELLS:
        raise CLIError(f"--map {args.map!r} x --map-state {args.map_state!r}: {heights.size * devs.size} "
                       f"cells, over the {MAX_CELLS} a map holds")
    if np.any(np.abs(heights) > H_MAX):
        raise CLIError(f"--map {args.map!r}: every step height must be within +-{H_MAX:g} m")
    for H in heights:
        Terrain(disturbance, float(H))  # its sign rule
    return heights, name, devs


def check_map_prefix(prefix: str) -> None:
    """--map-out PREFIX names two files, PREFIX.json and PREFIX.png: a prefix that is a folder
    (or ends in one), standard output or an existing non-file (a device) is refused."""
    if prefix == "-":
        raise CLIError("--map-out '-': the map is two files (PREFIX.json and PREFIX.png), not "
                       "standard output; give a name prefix")
    if not os.path.basename(prefix) or os.path.isdir(prefix):
        raise CLIError(f"--map-out {prefix!r} is a folder: give a name prefix (e.g. {os.path.join(prefix, 'map')!r})")
    if os.path.exists(prefix) and not os.path.isfile(prefix):
        raise CLIError(f"--map-out {prefix!r} is not a regular file's name (a device or pipe): give a "
                       "name prefix in a folder of your own")


def run_map(args, settings, c, d, e, executor, store, progress, map_args) -> int:
    heights, name, devs = map_args
    pyplot()      # loaded before the runs: an interrupt must not land in an import
    grid = basin_map(c, d, e, heights, name, devs, settings, executor, store, progress)
    from ..params import hopper_note
    note = hopper_note(settings.params)
    data = dict(controller=c, disturbance=d, engine=e, design=args.design, state=name,
                criterion=settings.criterion, params=dict(settings.params), note=note or None,
                heights=heights.tolist(), deviations=devs.tolist(), grid=grid, version=__version__)
    with replacing(args.map_out + ".json") as fh:
        fh.write(json_text(data))
    write_tables(args, [cell for row in grid for cell in row])
    write_map_png(grid, name, f"{c} on {e}, {d} step against initial {name} deviation", args.map_out + ".png")
    if args.csv == "-":
        return 0
    conv = sum(cell["survived"] for r in grid for cell in r)   # the criterion's verdict
    verb = {"converge": "converged", "survive": "survived"}.get(settings.criterion,
                                                              "converged within the limits")
    if args.json:
        print(json_text(dict(map=args.map_out + ".json", png=args.map_out + ".png",
                              survived=conv, cells=len(heights) * len(devs), criterion=settings.criterion,
                              params=dict(settings.params), note=note or None)))
    else:
        print(f"basin map: {conv} of {len(heights) * len(devs)} runs {verb} (criterion {settings.criterion}); "
              f"wrote {args.map_out}.json and {args.map_out}.png" + (f"\n{note}" if note else ""))
    return 0


def write_tables(args, rows: list[dict]) -> None:
    from ..tables import write_csv, write_parquet
    if args.csv:
        write_csv(rows, args.csv)
    if args.parquet:
        write_parquet(rows, args.parquet)
