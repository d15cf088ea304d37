"""models/scene.xml as a MuJoCo user meets it: the file is the model the engines simulate.

Loaded by plain MuJoCo (`MjModel.from_xml_path`), the file has the engines' frame (the root
slides along the world's x and z, the pitch is theta, qpos the engines' coordinates) and the
engines' bodies, joints, masses and inertias; its keyframes are computed here from the
reference model, and stepped from "gait" it flies as the engines' flight phase 1 does.
"""
import math
import os
import shutil
import subprocess
import sys

import mujoco
import numpy as np
import pytest

from slom_mj import Inputs, Params, State, lagrangian as lg, make_engine, nominal_fixed_point
from slom_mj.mujoco_engine import MuJoCoContactEngine, ModelError, build_model, model_path

P = Params()


@pytest.fixture(scope="module")
def plain():
    m = mujoco.MjModel.from_xml_path(str(model_path()))
    return m, mujoco.MjData(m)


def _poses(m):
    """qpos0 and every keyframe's (name, qpos, qvel)."""
    yield "qpos0", m.qpos0.copy(), np.zeros(m.nv)
    for k in range(m.nkey):
        yield m.key(k).name, m.key_qpos[k].copy(), m.key_qvel[k].copy()


def test_the_root_slides_along_the_worlds_axes_and_qpos_is_the_engines_coordinates(plain):
    """At qpos0 and at every keyframe the root slides' world axes are x and z, the pitch
    turns about -y, and qpos reads the thesis's coordinates: the torso's CG at (x_b, y_b)
    and its x axis, the leg axis, at angle theta."""
    m, d = plain
    assert {m.key(k).name for k in range(m.nkey)} >= {"gait", "stand"}
    for name, qpos, qvel in _poses(m):
        mujoco.mj_resetData(m, d)
        d.qpos[:], d.qvel[:] = qpos, qvel
        mujoco.mj_forward(m, d)
        np.testing.assert_array_equal(d.xaxis[m.joint("root_x").id], [1.0, 0.0, 0.0], err_msg=name)
        np.testing.assert_array_equal(d.xaxis[m.joint("root_z").id], [0.0, 0.0, 1.0], err_msg=name)
        np.testing.assert_array_equal(d.xaxis[m.joint("pitch").id], [0.0, -1.0, 0.0], err_msg=name)
        torso = m.body("torso").id
        np.testing.assert_allclose(d.xipos[torso], [qpos[0], 0.0, qpos[1]], rtol=0, atol=1e-15, err_msg=name)
        leg_axis = d.xmat[torso].reshape(3, 3)[:, 0]
        np.testing.assert_allclose(leg_axis, [math.cos(qpos[2]), 0.0, math.sin(qpos[2])], atol=1e-15)
        # the foot tip where the thesis's kinematics (A.53) put it
        q = np.array([qpos[0], qpos[1], qpos[4] + P.L_to, qpos[2]])
        tip = d.site_xpos[m.site("foot_tip").id]
        np.testing.assert_allclose(tip[[0, 2]], lg.foot_position(P, q), rtol=0, atol=1e-15, err_msg=name)


# The compiled fields that make the hopper's dynamics: every body's frame, mass and
# inertia, the joints, the dofs, the actuators, the latch and the world's options; the
# foot's and the terrain's contact (the engines write mu into the foot's friction, inf as
# NO_SLIP_FRICTION = 100, the file's own).  The engines delete the visual geoms and switch the
# hulls off (in the thesis only the foot touches the ground); they are not compared.
_FIELDS = ("body_parentid", "body_pos", "body_quat", "body_ipos", "body_iquat", "body_mass", "body_inertia",
           "jnt_type", "jnt_bodyid", "jnt_pos", "jnt_axis", "jnt_range", "jnt_limited", "jnt_stiffness",
           "jnt_margin", "jnt_solref", "jnt_solimp", "qpos0", "qpos_spring",
           "dof_damping", "dof_armature", "dof_frictionloss",
           "actuator_trnid", "actuator_gear", "actuator_ctrlrange", "actuator_ctrllimited",
           "actuator_gainprm", "actuator_biasprm",
           "eq_type", "eq_obj1id", "eq_data", "eq_solref", "eq_solimp", "key_qpos", "key_qvel", "key_ctrl")
