"""MuJoCo's tracked flight steps in C (phase2.c's slom_tracked_steps), and the touchdown
prediction, the pinned stance and the whole pinned stride there too, against the same
computations in Python: bit-identical strides, every failure of the flight included; one
library shared by threads, each stepping its own MjData; no MuJoCo callback installed, and
the timers off only while a stride runs."""
from __future__ import annotations

import ctypes
import threading

import mujoco
import numpy as np
import pytest

from slom_mj.mujoco_engine import MuJoCoEngine, native, rigid_stride
from slom_mj.stride import Inputs, State


def _cases(n_near: int, n_wild: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    near = [(State(1.39925 + rng.normal(0, 0.01), 2.91929 + rng.normal(0, 0.05), 0.14549 + rng.normal(0, 0.05),
                   w_r=float(rng.uniform(-20, 20))), Inputs(0.05 + rng.uniform(-0.01, 0.01), rng.uniform(-2, 2)),
             float(rng.uniform(-0.3, 0.2))) for _ in range(n_near)]
    wild = [(State(rng.uniform(0.3, 2.8), rng.uniform(0, 5), rng.uniform(-8, 8)),
             Inputs(rng.uniform(0, 0.2), rng.uniform(-4, 4)), float(rng.uniform(-0.5, 0.3))) for _ in range(n_wild)]
    return near + wild


def _outcome(engine, case):
    r = engine.stride(*case)
    state = None if r.state is None else (r.state.theta, r.state.ldot, r.state.thetadot, r.state.w_r,
                                          r.state.x_foot, r.state.y_ground)
    # repr: exact for floats (round-trip), and nan equals nan
    return repr((r.status, r.reason, state, r.t_end, r.friction_ratio, engine.steps_taken))


@pytest.fixture
def python_phase2(monkeypatch):
    """Run with phase 2 stepped in Python (as where no C compiler is found)."""
    assert native.library() is not None, "the native library did not build"
    def use():
        monkeypatch.setitem(native._state, "lib", None)
    return use


def test_native_phase2_is_bit_identical_to_python(python_phase2):
    cases = _cases(15, 120)
    e = MuJoCoEngine()
    fast = [_outcome(e, c) for c in cases]
    python_phase2()
    slow = [_outcome(e, c) for c in cases]
    assert fast == slow           # exact equality of every float
    assert any("tumbled in flight phase 2" in o for o in fast)
    assert any("came back to the take-off ground in flight phase 1 or 2" in o and "(flight phase 2)" in o
               for o in fast)
    assert sum(o.startswith("('ok'") for o in fast) >= 15


def test_threads_share_the_library_each_with_its_own_data():
    cases = _cases(12, 24, seed=1)
    serial = [_outcome(MuJoCoEngine(), c) for c in cases]
    results: dict = {}

    def work(i):
        e = MuJoCoEngine()
        results[i] = [_outcome(e, c) for c in cases[i::3]]

    threads = [threading.Thread(target=work, args=(i,)) for i in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for i in range(3):
        assert results[i] == serial[i::3]


def test_no_callback_and_the_timers_off_only_while_a_stride_runs():
    timer = ctypes.c_void_p.in_dll(ctypes.CDLL(native.mujoco_library()), "mjcb_time")
    before = timer.value
    seen = {}
    e = MuJoCoEngine()
    real = rigid_stride._result     # the stride's result, made right after its steps (one C call)

    def spy(*args):
        seen["callback"] = mujoco.get_mjcb_control() is not None
        seen["timer"] = timer.value
        return real(*args)

    rigid_stride._result = spy
    try:
        e.stride(State(1.39925, 2.91929, 0.14549), Inputs(0.05))
    finally:
        rigid_stride._result = real
    assert seen == {"callback": False, "timer": None}
    assert mujoco.get_mjcb_control() is None and timer.value == before
    # another model stepped while the timers are off steps as it does with them on
    m = mujoco.MjModel.from_xml_string('<mujoco><size nuserdata="20"/><worldbody><body><freejoint/>'
                                       '<geom size=".1"/></body></worldbody></mujoco>')
    d1, d2 = mujoco.MjData(m), mujoco.MjData(m)
    with native.stepping():
        mujoco.mj_step(m, d1, 50)
    mujoco.mj_step(m, d2, 50)
    assert np.array_equal(d1.qpos, d2.qpos) and not d1.userdata.any()


def _stance_outcome(engine, r):
    state = None if r.state is None else (r.state.theta, r.state.ldot, r.state.thetadot, r.state.w_r,
                                          r.state.x_foot, r.state.y_ground, r.state.foot_vx)
    end = None if r.stance_end is None else r.stance_end.tolist()
    return repr((r.status, r.reason, state, r.t_end, r.friction_ratio, r.phase_times, r.energies, r.slip_time,
                 end, r.landing_impulse_ratio, r.stance_friction_ratio, r.slip, r.slide_time, r.friction_work,
                 engine.steps_taken))


def test_native_stance_is_bit_identical_to_python(python_phase2, monkeypatch):
    """The whole pinned stride in one C call (phase2.c's slom_pinned_stride: the impacts,
    the flight, the stance's step loop) against the same steps in Python, both with its
    pieces in C (as when a trajectory is recorded) and with none (no compiler): every field
    of every stride equal to the bit, on the no-slip foot and at mu = 0.6 (where feet
    slide: the sliding stance runs from the touchdown on either path), with each torque
    profile, and a natural take-off's drop; every way a stance ends."""
    from slom_mj.params import Params
    cases = _cases(20, 100, seed=2)
    engines = [MuJoCoEngine(), MuJoCoEngine(Params(mu=0.6))] + [
        MuJoCoEngine(Params(torque_profile=prof)) for prof in ("quadratic", "square", "triangle")]
    natural = MuJoCoEngine(natural_takeoff=True)
    drop = (np.array([0.0, 0.8, 0.65, np.pi / 2]), np.zeros(4))

    def outcomes():
        out = [_stance_outcome(e, e.stride(*c)) for e in engines for c in cases]
        return out + [_stance_outcome(natural, natural.drop(*drop))]
    fast = outcomes()
    monkeypatch.setattr(rigid_stride, "C_STRIDE", False)
    pieces = outcomes()
    python_phase2()
    slow = outcomes()
    assert fast == pieces == slow           # exact equality of every float
    ends = {o.split("'")[1] for o in fast}
    assert {"ok", "foot_lifted", "fell"} <= ends, ends
    slid = [e.stride(*c) for e in engines[1:2] for c in cases]
    assert sum(r.ok and r.slide_time > 0 for r in slid) >= 5


def test_native_touchdown_prediction_is_bit_identical_to_python():
    """phase2.c's slom_predict_touchdown against touchdown.py's Python path, from random
    flight states: the same time to the bit (0, finite and never), and the same qacc left
    behind (the next tracked step's velocity correction reads it)."""
    from slom_mj.mujoco_engine import touchdown
    from slom_mj.mujoco_engine.touchdown import predict_touchdown
    assert touchdown.T_GRID == native.TOUCHDOWN_SIZE - 1       # every number phase2.c reads is named
    lib = native.library()
    assert lib is not None, "the native library did not build"
    e = MuJoCoEngine()
    rng = np.random.default_rng(7)
    seen = {"zero": 0, "finite": 0, "never": 0}
    for _ in range(400):
        q = np.array([0.0, rng.uniform(0.2, 3.0), rng.uniform(0.5, 1.0), rng.uniform(0.6, 2.5)])
        qd = np.array([rng.uniform(-2, 2), rng.uniform(-6, 6), rng.uniform(-1, 1), rng.uniform(-8, 8)])
        qpos, qvel = e.to_mujoco(q, qd, rng.uniform(-30, 30))
        H = float(rng.choice([rng.uniform(-0.3, 0.3), -1e4]))
        e.dev.world.flags(contact=False, limit=False)
        got = []
        for use in (None, lib):
            e.data.qpos[:], e.data.qvel[:] = qpos, qvel
            with native.stepping():
                t = predict_touchdown(e.dev, H, use)
            got.append((repr(t), e.data.qacc.tobytes()))
        assert got[0] == got[1]
        t = float(got[0][0])
        seen["zero" if t == 0 else "never" if t == float("inf") else "finite"] += 1
    assert min(seen.values()) >= 10, seen


def _full_model_twin(monkeypatch, make):
    """The engine `make()` builds, on the full model (every geom, camera and light), with
    MuJoCo's constraint stage run at every step and the model's implicitfast integrator, as
    the engines stepped before the shortcuts."""
    import slom_mj.mujoco_engine.engine as engine_module
    build = engine_module.build_model
    with monkeypatch.context() as mp:
        mp.setattr(engine_module, "build_model", lambda *a, physics_only=False, **k: build(*a, **k))
        twin = make()
    twin.dev.world.skip_idle_constraint = False
    return twin


@pytest.mark.parametrize("which", ["mujoco", "mujoco mu=0.6", "mujoco-contact"])
def test_the_engines_stepping_model_steps_as_the_full_model_to_the_bit(monkeypatch, which):
    """The engines step the model without what only a picture needs, and skip MuJoCo's
    constraint stage where nothing is on (the pinned flight), stepping Euler's integrator
    there: every stride, failures included, equals the full model's with the stage and
    implicitfast run, on both paths."""
    from slom_mj.mujoco_engine import MuJoCoContactEngine
    from slom_mj.params import Params
    make = {"mujoco": MuJoCoEngine, "mujoco mu=0.6": lambda: MuJoCoEngine(Params(mu=0.6)),
            "mujoco-contact": MuJoCoContactEngine}[which]
    engine, twin = make(), _full_model_twin(monkeypatch, make)
    assert (engine.model.ngeom, engine.model.ncam, engine.model.nlight) == (2, 0, 0)
    assert (twin.model.ngeom, twin.model.ncam, twin.model.nlight) == (13, 2, 1)
    cases = _cases(8, 16, seed=5) if which == "mujoco-contact" else _cases(15, 35, seed=5)
    lib = native.library()
    for use_lib in (lib, None):
        monkeypatch.setitem(native._state, "lib", use_lib)
        got = [_outcome(engine, c) for c in cases]
        assert got == [_outcome(twin, c) for c in cases]
        # strides through the stance (ok, or slipped at mu = 0.6), not only early failures
        assert sum(o.startswith(("('ok'", "('slipped'")) for o in got) >= 5


def test_the_constraint_stage_is_off_exactly_while_nothing_is_on():
    """... and Euler's integrator steps then, in place of the model's implicitfast (the
    engine's model has no velocity-dependent force: its D is 0)."""
    world = MuJoCoEngine().dev.world
    euler, implicitfast = mujoco.mjtIntegrator.mjINT_EULER, mujoco.mjtIntegrator.mjINT_IMPLICITFAST

    def off():
        stage_off = bool(world.model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
        assert world.model.opt.integrator == (euler if stage_off else implicitfast)
        return stage_off
    world.latch(None)
    world.flags(contact=False, limit=False)
    assert off()
    world.latch(0.0)
    assert not off()
    world.latch(None)
    assert off()
    for contact, limit in [(True, False), (False, True), (True, True)]:
        world.flags(contact=contact, limit=limit)
        assert not off()
    world.flags(contact=False, limit=False)
    world.skip_idle_constraint = False
    world.flags(contact=False, limit=False)
    assert not off()


def test_native_phase3_is_bit_identical_to_python_on_drops(python_phase2):
    """Flight phase 3 in one C call (phase2.c's slom_phase3) against its Python loop, on
    drops that land, tumble in phase 3, or fly up for longer than FLIGHT_T_MAX (no landing):
    the same result, time and step count to the bit."""
    rng = np.random.default_rng(3)
    cases = [(np.array([0.0, rng.uniform(0.7, 1.2), rng.uniform(0.55, 0.65), rng.uniform(1.0, 2.1)]),
              np.array([rng.uniform(-1, 1), rng.uniform(-2, 2), 0.0, rng.uniform(-6, 6)]),
              float(rng.uniform(-0.2, 0.1))) for _ in range(40)]
    cases.append((np.array([0.0, 0.8, 0.6, 1.4]), np.array([0.0, 60.0, 0.0, 0.0]), 0.0))  # 12 s up
    engine = MuJoCoEngine()

    def outcome(case):
        r = engine.drop(*case)
        state = None if r.state is None else (r.state.theta, r.state.ldot, r.state.thetadot, r.state.w_r,
                                              r.state.x_foot)
        landing = None if r.landing_state is None else [v.tolist() for v in r.landing_state]
        # repr of floats (not of arrays): exact
        return repr((r.status, r.reason, state, r.t_end, landing, engine.steps_taken))

    native_out = [outcome(c) for c in cases]
    python_phase2()
    assert native_out == [outcome(c) for c in cases]
    statuses = [o.split(",")[0] for o in native_out]
    assert statuses.count("('ok'") >= 10 and statuses[-1] == "('no_landing'"
    assert sum("tumbled in flight phase 3" in o for o in native_out) >= 10


def test_euler_stands_in_for_implicitfast_only_without_velocity_forces():
    """A model with joint damping (a velocity-dependent force: implicitfast's D is not 0)
    keeps its integrator in the pinned flight."""
    from slom_mj.mujoco_engine.world import World, _no_velocity_forces
    engine = MuJoCoEngine()
    assert _no_velocity_forces(engine.model)
    engine.model.dof_damping[engine.dev.coords.iv["rotor"]] = 0.01
    world = World(engine.model, engine.data)
    world.latch(None)
    world.flags(contact=False, limit=False)
    assert engine.model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert engine.model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONSTRAINT


def test_an_integrator_set_on_the_engines_model_is_kept():
    engine = MuJoCoEngine()
    world, opt = engine.dev.world, engine.model.opt
    world.latch(None)
    world.flags(contact=False, limit=False)
    assert opt.integrator == mujoco.mjtIntegrator.mjINT_EULER          # standing in for implicitfast
    world.flags(contact=True, limit=False)
    assert opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    opt.integrator = mujoco.mjtIntegrator.mjINT_RK4                    # a user's choice
    for contact in (False, True, False):
        world.flags(contact=contact, limit=False)
        assert opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    opt.integrator = mujoco.mjtIntegrator.mjINT_EULER
    world.flags(contact=True, limit=False)
    assert opt.integrator == mujoco.mjtIntegrator.mjINT_EULER


def test_a_model_with_another_constraint_keeps_its_constraint_stage():
    """Friction loss on a joint is a constraint the three switches do not turn off: the
    constraint stage (and implicitfast) stay on in the pinned flight."""
    from slom_mj.mujoco_engine.world import World
    engine = MuJoCoEngine()
    engine.model.dof_frictionloss[engine.dev.coords.iv["rotor"]] = 0.01
    world = World(engine.model, engine.data)
    world.latch(None)
    world.flags(contact=False, limit=False)
    assert not engine.model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    assert engine.model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
