"""The MuJoCo engine against its parameters, the physics of section 2.3 and the reference.

Tolerances, per quantity (timestep 0.5 ms):
* flight phases 1-2 are leapfrog with the leg held exactly: energy to 1e-6 J; phase 3 is
  held by the latch, a soft joint equality whose compliance stores up to ~2e-4 J against
  the 104 N spring: 5e-4 J; stance runs on the soft contact, first order: 5e-3 J (1.5e-4
  of the total);
* angular momentum in flight to 1e-6 (phase 2's deadbeat leg force is internal);
* the system CG on its parabola to 1e-6 m;
* impact losses within 0.5 % of the rigid map at the same pre-impact state (the issue's bar;
  seen: landing 0.1-0.2 %, take-off 1e-6);
* fixed point 1e-3 relative, A 1 % of its column's largest entry, lambda_1 0.5 %, B 1 %.
"""
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from slom_mj import lagrangian as lg
from slom_mj.mujoco_engine import (ModelError, MuJoCoEngine, MuJoCoWarningError, build_model,
                                   model_path)
from slom_mj.params import Params, ParameterError, parse_set
from slom_mj.stride import Inputs, State, StateError
from slom_mj import thesis


P = Params()
IN_PLACE = Params(d=0.0)
DROP_Q = np.array([0.0, 0.8, 0.65, math.pi / 2])


def _model_numbers(m: mujoco.MjModel) -> dict:
    b = lambda n: m.body(n).id  # noqa: E731
    j = m.joint("leg")
    return dict(
        m_b=m.body_mass[b("torso")] + m.body_mass[b("rotor")], m_l=m.body_mass[b("leg")],
        m_r=m.body_mass[b("rotor")], I_b=m.body_inertia[b("torso")][1],
        I_l=m.body_inertia[b("leg")][1], I_r=m.body_inertia[b("rotor")][1],
        d=-m.body_pos[b("leg")][2], L_to=-m.body_pos[b("leg")][0], h=m.body_ipos[b("leg")][0],
        K_s=m.jnt_stiffness[j.id], delta=m.qpos_spring[j.qposadr[0]], g=-m.opt.gravity[2],
        tau_max=m.actuator_ctrlrange[m.actuator("wheel_motor").id][1])


def _expected(p: Params) -> dict:
    return dict(m_b=p.m_b, m_l=p.m_l, m_r=p.m_r, I_b=p.I_b, I_l=p.I_l, I_r=p.I_r, d=p.d, L_to=p.L_to,
                h=p.h, K_s=p.K_s, delta=p.delta, g=p.g, tau_max=p.tau_max)


def test_compiled_model_equals_parameters():
    got = _model_numbers(MuJoCoEngine().model)
    for k, v in _expected(P).items():
        assert got[k] == pytest.approx(v, rel=1e-12, abs=1e-15), k


def test_xml_defaults_equal_parameters():
    """The numbers written in models/slom.xml are Table 2.1 / 4.2 too (no drift)."""
    m = mujoco.MjModel.from_xml_path(str(model_path()))
    got = _model_numbers(m)
    for k, v in _expected(P).items():
        assert got[k] == pytest.approx(v, rel=1e-12, abs=1e-15), k


def test_set_overrides_reach_the_model():
    p = parse_set(["K_s=2500", "m_l=0.4", "d=0.08", "delta=0.003"])
    got = _model_numbers(MuJoCoEngine(p).model)
    for k, v in _expected(p).items():
        assert got[k] == pytest.approx(v, rel=1e-12, abs=1e-15), k


def test_mujoco_energy_equals_lagrangian_energy():
    """MuJoCo's own energy (mjENBL_ENERGY) equals T + V of (A.19) plus the rotor's spin."""
    e = MuJoCoEngine()
    m, d = e.model, e.data
    m.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
    rng = np.random.default_rng(3)
    for _ in range(10):
        q = np.array([rng.normal(), rng.uniform(0.5, 1.0), rng.uniform(0.5, 0.65), rng.uniform(1.0, 2.0)])
        qd = rng.normal(size=4)
        w_r = rng.normal() * 10
        d.qpos[:], d.qvel[:] = e.to_mujoco(q, qd, w_r)
        mujoco.mj_forward(m, d)
        mine = lg.energy(P, q, qd) + 0.5 * P.I_r * w_r ** 2
        assert d.energy[0] + d.energy[1] == pytest.approx(mine, abs=1e-10)
        assert e.energy(d.qpos, d.qvel) == pytest.approx(mine, abs=1e-12)


# --- section 2.3 on MuJoCo ------------------------------------------------------------

@pytest.fixture(scope="module")
def mj_stride(mujoco_fixed_point):
    rmap, fp = mujoco_fixed_point()
    return rmap.engine.stride(State.from_vector(fp.x), Inputs(0.05), trajectory=True)


@pytest.fixture(scope="module")
def mj_passive(mujoco_fixed_point):
    rmap, fp = mujoco_fixed_point()
    return rmap.engine.stride(State.from_vector(fp.x), Inputs(0.0), trajectory=True)