_OPTIONS = ("timestep", "gravity", "integrator", "cone", "impratio", "disableflags")
_GEOM_FIELDS = ("geom_type", "geom_size", "geom_pos", "geom_quat", "geom_friction", "geom_solref",
                "geom_solimp", "geom_margin", "geom_priority", "geom_condim", "geom_bodyid")


def test_the_engines_build_at_default_params_is_the_file(plain):
    """build_model(Params()) has the file's body frames, masses and inertias, joints,
    actuators, latch, keyframes and options, to the bit: the engines write the numbers of
    Params into the file and move nothing."""
    m, _ = plain
    for physics_only in (False, True):
        e = build_model(P, physics_only=physics_only)
        for field in _FIELDS:
            np.testing.assert_array_equal(getattr(e, field), getattr(m, field), err_msg=field)
        for field in _OPTIONS:
            np.testing.assert_array_equal(getattr(e.opt, field), getattr(m.opt, field), err_msg=field)
        for name in ("foot", "terrain"):
            for field in _GEOM_FIELDS:
                np.testing.assert_array_equal(getattr(e, field)[e.geom(name).id], getattr(m, field)[m.geom(name).id],
                                              err_msg=f"{name} {field}")


def test_the_gait_keyframe_is_the_nominal_gait_entering_flight_phase_1(plain):
    """The keyframe "gait" is the reference's nominal fixed point (Delta s = 0.05 m) at its
    standard position, foot on the origin, after the rigid take-off impact (2.5) with the
    leg's stop: l' = 0, the rotor at rest in space.  The file holds 12 significant digits;
    the fixed point itself is solved to about 1e-10."""
    m, _ = plain
    _, fp = nominal_fixed_point("reference")
    theta, ldot, thetadot = fp.x
    q, qd = lg.stance_q(P, 0.0, 0.0, P.L_to, theta, ldot, thetadot)
    qd_plus, _ = lg.impact(P, q, qd, lg.LEG_JACOBIAN)
    k = m.key("gait").id
    expected_qpos = [q[0], q[1], q[3], 0.0, q[2] - P.L_to]
    expected_qvel = [qd_plus[0], qd_plus[1], qd_plus[3], -qd_plus[3], qd_plus[2]]
    np.testing.assert_allclose(m.key_qpos[k], expected_qpos, rtol=0, atol=2e-10)
    np.testing.assert_allclose(m.key_qvel[k], expected_qvel, rtol=0, atol=2e-10)
    assert m.key_qvel[k][4] == 0.0 and m.key_time[k] == 0.0


def test_the_stand_keyframe_rests_on_its_foot_with_the_cg_over_it(plain):
    """The keyframe "stand": at rest, the foot tip on the origin, l = L_to, and the whole
    CG over the foot (the angle atan((m_b L_to + m_l h) / (m_b d))); stepped by plain MuJoCo
    for 0.5 s it stands (an inverted pendulum balanced to the file's 12 digits: theta to
    5e-12, the foot and the CG to 0.65 m times that)."""
    m, d = plain
    k = m.key("stand").id
    qpos = m.key_qpos[k]
    q = np.array([qpos[0], qpos[1], qpos[4] + P.L_to, qpos[2]])
    assert np.all(m.key_qvel[k] == 0.0)
    np.testing.assert_allclose(lg.foot_position(P, q), [0.0, 0.0], rtol=0, atol=4e-12)
    assert lg.system_cg(P, q)[0] == pytest.approx(0.0, abs=4e-12)
    assert qpos[2] == pytest.approx(math.atan2(P.m_b * P.L_to + P.m_l * P.h, P.m_b * P.d), abs=1e-11)
    mujoco.mj_resetDataKeyframe(m, d, k)
    start = d.qpos.copy()
    mujoco.mj_step(m, d, nstep=round(0.5 / m.opt.timestep))
    assert np.max(np.abs(d.qpos[:3] - start[:3])) < 1e-4, d.qpos - start
    assert d.ncon >= 1 and all(m.geom(int(c.geom[i])).name in ("terrain", "foot") for c in d.contact[:d.ncon]
                               for i in (0, 1))


