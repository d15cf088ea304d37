"""How a command-line tool runs as a program: the project's own errors as one line (any
other exception is a bug and shows its traceback), SIGTERM as Ctrl-C, one exit for an
interrupted sweep (status 130, what is recorded said), a closed pipe on standard output
ended quietly."""
from __future__ import annotations

import atexit
import os
import signal
import sys
import threading
from contextlib import contextmanager
from typing import NoReturn

from .errors import ArgumentError, CLIError, InputError


@contextmanager
def user_errors(prog: str, flags: dict[str, str] | None = None):
    """Turn user errors into one clear line on stderr: exit status 2; 1 when no fixed
    point exists (a finding about the hopper, not a bad input).  Only the project's own
    errors are the user's (`errors.InputError` and its kinds, `CLIError`, a simulation that
    broke): any other exception, a ValueError from numpy included, is a bug and shows as
    its traceback.  A library `ArgumentError` is said with the tool's option for its
    argument: `flags` maps argument names to options (default ``--name``)."""
    from .analysis import FixedPointError
    from .stride import SimulationError, StrideFailed
    prog = label(prog)
    try:
        yield
    except FixedPointError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        raise SystemExit(1) from None
    except ArgumentError as exc:
        print(f"{prog}: error: {exc.as_flag(flags)}", file=sys.stderr)
        raise SystemExit(2) from None
    except (CLIError, InputError, SimulationError, StrideFailed) as exc:   # not any ValueError: a bug shows
        print(f"{prog}: error: {exc}", file=sys.stderr)
        raise SystemExit(2) from None
    except BrokenPipeError:
        raise                     # `| head`: the program's entry ends quietly
    except OSError as exc:
        if exc.filename is None and not _stdout_writable():
            _stdout_to_devnull()
            print(f"{prog}: error: cannot write standard output ({exc.strerror or exc})", file=sys.stderr)
            raise SystemExit(2) from None
        where = f" ({exc.filename})" if exc.filename else ""
        print(f"{prog}: error: {exc.strerror or exc}{where}", file=sys.stderr)
        raise SystemExit(2) from None
    except RuntimeError as exc:
        if "MUJOCO_GL" not in str(exc):
            raise
        # MuJoCo refuses, at its import, an OpenGL backend it does not know
        print(f"{prog}: error: {' '.join(str(exc).split())}: set MUJOCO_GL to egl, osmesa or glfw, "
              "or leave it unset", file=sys.stderr)
        raise SystemExit(2) from None


@contextmanager
def interrupted(prog: str, records, what: str = "runs", out: str | None = None):
    """The one exit of an interrupted sweep (Ctrl-C, or SIGTERM through `entry`): says how
    many `what` are recorded (`records`: the store's records) and where, then exits with
    status 130.  Nothing recorded is lost: a rerun with the same store goes on from them."""
    try:
        yield
    except KeyboardInterrupt:
        where = f" in {out}: rerun with the same --out to go on" if out else ""
        print(f"{label(prog)}: interrupted; {len(records)} {what} recorded{where}", file=sys.stderr)
        raise SystemExit(130) from None


def _stdout_writable() -> bool:
    """Whether standard output takes a write: a write of no bytes, which a full device
    (/dev/full) refuses as a real one, and a file or pipe with room takes with no effect."""
    try:
        os.write(sys.stdout.fileno(), b"")
    except (OSError, AttributeError, ValueError):
        return False
    return True


_MAIN: dict = {"pid": None}     # the process whose `entry` installed _terminate


def _terminate(signum, frame):
    if _MAIN["pid"] is not None and os.getpid() != _MAIN["pid"]:
        # a worker forked before it set its own handler: it ends as the signal's default does
        signal.signal(signum, signal.SIG_DFL)
        os.kill(os.getpid(), signum)
        return
    raise KeyboardInterrupt


def label(prog: str) -> str:
    """The name a tool's messages begin with: the one the user typed.  A console script
    (`slom-basin`) is labelled by its own name, `python -m slom_mj.basin` by that."""
    typed = os.path.basename(sys.argv[0]) if sys.argv and sys.argv[0] else ""
    return typed if typed.startswith("slom-") and prog.startswith("python -m slom_mj") else prog


def _prog(main) -> str:
    mod = getattr(main, "__module__", "") or "slom_mj"
    if mod == "__main__":        # run as python -m NAME: the module's own name
        spec = getattr(sys.modules.get("__main__"), "__spec__", None)
        name = getattr(spec, "name", None)
        if name is None:         # a script (a benchmark): its file's name
            return os.path.basename(sys.argv[0]) if sys.argv and sys.argv[0] else "slom_mj"
        mod = name
    for tail in (".cli", ".__main__", ".build"):
        if mod.endswith(tail):
            mod = mod[: -len(tail)]
    return label(f"python -m {mod}")