def _E(e, tr):
    return np.array([e.energy(*e.to_mujoco(q, qd, w)) for q, qd, w in zip(tr.q, tr.qd, tr.w_r)])


def test1_energy_constant_in_passive_phases(mj_stride, mj_passive):
    e = MuJoCoEngine()
    for res, tol in ((mj_stride, dict(flight1=1e-6, flight3=5e-4, stance=5e-3)),
                     (mj_passive, dict(flight1=1e-6, flight2=1e-6, flight3=1e-6, stance=5e-3))):
        assert res.ok
        E = _E(e, res.trajectory)
        for ph, t in tol.items():
            m = np.flatnonzero(res.trajectory.phase == ph)[2:]  # skip the steps of an impact
            assert np.ptp(E[m]) < t, (ph, np.ptp(E[m]))


def test2_landing_loss_in_place_drop():
    res = MuJoCoEngine(IN_PLACE).drop(DROP_Q, np.zeros(4))
    assert res.ok
    loss = res.energies["landing_before"] - res.energies["landing_after"]
    rigid = 0.5 * IN_PLACE.m_l * 2 * IN_PLACE.g * 0.15
    assert loss == pytest.approx(rigid, rel=5e-3)
    assert loss == pytest.approx(thesis.DROP_LANDING_LOSS_J, abs=3e-3)


def test2_forward_landing_loss_against_rigid_map(mj_stride):
    q, qd = mj_stride.extra["landing_state"]
    qp, _ = lg.impact(P, q, qd, lg.foot_jacobian(P, q))
    rigid = lg.energy(P, q, qd) - lg.energy(P, q, qp)
    loss = mj_stride.energies["landing_before"] - mj_stride.energies["landing_after"]
    assert loss == pytest.approx(rigid, rel=5e-3)


@pytest.mark.parametrize("case", ["forward", "in_place"])
def test3_takeoff_loss_against_rigid_map(case, mj_stride, mujoco_fixed_point):
    if case == "forward":
        p, res = P, mj_stride
        rmap, fp = mujoco_fixed_point()
        x = fp.x
        state = State.from_vector(x)
    else:
        p = IN_PLACE
        state = MuJoCoEngine(p).drop(DROP_Q, np.zeros(4)).state
        res = MuJoCoEngine(p).stride(state, Inputs(0.0))
    q, qd = lg.stance_q(p, 0.0, 0.0, p.L_to, state.theta, state.ldot, state.thetadot)
    qp, _ = lg.impact(p, q, qd, lg.LEG_JACOBIAN)
    rigid = lg.energy(p, q, qd) - lg.energy(p, q, qp)
    loss = res.energies["takeoff_before"] - res.energies["takeoff_after"]
    assert loss == pytest.approx(rigid, rel=5e-3)
    if case == "in_place":  # m_b v- = (m_b + m_l) v+: the loss is m_b m_l v^2 / (2 M)
        assert loss == pytest.approx(p.m_b * p.m_l * state.ldot ** 2 / (2 * p.M), rel=5e-3)


def test4_flight_ballistic(mj_stride):
    tr = mj_stride.trajectory
    m = np.flatnonzero(np.isin(tr.phase, ["flight1", "flight2", "flight3"]))[2:]
    t = tr.t[m] - tr.t[m[0]]
    cg = np.array([lg.system_cg(P, q) for q in tr.q[m]])
    q0, qd0 = tr.q[m[0]], tr.qd[m[0]]
    v = (lg.mass_matrix(P, q0) @ qd0)[:2] / P.M
    np.testing.assert_allclose(cg[:, 0], cg[0, 0] + v[0] * t, atol=1e-6)
    np.testing.assert_allclose(cg[:, 1], cg[0, 1] + v[1] * t - 0.5 * P.g * t ** 2, atol=1e-6)


def test5_natural_takeoff_length():
    """Sampled once per step: the foot travels 0.85 mm a step, so 0.5 mm."""
    res = MuJoCoEngine(IN_PLACE, natural_takeoff=True).drop(DROP_Q, np.zeros(4))
    assert res.status == "foot_lifted"
    assert res.extra["stance_end"][0] == pytest.approx(thesis.NATURAL_TAKEOFF_LENGTH, abs=5e-4)


def test6_angular_momentum_in_flight(mj_stride):
    tr = mj_stride.trajectory
    m = np.flatnonzero(np.isin(tr.phase, ["flight1", "flight2", "flight3"]))[2:]
    H = np.array([lg.angular_momentum_about_cg(P, q, qd) for q, qd in zip(tr.q[m], tr.qd[m])])
    assert np.ptp(H) < 1e-6


# --- against the reference -------------------------------------------------------------

def test_fixed_point_matches_reference(reference_fixed_point, mujoco_fixed_point):
    _, fp = mujoco_fixed_point()
    np.testing.assert_allclose(fp.x, reference_fixed_point(0.05).x, rtol=1e-3)


