"""The engine "mujoco-contact": MuJoCo's own contact, stop and latch decide the stride.

Against the reference engine at rtol 1e-12 (the bounds are the engine's stated accuracy:
MuJoCo's soft contact is first order in the timestep); slip as physics, with Params.mu in
the contact; the constraints MuJoCo has active in each phase; the impact losses against
the rigid maps; every tool accepts the engine; processes and threads store the same
records."""
from __future__ import annotations

from dataclasses import replace
import json
import math
import re
import subprocess
import sys

import mujoco
import numpy as np
import pytest

from slom_mj import lagrangian as lg
from slom_mj.analysis import nominal_fixed_point
from slom_mj.engines import make_engine
from slom_mj.errors import InputError
from slom_mj.mujoco_engine import NO_SLIP_FRICTION, MuJoCoContactEngine
from slom_mj.params import Params
from slom_mj.stride import Inputs, State


@pytest.fixture(scope="module")
def exact():
    return make_engine("reference", rtol=1e-12, atol=1e-12)


def _start(ds):
    _, fp = nominal_fixed_point("reference", ds=ds)
    return State.from_vector(fp.x)


def _error(exact, ds, H, **kw):
    s = _start(ds)
    ref = exact.stride(s, Inputs(ds), landing_height=H)
    res = make_engine("mujoco-contact", **kw).stride(s, Inputs(ds), landing_height=H)
    assert res.ok and ref.ok, res.reason
    return float(np.max(np.abs(res.state.x - ref.state.x)))


def test_one_stride_within_the_stated_accuracy(exact):
    """At the default 0.5 ms: 3.2e-4 measured at Delta s = 0.05 m on level ground and
    1.03e-3 after a 0.5 m drop; the bounds 5e-4 and 1.5e-3 are the engine's claim."""
    assert _error(exact, 0.05, 0.0) <= 5e-4
    assert _error(exact, 0.05, -0.5) <= 1.5e-3


def test_first_order_in_the_timestep(exact):
    """Fitted order over 0.5, 0.25, 0.125 ms with the time constant at 2 timesteps: 0.97
    measured; at least 0.9, and below 1.5 (it is not the rigid engine's second order)."""
    dts = [5e-4, 2.5e-4, 1.25e-4]
    errs = [_error(exact, 0.05, 0.0, timestep=dt) for dt in dts]
    order = np.polyfit(np.log(dts), np.log(errs), 1)[0]
    assert 0.9 <= order < 1.5, (errs, order)


def test_fixed_points_and_lambda_1_against_the_reference():
    """Table 2.3's rows at Delta s = 0.05 and 0.10 m: within 5e-4 and 3e-3 (relative) of the
    reference's (3.1e-4 and 5.1e-4 measured), lambda_1 within 0.1 % (2e-4 and 2e-5); the
    solve reaches the engine's residual floor, not a FixedPointError."""
    from slom_mj.linearization import linearize
    for ds, rel in ((0.05, 5e-4), (0.10, 3e-3)):
        r, f = nominal_fixed_point("reference", ds=ds)
        c, g = nominal_fixed_point("mujoco-contact", ds=ds, x0=f.x)
        assert g.residual <= c.engine.fixed_point_tol
        assert np.max(np.abs(g.x / f.x - 1)) <= rel
        lam = [max(linearize(m, p.x, p.u).eigenvalues, key=abs).real for m, p in ((r, f), (c, g))]
        assert abs(lam[1] / lam[0] - 1) <= 1e-3


