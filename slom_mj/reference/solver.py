"""solve_ivp as the scipy path runs it: with a limit on the evaluations of the equations of
motion, so that no integration runs on without progress (its events: `guards.py`)."""
from __future__ import annotations

import numpy as np

# right-hand-side evaluations one integration may make: DOP853 makes 12 a step, so this is
# the compiled path's MAX_STEPS; a problem that needs more makes no progress (a state or a
# parameter far outside the hopper's range) and ends as "no_progress", not running on
MAX_EVALUATIONS = 12 * 100_000


class _Stalled(Exception):
    pass


def _solve(rhs, span, y0, **kw):
    """solve_ivp with the evaluation limit: past it, a result of status -1 (as scipy gives
    when its step becomes too small) with its message.  scipy.integrate is imported here,
    on the first integration: the compiled path, which every tool runs by default, has no
    need of it (it takes 0.3 s to import)."""
    from scipy.integrate import solve_ivp
    from scipy.integrate._ivp.ivp import OdeResult
    count = [0]

    def counted(t, y):
        count[0] += 1
        if count[0] > MAX_EVALUATIONS:
            raise _Stalled(t)
        return rhs(t, y)
    try:
        return solve_ivp(counted, span, y0, **kw)
    except _Stalled as exc:
        return OdeResult(status=-1, t=np.array([float(exc.args[0])]), message=f"took {MAX_EVALUATIONS} "
                         "evaluations of the equations of motion without finishing")
