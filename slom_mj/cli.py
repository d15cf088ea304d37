"""Shared pieces of the command-line tools: --set, --engine, one-line errors."""
from __future__ import annotations

import argparse
import sys
from contextlib import contextmanager

from .engines import ENGINES
from .params import ParameterError, parse_set


class CLIError(Exception):
    """A user error: printed as one line, exit status 2."""


def add_common(parser: argparse.ArgumentParser, engine_default: str = "reference") -> None:
    parser.add_argument("--engine", default=engine_default, choices=ENGINES,
                        help=f"which engine runs the strides (default {engine_default})")
    parser.add_argument("--set", dest="sets", action="append", default=[], metavar="NAME=VALUE",
                        help="override a parameter field (repeatable), e.g. --set K_s=2500")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def params_from(args):
    return parse_set(args.sets)


@contextmanager
def user_errors(prog: str):
    """Turn user errors into one clear line on stderr and exit status 2."""
    from .stride import StateError
    try:
        yield
    except (CLIError, ParameterError, StateError, ValueError, FileNotFoundError) as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        raise SystemExit(2) from None