def test_the_foot_slides_and_the_slip_is_the_foots_travel_in_mujocos_data():
    """With mu = 0.3 the nominal landing (which needs 1.06) slides: the stride completes
    (a slip is not a fall), and its slip equals the foot site's travel in MuJoCo's own
    kinematics from the touchdown sample to the take-off sample, to 1e-9 m."""
    P = Params(mu=0.3)
    eng = MuJoCoContactEngine(P)
    assert eng.model.geom_friction[eng.model.geom("foot").id][0] == 0.3
    res = eng.stride(_start(0.05), Inputs(0.05), trajectory=True)
    assert res.ok, res.reason
    assert res.slip > 1e-3                        # millimetres, where the rigid need is 1.06
    assert res.friction_ratio <= 0.3 * (1 + 1e-6)  # the cone held the contact force
    tr = res.trajectory
    stance = np.flatnonzero(tr.phase == "stance")
    m, d = eng.model, mujoco.MjData(eng.model)
    site = m.site("foot_tip").id
    xs = []
    for i in (stance[0], stance[-1]):
        d.qpos[:], _ = eng.to_mujoco(tr.q[i], tr.qd[i])
        mujoco.mj_kinematics(m, d)
        xs.append(float(d.site_xpos[site][0]))
    assert abs((xs[1] - xs[0]) - res.slip) <= 1e-9
    assert abs(res.state.x_foot - xs[1]) <= 1e-9
    assert res.touchdown[0] == pytest.approx(xs[0], abs=1e-9)


def test_no_slip_friction_and_mu_reach_the_model():
    """mu reaches the model up to NO_SLIP_FRICTION; inf and any mu above it are that cone,
    which gives the same stride (mu = 1e300 overflowed MuJoCo's solver before)."""
    for mu, expected in ((math.inf, NO_SLIP_FRICTION), (0.5, 0.5), (5.0, 5.0), (1e300, NO_SLIP_FRICTION)):
        eng = MuJoCoContactEngine(Params(mu=mu))
        assert eng.model.geom_friction[eng.model.geom("foot").id][0] == expected
    s = _start(0.05)
    strides = [MuJoCoContactEngine(Params(mu=mu)).stride(s, Inputs(0.05)) for mu in (math.inf, 1e300)]
    assert strides[0].ok and strides[1].state == strides[0].state


def test_the_constraints_mujoco_decides_in_each_phase():
    """The compliant stride has MuJoCo's stop at the take-off (the leg joint's limit: one
    row), its latch in flight phase 3 (a joint equality: one row) and the elliptic foot
    contact in stance (condim 3: three rows); the rigid engine has none anywhere."""
    s = _start(0.05)
    res = make_engine("mujoco-contact").stride(s, Inputs(0.05))
    assert res.constraint_rows == {"takeoff": 1, "flight3": 1, "stance": 3}
    assert make_engine("mujoco").stride(s, Inputs(0.05)).constraint_rows == {}


def test_impact_losses_against_the_rigid_maps():
    """From the fixed point: the soft landing loses within 0.2 % of the rigid impact's
    loss at the same pre-impact state (0.11 % less measured), the stop's take-off within
    1e-5 (1.5e-6 measured)."""
    p = Params()
    s = _start(0.05)
    res = make_engine("mujoco-contact").stride(s, Inputs(0.05))
    q, qd = res.landing_state
    qp, _ = lg.impact(p, q, qd, lg.foot_jacobian(p, q))
    rigid = lg.energy(p, q, qd) - lg.energy(p, q, qp)
    soft = res.energies["landing_before"] - res.energies["landing_after"]
    assert abs(soft / rigid - 1) <= 2e-3
    q0, qd0 = lg.stance_q(p, 0.0, 0.0, p.L_to, s.theta, s.ldot, s.thetadot)
    qp0, _ = lg.impact(p, q0, qd0, lg.LEG_JACOBIAN)
    rigid_to = lg.energy(p, q0, qd0) - lg.energy(p, q0, qp0)
    soft_to = res.energies["takeoff_before"] - res.energies["takeoff_after"]
    assert abs(soft_to / rigid_to - 1) <= 1e-5


