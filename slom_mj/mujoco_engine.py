"""The MuJoCo engine: the same stride as the reference engine, simulated by MuJoCo.

The model (models/slom.xml) is rebuilt from `Params` through MjSpec, so every physical
number comes from the one parameters dataclass.  A stride runs the schedule of
`schedule.py`:

* take-off: contacts off (the foot is free at take-off, as in the rigid model), the stop
  (the leg joint's upper limit) on: MuJoCo's limit constraint performs the impact;
* flight phases 1 and 3: the latch (a joint equality) holds l at L_to, then at L_d, and the
  steps run in batches inside MuJoCo; flight phase 2: the leg actuator applies a computed
  force, deadbeat on the next step's leg length (through the inverse inertia from
  mj_solveM), so l follows the quintic, and the wheel motor applies the torque profile
  averaged over each step's window (the exact impulse);
* touchdown located inside the step (the state is rewound to the crossing), the latch
  released, contacts on: MuJoCo's contact constraint performs the landing impact;
* stance until l = L_to, located inside the step: the next standard position.

Integration is MuJoCo's semi-implicit step.  Its stored velocity is read as the half-step
velocity of a leapfrog scheme: every state written is converted (v_stored = v - h/2 a) and
every state read at an event is converted back (v = v_stored + (alpha - 1/2) h a), which
makes the contact-free parts second order in the timestep (SPEC-NOTES).  At an impact the
stored velocity is taken with the post-event smooth acceleration, corrected for MuJoCo
evaluating the first step's velocity terms at the pre-impact velocity (`_start_impact`).
"""
from __future__ import annotations

import math
from importlib import resources
from pathlib import Path

import mujoco
import numpy as np

from . import lagrangian as lg
from .params import Params
from .schedule import flight_times, quintic, rotor_speed_peak, torque_shape_integral
from .stride import OK, Inputs, SimulationError, State, StateError, StrideResult, Trajectory, check_drop, check_stride, failure

DEFAULT_TIMESTEP = 5e-4
_STANCE_T_MAX = 5.0
_FLIGHT_T_MAX = 10.0
TAKEOFF_IMPACT_STEPS = 2   # steps with the stop active before the leg actuator holds it
LANDING_IMPACT_STEPS = 3   # the landing energy is read this many steps after touchdown
STANCE_CHUNK = 16          # stance steps per call between event checks


_WARNINGS = [(n, int(v)) for n, v in mujoco.mjtWarning.__members__.items() if n != "mjNWARNING"]


class ModelError(ValueError):
    """The model file is missing or malformed, or the parameters make it invalid."""


class MuJoCoWarningError(SimulationError):
    """MuJoCo raised a warning (or produced a non-finite state) during a stride."""


def model_path() -> Path:
    try:
        p = Path(str(resources.files("slom_mj.models") / "slom.xml"))
        if p.exists():
            return p
    except ModuleNotFoundError:
        pass
    return Path(__file__).resolve().parent.parent / "models" / "slom.xml"