def _stdout_to_devnull() -> None:
    """Standard output can take no more (closed reader, full disk): what is buffered is
    dropped, so that the interpreter's last flush raises nothing at exit."""
    try:
        fd = os.open(os.devnull, os.O_WRONLY)
        os.dup2(fd, sys.stdout.fileno())
    except (OSError, AttributeError, ValueError):
        sys.stdout = None


def _say_long_compiles(prog: str) -> None:
    """A tool says on standard error when a first run compiles for a minute (logger
    "slom_mj.compile"); a library user's logging is left as it is."""
    import logging
    log = logging.getLogger("slom_mj.compile")
    if not log.handlers:
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter(f"{prog}: %(message)s"))
        log.addHandler(handler)
        log.setLevel(logging.INFO)


def entry(main, files: bool = False) -> int:
    """Run a CLI's main as a program: SIGTERM (and SIGHUP) stops it as Ctrl-C does; a closed pipe on
    standard output (`| head`) ends it quietly; standard output closed (`>&-`) is refused
    before any work (where `files`, a tool whose results are files, it writes them all the
    same), and one that cannot be written (`> /dev/full`) is said in one line."""
    _MAIN["pid"] = os.getpid()
    signal.signal(signal.SIGTERM, _terminate)
    if hasattr(signal, "SIGHUP") and signal.getsignal(signal.SIGHUP) is signal.SIG_DFL:
        signal.signal(signal.SIGHUP, _terminate)   # a closed terminal too (nohup's ignoring it is kept)
    signal.signal(signal.SIGINT, signal.default_int_handler)   # a Ctrl-C is KeyboardInterrupt again (see slom_mj/__init__)
    prog = _prog(main)
    if sys.stderr is None:
        # 2>&-: Python's print(file=None) would write warnings into the results, a file
        # opened later would take descriptor 2 (and whatever C code writes to standard
        # error with it), and child processes (glfw's library probe) fail without one
        fd = os.open(os.devnull, os.O_WRONLY)
        if fd != 2:
            os.dup2(fd, 2)
            os.close(fd)
        os.set_inheritable(2, True)      # os.open's descriptors are not, and a child needs it
        sys.stderr = open(2, "w", closefd=False)
    _say_long_compiles(prog)
    if sys.stdout is None and files:
        # a tool whose results are files (figures, a video, a report) writes them all the
        # same; what it would print (the files' names) goes nowhere
        fd = os.open(os.devnull, os.O_WRONLY)
        if fd != 1:
            os.dup2(fd, 1)
            os.close(fd)
        sys.stdout = open(1, "w", closefd=False)
    if sys.stdout is None:
        print(f"{prog}: error: standard output is closed: the results would be lost (give it a "
              "file or a pipe)", file=sys.stderr)
        return 2
    try:
        code = main()
    except SystemExit as exc:
        # an error is said already; a clean exit (--help, --version) whose output is lost says so
        ok = _flush_stdout(prog, quiet=bool(exc.code))
        if not exc.code and not ok:
            return 2
        raise
    except BrokenPipeError:
        _stdout_to_devnull()
        return 0
    except OSError as exc:          # writing standard output failed (a full disk, say)
        _stdout_to_devnull()
        print(f"{prog}: error: cannot write standard output ({exc.strerror or exc})", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        _flush_stdout(prog, quiet=True)
        print("interrupted", file=sys.stderr)
        return 130
    return code if _flush_stdout(prog) else 2


def script(main) -> int:
    """Run a script's main (a benchmark's) as a tool runs: `entry`, with the project's own
    errors said in one line by `user_errors`."""
    prog = _prog(main)

    def run():
        with user_errors(prog):
            return main()
    run.__module__ = main.__module__
    return entry(run)


def exit_program(code: int) -> NoReturn:
    """End a tool's process with `code` once its run is over (`python -m slom_mj.NAME`): the
    exit handlers run and standard output and error are flushed, as at any exit, and then
    the process ends without the interpreter's teardown of every object, which takes about
    0.4 s once the compiled reference stride is loaded (LLVM's objects freed one by one).
    A tool has closed what it wrote (its stores, files and executors) before it returns;
    should another thread still run, the interpreter's own exit waits for it instead."""
    if threading.active_count() > 1:
        sys.exit(code)
    try:
        atexit._run_exitfuncs()
    finally:
        for stream in (sys.stdout, sys.stderr):
            try:
                if stream is not None:
                    stream.flush()
            except (OSError, ValueError):     # a closed pipe: what is lost was said already
                pass
        os._exit(code)


def _flush_stdout(prog: str, quiet: bool = False) -> bool:
    """Flush standard output; False (and one line, unless quiet) when it cannot be written."""
    try:
        sys.stdout.flush()
        return True
    except BrokenPipeError:
        _stdout_to_devnull()
        return True
    except OSError as exc:
        _stdout_to_devnull()
        if not quiet:
            print(f"{prog}: error: cannot write standard output ({exc.strerror or exc})", file=sys.stderr)
        return False
