"""Chapter 2's tables and (2.20), (3.7) on the reference engine, against the thesis, within
the tolerances of slom_mj.tolerances (the report reads the same ones)."""
import control
import numpy as np
import pytest

from slom_mj import thesis
from slom_mj.tolerances import TOL



@pytest.mark.parametrize("ds", sorted(thesis.FIXED_POINTS))
def test_table_2_3_fixed_points(ds, reference_fixed_point):
    """All 15 rows within 1e-3 relative (the thesis prints 5-6 significant digits; the
    remaining difference, up to 8e-4 in thetadot, comes from its ode45 at 1e-6 tolerance
    and its interp1 event location)."""
    fp = reference_fixed_point(ds)
    assert fp.residual < 1e-11
    assert TOL["fixed_points"]["reference"].ok(fp.x, thesis.FIXED_POINTS[ds]), (fp.x, thesis.FIXED_POINTS[ds])


def test_linearization_220_at_005(ref_lin05):
    """Every entry within 0.5 %, or 2e-3 absolute where the entry is below 0.4 in size."""
    tol = TOL["linear_model"]["reference"]
    for M, T in ((ref_lin05.A, thesis.LINEAR_A), (ref_lin05.B.ravel(), thesis.LINEAR_B.ravel())):
        assert tol.ok(M, T), (M, T)
    assert ref_lin05.controllability_rank == 3


@pytest.mark.parametrize("ds", sorted(thesis.EIGENVALUES))
def test_table_2_7_eigenvalues(ds, reference_linearization):
    """Within 0.5 % of the thesis, with an absolute floor of 5e-4 for eigenvalues below 0.1
    in size (lambda_2 crosses zero near Delta s = 0.045: at 0.04 the thesis prints 0.01966,
    where 0.5 % would be 1e-4, finer than the 2-4e-4 scatter the same band shows on the other
    rows).  Rows 0.01 and 0.02 are on the capped schedule (phase 2 at most 0.7 T_est: their
    hops are shorter than phase 1 + T_a) and agree too."""
    ev = np.sort(reference_linearization(ds).eigenvalues.real)
    th = np.sort(thesis.EIGENVALUES[ds])
    assert TOL["open_loop_eigenvalues"]["reference"].ok(ev, th), (ev, th)


def test_dlqr_37_from_computed_AB(ref_lin05):
    K, _, poles = control.dlqr(ref_lin05.A, ref_lin05.B, np.diag([1.0, 1.0, 10.0]), 200.0)
    K = np.asarray(K).ravel()
    tol = TOL["lqr_gain"]["reference"]
    assert tol.ok(K, thesis.LQR_GAIN) and tol.ok(np.sort(poles.real), np.sort(thesis.LQR_POLES)), (K, poles)
