"""Shared fixtures: the engines' fixed points and linearizations, computed once a session.
The disk cache of designs (`slom_mj.cache`) is a folder of the session's own, so no test
reads what another run, or the user's tools, left there."""
import functools
import os
import shutil
import tempfile

import pytest

from slom_mj.analysis import nominal_fixed_point

from slom_mj.linearization import linearize
from slom_mj.reference import ReferenceEngine
from slom_mj.schedule import row_params


@functools.lru_cache(maxsize=None)
def _reference_fixed_point(ds: float):
    return nominal_fixed_point(ReferenceEngine(row_params(ds)), ds=ds)


@functools.lru_cache(maxsize=None)
def _reference_linearization(ds: float):
    rmap, fp = _reference_fixed_point(ds)
    return linearize(rmap, fp.x, fp.u)


@functools.lru_cache(maxsize=None)
def _mujoco_fixed_point(ds: float = 0.05, timestep: float = 5e-4):
    from slom_mj.mujoco_engine import MuJoCoEngine
    return nominal_fixed_point(MuJoCoEngine(row_params(ds), timestep=timestep), ds=ds,
                               x0=_reference_fixed_point(ds)[1].x)


@functools.lru_cache(maxsize=None)
def _mujoco_linearization(ds: float = 0.05):
    rmap, fp = _mujoco_fixed_point(ds)
    return linearize(rmap, fp.x, fp.u)


@pytest.fixture(scope="session")
def reference_fixed_point():
    """ds -> the reference engine's fixed point at Delta s = ds (cached)."""
    return lambda ds: _reference_fixed_point(ds)[1]


@pytest.fixture(scope="session")
def reference_linearization():
    """ds -> the reference engine's linearization (2.16) with Table 2.4's band (cached)."""
    return _reference_linearization


@pytest.fixture(scope="session")
def mujoco_fixed_point():
    """(ds=0.05, timestep=5e-4) -> (return map, fixed point) on the MuJoCo engine (cached)."""
    return _mujoco_fixed_point


@pytest.fixture(scope="session")
def mujoco_linearization():
    """ds -> the MuJoCo engine's linearization with its default band (cached)."""
    return _mujoco_linearization


@pytest.fixture(scope="session")
def ref_lin05():
    """The reference engine's linearization at Delta s = 0.05 m."""
    return _reference_linearization(0.05)


@pytest.fixture
def one_line_error(capsys):
    """check(main, argv, words): a CLI's main exits with status 2 and exactly one line on
    stderr, which contains `words`."""
    def check(main, argv, words):
        with pytest.raises(SystemExit) as exc:
            main(argv)
        assert exc.value.code == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and words in err[0], err
    return check


def pytest_configure(config):
    config._slom_mj_cache = os.environ.get("SLOM_MJ_CACHE")
    os.environ["SLOM_MJ_CACHE"] = config._slom_mj_cache_dir = tempfile.mkdtemp(prefix="slom_mj-test-cache-")


def pytest_unconfigure(config):
    shutil.rmtree(config._slom_mj_cache_dir, ignore_errors=True)
    if config._slom_mj_cache is None:
        os.environ.pop("SLOM_MJ_CACHE", None)
    else:
        os.environ["SLOM_MJ_CACHE"] = config._slom_mj_cache