def build_spec(params: Params, path: Path | str | None = None,
               timestep: float = DEFAULT_TIMESTEP) -> mujoco.MjSpec:
    """Load models/slom.xml and write every physical number from `params` into it."""
    path = Path(path) if path is not None else model_path()
    if not path.is_file():
        raise ModelError(f"model file {str(path)!r} does not exist")
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except Exception as exc:  # mujoco raises ValueError with the parser's message
        raise ModelError(f"model file {str(path)!r} is malformed: {exc}") from None
    p = params
    need = [("body", spec.body, ("torso", "rotor", "leg")),
            ("joint", spec.joint, ("root_x", "root_z", "pitch", "rotor", "leg")),
            ("geom", spec.geom, ("terrain", "foot")), ("equality", spec.equality, ("latch",)),
            ("actuator", spec.actuator, ("leg_actuator", "wheel_motor")),
            ("camera", spec.camera, ("track",))]
    for kind, finder, names in need:
        for n in names:
            if finder(n) is None:
                raise ModelError(f"model file {str(path)!r} has no {kind} named {n!r}")
    if not (timestep > 0 and math.isfinite(timestep)):
        raise ModelError(f"timestep={timestep!r} s: must be a positive number")
    spec.option.timestep = timestep
    # Near-rigid, inelastic contact and stop (SPEC-NOTES): time constant two timesteps.
    for name in ("terrain", "foot"):
        spec.geom(name).solref = [2.0 * timestep, 1.0]
    spec.joint("leg").solref_limit = [2.0 * timestep, 1.0]
    spec.equality("latch").solref = [2.0 * timestep, 1.0]
    spec.option.gravity = [0.0, 0.0, -p.g]
    torso, rotor, leg = spec.body("torso"), spec.body("rotor"), spec.body("leg")
    torso.pos = [0.0, 0.0, 0.0]  # the root slides are the body CG coordinates
    torso.mass = p.m_b - p.m_r
    torso.inertia = [p.I_b, p.I_b, p.I_b]
    torso.ipos = [0, 0, 0]
    rotor.mass = p.m_r
    rotor.inertia = [p.I_r, p.I_r, p.I_r]
    leg.pos = [-p.L_to, 0.0, -p.d]
    leg.mass = p.m_l
    leg.inertia = [p.I_l, p.I_l, p.I_l]
    leg.ipos = [p.h, 0.0, 0.0]
    j = spec.joint("leg")
    j.stiffness[0] = p.K_s
    j.springref = p.delta
    j.range = [-(p.ds_max + 0.1), 0.0]
    for name in ("housing",):
        g = spec.geom(name)
        if g is not None:
            g.size = [(p.L_UB + p.L_LB) / 2, 0.012, 0.03]
            g.pos = [(p.L_UB - p.L_LB) / 2, 0.035, -p.d]
    g = spec.geom("offset_link")
    if g is not None:
        g.fromto = [0, 0, 0, 0, 0, -max(p.d, 1e-3)]  # visual only; d = 0 is admissible
    g = spec.geom("leg_rod")
    if g is not None:
        g.fromto = [0, 0, 0, p.L_L, 0, 0]
    g = spec.geom("spring_coil")
    if g is not None:
        g.fromto = [p.L_L, 0, 0, p.L_to, 0, 0]
    spec.actuator("wheel_motor").ctrlrange = [-p.tau_max, p.tau_max]
    return spec


def build_model(params: Params, path=None, timestep: float = DEFAULT_TIMESTEP) -> mujoco.MjModel:
    spec = build_spec(params, path, timestep)
    try:
        return spec.compile()
    except Exception as exc:
        raise ModelError(f"the parameters make the model invalid: {exc}") from None


