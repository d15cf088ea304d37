"""The reference stride, compiled: the same stride as the scipy path (`..scipy_path`),
in numba, about sixty times faster.

It is a port, not a new method.  The integrator is scipy's DOP853 step for step: the same
Butcher coefficients (read from scipy), the same initial step (`select_initial_step`), the
same error norm and step-size control, the same dense output, solve_ivp's event rule (a
sign change in the event's direction between two steps, the earliest root terminates) and
scipy's brentq on the dense output with xtol = rtol = 4 eps.  The equations of motion are
the very functions the scipy path calls (`lagrangian.flight_accel_core`,
`stance_accel_core`), compiled.  So the two paths take the same steps and agree to
rounding; `tests/test_compiled.py` holds them together to 1e-12 over random states, every
torque profile and every failure kind.

Six rooms: `hopper.py` (the hopper's formulas, right-hand sides and events),
`dop853_tables.py` (the integrator's tables), `dop853.py` (the integrator's steps and event
rule), `dense.py` (its dense output and brentq), `phases.py` (the phases of a stride;
`stride_core` returns plain arrays) and `outcome.py` (the arrays' codes and layout;
`result` turns them into the `StrideResult` the scipy path builds).  numba caches the
machine code on disk (`cache=True`): the first call in a fresh environment compiles for
about 40 s, later processes load it in about a second.
"""
from .hopper import PROFILES
from .outcome import LABELS, STATUS, result
from .phases import drop_core, params_vector, stride_core

__all__ = ["LABELS", "PROFILES", "STATUS", "drop_core", "params_vector", "result", "stride_core"]