def test_linearization_matches_reference(reference_linearization, mujoco_linearization):
    mj, ref = mujoco_linearization(), reference_linearization(0.05)
    col_max = np.abs(ref.A).max(axis=0)
    assert np.all(np.abs(mj.A - ref.A) <= 0.01 * col_max), (mj.A, ref.A)
    l1 = lambda lin: np.max(np.abs(lin.eigenvalues))  # noqa: E731
    assert l1(mj) == pytest.approx(l1(ref), rel=5e-3)
    np.testing.assert_allclose(mj.B, ref.B, rtol=1e-2)
    assert mj.controllability_rank == 3


# --- menagerie-style model checks and bad input ------------------------------------------

def test_steps_without_warnings_from_keyframe_and_random_states(mujoco_fixed_point):
    e = MuJoCoEngine()
    m, d = e.model, e.data
    rng = np.random.default_rng(11)
    starts = []
    for k in range(m.nkey):
        mujoco.mj_resetDataKeyframe(m, d, k)
        starts.append((d.qpos.copy(), d.qvel.copy()))
    for _ in range(10):
        q = np.array([rng.normal(), rng.uniform(0.6, 1.2), rng.uniform(0.5, 0.65), rng.uniform(1.0, 2.1)])
        starts.append(e.to_mujoco(q, rng.normal(size=4), rng.normal()))
    for qpos, qvel in starts:
        mujoco.mj_resetData(m, d)
        e.set_ground(0.0)
        d.qpos[:], d.qvel[:] = qpos, qvel
        mujoco.mj_step(m, d, nstep=2000)
        assert all(d.warning[i].number == 0 for i in range(len(d.warning)))
        assert np.all(np.isfinite(d.qpos))
    # strides from random admissible states near the fixed point raise no warning
    _, fp = mujoco_fixed_point()
    for _ in range(5):
        x = fp.x + rng.normal(size=3) * np.array([0.01, 0.1, 0.05])
        res = e.stride(State.from_vector(x), Inputs(rng.uniform(0.0, 0.1)))
        assert res.status and (res.ok or res.reason)


def test_keyframe_is_the_nominal_fixed_point(reference_fixed_point):
    e = MuJoCoEngine()
    m = e.model
    q, qd, _ = e.from_mujoco(m.key_qpos[0], m.key_qvel[0])
    x = np.array([q[3], qd[2], qd[3]])
    np.testing.assert_allclose(x, reference_fixed_point(0.05).x, rtol=1e-4)
    assert lg.foot_position(P, q)[1] == pytest.approx(0.0, abs=1e-4)


def test_missing_and_malformed_model_file(tmp_path: Path):
    with pytest.raises(ModelError, match="does not exist"):
        MuJoCoEngine(model_file=tmp_path / "nope.xml")
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco><worldbody><body name='torso'>")
    with pytest.raises(ModelError, match="malformed"):
        MuJoCoEngine(model_file=bad)
    incomplete = tmp_path / "incomplete.xml"
    incomplete.write_text("<mujoco><worldbody><geom name='terrain' type='plane' size='1 1 1'/></worldbody></mujoco>")
    with pytest.raises(ModelError, match="no body named 'torso'"):
        MuJoCoEngine(model_file=incomplete)


def test_set_that_would_break_the_model_is_refused():
    with pytest.raises(ParameterError, match="m_r=3.5 breaks the rule m_r < m_b"):
        parse_set(["m_r=3.5"])  # the torso's mass would be negative
    with pytest.raises(ModelError, match="timestep"):
        build_model(P, timestep=-1.0)


def test_foot_below_ground_is_a_clear_error():
    q = np.array([0.0, 0.3, 0.65, 1.4])  # the foot would be 0.36 m under the ground
    for engine in (MuJoCoEngine(), ):
        with pytest.raises(StateError, match="below the ground"):
            engine.drop(q, np.zeros(4))


def test_warning_stops_the_stride_with_its_name(reference_fixed_point):
    e = MuJoCoEngine()
    e.model.opt.timestep = 5e-4
    e.data.warning[int(mujoco.mjtWarning.mjWARN_BADQACC)].number = 0
    # a near-singular leg inertia makes MuJoCo's accelerations blow up
    e.model.body_mass[e.model.body("leg").id] = 1e-300
    e.model.body_inertia[e.model.body("leg").id] = 1e-300
    with pytest.raises(MuJoCoWarningError, match="mjWARN|non-finite"):
        e.stride(State.from_vector(reference_fixed_point(0.05).x), Inputs(0.05))


def test_a_broken_simulation_ends_a_closed_loop_as_a_named_result():
    from slom_mj.controllers import build, design_model
    from slom_mj.closed_loop import run
    plant, rmap = design_model("mujoco")
    e = MuJoCoEngine()
    e.model.body_mass[e.model.body("leg").id] = 1e-300
    e.model.body_inertia[e.model.body("leg").id] = 1e-300
    from slom_mj.analysis import ReturnMap
    broken = ReturnMap(e, ("ds",), Inputs(0.05))
    c = build("lqr", "mujoco").at_setpoint(plant.x_bar, plant.u_bar)
    res = run(broken, c, plant.x_bar, max_hops=3)
    assert res.status == "fell" and res.fail_hop == 0 and "simulation_error" in res.reason
