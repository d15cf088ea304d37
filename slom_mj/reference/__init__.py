"""The reference engine: the exact rigid-body hopper of section 2.2, one stride at a time.

`ReferenceEngine(backend="compiled")` ("reference", the default) and
`ReferenceEngine(backend="scipy")` ("reference-scipy", also `ScipyReferenceEngine`) compute
the same stride: `scipy_path.py` is the readable one, written with scipy's solve_ivp (DOP853,
every event a function with a direction: touchdown, the stop l = L_to, the foot lifting, the
leg falling); `compiled/` runs the same integrator, events and equations in numba, about
sixty times faster, within 1e-12 of it.  Without numba, "reference" runs the scipy path and
says so once in the log.  `engine.py` holds what both share: the checks of the arguments,
the bands, and the friction a stride used (`friction.py`: its foot sticks or slides).
"""
from .engine import BACKENDS, RTOL_MIN, ReferenceEngine, ScipyReferenceEngine

__all__ = ["BACKENDS", "RTOL_MIN", "ReferenceEngine", "ScipyReferenceEngine"]
