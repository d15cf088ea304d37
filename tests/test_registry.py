"""One contract over every registered controller (dm_control's domains_test in spirit):
it builds by name, declares its plant's inputs, runs deterministically on the reference
engine, and its run record survives a JSON round trip."""
import json

import numpy as np
import pytest

from slom_mj import thesis
from slom_mj.basin import SweepSettings, run_one
from slom_mj.controllers import CONTROLLERS, PLANT_INPUTS, REGISTRY, ControllerDesignError, build, spec


@pytest.mark.parametrize("name", CONTROLLERS)
def test_every_registered_controller(name):
    entry = spec(name)
    assert entry.inputs == PLANT_INPUTS[name] and entry.chapter in (3, 4, 5) and entry.doc
    assert name in thesis.BASINS                       # the thesis's number, or None, is known
    a, b = build(name), build(name)
    assert a is not b                                  # each caller owns its controller
    x = a.x_bar + 0.001
    np.testing.assert_array_equal(a(x, 0), b(x, 0))
    sweep = SweepSettings(max_hops=6)
    first = run_one(sweep.spec(name, "reference", "UAN", 0.005))
    again = run_one(sweep.spec(name, "reference", "UAN", 0.005))
    for rec in (first, again):
        rec.pop("wall_s")
    assert first == again
    assert json.loads(json.dumps(first)) == first


def test_registry_order_is_the_thesis_order():
    assert list(REGISTRY) == list(thesis.BASINS)


def test_unknown_name_lists_the_known_ones():
    with pytest.raises(ControllerDesignError, match="unknown controller 'pid'; choose one of lqr, pole"):
        spec("pid")