def test_a_slipping_closed_loop_is_not_a_fall():
    """The LQR with mu = 0.8 (the no-slip gait needs 1.06): the foot slides a little at
    every landing on MuJoCo's contact and on the rigid stick-slip foot, and both loops
    converge in the same hops; each total slip is the sum of its hops' slips, and the
    compliant foot's is the rigid one's within 12 % (measured +8.6 %: at 0.5 ms MuJoCo's
    contact slips about 0.02 mm a stride more, first order in the timestep, as its friction
    acts on velocities)."""
    from slom_mj.basin.runs import controller, plant
    from slom_mj.closed_loop import run
    from slom_mj.terrain import Terrain
    overrides = (("mu", 0.8),)
    out = {}
    for engine in ("mujoco-contact", "reference"):
        design, rmap = plant(engine, overrides, ("ds",))
        c = controller("lqr", "same", engine, overrides)
        c.at_setpoint(design.x_bar, design.u_bar)
        res = out[engine] = run(rmap, c, design.x_bar, Terrain("UAN", 0.01), max_hops=80)
        assert res.converged, res.reason
        assert res.total_slip == pytest.approx(np.abs(res.slip).sum())
        assert np.all(np.abs(res.slip) > 1e-4)
    assert out["mujoco-contact"].hops == out["reference"].hops
    assert out["mujoco-contact"].total_slip == pytest.approx(out["reference"].total_slip, rel=0.12)


@pytest.mark.parametrize("mu,rel", [(0.3, 0.01), (0.6, 0.03)])
def test_the_compliant_slip_is_the_coulomb_slip(mu, rel):
    """One stride from the nominal fixed point at the default timestep (0.5 ms): the slip of
    MuJoCo's sliding contact against the exact stick-slip stride's (4.537 mm at mu = 0.3,
    1.024 mm at 0.6), within 1 % and 3 % (measured +0.27 % and +2.0 %; first order in the
    timestep: +0.55 % at 0.6 with 0.125 ms)."""
    from slom_mj.reference import ReferenceEngine
    p = Params(mu=mu)
    exact = ReferenceEngine(p).stride(_start(0.05), Inputs(0.05))
    res = MuJoCoContactEngine(p).stride(_start(0.05), Inputs(0.05))
    assert exact.ok and res.ok and exact.slip > 1e-3
    assert res.slip == pytest.approx(exact.slip, rel=rel)


