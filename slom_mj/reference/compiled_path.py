"""The reference stride compiled with numba (`compiled/`): the back-end of `ReferenceEngine`
("reference") that runs the scipy path's DOP853 steps, events and equations in machine
code, within 1e-12 of it and about sixty times faster."""
from __future__ import annotations

import logging
import threading

import numpy as np

from ..stride import Inputs, State, StrideResult

_log = logging.getLogger("slom_mj.reference")
# said when the first compiled call of a process is still running after COMPILE_NOTE_S:
# numba is compiling (a fresh environment; about a minute on two cores, then cached on
# disk).  The tools show this logger on standard error (program.entry).
COMPILE_LOG = logging.getLogger("slom_mj.compile")
COMPILE_NOTE_S = 5.0
_first = [True]


def _first_call_note():
    """A timer that says the compile, if the process's first compiled call is that long."""
    if not _first[0]:
        return None
    _first[0] = False
    timer = threading.Timer(COMPILE_NOTE_S, COMPILE_LOG.info,
                            ("compiling the reference engine's stride with numba (once in a fresh environment: "
                             "about a minute on two cores; cached on disk after) ...",))
    timer.daemon = True
    timer.start()
    return timer


def compiled_module():
    """The compiled module, or None without numba (said once in the log)."""
    import os
    threads = os.environ.get("NUMBA_NUM_THREADS")
    if threads is not None and not (threads.strip().isdigit() and int(threads) > 0):
        from ..errors import InputError       # numba would refuse it, or warn in a traceback and go on
        raise InputError(f"NUMBA_NUM_THREADS={threads!r}: numba's thread count must be a whole number > 0 "
                         "(unset it for numba's default)")
    try:
        from . import compiled
    except ImportError as exc:   # numba is an optional extra ("fast")
        if not getattr(compiled_module, "warned", False):
            compiled_module.warned = True
            _log.warning("numba is not installed (%s): the reference engine runs its scipy "
                         "path, about sixty times slower; pip install 'slom_mj[fast]'", exc)
        return None
    except ValueError as exc:    # numba refuses another of its settings at import
        from ..errors import InputError
        given = ", ".join(f"{k}={v!r}" for k, v in sorted(os.environ.items()) if k.startswith("NUMBA_"))
        raise InputError(f"numba cannot start with the environment's {given or 'NUMBA_ settings'}: {exc} "
                         "(unset it, or give a value numba takes)") from None
    return compiled


def _call(fn, *args):
    """Call a compiled function.  It runs without the GIL, so a Ctrl-C that arrives during
    it is raised as the GIL comes back, and the call reports a SystemError with the
    KeyboardInterrupt as its cause: that is an interruption, and is raised as one."""
    note = _first_call_note()
    try:
        return fn(*args)
    except SystemError as exc:
        cause, depth = exc, 0
        while cause is not None and depth < 8:     # the interrupt sits a link or two down
            if isinstance(cause, KeyboardInterrupt):
                raise KeyboardInterrupt from None
            cause, depth = cause.__cause__ or cause.__context__, depth + 1
        raise
    finally:
        if note is not None:
            note.cancel()


class CompiledPath:
    """The compiled stride for a `ReferenceEngine` (whose params, rtol, atol and
    natural_takeoff it reads; the packed parameters `P` are made once, from its params).
    The compiled module is looked up, not stored, so the engine pickles (process pools)."""

    def __init__(self, engine, core):
        self.engine = engine
        self.P = core.params_vector(engine.params)
        self.profile = core.PROFILES.index(engine.params.torque_profile)

    def stride(self, state: State, inputs: Inputs, landing_height: float = 0.0,
               trajectory: bool = False) -> StrideResult:
        core, e = compiled_module(), self.engine
        info, rows = _call(core.stride_core, self.P, self.profile, e.natural_takeoff, e.rtol, e.atol,
                           float(e.params.mu), float(state.theta), float(state.ldot), float(state.thetadot),
                           float(state.w_r), float(state.x_foot), float(state.y_ground), float(state.foot_vx),
                           float(inputs.ds), float(inputs.tau), float(landing_height), bool(trajectory))
        return core.result(info, rows, trajectory)

    def drop(self, q, qd, landing_height: float = 0.0, trajectory: bool = False) -> StrideResult:
        core, e = compiled_module(), self.engine
        info, rows = _call(core.drop_core, self.P, e.natural_takeoff, e.rtol, e.atol, float(e.params.mu),
                           np.asarray(q, dtype=float), np.asarray(qd, dtype=float), float(landing_height),
                           bool(trajectory))
        return core.result(info, rows, trajectory)