def test_the_gait_keyframe_flies_as_the_engines_flight_phase_1(plain):
    """Stepped by plain MuJoCo from "gait" over the nominal flight phase 1 (213 steps of
    0.5 ms), the hopper follows the contact engine's own phase 1 from the same state (its
    model, with the switches its stride makes for phase 1, `World.hold_at_stop`: the latch
    engaged at the stop, the stop on, the contact on): every body's position, the whole
    hopper's centre of mass and momentum, and the velocities are the engine's to the bit
    (the 1e-9 asked of it is met with nothing to spare).  Its M(q) and bias forces at the
    keyframe are the engine's too."""
    m, d = plain
    k = m.key("gait").id
    _, fp = nominal_fixed_point("reference")
    T1 = make_engine("reference").stride(State.from_vector(fp.x), Inputs(0.05)).phase_times["flight1"]
    n = int(T1 / m.opt.timestep)
    assert n == 213
    mujoco.mj_resetDataKeyframe(m, d, k)
    e = MuJoCoContactEngine()
    em, ed = e.model, e.data
    mujoco.mj_resetData(em, ed)
    ed.qpos[:], ed.qvel[:] = m.key_qpos[k], m.key_qvel[k]
    e.dev.world.hold_at_stop()
    mujoco.mj_forward(m, d)
    mujoco.mj_forward(em, ed)
    M_file, M_engine = np.zeros((m.nv, m.nv)), np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M_file)
    mujoco.mj_fullM(em, ed, M_engine)
    np.testing.assert_array_equal(M_file, M_engine)
    np.testing.assert_array_equal(d.qfrc_bias, ed.qfrc_bias)
    assert d.nefc == ed.nefc == 2      # the latch's row and the stop's
    for _ in range(n):
        mujoco.mj_step(m, d)
        mujoco.mj_step(em, ed)
        assert d.ncon == 0 and ed.eq_active[0] == 1
        for b in ("torso", "rotor", "leg"):
            np.testing.assert_array_equal(d.body(b).xpos, ed.body(b).xpos)
        mujoco.mj_subtreeVel(m, d)
        mujoco.mj_subtreeVel(em, ed)
        for field in ("subtree_com", "subtree_linvel", "subtree_angmom"):
            np.testing.assert_array_equal(getattr(d, field)[1], getattr(ed, field)[1])
        np.testing.assert_array_equal(d.qvel, ed.qvel)


def _frames_hopper(m, d, camera) -> float:
    """The largest |normalised image coordinate| of the hopper's visual geoms (their
    bounding spheres' extreme points) in `camera` (a fixed camera's id, or -1 for the
    viewer's default free camera) at a 4:3 image: within 1 it is all in the picture."""
    opt, pert, scn = mujoco.MjvOption(), mujoco.MjvPerturb(), mujoco.MjvScene(m, maxgeom=200)
    cam = mujoco.MjvCamera()
    if camera < 0:
        mujoco.mjv_defaultFreeCamera(m, cam)
    else:
        cam.type, cam.fixedcamid = mujoco.mjtCamera.mjCAMERA_FIXED, camera
    mujoco.mjv_updateScene(m, d, opt, pert, cam, mujoco.mjtCatBit.mjCAT_ALL, scn)
    gl = scn.camera[0]
    forward, up = np.array(gl.forward), np.array(gl.up)
    right = np.cross(forward, up)
    half_h = (gl.frustum_top - gl.frustum_bottom) / 2 / gl.frustum_near
    worst = 0.0
    for g in range(m.ngeom):
        if m.geom_bodyid[g] == 0 or m.geom_group[g] not in (0, 1):
            continue
        for s in (-1.0, 1.0):
            for axis in (right, up, forward):
                p = d.geom_xpos[g] + s * m.geom_rbound[g] * axis - np.array(gl.pos)
                depth = p @ forward
                worst = max(worst, abs(p @ up) / depth / half_h, abs(p @ right) / depth / (half_h * 4 / 3))
    return worst


