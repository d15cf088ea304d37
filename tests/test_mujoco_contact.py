"""The engine "mujoco-contact": MuJoCo's own contact, stop and latch decide the stride.

Against the reference engine at rtol 1e-12 (the bounds are the engine's stated accuracy:
MuJoCo's soft contact is first order in the timestep); slip as physics, with Params.mu in
the contact; the constraints MuJoCo has active in each phase; the impact losses against
the rigid maps; every tool accepts the engine; processes and threads store the same
records."""
from __future__ import annotations

import json
import math
import subprocess
import sys

import mujoco
import numpy as np
import pytest

from slom_mj import lagrangian as lg
from slom_mj.analysis import nominal_fixed_point
from slom_mj.engines import make_engine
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
    """The LQR with mu = 0.8 (the rigid gait cannot exist below 1.06): on MuJoCo's contact
    the foot slides a little at every landing and the loop converges; its total slip is
    the sum of the hops' slips.  On the rigid engine the same plant slips at hop 1."""
    from slom_mj.basin.runs import controller, plant
    from slom_mj.closed_loop import run
    from slom_mj.terrain import Terrain
    overrides = (("mu", 0.8),)
    for engine in ("mujoco-contact", "reference"):
        design, rmap = plant(engine, overrides, ("ds",))
        c = controller("lqr", "same", engine, overrides)
        c.at_setpoint(design.x_bar, design.u_bar)
        res = run(rmap, c, design.x_bar, Terrain("UAN", 0.01), max_hops=80)
        if engine == "reference":
            assert res.status == "fell" and res.fail_hop == 0 and "slipped" in res.reason
        else:
            assert res.converged, res.reason
            assert res.total_slip == pytest.approx(np.abs(res.slip).sum())
            assert np.all(np.abs(res.slip) > 1e-4)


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
        return json.loads(out.stdout)["rows"], {r["key"]: {k: v for k, v in r.items() if k != "wall_s"}
                                                for r in recs}
    rows1, recs1 = cli(1, "one.jsonl")
    rows2, recs2 = cli(2, "two.jsonl")
    assert [(r["height"], r["gaps"]) for r in rows1] == [(r["height"], r["gaps"]) for r in rows2]
    common = set(recs1) & set(recs2)
    assert len(common) >= len(recs1) - 2
    assert all(recs1[k] == recs2[k] for k in common)


def test_contact_settings_that_let_the_foot_sink_are_refused_or_raise():
    """A pyramidal cone with the no-slip friction is refused before the stride, in one line
    naming both; a stance deeper than PENETRATION_MAX (5 mm, 20 times the deepest measured
    over the timesteps, landings and frictions the tools use) is a SimulationError naming
    the depth: a pyramid with mu = 20 sank 27 mm, and read "ok" before."""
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
    with pytest.raises(SimulationError, match=r"the foot sank 2\d\.\d mm into the ground .*\(at most 5 mm"):
        steep.stride(s, Inputs(0.05))
    elliptic = MuJoCoContactEngine(Params(mu=20.0)).stride(s, Inputs(0.05), -0.5)
    assert elliptic.ok and 0 < elliptic.penetration < PENETRATION_MAX / 20
