"""Shared pieces of the command-line tools: the parser, --set, --engine, --workers and the
output checks.  How a tool runs as a program (its errors as one line, Ctrl-C, a closed pipe)
is `program.py`; its names are re-exported here for the tools."""
from __future__ import annotations

import argparse
import errno
import os
import re
import stat
import sys

from .engines import ENGINE_CHOICES
from .errors import CLIError
from .params import parse_set
from .program import entry, interrupted, label, user_errors

__all__ = ["CLIError", "Parser", "add_common", "add_list_controllers", "add_params", "add_workers",
           "check_distinct", "check_output_file", "check_output_folder", "controller_help", "entry",
           "given", "interrupted", "label", "negative_values", "not_with", "params_from",
           "user_errors", "workers_from"]


_NEGATIVE = re.compile(r"^-(\d|\.\d|inf|nan)", re.IGNORECASE)


class Parser(argparse.ArgumentParser):
    """argparse with its usage errors on one line (`prog: error: ...`, exit status 2);
    --help shows the usage."""

    def __init__(self, *args, **kwargs):
        if isinstance(kwargs.get("prog"), str):
            kwargs["prog"] = label(kwargs["prog"])      # a console script's own name
        super().__init__(*args, **kwargs)
        from . import __version__
        self.add_argument("--version", action="version", version=f"%(prog)s (slom_mj {__version__})")
        # values that start with '-' and are numbers or ranges (-0.05, -1e-3, -inf, -0.05:0:3)
        # are values, not options, also for options that take several (--noise -0.01 0 0):
        # argparse's own pattern knows only -1 and -.5 (no option of ours looks like a number)
        self._negative_number_matcher = _NEGATIVE

    def parse_args(self, args=None, namespace=None):  # type: ignore[override]
        """As argparse's; --list-controllers (`add_list_controllers`) prints its listing
        here, after the whole command line has parsed, and exits."""
        ns = super().parse_args(args, namespace)
        if getattr(ns, "list_controllers", False):
            self._print_message(_list_controllers(bool(getattr(ns, "json", False))) + "\n", sys.stdout)
            self.exit(0)
        return ns

    def parse_known_args(self, args=None, namespace=None):
        """A single-value option given twice is refused (argparse would keep the last one
        without a word: `--ds 0.05 --ds 0.07` ran at 0.07)."""
        tokens = list(sys.argv[1:] if args is None else args)
        for action in self._actions:
            if type(action).__name__ != "_StoreAction" or not action.option_strings:
                continue
            n = sum(1 for tok in tokens for opt in action.option_strings
                    if tok == opt or tok.startswith(opt + "="))
            if n > 1:
                self.error(f"{action.option_strings[-1]} is given {n} times: give it once")
        return super().parse_known_args(args, namespace)

    def _print_message(self, message, file=None):
        """As argparse's, but a write that fails (--version or --help into a full disk) is
        raised, for the tool to say so, not dropped."""
        if message:
            (file or sys.stderr).write(message)

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def add_common(parser: argparse.ArgumentParser, engine_default: str = "reference") -> None:
    parser.add_argument("--engine", default=engine_default, choices=ENGINE_CHOICES,
                        help=f"which engine runs the strides (default {engine_default})")
    add_params(parser)
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def controller_help(what: str) -> str:
    """--controller's help: `what`, then every registered name (the registry, read at once)."""
    from .controllers import REGISTRY
    return f"{what}; one of: {', '.join(REGISTRY)} (--list-controllers describes them)"


def add_list_controllers(parser: argparse.ArgumentParser) -> None:
    """--list-controllers: the listing is printed once the whole command line has parsed
    (`Parser.parse_args`), so a flag the tool does not have is refused and --json is kept."""
    parser.add_argument("--list-controllers", action="store_true",
                        help="list the registered controllers (name, chapter, inputs, what it is) and exit"
                             " (with --json, where the tool has it, as JSON)")


def _first_sentence(doc: str, width: int = 100) -> str:
    text = " ".join(doc.split())
    end = text.find(". ")
    text = text if end < 0 else text[: end + 1]
    return text if len(text) <= width else text[: width - 3].rstrip() + "..."


