"""`ReferenceEngine`: the exact rigid-body hopper of section 2.2, one stride at a time, on
one of two back-ends that compute the same stride: "compiled" (numba, the default, engine
name "reference") and "scipy" (the readable solve_ivp path, "reference-scipy")."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from .. import friction, thesis
from ..errors import InputError, is_number
from ..params import Params, check_params
from ..stride import ROTOR_BAND_TAU, Inputs, State, StrideResult, check_drop, check_stride
from .compiled_path import CompiledPath, compiled_module
from .scipy_path import ScipyPath

RTOL_MIN = 100 * np.finfo(float).eps
METHODS = ("DOP853", "RK45", "RK23", "Radau", "BDF", "LSODA")     # scipy.integrate.solve_ivp's


def _is_ode_solver(method) -> bool:
    from scipy.integrate import OdeSolver
    return isinstance(method, type) and issubclass(method, OdeSolver)
BACKENDS = {"compiled": "reference", "scipy": "reference-scipy"}


class ReferenceEngine:
    """The reference engine.  rtol/atol are those of the DOP853 integrator (solve_ivp's on
    the scipy back-end, the same steps compiled on the other); `method` another solve_ivp
    method (the scipy back-end only); natural_takeoff: no mechanical stop, the stance ends
    where R_y = 0 (Test 5 of section 2.3 only).  The compiled back-end without numba, or with
    another method, runs the scipy path (said once in the log); `compiled` says which runs."""

    input_band = (thesis.LINEAR_BAND_U, ROTOR_BAND_TAU)   # Table 2.4's band for Delta s
    taylor_band_scale = 1.0
    # strides agree with the exact map to about rtol = 1e-10 relative: bands down to 1e-8
    # still give (2.20) to all printed digits; 1e-15 gives nonsense
    min_band = (1e-8, 1e-8)

    def __init__(self, params: Params | None = None, rtol: float = 1e-10, atol: float = 1e-12,
                 method: str = "DOP853", natural_takeoff: bool = False, backend: str = "compiled"):
        check_params(params)
        self.params = params or Params()
        for name, v in (("rtol", rtol), ("atol", atol)):
            if not is_number(v) or not (math.isfinite(v) and 0 < v < 1):
                raise InputError(f"ReferenceEngine {name}={v!r}: must be a number in (0, 1)")
        if rtol < RTOL_MIN:   # scipy raises such an rtol to this; the compiled path would only spin
            raise InputError(f"ReferenceEngine rtol={rtol!r}: must be at least {RTOL_MIN:.3g} "
                             "(100 x the machine epsilon: no step meets a tighter tolerance)")
        if backend not in BACKENDS:
            raise InputError(f"ReferenceEngine backend={backend!r}: choose {' or '.join(map(repr, BACKENDS))}")
        if not (isinstance(method, str) and method in METHODS) and not _is_ode_solver(method):
            raise InputError(f"ReferenceEngine method={method!r}: choose one of solve_ivp's methods "
                             f"({', '.join(METHODS)}) or an OdeSolver subclass")
        self.rtol, self.atol, self.method, self.natural_takeoff = rtol, atol, method, natural_takeoff
        self.backend, self.name = backend, BACKENDS[backend]
        self._scipy = ScipyPath(self)
        core = compiled_module() if backend == "compiled" and method == "DOP853" else None
        self._compiled = CompiledPath(self, core) if core is not None else None

    @property
    def compiled(self) -> bool:
        """Whether the strides run compiled."""
        return self._compiled is not None

    def __repr__(self) -> str:
        return f"<ReferenceEngine {self.name!r} rtol={self.rtol:g} atol={self.atol:g}>"

    def stride(self, state: State, inputs: Inputs, landing_height: float = 0.0,
               trajectory: bool = False) -> StrideResult:
        """One stride: the seam's contract, `slom_mj.stride.Engine.stride`."""
        check_stride(self.params, state, inputs, landing_height, trajectory)
        path = self._compiled or self._scipy
        res = path.stride(state, inputs, landing_height, trajectory)
        return self._friction(res)

    def drop(self, q, qd, landing_height: float = 0.0, trajectory: bool = False) -> StrideResult:
        """Flight from (q, q') with the leg latched at l = q[2], then landing and stance
        (the in-place drop of section 2.3; the same code as flight phase 3 onwards)."""
        check_drop(self.params, q, qd, landing_height, trajectory)
        path = self._compiled or self._scipy
        res = path.drop(q, qd, landing_height, trajectory)
        return self._friction(res)

    def _friction(self, res: StrideResult) -> StrideResult:
        """The friction the stride used: the peak of the landing impulse's |P_x / P_y| and
        the stance's |R_x / R_y| (each part its own field).  A foot that slides is physics
        here (`friction.Stance`), not a failure."""
        if res.landing_state is None:
            return res
        return replace(res, friction_ratio=friction.peak(res.landing_impulse_ratio, res.stance_friction_ratio))


class ScipyReferenceEngine(ReferenceEngine):
    """The reference engine on its scipy back-end ("reference-scipy"): `ReferenceEngine`
    with backend="scipy", under the name it has always had."""

    def __init__(self, params: Params | None = None, rtol: float = 1e-10, atol: float = 1e-12,
                 method: str = "DOP853", natural_takeoff: bool = False):
        super().__init__(params, rtol, atol, method, natural_takeoff, backend="scipy")
