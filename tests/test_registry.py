"""One contract over every registered controller (dm_control's domains_test in spirit):
it builds by name, declares its plant's inputs, runs deterministically on the reference
engine, and its run record survives a JSON round trip."""
import json

import numpy as np
import pytest

from slom_mj import thesis
from slom_mj.basin import SweepSettings, run_one
from slom_mj.controllers import CONTROLLERS, PLANT_INPUTS, REGISTRY, ControllerDesignError, build, spec


# registered controllers the thesis prints no basin for and that are not tagged as a variant
# of one it does: the predictor law of chapter 3, the optimal law with a rotor speed bound,
# and the receding-horizon laws beyond the thesis (its recommendation 6.2.5)
NO_PRINTED_BASIN = ("predictor-theta", "wheel-optimal-wr", "mpc", "wheel-mpc", "dual-mpc")


@pytest.mark.parametrize("name", CONTROLLERS)
def test_every_registered_controller(name):
    entry = spec(name)
    assert entry.inputs == PLANT_INPUTS[name] and entry.chapter in (3, 4, 5) and entry.doc
    # the thesis prints its basins, or it is this project's variant of a controller whose it
    # prints, or one of those known to have none printed
    assert name in thesis.BASINS or entry.variant_of is not None or name in NO_PRINTED_BASIN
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
    assert [n for n in REGISTRY if n in thesis.BASINS] == list(thesis.BASINS)


def test_unknown_name_lists_the_known_ones():
    with pytest.raises(ControllerDesignError, match="unknown controller 'pid'; choose one of lqr, pole"):
        spec("pid")


def test_the_report_tables_come_from_the_registry():
    """The report's per-chapter basin tables are the registry's controllers of that chapter
    with a thesis basin, in the registry's order, and its own-variant tables those registered
    as a variant of a thesis controller of the same chapter."""
    from slom_mj import thesis
    from slom_mj.controllers import REGISTRY
    from slom_mj.report.basins import BASIN_TABLES, OWN_VARIANTS
    assert [cs for _, _, cs in BASIN_TABLES] == [
        ("lqr", "pole", "current-theta", "current-ldot", "current-thetadot", "optimal", "dsmc-gao", "dsmc-sat"),
        ("wheel-lqr", "wheel-optimal", "wheel-dsmc-gao", "wheel-dsmc-sat"),
        ("dual-pole-thesis", "dual-dsmc-gao", "dual-dsmc-sat")]
    assert OWN_VARIANTS == {"ch3": ("dsmc-sat-deadbeat",), "ch4": ("wheel-optimal-own", "wheel-dsmc-sat-deadbeat"),
                            "ch5": ("dual-pole", "dual-dsmc-gao-unit", "dual-dsmc-sat-unit")}
    for cs in OWN_VARIANTS.values():
        for name in cs:
            base = REGISTRY[REGISTRY[name].variant_of]
            assert base.chapter == REGISTRY[name].chapter and thesis.BASINS.get(base.name) is not None
            assert thesis.BASINS.get(name) is None


def test_the_engine_names_come_from_one_registry():
    """ENGINES, ENGINE_CHOICES and RIGID_ENGINES are read off the engine registry (the
    `engine` decorator), and make_engine builds each registered name."""
    from slom_mj import engines
    assert engines.ENGINES == ("reference", "mujoco", "mujoco-contact")
    assert engines.ENGINE_CHOICES == engines.ENGINES + ("reference-scipy",)
    assert set(engines.RIGID_ENGINES) == {"reference", "reference-scipy", "mujoco"}
    assert tuple(engines.REGISTRY) == ("reference", "mujoco", "mujoco-contact", "reference-scipy")
    for name in engines.ENGINE_CHOICES:
        assert engines.make_engine(name).name == name
    with pytest.raises(engines.InputError, match="engine 'reference' is registered twice"):
        engines.engine("reference", rigid=True)(lambda params: None)