def _list_controllers(as_json: bool) -> str:
    """The registered controllers, a line each (name, chapter, inputs, what it is), or as JSON."""
    from .controllers import REGISTRY
    if as_json:
        from .outputs import json_text
        return json_text(dict(controllers=[dict(name=s.name, chapter=s.chapter, inputs=list(s.inputs),
                                                 doc=_first_sentence(s.doc)) for s in REGISTRY.values()]))
    width = max(map(len, REGISTRY))
    return "\n".join(f"{s.name:<{width}}  ch{s.chapter}  {'+'.join(s.inputs):<6}  {_first_sentence(s.doc)}"
                     for s in REGISTRY.values())


def add_params(parser: argparse.ArgumentParser) -> None:
    """--mjcf FILE (the physical numbers of an MJCF file) and --set NAME=VALUE over them."""
    parser.add_argument("--mjcf", metavar="FILE", default=None,
                        help="read the hopper's physical numbers from this MJCF file (an edited "
                             "models/scene.xml; default: the thesis's numbers)")
    parser.add_argument("--set", dest="sets", action="append", default=[], metavar="NAME=VALUE",
                        help="override a parameter field (repeatable), e.g. --set K_s=2500; "
                             "applied after --mjcf")


def add_workers(parser: argparse.ArgumentParser, what: str = "runs") -> None:
    """--workers N and --workers-force (more processes than the machine has cores)."""
    parser.add_argument("--workers", type=int, default=None,
                        help=f"processes for the {what} (default: the machine's cores; more are capped "
                             "to them unless --workers-force)")
    parser.add_argument("--workers-force", action="store_true",
                        help="start --workers processes even beyond the machine's cores")


def workers_from(args, prog: str) -> int:
    """--workers checked: at least 1; above the machine's cores, capped to them with a
    warning (each would only wait for a core) unless --workers-force, which starts up to
    WORKERS_PER_CORE_MAX a core.  Under --scheduler the
    cluster's own workers run the jobs: --workers there is refused rather than dropped."""
    if getattr(args, "scheduler", None):       # (an empty address gets its own line later)
        if args.workers is not None or getattr(args, "workers_force", False):
            flag = "--workers-force" if args.workers is None else f"--workers {args.workers}"
            raise CLIError(f"{flag}: with --scheduler the cluster's workers run the jobs, not local "
                           "processes: give --workers or --scheduler, not both")
        return 1
    cores = os.cpu_count() or 1
    n = cores if args.workers is None else args.workers
    if n < 1:
        raise CLIError(f"--workers {n}: must be at least 1")
    if n > WORKERS_PER_CORE_MAX * cores and getattr(args, "workers_force", False):
        raise CLIError(f"--workers {n}: at most {WORKERS_PER_CORE_MAX} per core, {WORKERS_PER_CORE_MAX * cores} on "
                       f"this machine's {cores} cores, even with --workers-force (each process holds its engines "
                       "in memory; beyond that they only wait)")
    if n > cores and not getattr(args, "workers_force", False):
        print(f"{prog}: warning: --workers {n} is more than the {cores} cores of this machine: "
              f"using {cores} (--workers-force starts {n})", file=sys.stderr)
        n = cores
    return n


WORKERS_PER_CORE_MAX = 16     # --workers-force's limit: processes a core


def params_from(args):
    """The parameters of --mjcf (or Params()) with the --set changes applied."""
    base = None
    if getattr(args, "mjcf", None) is not None:
        from .mujoco_engine.file_params import params_from_model
        base = params_from_model(args.mjcf)
    return parse_set(args.sets, base)


def negative_values(argv: list[str] | None) -> list[str]:
    """The arguments as given.  Values that start with '-' (a negative number, a range such
    as -0.05:0:3) are read as values by `Parser` itself; this stays for the tools' calls."""
    return list(sys.argv[1:] if argv is None else argv)


def given(tokens: list[str], options) -> list[str]:
    """Which of `options` the command line names (as `--opt value` or `--opt=value`)."""
    return [o for o in options if any(t == o or t.startswith(o + "=") for t in tokens)]


def not_with(tokens: list[str], mode: str, options) -> None:
    """Refuse options that `mode` would ignore (an option silently ignored is a wrong answer
    to what was asked)."""
    used = given(tokens, options)
    if used:
        raise CLIError(f"{mode} does not use {', '.join(used)}: drop {'it' if len(used) == 1 else 'them'}")


