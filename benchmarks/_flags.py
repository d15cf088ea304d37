"""The benchmarks' command lines: flag types that refuse a bad value in one line naming it
and the rule (argparse's usage line and status 2), and `--quick`, which sets some flags
itself, refusing those flags given beside it."""
from __future__ import annotations

import argparse
import math


def _whole(text: str, least: int, most: int | None = None) -> int:
    try:
        value = int(text)
    except ValueError:
        value = least - 1
    if value < least or (most is not None and value > most):
        span = f"from {least} to {most}" if most is not None else f"of at least {least}"
        raise argparse.ArgumentTypeError(f"{text!r}: must be a whole number {span}")
    return value


def positive_int(text: str) -> int:
    return _whole(text, 1)


def at_least(least: int, most: int | None = None):
    """The type of a whole number of at least `least` (and at most `most`, where given)."""
    def whole(text: str) -> int:
        return _whole(text, least, most)
    return whole


def nonnegative_int(text: str) -> int:
    return _whole(text, 0)


def positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: must be a positive number") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"{text!r}: must be a positive finite number")
    return value


def folder(text: str) -> str:
    """An output folder's name: not empty, and not a file that is there already."""
    import os
    if not text.strip():
        raise argparse.ArgumentTypeError(f"{text!r}: give the output folder's name (it is made if missing)")
    where = os.path.abspath(text)
    while not os.path.lexists(where) and os.path.dirname(where) != where:
        where = os.path.dirname(where)          # the nearest part of the path that is there
    if not os.path.isdir(where):
        whose = "is a file" if where == os.path.abspath(text) else f"lies in {where!r}, which is not a folder"
        raise argparse.ArgumentTypeError(f"{text!r}: {whose}, not a folder")
    return text


def timestep_list(text: str) -> list[float]:
    """Comma-separated timesteps, s: each a positive number."""
    parts = [t.strip() for t in text.split(",")]
    try:
        return [positive_float(t) for t in parts]
    except argparse.ArgumentTypeError:
        raise argparse.ArgumentTypeError(f"{text!r}: give comma-separated positive timesteps in s, "
                                         "e.g. 1e-3,5e-4") from None


def figure_file(text: str) -> str:
    """A figure's file name whose suffix matplotlib writes (png, pdf, svg, ...)."""
    import os
    from matplotlib.backend_bases import FigureCanvasBase
    kinds = FigureCanvasBase.get_supported_filetypes()
    suffix = os.path.splitext(text)[1].lower().lstrip(".")
    if not text.strip() or suffix not in kinds:
        raise argparse.ArgumentTypeError(f"{text!r}: the figure's file must end in one of "
                                         f"{', '.join('.' + k for k in sorted(kinds))}")
    return text


def image_size(text: str, largest: int = 4096) -> tuple[int, int]:
    """WIDTHxHEIGHT in pixels, each 1 to `largest`."""
    parts = text.lower().split("x")
    try:
        w, h = (int(v) for v in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: give WIDTHxHEIGHT in pixels, e.g. 640x480") from None
    if not (1 <= w <= largest and 1 <= h <= largest):
        raise argparse.ArgumentTypeError(f"{text!r}: each side must be 1 to {largest} pixels")
    return w, h


def quick_sets(ap: argparse.ArgumentParser, args: argparse.Namespace, *names: str, argv=None) -> None:
    """With --quick, refuse any of `names` (dest names) given on the command line (`argv`,
    default sys.argv's; argparse's abbreviations too): --quick sets them itself, and the
    value given would be dropped, even one equal to the default."""
    if not args.quick:
        return
    import sys
    tokens = [t.split("=")[0] for t in (sys.argv[1:] if argv is None else argv) if t.startswith("--")]
    given = [n for n in names
             if any(len(t) > 2 and f"--{n.replace('_', '-')}".startswith(t) for t in tokens)]
    if given:
        flags = [f"--{n.replace('_', '-')}" for n in given]
        shown = ", ".join(f"{f} {getattr(args, n)}" for f, n in zip(flags, given))
        ap.error(f"{shown}: --quick sets {' and '.join(flags)} itself; give one or the other")