@pytest.mark.parametrize("tool", ["basin", "fixedpoint", "render", "view", "robust", "continuation", "design"])
def test_every_tool_names_the_engine_among_its_choices(tool):
    """A bad --engine is refused in one line that lists mujoco-contact (the choices come
    from one registry); validate and report run every engine of the registry."""
    out = subprocess.run([sys.executable, "-m", f"slom_mj.{tool}", "--engine", "nope"], capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 2
    assert "mujoco-contact" in out.stderr and "Traceback" not in out.stderr


def test_fixedpoint_cli_on_the_engine():
    out = subprocess.run([sys.executable, "-m", "slom_mj.fixedpoint", "--engine", "mujoco-contact", "--json"],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    x = json.loads(out.stdout)
    assert x["engine"] == "mujoco-contact"


def test_processes_and_one_worker_store_the_same_records(tmp_path):
    """A basin search on two processes stores, for every key both ran, the record one
    process stores (wall time aside)."""
    def cli(workers, name):
        out = subprocess.run([sys.executable, "-m", "slom_mj.basin", "--engine", "mujoco-contact",
                              "--controller", "lqr", "--disturbance", "UAN", "--resolution", "0.004",
                              "--workers", str(workers), "--out", str(tmp_path / name), "--json"],
                             capture_output=True, text=True, timeout=600)
        assert out.returncode == 0, out.stderr
        recs = [json.loads(line) for line in (tmp_path / name).read_text().splitlines()[1:]]
        return json.loads(out.stdout)["rows"], {r["key"]: {k: v for k, v in r.items() if k not in ("wall_s", "sum")}
                                                for r in recs}
    rows1, recs1 = cli(1, "one.jsonl")
    rows2, recs2 = cli(2, "two.jsonl")
    assert [(r["height"], r["gaps"]) for r in rows1] == [(r["height"], r["gaps"]) for r in rows2]
    common = set(recs1) & set(recs2)
    assert len(common) >= len(recs1) - 2
    assert all(recs1[k] == recs2[k] for k in common)


def test_contact_settings_that_let_the_foot_sink_are_refused_or_raise():
    """A pyramidal cone with the no-slip friction is refused before the stride, in one line
    naming both; a stance deeper than its bound (3 v tc, at least 5 mm: eight times the deepest
    measured over the timesteps, landings and frictions the tools use) is a SimulationError
    naming the depth: a pyramid with mu = 20 sank 27 mm, and read "ok" before."""
    from slom_mj.errors import InputError
    from slom_mj.mujoco_engine.landing import PENETRATION_MAX
    from slom_mj.stride import SimulationError
    s = _start(0.05)
    noslip = MuJoCoContactEngine(Params())
    noslip.model.opt.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL
    with pytest.raises(InputError, match=r"cone is pyramidal with the foot's no-slip friction \(100, for mu = inf\)"):
        noslip.stride(s, Inputs(0.05))
    steep = MuJoCoContactEngine(Params(mu=20.0))
    steep.model.opt.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL
    with pytest.raises(SimulationError, match=r"the foot sank 2\d\.\d mm into the ground .*\(at most 8\.\d+ mm here"):
        steep.stride(s, Inputs(0.05))
    elliptic = MuJoCoContactEngine(Params(mu=20.0)).stride(s, Inputs(0.05), -0.5)
    assert elliptic.ok and 0 < elliptic.penetration < PENETRATION_MAX / 20


def _contact_cases(n: int, seed: int):
    rng = np.random.default_rng(seed)
    near = [(State(1.39925 + rng.normal(0, 0.01), 2.91929 + rng.normal(0, 0.1), 0.14549 + rng.normal(0, 0.05)),
             Inputs(float(rng.uniform(0.03, 0.15))), float(rng.uniform(-0.4, 0.15))) for _ in range(n)]
    wild = [(State(rng.uniform(0.3, 2.8), rng.uniform(0, 5), rng.uniform(-8, 8)),
             Inputs(rng.uniform(0, 0.2), rng.uniform(-4, 4)), float(rng.uniform(-0.5, 0.3))) for _ in range(n)]
    return near + wild


def _every_field(r) -> str:
    import dataclasses
    out = {}
    for f in dataclasses.fields(r):
        v = getattr(r, f.name)
        if f.name == "state":
            v = v and dataclasses.astuple(v)
        elif f.name in ("trajectory",):
            continue
        elif isinstance(v, tuple) and f.name == "landing_state":
            v = [a.tolist() for a in v]
        elif isinstance(v, np.ndarray):
            v = v.tolist()
        out[f.name] = v
    return repr(out)       # repr: exact for floats, and nan equals nan


def test_the_compliant_stride_in_c_is_bit_identical_to_python(monkeypatch):
    """The whole compliant stride in one C call (phase2.c's slom_contact_stride: the take-off
    impact, the flight, the touchdown, the landing's and the stance's steps) against the same
    steps in Python with the landing and stance in one C call (slom_contact_land, which goes
    on into slom_contact_stance), against their Python loops and against a process with no C
    at all: every field of every stride equal to the bit, on the no-slip foot and at mu = 0.3
    (where every stride slides), at 0.5 and 1 ms, with a torque profile and with the stance's
    own timestep; every way a stride ends on the way."""
    from slom_mj.mujoco_engine import contact_steps, contact_stride, landing, native
    # the layouts the library is checked against are the ones the engine writes and reads
    assert (contact_steps.K_N, contact_steps.C_N) == native.CONTACT_SIZES
    assert (contact_steps.KL_N, contact_steps.L_SIZE) == native.LAND_SIZES
    assert (contact_stride.X_N, contact_stride.Q_N) == native.CONTACT_STRIDE_SIZES
    nominal = State(1.39925, 2.91929, 0.14549)
    cases = _contact_cases(12, seed=5) + [(nominal, Inputs(0.05), 0.4),                          # step too high
                                          (replace(nominal, thetadot=6.0), Inputs(0.05), -0.5),  # tumbles
                                          (replace(nominal, ldot=0.3), Inputs(0.05), 0.0)]       # foot hits
    engines = [MuJoCoContactEngine(Params(mu=mu), timestep=dt) for mu in (math.inf, 0.3) for dt in (5e-4, 1e-3)]
    engines += [MuJoCoContactEngine(Params(mu=0.6, torque_profile="triangle")),
                MuJoCoContactEngine(Params(mu=0.3), timestep=1e-3, stance_timestep=2.5e-4)]

    def outcomes():
        return [_every_field(e.stride(*c)) for e in engines for c in cases]
    fast = outcomes()
    monkeypatch.setattr(contact_stride, "C_STRIDE", False)
    pieces = outcomes()
    monkeypatch.setattr(landing, "C_STANCE", False)
    loop = outcomes()
    monkeypatch.setitem(native._state, "lib", None)
    bare = outcomes()
    assert fast == pieces == loop == bare
    assert sum("'status': 'ok'" in o for o in fast) >= 36
    ends = {o.split("'status': '")[1].split("'")[0] for o in fast}
    assert {"ok", "fell", "foot_hit_ground", "step_too_high", "no_flight"} <= ends, ends
    assert any(e.stride(*c).stance_air_time > 0 for e in engines[2:4] for c in cases[:3])   # mu = 0.3: micro-hops


@pytest.mark.parametrize("timestep", (5e-4, 1e-3))
def test_a_sliding_foot_is_not_a_fall(timestep):
    """Its micro-hops (up to a fraction of a millimetre here) once ended every sliding stride at
    1 ms as foot_lifted ('the foot would have to pull on the ground'), and the compliant
    engine had no fixed point below mu of about 1: now the gait has one at every mu from 0.2
    to 1, its stride slides (less with more friction), and it reports the foot's hops."""
    from slom_mj.analysis import nominal_fixed_point
    slips = []
    for mu in (0.2, 0.3, 0.4, 0.6, 0.8, 1.0):
        rmap, fp = nominal_fixed_point(MuJoCoContactEngine(Params(mu=mu), timestep=timestep))
        r = rmap.stride(fp.x, fp.u)
        assert r.ok and fp.residual < 1e-9, (mu, r.reason)
        assert 0 <= r.stance_air_longest <= r.stance_air_time and r.stance_hop_peak < 0.5e-3
        slips.append(r.slip)
    assert all(a > b > 0 for a, b in zip(slips, slips[1:]))       # more friction, less slip
    assert slips[1] == pytest.approx(4.7e-3, abs=0.1e-3)          # mu = 0.3: 4.7 mm


@pytest.mark.parametrize("timestep", (2e-3, 1e-3, 5e-4, 1.25e-4))
def test_the_lift_time_lies_far_above_the_sliding_contacts_micro_hops(timestep):
    """LIFT_TIME by measurement, at timesteps across the range the engine takes: hard sliding
    landings (random states, mu 0.2 and 0.3) leave the ground in hops up to millimetres high
    but never a third of LIFT_TIME long, and their strides reach the take-off; a stance whose
    foot stays off longer is a lift, said with its time and height (here forced by a lower
    threshold)."""
    from slom_mj.mujoco_engine import landing
    rng = np.random.default_rng(11)
    cases = [(State(rng.uniform(1.3, 1.45), rng.uniform(2.0, 4.5), rng.uniform(-0.1, 0.4)),
              Inputs(rng.uniform(0.02, 0.15)), rng.uniform(-0.6, 0.15)) for _ in range(6)]
    longest = 0.0
    for mu in (0.2, 0.3):
        e = MuJoCoContactEngine(Params(mu=mu), timestep=timestep)
        for c in cases:
            r = e.stride(*c)
            assert r.status != "foot_lifted", r.reason
            longest = max(longest, r.stance_air_longest)
    assert 0 < longest < landing.LIFT_TIME / 3
    landing.LIFT_TIME, saved = 0.5 * longest, landing.LIFT_TIME
    try:
        lifted = [e.stride(*c) for c in cases]
    finally:
        landing.LIFT_TIME = saved
    r = next(x for x in lifted if x.status == "foot_lifted")
    assert "the foot left the ground for real:" in r.reason and "ms without contact" in r.reason


def test_the_penetration_bound_holds_every_hard_landing_at_the_coarsest_timestep():
    """At 2 ms the contact's time constant is 4 ms and hard landings go 5.5 mm deep (a fixed
    5 mm bound called them broken): the bound grows with v tc, and every stride of random
    hard landings stays within a quarter of it."""
    from slom_mj import lagrangian as lg
    from slom_mj.mujoco_engine.landing import penetration_bound
    rng = np.random.default_rng(1)
    p = Params()
    worst = 0.0
    for mu in (0.3, math.inf):
        e = MuJoCoContactEngine(Params(mu=mu), timestep=2e-3)
        for _ in range(30):
            c = (State(rng.uniform(1.3, 1.45), rng.uniform(2.0, 4.5), rng.uniform(-0.1, 0.4)),
                 Inputs(rng.uniform(0.02, 0.15)), rng.uniform(-0.6, 0.15))
            r = e.stride(*c)
            if r.landing_state is None:
                continue
            q, qd = r.landing_state
            vz = abs((lg.foot_jacobian(p, q) @ qd)[1])
            worst = max(worst, r.penetration / penetration_bound(vz, 4e-3))
    assert 0.01 < worst < 0.25


def test_the_friction_used_converges_with_the_timestep():
    """The friction the compliant contact used (the landing's momentum jump, the stance's
    ratio where the normal force carries a quarter of the weight) from the nominal state:
    with mu = inf it changes by less than 3 % from 0.5 ms to 62.5 us (measured 2.5 %:
    1.085, 1.071, 1.063, 1.059), each within 3 % of the rigid impact's 1.057; with mu = 0.6
    it is mu at every timestep.  (The per-step peak of |f_t / f_n| it replaced read 1.01 at
    0.5 ms and 1.57 at 62.5 us.)"""
    from slom_mj.reference import ReferenceEngine
    rigid = ReferenceEngine().stride(_start(0.05), Inputs(0.05)).friction_ratio
    used = {dt: MuJoCoContactEngine(timestep=dt).stride(_start(0.05), Inputs(0.05)).friction_ratio
            for dt in (5e-4, 2.5e-4, 1.25e-4, 6.25e-5)}
    assert abs(used[5e-4] / used[6.25e-5] - 1) < 0.03
    assert all(a > b for a, b in zip(list(used.values()), list(used.values())[1:]))
    assert all(abs(u / rigid - 1) < 0.03 for u in used.values()), used
    for dt in (5e-4, 6.25e-5):
        assert MuJoCoContactEngine(Params(mu=0.6), timestep=dt).stride(_start(0.05), Inputs(0.05)).friction_ratio \
            == pytest.approx(0.6, rel=1e-12)


def test_the_stance_timestep_buys_accuracy_in_stance():
    """The landing and stance stepped at 0.5 ms / 4 (stance_timestep), the flight at 0.5 ms:
    the stride's error against the exact one falls from 3.2e-4 to 7.1e-5 (the stance is
    first order in its timestep; measured), and the slip's with mu = 0.3 from 12 um to 2 um;
    a stance timestep equal to the timestep is the default stride to the bit; the model's
    timestep is the flight's again after the stride."""
    from slom_mj.reference import ReferenceEngine

    def err(res, exact):
        a, b = res.state, exact.state
        return max(abs(a.theta - b.theta), abs(a.ldot - b.ldot), abs(a.thetadot - b.thetadot))
    x = _start(0.05)
    exact = ReferenceEngine().stride(x, Inputs(0.05))
    fine = MuJoCoContactEngine(stance_timestep=1.25e-4)
    coarse, same = MuJoCoContactEngine().stride(x, Inputs(0.05)), MuJoCoContactEngine(stance_timestep=5e-4)
    assert err(coarse, exact) == pytest.approx(3.2e-4, rel=0.1)
    assert err(fine.stride(x, Inputs(0.05)), exact) == pytest.approx(7.1e-5, rel=0.1)
    assert fine.model.opt.timestep == 5e-4 and fine.dev.stepper.dt == 5e-4
    assert same.stride(x, Inputs(0.05)).state == coarse.state
    p = Params(mu=0.3)
    slip = ReferenceEngine(p).stride(x, Inputs(0.05)).slip
    assert abs(MuJoCoContactEngine(p).stride(x, Inputs(0.05)).slip - slip) == pytest.approx(12.2e-6, rel=0.1)
    assert abs(MuJoCoContactEngine(p, stance_timestep=1.25e-4).stride(x, Inputs(0.05)).slip - slip) < 2.5e-6


@pytest.mark.parametrize("value,words", [(3e-4, "divides it into 1.66667"), (1e-3, "divides it into 0.5"),
                                         (5e-4 / 17, "divides it into 17"), (0.0, "1 to 16 steps"),
                                         ("fast", "1 to 16 steps"), (math.nan, "1 to 16 steps")])
def test_a_bad_stance_timestep_is_one_line(value, words):
    from slom_mj.engines import make_engine
    with pytest.raises(InputError, match=re.escape(words)) as exc:
        make_engine("mujoco-contact", stance_timestep=value)
    assert f"stance_timestep={value!r}" in str(exc.value) and "\n" not in str(exc.value)
    with pytest.raises(InputError, match="the mujoco engine takes timestep"):
        make_engine("mujoco", stance_timestep=1e-4)
    out = subprocess.run([sys.executable, "-m", "slom_mj.basin", "--engine", "mujoco",
                          "--engine-option", "stance_timestep=1e-4"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and "mujoco engine takes timestep" in out.stderr and "Traceback" not in out.stderr


def test_a_flight_step_that_begins_within_the_contacts_margin_feels_no_ground(monkeypatch):
    """The flight flies with the contact off: the touchdown is the foot's crossing of the
    landing height, and the contact acts from it on.  With the contact on in flight, a
    step that began 0.3 um above the ground (inside the foot's 1 um margin) already felt
    it, and the stride's end jumped by 1.11 (ldot, m/s) for 1.7 um of landing height
    (measured).  Now the stride is smooth in the landing height across the margin: the
    change from 2 um to 0.3 um above is what the change from 5 um to 2 um gives in
    proportion (measured: 5.7e-6 and 1.0e-5 for 1.7 and 3 um), within 20 %.  (On the
    Python path, whose phase 3 can be watched; the C stride is the same to the bit.)"""
    from slom_mj.mujoco_engine import contact_stride, landing
    monkeypatch.setattr(contact_stride, "C_STRIDE", False)
    e = make_engine("mujoco-contact")
    s = State.from_vector(nominal_fixed_point("reference")[1].x)
    seen = {}
    flight3 = landing._flight3

    def spy(dev, log, H, t3, lib):
        out = flight3(dev, log, H, t3, lib)
        seen["z0"], seen["ncon"] = out[0], dev.data.ncon     # the foot's height as the crossing step began
        return out
    monkeypatch.setattr(landing, "_flight3", spy)
    e.stride(s, Inputs(0.05), 0.0)
    z0 = seen["z0"]
    assert 1e-5 < z0 < 1e-3          # the crossing step of the nominal landing: the same step for every gap
    end = {}
    for gap in (3e-7, 2e-6, 5e-6):   # how far above the ground the crossing step begins, m
        r = e.stride(s, Inputs(0.05), z0 - gap)
        assert r.status == "ok" and seen["ncon"] == 0, (gap, r.status, seen["ncon"])
        end[gap] = r.state.x
    near, far = np.abs(end[3e-7] - end[2e-6]).max(), np.abs(end[5e-6] - end[2e-6]).max()
    assert near == pytest.approx(far * 1.7 / 3.0, rel=0.2), (near, far)
