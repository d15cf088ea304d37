"""The thesis's controllers run on the design data it prints (3.5.3's K and phi, 4.4's D1
and D2, 4.5's K and phi, (5.4)'s G), and reproduce its basins with them; the project's own
variants keep their own names, their own designs and the basins they gave before.

The basins are checked at their edges: one run inside the thesis's number by the stated
bound survives the step (converging, the input never at its limits: the no-saturation
criterion), one run beyond it does not, on both engines.  Each run is one closed loop, so
the checks take seconds; the searches that find the edges at 1 mm are the report's
(python -m slom_mj.report)."""
from __future__ import annotations

import numpy as np
import pytest

from slom_mj import thesis
from slom_mj.basin import SweepSettings, run_one
from slom_mj.basin.runs import verdict
from slom_mj.controllers import build
from slom_mj.params import Params
from slom_mj.tolerances import basin_known

NO_SATURATION = SweepSettings(criterion="no-saturation")


def survives(name: str, engine: str, disturbance: str, H: float) -> bool:
    return verdict(run_one(NO_SATURATION.spec(name, engine, disturbance, H)), "no-saturation")


# --- the printed data are the controllers' data ----------------------------------------------

def test_dsmc_sat_uses_the_printed_k_and_phi():
    c = build("dsmc-sat")
    assert c.K.tolist() == [thesis.SATURATION_LAW["K"]] and c.phi.tolist() == [thesis.SATURATION_LAW["phi"]]
    assert (thesis.SATURATION_LAW["K"], thesis.SATURATION_LAW["phi"]) == (0.7021, 1.701)   # 3.5.3
    own = build("dsmc-sat-deadbeat")   # (3.43) with equality on its own gamma
    np.testing.assert_allclose([own.K[0], own.phi[0]], [own.gamma + 2e-3, own.gamma + 1e-3], rtol=1e-12)
    assert own.gamma < 0.2 and own.K[0] / own.phi[0] > 0.99       # dead-beat: K / phi near 1
    np.testing.assert_array_equal(own.G, c.G)                     # the same surface


def test_wheel_dsmc_sat_uses_the_printed_k_and_phi():
    c = build("wheel-dsmc-sat")
    assert c.K.tolist() == [0.3120] and c.phi.tolist() == [1.7601]                      # 4.5
    assert c.K.tolist() == [thesis.WHEEL_SATURATION_LAW["K"]]
    own = build("wheel-dsmc-sat-deadbeat")
    np.testing.assert_allclose(own.K[0], own.gamma + 2e-3, rtol=1e-12)


def test_wheel_optimal_uses_the_printed_taylor_model():
    c = build("wheel-optimal")
    np.testing.assert_array_equal(c.model.D1, np.array(thesis.WHEEL_TAYLOR_D1_T).T)
    np.testing.assert_array_equal(c.model.D2, np.array(thesis.WHEEL_TAYLOR_D2_T).T)
    assert c.model.D2[:, 3].tolist() == [-0.0451, 5.9674, 0.9272]   # 4.4's tau^3 row
    own = build("wheel-optimal-own")
    np.testing.assert_array_equal(own.model.A, c.model.A)           # the same (A, B)
    # the model computed afresh: D1 within 3e-3 of the printed one, D2's tau^3 row near zero
    assert np.max(np.abs(own.model.D1 - c.model.D1)) < 3e-3
    assert np.max(np.abs(own.model.D2[:, 3])) < 0.01


def test_printed_d1_reading_is_chapter_3s_term():
    """4.4's D1 prints 0.02455 for the theta-ldot term; (3.21) prints 0.2455 for the same term
    of the same map, and the computed model gives 0.2456 (within 2e-4, its band's error)."""
    assert thesis.WHEEL_TAYLOR_D1_T[4][0] == thesis.TAYLOR_D1_T[4][0] == 0.2455
    assert build("wheel-optimal-own").model.D1[0, 4] == pytest.approx(0.2455, abs=2e-4)


