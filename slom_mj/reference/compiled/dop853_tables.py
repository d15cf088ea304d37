"""The constants of DOP853 as scipy.integrate.DOP853 has them: its Butcher tables (read
from scipy's own module of them), their sizes, and the step-size control's factors."""
from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np


def _scipy_tables():
    """scipy.integrate._ivp.dop853_coefficients, the module itself (it needs numpy alone),
    without importing the scipy.integrate package first, which takes 0.35 s (scipy.special,
    scipy.optimize, scipy.sparse) that a compiled stride never uses; imported the normal
    way where scipy.integrate is loaded already, or where scipy's file is not found."""
    name = "scipy.integrate._ivp.dop853_coefficients"
    if "scipy.integrate" not in sys.modules:
        top = importlib.util.find_spec("scipy")
        if top is not None and top.submodule_search_locations:
            path = Path(next(iter(top.submodule_search_locations)), "integrate", "_ivp", "dop853_coefficients.py")
            spec = importlib.util.spec_from_file_location("_slom_mj_dop853_coefficients", path)
            if path.is_file() and spec is not None and spec.loader is not None:
                module = importlib.util.module_from_spec(spec)
                spec.loader.exec_module(module)
                return module
    return importlib.import_module(name)


_dop = _scipy_tables()

# DOP853 (scipy.integrate.DOP853's tables)
_NS = _dop.N_STAGES                    # 12
_A = np.ascontiguousarray(_dop.A[:_NS, :_NS])
_B = np.ascontiguousarray(_dop.B)
_C = np.ascontiguousarray(_dop.C[:_NS])
_E3 = np.ascontiguousarray(_dop.E3)
_E5 = np.ascontiguousarray(_dop.E5)
_D = np.ascontiguousarray(_dop.D)
_A_EXTRA = np.ascontiguousarray(_dop.A[_NS + 1:])
_C_EXTRA = np.ascontiguousarray(_dop.C[_NS + 1:])
_NX = _dop.N_STAGES_EXTENDED           # 16
_NF = _dop.INTERPOLATOR_POWER          # 7
_SAFETY, _MIN_FACTOR, _MAX_FACTOR = 0.9, 0.2, 10.0
_ERR_EXP = -1.0 / 8.0                  # -1 / (error estimator order 7 + 1)
_EPS = np.finfo(float).eps