class MuJoCoEngine:
    """MuJoCo engine behind the stride seam.  `input_band`: the default central-difference
    band for the inputs (Delta s, tau): wider than the thesis's 2e-5 m, since where
    touchdown falls inside a step gives the map a jitter of about 1e-5 rad/s."""

    name = "mujoco"
    input_band = (1e-3, 1e-2)
    # the Taylor model's second and third differences need a band this much wider than on
    # the reference engine, for the same reason
    taylor_band_scale = 16.0

    def __init__(self, params: Params | None = None, timestep: float = DEFAULT_TIMESTEP,
                 model_file=None, slip_tol: float = 1e-3, check_warnings: bool = True,
                 natural_takeoff: bool = False):
        self.params = params or Params()
        self.model = build_model(self.params, model_file, timestep)
        self.data = mujoco.MjData(self.model)
        self.h = self.model.opt.timestep
        self.slip_tol = slip_tol
        # natural_takeoff: no stop event; stance ends when the ground stops pushing (Test 5)
        self.natural_takeoff = natural_takeoff
        self.check_warnings = check_warnings
        m = self.model
        self.iq = {n: m.joint(n).qposadr[0] for n in ("root_x", "root_z", "pitch", "rotor", "leg")}
        self.iv = {n: m.joint(n).dofadr[0] for n in ("root_x", "root_z", "pitch", "rotor", "leg")}
        self.a_leg = m.actuator("leg_actuator").id
        self.a_wheel = m.actuator("wheel_motor").id
        self.g_terrain = m.geom("terrain").id
        self.g_foot = m.geom("foot").id
        self.s_foot = m.site("foot_tip").id
        self.r_foot = float(m.geom_size[self.g_foot][0])
        self.terrain_half = float(m.geom_size[self.g_terrain][2])
        self._e_leg = np.zeros((1, m.nv))
        self._e_leg[0, self.iv["leg"]] = 1.0
        self._x2 = np.zeros((1, m.nv))
        self._x = self._x2[0]
        self._rhs2 = np.zeros((2, m.nv))
        self._sol2 = np.zeros((2, m.nv))
        self._flags0 = m.opt.disableflags | mujoco.mjtDisableBit.mjDSBL_AUTORESET
        if [self.iq[n] for n in ("root_x", "root_z", "pitch", "rotor", "leg")] != [0, 1, 2, 3, 4]:
            raise ModelError("the model's joints must be root_x, root_z, pitch, rotor, leg, in this order")
        self.e_latch = m.equality("latch").id
        self._state_spec = mujoco.mjtState.mjSTATE_INTEGRATION
        self._state_buf = np.zeros(mujoco.mj_stateSize(m, self._state_spec))

    # -- coordinates ------------------------------------------------------------------
    def to_mujoco(self, q, qd, w_r: float = 0.0, rotor_angle: float = 0.0):
        L_to = self.params.L_to
        qpos = np.zeros(self.model.nq)
        qvel = np.zeros(self.model.nv)
        iq, iv = self.iq, self.iv
        qpos[iq["root_x"]], qpos[iq["root_z"]], qpos[iq["pitch"]] = q[0], q[1], q[3]
        qpos[iq["leg"]] = q[2] - L_to
        qpos[iq["rotor"]] = rotor_angle
        qvel[iv["root_x"]], qvel[iv["root_z"]], qvel[iv["pitch"]] = qd[0], qd[1], qd[3]
        qvel[iv["leg"]] = qd[2]
        qvel[iv["rotor"]] = w_r - qd[3]
        return qpos, qvel

    def from_mujoco(self, qpos, qvel):
        """(q, q', w_r) in the thesis's coordinates."""
        iq, iv = self.iq, self.iv
        q = np.array([qpos[iq["root_x"]], qpos[iq["root_z"]], qpos[iq["leg"]] + self.params.L_to,
                      qpos[iq["pitch"]]])
        qd = np.array([qvel[iv["root_x"]], qvel[iv["root_z"]], qvel[iv["leg"]], qvel[iv["pitch"]]])
        return q, qd, float(qvel[iv["pitch"]] + qvel[iv["rotor"]])

    def set_ground(self, height: float) -> None:
        """Move the terrain's top face so that the foot tip touches it at `height`."""
        self.model.geom_pos[self.g_terrain][2] = height - self.r_foot - self.terrain_half

    def energy(self, qpos, qvel) -> float:
        """Total mechanical energy in the thesis's terms plus the rotor's spin, J."""
        q, qd, w_r = self.from_mujoco(qpos, qvel)
        return lg.energy(self.params, q, qd) + 0.5 * self.params.I_r * w_r ** 2

    # -- stepping helpers ---------------------------------------------------------------
    def _flags(self, contact: bool, limit: bool) -> None:
        f = self._flags0
        if not contact:
            f |= mujoco.mjtDisableBit.mjDSBL_CONTACT
        if not limit:
            f |= mujoco.mjtDisableBit.mjDSBL_LIMIT
        self.model.opt.disableflags = f

    def _leg_force(self, s_target: float) -> float:
        """Leg actuator force that puts the leg coordinate on s_target after the next step."""
        m, d = self.model, self.data
        d.ctrl[self.a_leg] = 0.0
        mujoco.mj_forward(m, d)
        mujoco.mj_solveM(m, d, self._x2, self._e_leg)
        i = self.iv["leg"]
        h = self.h
        return (((s_target - d.qpos[self.iq["leg"]]) / h - d.qvel[i]) / h - d.qacc[i]) / self._x[i]

    def _tracked_step(self, s_target: float) -> None:
        """One step with the deadbeat leg force, computed between mj_step1 and mj_step2 so
        that the dynamics are evaluated once (the same force as `_leg_force`; flight phase 2
        has no active constraint, so the acceleration is M^-1 times the smooth forces)."""
        m, d = self.model, self.data
        mujoco.mj_step1(m, d)
        f = d.qfrc_passive - d.qfrc_bias + d.qfrc_applied
        f[self.iv["rotor"]] += m.actuator_gear[self.a_wheel][0] * d.ctrl[self.a_wheel]
        self._rhs2[0] = f
        self._rhs2[1] = self._e_leg[0]
        mujoco.mj_solveM(m, d, self._sol2, self._rhs2)
        i = self.iv["leg"]
        h = self.h
        a0, x = self._sol2[0, i], self._sol2[1, i]
        d.ctrl[self.a_leg] = (((s_target - d.qpos[self.iq["leg"]]) / h - d.qvel[i]) / h - a0) / x
        mujoco.mj_step2(m, d)
        self.steps_taken += 1

    def _held_accel(self) -> np.ndarray:
        """qacc with the leg actuator holding the leg (zero leg acceleration)."""
        m, d = self.model, self.data
        d.ctrl[self.a_leg] = 0.0
        mujoco.mj_forward(m, d)
        mujoco.mj_solveM(m, d, self._x2, self._e_leg)
        i = self.iv["leg"]
        F = -d.qacc[i] / self._x[i]
        return d.qacc + F * self._x

    def _start_impact(self, qpos, v_pre, t, contact, limit, steps, zero_leg) -> None:
        """Write the pre-impact state (q, v-) at time t for an impact that MuJoCo's
        constraint (the stop, or the contact) will perform in the next steps.

        The stored half-step velocity is v- - h/2 a+, with a+ the smooth acceleration of the
        dynamics after the event (no contact, no stop, latch released) at the post-impact
        velocity: the constraint then projects it as the rigid impact would.  The post-impact
        velocity is estimated by a first pass over the impact steps."""
        m, d = self.model, self.data
        v_est = np.array(v_pre, dtype=float)
        if zero_leg:
            v_est[self.iv["leg"]] = 0.0
        h = self.h
        self._latch(None)
        for first in (True, False):
            self._flags(contact=False, limit=False)
            d.ctrl[:] = 0.0
            d.qpos[:], d.qvel[:] = qpos, v_est
            mujoco.mj_forward(m, d)
            a_plus = d.qacc.copy()
            v_s = np.asarray(v_pre) - 0.5 * h * a_plus
            # MuJoCo's first step evaluates the velocity-dependent forces at the stored,
            # pre-impact velocity; correct for their difference from the post-impact ones.
            d.qvel[:] = v_s
            mujoco.mj_forward(m, d)
            v_s = v_s - h * (d.qacc - a_plus)
            d.qpos[:], d.qvel[:] = qpos, v_s
            d.time = t
            self._flags(contact=contact, limit=limit)
            if first:
                for _ in range(steps):
                    mujoco.mj_step(m, d)
                v_est = d.qvel + 0.5 * self.h * d.qacc
                if zero_leg:
                    v_est[self.iv["leg"]] = 0.0
        self._check()

    def _latch(self, s_target: float | None) -> None:
        """Engage the latch (joint equality) at leg coordinate s_target, or release it."""
        d = self.data
        if s_target is None:
            d.eq_active[self.e_latch] = 0
        else:
            self.model.eq_data[self.e_latch][0] = s_target
            d.eq_active[self.e_latch] = 1
            d.ctrl[self.a_leg] = 0.0

    def _save(self) -> None:
        mujoco.mj_getState(self.model, self.data, self._state_buf, self._state_spec)

    def _restore(self) -> None:
        mujoco.mj_setState(self.model, self.data, self._state_buf, self._state_spec)
        self.steps_taken -= STANCE_CHUNK  # the chunk is redone step by step

    def _predict_touchdown(self, H: float) -> float:
        """Time from now until the foot reaches height H with the leg latched: the system
        CG is ballistic and the rigid hopper turns at constant rate (flight is passive)."""
        p, d = self.params, self.data
        a = self._held_accel()
        q, qd, _ = self.from_mujoco(d.qpos, d.qvel + 0.5 * self.h * a)
        xc, yc = lg.system_cg(p, q)
        vyc = (lg.mass_matrix(p, q) @ qd)[1] / p.M
        fx, fz = lg.foot_position(p, q)
        rx, rz = fx - xc, fz - yc
        w = qd[3]

        def z(t):
            c, s = np.cos(w * t), np.sin(w * t)
            return yc + vyc * t - 0.5 * p.g * t * t + s * rx + c * rz - H

        if z(0.0) <= 0:
            return 0.0
        ts = np.linspace(0.0, _FLIGHT_T_MAX, 2001)
        zs = z(ts)
        below = np.flatnonzero(zs <= 0)
        if below.size == 0:
            return math.inf
        from scipy.optimize import brentq
        k = below[0]
        return brentq(z, ts[k - 1], ts[k], xtol=1e-12)

    def _write_true_state(self, qpos, qvel_true, t: float, accel) -> None:
        d = self.data
        d.qpos[:] = qpos
        d.qvel[:] = qvel_true - 0.5 * self.h * np.asarray(accel)
        d.time = t

    def _check(self) -> None:
        d = self.data
        if not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))):
            raise MuJoCoWarningError(f"MuJoCo produced a non-finite state at t={d.time:.4f} s")
        if self.check_warnings:
            for name, w in _WARNINGS:
                if d.warning[w].number > 0:
                    raise MuJoCoWarningError(
                        f"MuJoCo warning {name} at t={d.time:.4f} s (info {d.warning[w].lastinfo})")

    def _foot(self, qpos=None) -> tuple[float, float]:
        """Foot tip (x, z) from the current qpos, by the kinematics (A.53)."""
        qp = self.data.qpos if qpos is None else qpos
        x, z, th, _, sl = qp.tolist()
        l = sl + self.params.L_to
        s, c = math.sin(th), math.cos(th)
        d = self.params.d
        return (x - l * c + d * s, z - l * s - d * c)

    def _contact_force(self) -> np.ndarray:
        """The foot contact's force in its frame (normal, tangential, tangential); zeros
        without contact."""
        f6 = np.zeros(6)
        if self.data.ncon:
            mujoco.mj_contactForce(self.model, self.data, 0, f6)
        return f6[:3]

    def _normal_force(self) -> float:
        return float(self._contact_force()[0])

    def _friction_ratio(self) -> float:
        """|tangential| / normal force of the foot contact (0 without contact)."""
        f = self._contact_force()
        return math.hypot(f[1], f[2]) / f[0] if f[0] > 1e-9 else 0.0

    def _foot_z(self) -> float:
        return self._foot()[1]

    def _foot_x(self) -> float:
        return self._foot()[0]

    # -- the stride -------------------------------------------------------------------
    def stride(self, state: State, inputs: Inputs, landing_height: float = 0.0,
               trajectory: bool = False) -> StrideResult:
        p = self.params
        check_stride(p, inputs, landing_height)
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        q, qd = lg.stance_q(p, state.x_foot, state.y_ground, p.L_to, state.theta, state.ldot,
                            state.thetadot)
        qpos, qvel = self.to_mujoco(q, qd, state.w_r)
        self.set_ground(state.y_ground)
        d.qpos[:], d.qvel[:] = qpos, qvel
        if self._foot_z() < state.y_ground - 1e-9:
            raise StateError(f"foot at z={self._foot_z():.6g} m is below the ground {state.y_ground} m")
        run = _Run(self, trajectory)
        run.energies["takeoff_before"] = self.energy(qpos, qvel)
        # Take-off impact: contacts off (the foot is free), the stop on.
        self._start_impact(qpos, qvel, 0.0, contact=False, limit=True, steps=TAKEOFF_IMPACT_STEPS,
                           zero_leg=True)
        d.ctrl[:] = 0.0
        for _ in range(TAKEOFF_IMPACT_STEPS):
            run.step("takeoff")
        # The leg actuator takes over at the stop: a deadbeat step puts the leg back on L_to
        # exactly (it absorbs what the soft stop left); after a second the flight is smooth.
        self._flags(contact=True, limit=False)
        for _ in range(2):  # the second step leaves the stored leg velocity at zero
            d.ctrl[self.a_leg] = self._leg_force(0.0)
            run.step("takeoff")
        a = self._held_accel()
        qt, qdt, _ = self.from_mujoco(d.qpos, d.qvel + 0.5 * self.h * a)
        # vy_b just after the impact: the flight is ballistic, extrapolate back to t = 0.
        vy_b0 = qdt[1] + p.g * d.time
        if vy_b0 <= 0:
            return run.fail("no_flight", f"vy_b+={vy_b0:.4g} m/s")
        ft = flight_times(p, vy_b0)
        ds, tau = inputs.ds, inputs.tau
        t2, t3 = ft.T1, ft.T1 + ft.T2
        run.times.update(flight1=ft.T1, flight2=ft.T2)

        h = self.h
        prof = p.torque_profile

        def torque(t):
            """Torque averaged over [t - h/2, t + h/2] (exact impulse per step)."""
            if tau == 0.0:
                return 0.0
            a = torque_shape_integral(prof, (t - 0.5 * h - t2) / ft.T2)
            b = torque_shape_integral(prof, (t + 0.5 * h - t2) / ft.T2)
            return tau * (b - a) * ft.T2 / h

        # Flight phase 1: latched at the stop, stepped in one batch.
        self._latch(0.0)
        # (up to the first step whose torque window [t - h/2, t + h/2] reaches t2)
        n1 = max(0, math.ceil((t2 - 0.5 * h - d.time) / h - 1e-9))
        run.steps(n1, "flight1")
        if self._foot_z() < state.y_ground - 1e-6:
            return run.fail("foot_hit_ground", "flight phase 1")
        if not 0 < d.qpos[self.iq["pitch"]] < math.pi:
            return run.fail("fell", "tumbled in flight phase 1")
        # phase 1 is passive: its energy is the energy just after the take-off impact
        a = self._held_accel()
        run.energies["takeoff_after"] = self.energy(d.qpos, d.qvel + 0.5 * h * a)
        self._latch(None)
        # Flight phase 2: the quintic, by the deadbeat leg force; the wheel torque.  The
        # grid of step times, the leg targets and the step-averaged torques are computed at
        # once; the loop only steps.
        n2 = max(0, math.ceil((t3 - d.time) / h - 1e-12))
        times = d.time + h * np.arange(n2)
        targets = quintic(p.L_to, ds, ft.T2, times + h - t2)[0] - p.L_to
        if tau != 0.0:
            I = np.vectorize(lambda s: torque_shape_integral(prof, s))
            torques = tau * (I((times + 0.5 * h - t2) / ft.T2) - I((times - 0.5 * h - t2) / ft.T2)) * ft.T2 / h
        else:
            torques = np.zeros(n2)
        y_floor = state.y_ground - 1e-6
        for k in range(n2):
            d.ctrl[self.a_wheel] = torques[k]
            if run.rec is None:
                self._tracked_step(targets[k])
            else:
                d.ctrl[self.a_leg] = self._leg_force(targets[k])
                run.step("flight2")
            if k % 8 == 7 or k == n2 - 1:
                if self._foot_z() < y_floor:
                    return run.fail("foot_hit_ground", "flight phase 2")
                if not 0 < d.qpos[2] < math.pi:
                    return run.fail("fell", "tumbled in flight phase 2")
        # peak rotor speed over phase 2, from I_r w_r' = -tau (4.2), as on the reference engine
        w_peak = rotor_speed_peak(p, state.w_r, tau, ft.T2)
        d.ctrl[self.a_wheel] = 0.0
        self._check()
        run.w_r_peak = w_peak
        foot_h = self._foot_z() - landing_height
        run.foot_height_end_phase2 = foot_h
        if foot_h <= 0:
            return run.fail("step_too_high", f"foot {foot_h:+.4f} m relative to the landing ground")
        self.set_ground(landing_height)
        return self._land_and_stance(run, ds, landing_height, t3)

    def drop(self, q, qd, landing_height: float = 0.0, trajectory: bool = False) -> StrideResult:
        """Flight from (q, q') with the leg latched at l = q[2], then landing and stance."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        check_drop(self.params, q, qd, landing_height)
        qpos, qvel = self.to_mujoco(q, qd)
        self.set_ground(landing_height)
        self._flags(contact=True, limit=False)
        d.qpos[:], d.qvel[:] = qpos, qvel
        self._latch(q[2] - self.params.L_to)
        a0 = self._held_accel()
        self._write_true_state(qpos, qvel, 0.0, a0)
        run = _Run(self, trajectory)
        return self._land_and_stance(run, self.params.L_to - q[2], landing_height, 0.0)

    def _land_and_stance(self, run: "_Run", ds: float, H: float, t3: float) -> StrideResult:
        p, d, h = self.params, self.data, self.h
        s_latch = -ds
        # Flight phase 3: latched; stepped in one batch up to a few steps before the
        # predicted touchdown, then step by step until the foot crosses the landing ground.
        self._latch(s_latch)
        t_pred = self._predict_touchdown(H)
        if not math.isfinite(t_pred):
            return run.fail("no_landing")
        run.steps(max(0, int(t_pred / h) - 3), "flight3")
        while True:
            if d.time - t3 > _FLIGHT_T_MAX:
                return run.fail("no_landing")
            z0 = self._foot_z()
            q0 = d.qpos.copy()
            t0 = d.time
            run.step("flight3")
            if not 0 < d.qpos[self.iq["pitch"]] < math.pi:
                return run.fail("fell", "tumbled in flight phase 3")
            z1 = self._foot_z()
            if z1 <= H:
                break
        self._check()
        alpha = (z0 - H) / (z0 - z1)
        v_half, a = d.qvel.copy(), d.qacc.copy()
        q_td = q0 + alpha * (d.qpos - q0)
        v_td = v_half + (alpha - 0.5) * h * a
        run.times["flight3"] = t0 + alpha * h - t3
        run.energies["landing_before"] = self.energy(q_td, v_td)
        run.extra["landing_state"] = self.from_mujoco(q_td, v_td)[:2]
        # Rewind to the touchdown instant.  The stored (half-step) velocity is taken with the
        # acceleration of the dynamics after the event (latch released, no contact yet): the
        # contact constraint then projects it exactly as the rigid impact would.
        run.trim_last()
        self._start_impact(q_td, v_td, t0 + alpha * h, contact=True, limit=False,
                           steps=LANDING_IMPACT_STEPS, zero_leg=False)
        x_td, z_td = self._foot_x(), self._foot_z()
        run.touchdown = (x_td, z_td)
        t_td = d.time
        # Landing impact and stance: latch released, contacts on, the stop off until l = L_to.
        d.ctrl[:] = 0.0
        self._flags(contact=True, limit=False)
        i_leg = self.iq["leg"]
        fr = 0.0
        n = 0
        chunk = STANCE_CHUNK
        f_prev = l_prev = 0.0
        while True:
            if chunk > 1 and n >= LANDING_IMPACT_STEPS and not self.natural_takeoff:
                # a chunk of steps in one call; on any event, go back and step singly
                self._save()
                run.steps(chunk, "stance")
                if (d.qpos[i_leg] < 0.0 and d.time - t_td <= _STANCE_T_MAX
                        and 0 < d.qpos[self.iq["pitch"]] < math.pi
                        and abs(self._foot_x() - x_td) <= self.slip_tol
                        and self._foot_z() - z_td <= 1e-4):
                    n += chunk
                    fr = max(fr, self._friction_ratio())
                    continue
                self._restore()
                run.trim(chunk)
                chunk = 1
            q0 = d.qpos.copy()
            t0 = d.time
            run.step("stance")
            n += 1
            if n == LANDING_IMPACT_STEPS:
                run.energies["landing_after"] = self.energy(d.qpos, d.qvel + 0.5 * h * d.qacc)
            if self.natural_takeoff:
                # the contact force of a step belongs to the positions it started from
                f_n, l_n = self._normal_force(), q0[i_leg] + p.L_to
                if n > LANDING_IMPACT_STEPS and f_n <= 0.0:
                    w = f_prev / (f_prev - f_n)
                    run.extra["stance_end"] = np.array([l_prev + w * (l_n - l_prev), q0[self.iq["pitch"]]])
                    return run.fail("foot_lifted", "natural take-off")
                f_prev, l_prev = f_n, l_n
            elif d.qpos[i_leg] >= 0.0 and n > 1:
                break
            if d.time - t_td > _STANCE_T_MAX:
                return run.fail("stance_timeout", touchdown=run.touchdown)
            if not 0 < d.qpos[self.iq["pitch"]] < math.pi:
                return run.fail("fell")
            if abs(self._foot_x() - x_td) > self.slip_tol:
                return run.fail("slipped", f"foot moved {self._foot_x() - x_td:+.4g} m")
            if self._foot_z() - z_td > 1e-4:
                return run.fail("foot_lifted", f"foot {self._foot_z() - z_td:.3g} m above the ground")
            fr = max(fr, self._friction_ratio())
        alpha = (0.0 - q0[i_leg]) / (d.qpos[i_leg] - q0[i_leg])
        q_end = q0 + alpha * (d.qpos - q0)
        v_end = d.qvel + (alpha - 0.5) * h * d.qacc
        run.times["stance"] = t0 + alpha * h - t_td
        run.friction_ratio = fr
        q, qd, w_r = self.from_mujoco(q_end, v_end)
        run.extra["foot_slip"] = self._foot_x() - x_td
        nxt = State(theta=float(q[3]), ldot=float(qd[2]), thetadot=float(qd[3]), w_r=w_r,
                    x_foot=float(x_td), y_ground=float(H))
        return run.done(nxt, t0 + alpha * h)


class _Run:
    """Book-keeping of one stride on the MuJoCo engine."""

    def __init__(self, engine: MuJoCoEngine, trajectory: bool):
        self.e = engine
        self.times: dict = {}
        self.energies: dict = {}
        self.touchdown = (float("nan"), float("nan"))
        self.w_r_peak = 0.0
        self.friction_ratio = float("nan")
        self.foot_height_end_phase2 = float("nan")
        self.rec = [] if trajectory else None
        self.extra: dict = {}
        engine.steps_taken = 0

    def step(self, label: str) -> None:
        e = self.e
        mujoco.mj_step(e.model, e.data)
        e.steps_taken += 1
        if self.rec is not None:
            d = e.data
            self.rec.append((d.time, d.qpos.copy(), d.qvel + 0.5 * e.h * d.qacc, label))

    def steps(self, n: int, label: str) -> None:
        e = self.e
        if n <= 0:
            return
        if self.rec is None:
            mujoco.mj_step(e.model, e.data, nstep=n)
            e.steps_taken += n
        else:
            for _ in range(n):
                self.step(label)

    def trim_last(self) -> None:
        self.trim(1)

    def trim(self, n: int) -> None:
        if self.rec:
            del self.rec[-n:]

    def trajectory(self):
        if not self.rec:
            return None
        qs = [self.e.from_mujoco(qp, qv) for _, qp, qv, _ in self.rec]
        return Trajectory(np.array([r[0] for r in self.rec]), np.array([a for a, _, _ in qs]),
                          np.array([b for _, b, _ in qs]), np.array([r[3] for r in self.rec]),
                          np.array([c for _, _, c in qs]))

    def _common(self):
        return dict(phase_times=self.times, energies=self.energies, touchdown=self.touchdown,
                    w_r_peak=self.w_r_peak, friction_ratio=self.friction_ratio,
                    foot_height_end_phase2=self.foot_height_end_phase2)

    def fail(self, status: str, detail: str = "", touchdown=None) -> StrideResult:
        self.e._check()
        out = failure(status, self.e.data.time, detail, **self._common())
        out.trajectory = self.trajectory()
        out.extra.update(self.extra)
        return out

    def done(self, state: State, t_end: float) -> StrideResult:
        self.e._check()
        out = StrideResult(status=OK, state=state, t_end=t_end, **self._common())
        out.trajectory = self.trajectory()
        out.extra.update(self.extra)
        return out