@pytest.mark.parametrize("name", ["dual-dsmc-gao", "dual-dsmc-sat"])
def test_chapter_5_sliding_laws_use_the_printed_switching_matrix(name):
    c = build(name)
    np.testing.assert_array_equal(c.G, thesis.DUAL_SWITCHING_MATRIX)
    if name == "dual-dsmc-gao":
        assert c.eps.tolist() == [0.01, 0.001] and c.q.tolist() == [0.3, 0.7]
    else:
        assert c.K.tolist() == [0.3120, 0.3120] and c.phi.tolist() == [0.6, 0.6]
    own = build(name + "-unit")
    np.testing.assert_allclose(own.G @ own.design.B, np.eye(2), atol=1e-10)
    # the same sliding line (the null space of G), 3e-4 rad apart (the printed 4 decimals)
    n_printed, n_own = (np.linalg.svd(G)[2][-1] for G in (c.G, own.G))
    assert abs(n_printed @ n_own) > np.cos(1e-3)


def test_table_4_3_read_from_the_text_and_captions():
    """4.3's text and Fig. 4.3's caption (the LQR), Fig. 4.4's caption (the optimal law)."""
    assert thesis.BASINS["wheel-lqr"] == dict(UAN=0.29, DAN=-0.46, UDTN=0.33, DUTN=-0.73)
    assert thesis.BASINS["wheel-optimal"] == dict(UAN=0.29, DAN=-0.44, UDTN=0.33, DUTN=-0.67)


def test_own_variants_have_no_thesis_basin():
    for name in ("dsmc-sat-deadbeat", "wheel-optimal-own", "wheel-dsmc-sat-deadbeat", "dual-pole",
                 "dual-dsmc-gao-unit", "dual-dsmc-sat-unit"):
        assert thesis.BASINS.get(name) is None, name


# --- the printed data reproduce the thesis's basins -------------------------------------------

# (controller, disturbance, the thesis's basin, bound).  dsmc-sat: Table 3.4 prints 3
# decimals; 2 mm is one unit of them plus the 1 mm resolution.  wheel-optimal: Fig. 4.4's
# caption prints 2 decimals (0.44 and 0.67 stand for +-5 mm); 4 mm is tighter than that
# rounding, and above what the printed model gives (-0.442, -0.666 m at 1 mm).
# dual-dsmc-sat: Table 5.1's -0.81 within 3 cm (it gives -0.836 m).
EDGES = [("dsmc-sat", "DAN", -0.048, 0.002), ("dsmc-sat", "DUTN", -0.075, 0.002),
         ("wheel-optimal", "DAN", -0.44, 0.004), ("wheel-optimal", "DUTN", -0.67, 0.004),
         ("dual-dsmc-sat", "DAN", -0.81, 0.03)]


@pytest.mark.parametrize("name, disturbance, th, bound", EDGES)
def test_printed_designs_reach_the_thesis_basins_on_the_reference(name, disturbance, th, bound):
    inside, beyond = th + bound * np.sign(-th), th - (bound + 0.001) * np.sign(-th)
    assert survives(name, "reference", disturbance, inside), inside
    assert not survives(name, "reference", disturbance, beyond), beyond


@pytest.mark.parametrize("name, disturbance, th, bound", EDGES)
def test_printed_designs_reach_the_thesis_basins_on_mujoco(name, disturbance, th, bound):
    inside, beyond = th + bound * np.sign(-th), th - (bound + 0.001) * np.sign(-th)
    assert survives(name, "mujoco", disturbance, inside), inside
    assert not survives(name, "mujoco", disturbance, beyond), beyond


def test_dual_dsmc_gao_has_a_basin_on_the_printed_switching_matrix():
    """Table 5.1's approach 1: with (5.4)'s G the chatter stays within its quasi-sliding band
    and the law has a basin against every disturbance (5 cm steps); with G scaled to G B = I
    it chatters 20 times wider (ldot +-0.11 m/s) and has none."""
    for d, H in (("UAN", 0.05), ("DAN", -0.05), ("UDTN", 0.05), ("DUTN", -0.05)):
        assert survives("dual-dsmc-gao", "reference", d, H), d
        assert not survives("dual-dsmc-gao-unit", "reference", d, H), d
    for d, H in (("UAN", 0.05), ("DAN", -0.05), ("UDTN", 0.05)):
        assert survives("dual-dsmc-gao", "mujoco", d, H), d


# --- the own variants keep their basins -------------------------------------------------------

