"""The MuJoCo engine against its parameters and the reference engine.

Section 2.3's Tests 1-6 on MuJoCo are validate's checks (tests/test_validate_cli.py), at
the tolerances tolerances.TESTS_TOL states.  Here, the pinned engine's fixed point and
linearization against the reference: the stride agrees to about 1e-8 relative, so the
fixed point to 1e-7, A to 1e-6 of its column's largest entry, lambda_1 to 1e-7 and B to
1e-5 (measured: 1e-8, 3e-8, 8e-10, 3e-7; the central differences' own error sets B's).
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


# Section 2.3's Tests 1-6 on the MuJoCo engines are `slom_mj.validate`'s checks, at the
# tolerances of `tolerances.TESTS_TOL` (about ten times what is measured):
# tests/test_validate_cli.py runs them on every engine.

# --- against the reference -------------------------------------------------------------

def test_the_rigid_impact_is_the_impulse_law_on_mujocos_mass_matrix():
    """`Impacts.rigid` (M^-1 J^T from MuJoCo's factor of M, then Cramer's rule on the one or
    two rows, in scalars as the native stride computes it) against the impulse law solved
    by numpy on mj_fullM, at 300 random states, for the stop's row and the foot's two:
    P and v+ within 1e-14 (measured: 1.6e-15), the constraint J v+ = 0 to 1e-14 of J v-
    (1.1e-15), and the momentum jump M (v+ - v-) = J^T P to 1e-12 of |J^T P| (1.4e-13:
    M's entries span four decades)."""
    rng = np.random.default_rng(7)
    e = MuJoCoEngine()
    imp = e.dev.impacts
    for _ in range(300):
        q = np.array([rng.normal(), rng.uniform(0.5, 1.2), e.params.L_to - rng.uniform(0, 0.2),
                      rng.uniform(0.3, 2.8)])
        qpos, qvel = e.to_mujoco(q, rng.normal(size=4) * 2, rng.normal() * 20)
        for J in (imp.leg_row, imp.foot_jacobian(qpos)):
            v_plus, P = imp.rigid(qpos, qvel, J)
            P = np.array(P)
            M = np.zeros((5, 5))
            mujoco.mj_fullM(e.model, e.data, M)
            MiJt = np.linalg.solve(M, J.T)
            P_np = -np.linalg.solve(J @ MiJt, J @ qvel)
            assert np.max(np.abs(P - P_np)) <= 1e-14 * np.max(np.abs(P_np))
            assert np.max(np.abs(v_plus - (qvel + MiJt @ P_np))) <= 1e-14 * np.max(np.abs(qvel))
            assert np.max(np.abs(J @ v_plus)) <= 1e-14 * np.max(np.abs(J @ qvel))
            assert np.max(np.abs(M @ (v_plus - qvel) - J.T @ P)) <= 1e-12 * np.max(np.abs(J.T @ P))


def test_a_tracked_step_is_the_leapfrog_step_with_the_forces_at_its_own_time():
    """`Stepper.tracked_step` of the pinned flight (velocity correction on), from 200 random
    flight states (random stored velocity, previous acceleration and wheel torque): the
    acceleration it integrates is, to the bit, MuJoCo's own forward dynamics (mj_forward)
    evaluated apart at the step's time, (q, v + dt/2 a), with the step's controls; the
    integration is the semi-implicit Euler step v+ = v + dt a+, q+ = q + dt v+ from the
    stored velocity, to the bit; and the leg lands on its target (the deadbeat force) within
    1e-16 m (measured: 9e-19)."""
    rng = np.random.default_rng(11)
    e = MuJoCoEngine()
    st, m, d = e.dev.stepper, e.model, e.data
    assert st.correct_velocity
    e.dev.world.free()
    ref = mujoco.MjData(m)
    il = e.dev.coords.iq["leg"]
    for _ in range(200):
        q = np.array([rng.normal(), rng.uniform(0.5, 1.2), e.params.L_to - rng.uniform(0, 0.2),
                      rng.uniform(0.3, 2.8)])
        qpos, qvel = e.to_mujoco(q, rng.normal(size=4) * 2, rng.normal() * 20)
        a_prev = rng.normal(size=5) * 5
        d.qpos[:], d.qvel[:], d.qacc[:] = qpos, qvel, a_prev
        d.ctrl[:] = 0.0
        d.ctrl[st.a_wheel] = rng.uniform(-4, 4)
        target = qpos[il] + rng.uniform(-1e-3, 1e-3)
        st.tracked_step(target)
        # MuJoCo's forward dynamics, on their own, at the step's time with its controls
        ref.qpos[:], ref.qvel[:], ref.ctrl[:] = qpos, qvel + 0.5 * st.dt * a_prev, d.ctrl
        mujoco.mj_forward(m, ref)
        assert np.array_equal(d.qacc, ref.qacc)
        v_plus = qvel + st.dt * d.qacc
        assert np.array_equal(d.qvel, v_plus)
        assert np.array_equal(d.qpos[:4], qpos[:4] + st.dt * v_plus[:4])
        assert abs(d.qpos[il] - target) <= 1e-16


def test_recording_a_trajectory_leaves_the_stride_unchanged():
    """A stride recorded for a render steps in Python (each tracked step, then its sample
    kept): every field of its result, the trajectory aside, equals the unrecorded stride's
    to the bit, on both MuJoCo engines."""
    from test_native import _cases, _stance_outcome
    from slom_mj.mujoco_engine import MuJoCoContactEngine
    cases = _cases(10, 20, seed=4)
    for engine in (MuJoCoEngine(), MuJoCoContactEngine()):
        plain = [_stance_outcome(engine, engine.stride(*c)) for c in cases]
        recorded, kept = [], 0
        for c in cases:
            r = engine.stride(*c, trajectory=True)
            recorded.append(_stance_outcome(engine, r))
            kept += r.status == "ok" and r.trajectory is not None and len(r.trajectory.t) > 100
        assert plain == recorded
        assert kept == sum(o.startswith("('ok'") for o in plain) >= 3


def test_fixed_point_matches_reference(reference_fixed_point, mujoco_fixed_point):
    _, fp = mujoco_fixed_point()
    np.testing.assert_allclose(fp.x, reference_fixed_point(0.05).x, rtol=1e-7)


def test_linearization_matches_reference(reference_linearization, mujoco_linearization):
    mj, ref = mujoco_linearization(), reference_linearization(0.05)
    col_max = np.abs(ref.A).max(axis=0)
    assert np.all(np.abs(mj.A - ref.A) <= 1e-6 * col_max), (mj.A, ref.A)
    l1 = lambda lin: np.max(np.abs(lin.eigenvalues))  # noqa: E731
    assert l1(mj) == pytest.approx(l1(ref), rel=1e-7)
    np.testing.assert_allclose(mj.B, ref.B, rtol=1e-5)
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


def test_missing_and_malformed_model_file(tmp_path: Path):
    with pytest.raises(ModelError, match="does not exist"):
        MuJoCoEngine(model_file=tmp_path / "nope.xml")
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco><worldbody><body name='torso'>")
    with pytest.raises(ModelError, match="malformed"):
        MuJoCoEngine(model_file=bad)
    incomplete = tmp_path / "incomplete.xml"
    incomplete.write_text("<mujoco><worldbody><geom name='terrain' type='plane' size='1 1 1'/></worldbody></mujoco>")
    with pytest.raises(ModelError, match="has no body 'torso'"):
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


@pytest.mark.parametrize("stance", ("pinned", "contact"))
def test_a_copied_or_pickled_engine_simulates_the_same_strides(stance):
    """copy.deepcopy and pickle give an engine of its own (before, every stride of a copy
    was takeoff_into_ground; a copy of the model after a stride kept its terrain where the
    stride left it): the same strides to the bit, and an option set on the engine's model
    (its integrator) kept."""
    import copy
    import pickle
    import mujoco
    from slom_mj.stride import Inputs, State
    e = MuJoCoEngine(stance=stance)
    e.model.opt.integrator = mujoco.mjtIntegrator.mjINT_EULER
    cases = [(State(1.39925, 2.91929, 0.14549), Inputs(0.05), 0.0), (State(1.39, 3.2, 0.1), Inputs(0.08), -0.1)]
    fresh = copy.deepcopy(e)                 # before any stride, and after (below)
    want = [e.stride(s, u, h) for s, u, h in cases]
    for other in (fresh, copy.deepcopy(e), pickle.loads(pickle.dumps(e))):
        assert other.model is not e.model and other.data is not e.data
        assert other.model.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER and other.name == e.name
        for (s, u, h), w in zip(cases, want):
            got = other.stride(s, u, h)
            assert got.ok and got.state == w.state and got.t_end == w.t_end
    assert e.stride(*cases[0]).state == want[0].state      # the original is untouched


def test_an_engine_striding_in_one_thread_refuses_a_second():
    """Two threads striding one MuJoCo engine stepped the same MjData (MuJoCo warned of a bad
    acceleration, or worse, a wrong stride); while a stride holds the engine, another is
    refused in one line that says what to do.  Here the first stride's hold is taken by hand."""
    from slom_mj.errors import InputError
    e = MuJoCoEngine()
    s = State(1.39925, 2.91929, 0.14549)
    assert e._busy.acquire(blocking=False)
    try:
        with pytest.raises(InputError, match=r"is striding in another thread: .* give each thread its own"):
            e.stride(s, Inputs(0.05))
    finally:
        e._busy.release()
    assert e.stride(s, Inputs(0.05)).ok
