"""The MuJoCo stride converges to the reference's at second order in the timestep, from
landings 0.3 m high to 0.75 m low (benchmarks/timestep_convergence.py prints the figures)."""
import importlib.util
from pathlib import Path

import pytest

_spec = importlib.util.spec_from_file_location(
    "timestep_convergence", Path(__file__).parent.parent / "benchmarks" / "timestep_convergence.py")
bench = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(bench)


@pytest.fixture(scope="module")
def rows():
    return bench.one_stride("pinned")


def test_one_stride_error_at_the_default_timestep(rows):
    """At 0.5 ms every state component is within 1e-7 of the reference after one stride
    (measured: 0.8e-9 to 9.1e-9 over the four landings; about ten times that)."""
    for row in rows:
        assert row["max_error_default"] <= 1e-7, row


def test_one_stride_error_is_second_order(rows):
    """The order fitted over 0.5 to 0.0625 ms is at least 1.9 for every component
    (measured: 2.00 to 3.05; the reference runs 100 times tighter than its default, so its
    own error stays below)."""
    for row in rows:
        for c in bench.COMPONENTS:
            assert row["order"][c] >= 1.9, (row["H"], c, row["errors"][c])


def test_the_mujoco_map_is_smooth_enough_for_the_taylor_model():
    """With the reference's own band, the MuJoCo-designed Taylor model's D1 and D2 entries
    above 0.2 are within 5 % of the reference-designed ones (measured: 0.005 % and 1.3 %);
    a map that jitters where touchdown falls inside a step fails this by far."""
    import numpy as np
    from slom_mj.controllers import design_model
    from slom_mj.controllers.taylor import TAYLOR_BAND_U, TAYLOR_BAND_X, TaylorModel
    from slom_mj.mujoco_engine import MuJoCoEngine
    assert MuJoCoEngine().taylor_band_scale == 1.0
    band = list(TAYLOR_BAND_X[:3]) + [TAYLOR_BAND_U["ds"]]
    models = {}
    for source in ("reference", "mujoco"):
        design, rmap = design_model(source, None, ("ds",))
        models[source] = TaylorModel.from_map(rmap, design, band=band)
    for name in ("D1", "D2"):
        ref, mj = getattr(models["reference"], name), getattr(models["mujoco"], name)
        big = np.abs(ref) > 0.2
        assert big.sum() >= 20
        assert np.max(np.abs(mj[big] - ref[big]) / np.abs(ref[big])) < 0.05, name
