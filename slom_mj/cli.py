"""Shared pieces of the command-line tools: --set, --engine, output checks, one-line errors."""
from __future__ import annotations

import argparse
import os
import re
import signal
import sys
from contextlib import contextmanager

from .engines import ENGINE_CHOICES
from .params import ParameterError, parse_set


class CLIError(Exception):
    """A user error: printed as one line, exit status 2."""


class Parser(argparse.ArgumentParser):
    """argparse with its usage errors on one line (`prog: error: ...`, exit status 2);
    --help shows the usage."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def add_common(parser: argparse.ArgumentParser, engine_default: str = "reference") -> None:
    parser.add_argument("--engine", default=engine_default, choices=ENGINE_CHOICES,
                        help=f"which engine runs the strides (default {engine_default})")
    parser.add_argument("--set", dest="sets", action="append", default=[], metavar="NAME=VALUE",
                        help="override a parameter field (repeatable), e.g. --set K_s=2500")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def params_from(args):
    return parse_set(args.sets)


_NEGATIVE = re.compile(r"^-(\d|\.\d|inf|nan)", re.IGNORECASE)


def negative_values(argv: list[str] | None) -> list[str]:
    """`--height -0.05` as `--height=-0.05`: argparse would read a value that starts with
    '-' (a negative number, or a range such as -0.05:0:3) as an unknown option."""
    argv = list(sys.argv[1:] if argv is None else argv)
    out: list[str] = []
    for tok in argv:
        if out and out[-1].startswith("--") and "=" not in out[-1] and _NEGATIVE.match(tok):
            out[-1] = f"{out[-1]}={tok}"
        else:
            out.append(tok)
    return out


def check_output_file(path: str, what: str) -> str:
    """Refuse, before any work, an output file that cannot be written; make its folder when
    it is missing."""
    folder = os.path.dirname(os.path.abspath(path))
    if os.path.isdir(path):
        raise CLIError(f"{what} {path!r} is a folder, not a file")
    check_output_folder(folder, what)
    if not os.access(folder, os.W_OK) or (os.path.exists(path) and not os.access(path, os.W_OK)):
        raise CLIError(f"{what} {path!r} is not writable")
    return path


def check_output_folder(folder: str, what: str) -> str:
    """An output folder: made when missing, refused when it cannot be (a file on the way)."""
    try:
        os.makedirs(folder, exist_ok=True)
    except OSError as exc:
        raise CLIError(f"{what} {folder!r}: cannot make the folder ({exc.strerror})") from None
    if not os.access(folder, os.W_OK):
        raise CLIError(f"{what} {folder!r} is not a writable folder")
    return folder


def check_distinct(paths: dict[str, str]) -> None:
    """Refuse two outputs that are the same file (one would overwrite the other)."""
    seen: dict[str, str] = {}
    for what, path in paths.items():
        real = os.path.realpath(path)
        if real in seen:
            raise CLIError(f"{what} {path!r} is the same file as {seen[real]}: give them different names")
        seen[real] = what


@contextmanager
def user_errors(prog: str):
    """Turn user errors into one clear line on stderr: exit status 2; 1 when no fixed
    point exists (a finding about the hopper, not a bad input)."""
    from .analysis import FixedPointError
    from .stride import SimulationError, StateError, StrideFailed
    try:
        yield
    except FixedPointError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        raise SystemExit(1) from None
    except (CLIError, ParameterError, StateError, ValueError, SimulationError, StrideFailed) as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        raise SystemExit(2) from None
    except OSError as exc:
        where = f" ({exc.filename})" if exc.filename else ""
        print(f"{prog}: error: {exc.strerror or exc}{where}", file=sys.stderr)
        raise SystemExit(2) from None


def _terminate(signum, frame):
    raise KeyboardInterrupt


def entry(main) -> int:
    """Run a CLI's main as a program: SIGTERM stops it as Ctrl-C does; a closed pipe on
    standard output (`| head`) ends it quietly."""
    signal.signal(signal.SIGTERM, _terminate)
    try:
        code = main()
        sys.stdout.flush()
        return code
    except BrokenPipeError:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
