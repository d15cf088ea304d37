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
    """At 0.5 ms every state component is within 1e-4 of the reference after one stride
    (the target; the measured error is about 1e-8)."""
    for row in rows:
        assert row["max_error_default"] <= 1e-4, row


def test_one_stride_error_is_second_order(rows):
    """The order fitted over 0.5 to 0.0625 ms is at least 1.8 for every component (the
    reference runs 100 times tighter than its default, so its own error stays below)."""
    for row in rows:
        for c in bench.COMPONENTS:
            assert row["order"][c] >= 1.8, (row["H"], c, row["errors"][c])
