import functools
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from slom_mj.analysis import ReturnMap, fixed_point, linearize  # noqa: E402
from slom_mj.reference import ReferenceEngine  # noqa: E402
from slom_mj.stride import Inputs  # noqa: E402


@functools.lru_cache(maxsize=None)
def reference_fixed_point(ds: float):
    rmap = ReturnMap(ReferenceEngine(), ("ds",), Inputs(ds=ds))
    return fixed_point(rmap, [ds])


@functools.lru_cache(maxsize=None)
def reference_linearization(ds: float):
    rmap = ReturnMap(ReferenceEngine(), ("ds",), Inputs(ds=ds))
    fp = reference_fixed_point(ds)
    return linearize(rmap, fp.x, fp.u)


@pytest.fixture(scope="session")
def ref_lin05():
    return reference_linearization(0.05)


@functools.lru_cache(maxsize=None)
def mujoco_fixed_point(ds: float = 0.05, timestep: float = 5e-4):
    from slom_mj.mujoco_engine import MuJoCoEngine
    rmap = ReturnMap(MuJoCoEngine(timestep=timestep), ("ds",), Inputs(ds=ds))
    return rmap, fixed_point(rmap, [ds], x0=reference_fixed_point(ds).x)


@functools.lru_cache(maxsize=None)
def mujoco_linearization(ds: float = 0.05):
    rmap, fp = mujoco_fixed_point(ds)
    return linearize(rmap, fp.x, fp.u)