# (controller, disturbance, the basin it gave before, under the thesis's name, on the
# reference engine at 1 mm, no-saturation criterion)
OWN_EDGES = [("dsmc-sat-deadbeat", "DAN", -0.057), ("dsmc-sat-deadbeat", "UAN", 0.044),
             ("wheel-optimal-own", "DUTN", -0.763), ("wheel-dsmc-sat-deadbeat", "DAN", -0.707),
             ("dual-dsmc-sat-unit", "DAN", -0.315)]


@pytest.mark.parametrize("name, disturbance, edge", OWN_EDGES)
def test_own_variants_keep_their_old_basins(name, disturbance, edge):
    step = 0.001 * np.sign(edge)
    assert survives(name, "reference", disturbance, edge)
    assert not survives(name, "reference", disturbance, edge + step)


def test_the_wheel_sliding_laws_converge_at_table_4_4s_dan_height():
    """The known differences say of Table 4.4's DAN entry (-0.50 m for both wheel sliding
    laws, Fig. 4.5's example height) that both laws converge there within the limits, in 36
    and 78 hops, on both engines."""
    for engine in ("reference", "mujoco"):
        for name, hops in (("wheel-dsmc-gao", 36), ("wheel-dsmc-sat", 78)):
            rec = run_one(NO_SATURATION.spec(name, engine, "DAN", -0.50))
            assert verdict(rec, "no-saturation") and rec["converged_at"] == hops, (engine, name, rec["converged_at"])


@pytest.mark.parametrize("schedule", ("thesis", "capped"))
def test_phase_2_ended_10_ms_later_puts_the_foot_at_the_thesiss_height_and_moves_the_edge_little(schedule):
    """What the explanations of chapter 4's up-steps say of the end of phase 2: with
    T_a = 0.27 s the foot is 0.335 m up when phase 2 ends (the thesis's 'about 0.335 m';
    0.3449 m with T_a = 0.26 s), and wheel-lqr's UAN edge under no-saturation moves by
    13 mm at most.  On the thesis's schedule the edge is 0.306 m (0.293 m with T_a = 0.27 s),
    and 1 mm beyond it the first hop from the step is too short: the foot is back on the
    step during phase 2, at hop 1; on the capped schedule it is 0.304 m (0.298 m), and 1 mm
    beyond it the rotor exceeds its speed limit."""
    cases = {"thesis": ((Params(T_a=0.27), 0.293, 0.3346), (Params(), 0.306, 0.3449)),
             "capped": ((Params(T_a=0.27).capped(), 0.298, 0.3346), (Params().capped(), 0.304, 0.3449))}
    for p, edge, foot in cases[schedule]:
        settings = SweepSettings.overriding(p, criterion="no-saturation") if p != Params() else NO_SATURATION
        rec = run_one(settings.spec("wheel-lqr", "reference", "UAN", edge))
        assert rec["first_foot_height"] == pytest.approx(foot, abs=5e-5)
        assert verdict(rec, "no-saturation")
        beyond = run_one(settings.spec("wheel-lqr", "reference", "UAN", edge + 0.001))
        assert not verdict(beyond, "no-saturation")
        if schedule == "thesis":
            assert beyond["fail_hop"] == 1 and "foot_hit_ground" in beyond["reason"] and "phase 2" in beyond["reason"]
        else:
            assert beyond["survived"] and beyond["w_r_limit_exceeded"] > 0


# --- KNOWN means explained ----------------------------------------------------------------

def test_a_criterion_known_needs_its_no_saturation_twin_to_agree():
    clipped = dict(height=-0.085, up_step_limit=None, all_max_hops=False, best_clipped=True)
    agrees = dict(clipped, height=-0.065)
    differs = dict(clipped, height=-0.080)
    assert basin_known(clipped, -0.065, "converge", 0.001, agrees) == "criterion"
    assert basin_known(clipped, -0.065, "converge", 0.001, differs) is None
    assert basin_known(clipped, -0.065, "converge", 0.001, None) is None
    # a twin that is itself KNOWN (at the geometric up-step limit) lets the criterion explain
    below_limit = dict(clipped, height=0.338, up_step_limit=0.3449)
    assert basin_known(below_limit, 0.33, "converge", 0.001, dict(below_limit, height=0.344)) == "criterion"
    assert basin_known(below_limit, 0.33, "converge", 0.001, dict(below_limit, height=0.30)) is None
