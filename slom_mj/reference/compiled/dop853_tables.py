"""The constants of DOP853 as scipy.integrate.DOP853 has them: its Butcher tables (read
from scipy), their sizes, and the step-size control's factors."""
from __future__ import annotations

import numpy as np
from scipy.integrate._ivp import dop853_coefficients as _dop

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
