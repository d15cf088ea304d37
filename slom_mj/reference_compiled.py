"""The reference engine, compiled: `ReferenceEngine` ("reference") runs the stride of
`reference.ScipyReferenceEngine` ("reference-scipy") in numba (`slom_mj.compiled`): the same
DOP853 steps, events and equations, within 1e-12 of it.  Without numba it runs the scipy
path and says so once in the log."""
from __future__ import annotations

import logging

import numpy as np

from .params import Params
from .reference import ScipyReferenceEngine
from .stride import Inputs, State, StrideResult, check_drop, check_stride

_log = logging.getLogger(__name__)


def _compiled():
    """The compiled module, or None without numba."""
    try:
        from . import compiled
    except ImportError as exc:   # numba is an optional extra ("fast")
        if not getattr(_compiled, "warned", False):
            _compiled.warned = True
            _log.warning("numba is not installed (%s): the reference engine runs its scipy "
                         "path, about sixty times slower; pip install 'slom_mj[fast]'", exc)
        return None
    return compiled


def _compiled_call(fn, *args):
    """Call a compiled function.  It runs without the GIL, so a Ctrl-C that arrives during
    it is raised as the GIL comes back, and the call reports a SystemError with the
    KeyboardInterrupt as its cause: that is an interruption, and is raised as one."""
    try:
        return fn(*args)
    except SystemError as exc:
        cause, depth = exc, 0
        while cause is not None and depth < 8:     # the interrupt sits a link or two down
            if isinstance(cause, KeyboardInterrupt):
                raise KeyboardInterrupt from None
            cause, depth = cause.__cause__ or cause.__context__, depth + 1
        raise


class ReferenceEngine(ScipyReferenceEngine):
    """The reference engine, compiled: the scipy path's stride (same DOP853 steps, events
    and equations) in numba.  Only DOP853 is compiled; another `method` runs on scipy."""

    name = "reference"

    def __init__(self, params: Params | None = None, rtol: float = 1e-10, atol: float = 1e-12,
                 method: str = "DOP853", natural_takeoff: bool = False):
        super().__init__(params, rtol, atol, method, natural_takeoff)
        core = _compiled() if method == "DOP853" else None
        self._use_compiled = core is not None
        if core is not None:
            self._P = core.params_vector(self.params)
            self._profile = core.PROFILES.index(self.params.torque_profile)

    @property
    def _core(self):
        """The compiled module (None: the scipy path).  Looked up, not stored, so the engine
        pickles (for process pools)."""
        return _compiled() if self._use_compiled else None

    def _stride(self, state: State, inputs: Inputs, landing_height: float = 0.0,
                trajectory: bool = False) -> StrideResult:
        if self._core is None:
            return super()._stride(state, inputs, landing_height, trajectory)
        check_stride(self.params, state, inputs, landing_height)
        info, rows = _compiled_call(self._core.stride_core,
            self._P, self._profile, self.natural_takeoff, self.rtol, self.atol,
            float(state.theta), float(state.ldot), float(state.thetadot), float(state.w_r),
            float(state.x_foot), float(state.y_ground), float(inputs.ds), float(inputs.tau),
            float(landing_height), bool(trajectory))
        return self._core.result(info, rows, trajectory)

    def _drop(self, q, qd, landing_height: float = 0.0, trajectory: bool = False) -> StrideResult:
        if self._core is None:
            return super()._drop(q, qd, landing_height, trajectory)
        check_drop(self.params, q, qd, landing_height)
        info, rows = _compiled_call(self._core.drop_core,
            self._P, self.natural_takeoff, self.rtol, self.atol, np.asarray(q, dtype=float),
            np.asarray(qd, dtype=float), float(landing_height), bool(trajectory))
        return self._core.result(info, rows, trajectory)