def _kind(mode: int) -> str:
    """What a file that is not a regular file is, in words."""
    for test, words in ((stat.S_ISDIR, "a folder"), (stat.S_ISCHR, "a character device"),
                        (stat.S_ISBLK, "a block device"), (stat.S_ISFIFO, "a named pipe (fifo)"),
                        (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return words
    return "not a regular file"


def check_output_file(path: str, what: str, suffixes: tuple[str, ...] = (), stdout: bool = False) -> str:
    """Refuse, before any work, an output file that cannot be written, or that is there and
    is not a regular file (a device such as /dev/null, a folder, a fifo: the outputs are
    written to a temporary file and renamed over the target, which would replace it); with
    `suffixes`, a name that does not end in one of them (nothing is appended to a name).
    ``-`` is standard output where `stdout` offers it, and refused elsewhere.  Makes the
    file's folder when it is missing."""
    if not isinstance(path, str) or not path:
        raise CLIError(f"{what} {path!r}: give a file name")
    if path == "-":
        if stdout:
            return path
        raise CLIError(f"{what} '-': this output cannot go to standard output; give a file name")
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        mode = None
    except OSError as exc:
        mode = None
        if exc.errno not in (errno.ENOTDIR, errno.ENOENT):
            raise CLIError(f"{what} {path!r}: cannot check it ({exc.strerror})") from None
    if mode is not None and stat.S_ISDIR(mode):
        raise CLIError(f"{what} {path!r} is a folder, not a file")
    if mode is not None and not stat.S_ISREG(mode):
        raise CLIError(f"{what} {path!r} is {_kind(mode)}, not a regular file: give the name of a "
                       "file (new, or one to replace)")
    if suffixes and not path.lower().endswith(tuple(s.lower() for s in suffixes)):
        raise CLIError(f"{what} {path!r}: the file name must end in {' or '.join(suffixes)} "
                       "(nothing is appended to the name given)")
    folder = os.path.dirname(os.path.abspath(path))
    check_output_folder(folder, what)
    if not os.access(folder, os.W_OK) or (mode is not None and not os.access(path, os.W_OK)):
        raise CLIError(f"{what} {path!r} is not writable")
    import tempfile
    try:    # a file made and removed there: what the permission bits do not say (/proc, a full disk)
        fd, probe = tempfile.mkstemp(dir=folder, prefix=".slom-probe-")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise CLIError(f"{what} {path!r}: cannot write a file in {folder!r} ({exc.strerror})") from None
    return path


def check_output_folder(folder: str, what: str) -> str:
    """An output folder: made when missing, refused when it cannot be (a file on the way),
    and refused as "-", which names standard output for a file but cannot be a folder."""
    if folder.strip() == "-":
        raise CLIError(f"{what} {folder!r}: this output is a folder of files; '-' (standard output) "
                       "cannot hold it: name a folder")
    if not folder.strip():
        raise CLIError(f"{what} {folder!r}: an empty name names no folder: give the folder's path "
                       "('.' for this one)")
    try:
        mode = os.stat(folder).st_mode
    except OSError:
        mode = None
    if mode is not None and not stat.S_ISDIR(mode):
        kind = "a file" if stat.S_ISREG(mode) else _kind(mode)
        raise CLIError(f"{what} {folder!r} is {kind}, not a folder")
    try:
        os.makedirs(folder, exist_ok=True)
    except OSError as exc:
        raise CLIError(f"{what} {folder!r}: cannot make the folder ({exc.strerror})") from None
    if not os.access(folder, os.W_OK):
        raise CLIError(f"{what} {folder!r} is not a writable folder")
    return folder


def _identity(path: str):
    """What makes two names one file: its device and inode when it exists (hard links and
    symbolic links alike), else the resolved path it would be made at."""
    try:
        st = os.stat(path)
        return ("inode", st.st_dev, st.st_ino)
    except OSError:
        return ("path", os.path.realpath(path))


def check_distinct(paths: dict[str, str]) -> None:
    """Refuse two outputs that are the same file (one would overwrite the other)."""
    seen: dict = {}
    for what, path in paths.items():
        ident = ("stdout",) if path == "-" else _identity(path)
        if ident in seen:
            raise CLIError(f"{what} {path!r} is the same file as {seen[ident]}: give them different names")
        seen[ident] = what