def test_the_cameras_frame_the_whole_hopper_over_its_hop(plain):
    """From "gait" to the landing (the foot back on the ground), the track camera and the
    viewer's default camera (the file's statistic) show the whole hopper in a 4:3 image
    (measured: at most 0.55 and 0.86 of the way from the centre to the edge)."""
    m, d = plain
    mujoco.mj_resetDataKeyframe(m, d, m.key("gait").id)
    mujoco.mj_forward(m, d)
    worst = {"track": 0.0, "free": 0.0}
    tip = m.site("foot_tip").id
    steps = 0
    while True:
        for name, cam in (("track", m.camera("track").id), ("free", -1)):
            worst[name] = max(worst[name], _frames_hopper(m, d, cam))
        mujoco.mj_step(m, d, nstep=10)
        steps += 10
        if d.site_xpos[tip][2] < 1e-3 and steps > 100:
            break
    assert steps * m.opt.timestep > 0.4                  # the whole flight
    assert worst["track"] < 0.6 and worst["free"] < 0.9, worst


def test_a_file_without_the_hoppers_elements_gets_one_line_naming_them(tmp_path):
    """An MJCF file without the hopper's named bodies, joints, geoms, latch, actuators or
    camera is refused in one line that names every missing element."""
    text = (model_path().parent / "slom.xml").read_text()
    robot = text.replace('name="pitch"', 'name="tilt"').replace('name="wheel_motor"', 'name="wheel"')
    (tmp_path / "slom.xml").write_text(robot)
    shutil.copy(model_path(), tmp_path / "scene.xml")
    with pytest.raises(ModelError) as err:
        make_engine("mujoco", model_file=tmp_path / "scene.xml")
    message = str(err.value)
    assert "\n" not in message
    assert "joint 'pitch'" in message and "actuator 'wheel_motor'" in message, message
    bare = tmp_path / "bare.xml"
    bare.write_text("<mujoco><worldbody><geom name='floor' type='plane' size='1 1 1'/></worldbody></mujoco>")
    with pytest.raises(ModelError) as err:
        make_engine("mujoco-contact", model_file=bare)
    message = str(err.value)
    assert "\n" not in message
    for what in ("body 'torso'", "joint 'root_x'", "joint 'leg'", "geom 'terrain'", "geom 'foot'",
                 "equality 'latch'", "actuator 'leg_actuator'", "camera 'track'"):
        assert what in message, (what, message)


def test_view_opens_the_bare_file_at_a_keyframe_under_xvfb():
    """python -m slom_mj.view --model steps the file itself (plain MuJoCo) from a keyframe."""
    xvfb = shutil.which("xvfb-run")
    assert xvfb, "setup.sh installs xvfb (Debian's xvfb) for this test"
    r = subprocess.run([xvfb, "-a", "-s", "-screen 0 800x600x24", sys.executable, "-m", "slom_mj.view",
                        "--model", "--keyframe", "stand", "--frames", "20"], capture_output=True, text=True,
                       timeout=300, env=dict(os.environ, MUJOCO_GL="glfw"))
    assert r.returncode == 0, r.stderr
    assert "stepped scene.xml from its keyframe 'stand' for 20 frames" in r.stdout, r.stdout
