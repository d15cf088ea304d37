"""The MuJoCo engine: the same stride as the reference engine, simulated by MuJoCo.

A stride runs the schedule of `schedule.py`.  In the default, pinned mode:

* take-off: the rigid impact of the stop (l' -> 0), from MuJoCo's own mass matrix;
* flight phases 1-3: contacts, the stop and the latch off; the leg actuator applies a
  computed force, deadbeat on the next step's leg length, so l is held at the stop, follows
  the quintic, then is held at L_to - Delta s, exactly at every step; the wheel motor
  applies the torque profile averaged over each step's window (the exact impulse); the
  touchdown falls on a step boundary (`flight.py`);
* landing and stance: the rigid landing impact from MuJoCo's M and foot Jacobian, then the
  stance on the pinned-foot model (`pinned.py`, models/stance.xml);

the whole of it from the take-off state in `rigid_stride.py` (one C call where the native
library is built).

In the contact mode (stance="contact", the engine "mujoco-contact"), MuJoCo's constraint
solver performs the take-off at the stop (the leg joint's limit), the latch (a joint
equality) holds the leg in phases 1 and 3, and the landing, the stance and any slip run on
MuJoCo's foot contact with the terrain geom (`landing.py`); the whole of it from the take-off
state in `contact_stride.py` (one C call where the native library is built).

`devices.py` holds what the engine works MuJoCo with between steps (`world.py`, `stepper.py`,
`impacts.py`, `sensors.py`), `model.py` the model, `coordinates.py` its coordinates, `log.py` the
book-keeping of a stride.
"""
from __future__ import annotations

import contextlib
import decimal
import math
import os
import threading

import mujoco
import numpy as np

from .. import lagrangian as lg
from ..errors import InputError, check_flag, is_number
from ..params import Params, check_params
from ..stride import Inputs, State, StateError, StrideResult, check_drop, check_stride
from . import native
from .devices import Devices
from . import contact_stride, rigid_stride
from .landing import land_and_stance
from .log import StrideLog
from .pinned import PinnedStance

STANCES = ("pinned", "contact")   # the stance on the pinned-foot model, or on MuJoCo's contact
from .coordinates import Coordinates
from .model import CONTACT_TIMECONST, DEFAULT_TIMESTEP, build_model


class MuJoCoEngine:
    """MuJoCo engine behind the stride seam, in one of two modes.

    stance="pinned" (the engine "mujoco"): MuJoCo integrates the rigid-body dynamics
    (flight with the leg tracked, the stance on the pinned-foot model) and the engine
    applies the rigid impact law and the no-slip pin, from MuJoCo's own M and J; second
    order in the timestep, within about 1e-8 of the reference's stride at 0.5 ms.

    stance="contact" (the engine "mujoco-contact", `MuJoCoContactEngine`): MuJoCo's
    constraint solver performs the take-off at the stop (the leg joint's limit), the
    landing, the stance on the ground or step geom, the latch (a joint equality) and any
    slip, with Params.mu as the foot's friction; first order in the timestep, as MuJoCo's
    soft contact is (its friction rows act on the velocity alone, with no position term: the
    foot creeps 0.03-0.25 mm a stance even well inside the cone, and a sliding foot leaves
    the ground in micro-hops, which the stance reports and does not take for a lift).

    `input_band`: the default central-difference band for the inputs (Delta s, tau);
    `taylor_band_scale`: how much wider than the reference's the Taylor model's band is;
    `min_band`: the narrowest band the map's smoothness supports; `fixed_point_tol`: the
    residual a fixed-point solve can reach on this map.  The pinned mode's stride is within
    about 1e-8 of the reference's and its map is smooth: the thesis's band of 2e-5 m, and
    the reference's Taylor band.  The contact mode's map is smooth to about 1e-8 (its
    touchdown and take-off are located inside a step), but its first-order error varies
    with the state: a 50 times wider band for Delta s, 16 times for the Taylor model, and
    fixed points solved to 1e-9 (reached: about 2e-13 at Delta s = 0.05-0.15 m)."""

    name = "mujoco"
    BANDS = {"pinned": dict(input_band=(2e-5, 1e-2), taylor_band_scale=1.0, min_band=(1e-7, 1e-6),
                            fixed_point_tol=1e-11),
             "contact": dict(input_band=(1e-3, 1e-2), taylor_band_scale=16.0, min_band=(1e-6, 1e-4),
                             fixed_point_tol=1e-9)}
    input_band = BANDS["pinned"]["input_band"]
    taylor_band_scale = BANDS["pinned"]["taylor_band_scale"]
    min_band = BANDS["pinned"]["min_band"]
    fixed_point_tol = BANDS["pinned"]["fixed_point_tol"]

    def __init__(self, params: Params | None = None, timestep: float = DEFAULT_TIMESTEP,
                 model_file=None, check_warnings: bool = True, natural_takeoff: bool = False,
                 stance: str = "pinned", timeconst: float = CONTACT_TIMECONST, stance_timestep=None):
        self._setup(params, timestep, model_file, check_warnings, natural_takeoff, stance, timeconst,
                    stance_timestep)

    def __reduce__(self):
        """A copy or a pickle is the same engine built anew (its model, MuJoCo data, stance
        model and native stepping context its own), with this engine's `model.opt` (an option
        set on the model, such as its integrator, is kept): `copy.deepcopy`, `pickle` and the
        process pools and vector environments that pickle an engine get one that simulates
        the same strides.  The model is built anew rather than copied, since a stride leaves
        its terrain and contacts where it ended."""
        return (_restore, (type(self), self._init_args, _options(self.model.opt)))

    def _setup(self, params, timestep, model_file, check_warnings, natural_takeoff, stance, timeconst,
               stance_timestep=None):
        check_params(params)
        check_flag(check_warnings, "MuJoCoEngine check_warnings")
        check_flag(natural_takeoff, "MuJoCoEngine natural_takeoff")
        if model_file is not None and not isinstance(model_file, (str, os.PathLike)):
            raise InputError(f"MuJoCoEngine model_file={model_file!r}: must be the path of an MJCF file")
        self._init_args = dict(params=params, timestep=timestep, model_file=model_file, check_warnings=check_warnings,
                               natural_takeoff=natural_takeoff, stance=stance, timeconst=timeconst,
                               stance_timestep=stance_timestep)
        self._busy = threading.Lock()      # one stride at a time: the engine's MjData is one
        self.params = params or Params()
        if stance not in STANCES:
            raise InputError(f"MuJoCoEngine stance={stance!r}: choose one of {', '.join(STANCES)}")
        self.stance = stance
        self.name = "mujoco" if stance == "pinned" else "mujoco-contact"
        for name, value in self.BANDS[stance].items():
            setattr(self, name, value)
        self.model = build_model(self.params, model_file, timestep, timeconst, physics_only=True)
        self.timeconst = float(timeconst)
        self.data = mujoco.MjData(self.model)
        self.coords = Coordinates(self.model, self.params)
        self.dev = Devices(self.model, self.data, self.coords, self.params, check_warnings)
        if stance_timestep is not None:
            if stance == "pinned":
                raise InputError("MuJoCoEngine stance_timestep=...: the rigid engine's stance is its pinned model's; "
                                 "stance_timestep applies to 'mujoco-contact'")
            dt_s = check_stance_timestep(stance_timestep, timestep)
            self.dev.stance_dt = None if dt_s == timestep else dt_s     # one step a step: the timestep itself
        self.dev.stepper.correct_velocity = stance == "pinned"
        self.pinned = PinnedStance(self.params, timestep) if stance == "pinned" else None
        self.rigid = rigid_stride.RigidStride(self.dev, self.pinned) if self.pinned is not None else None
        self.contact = contact_stride.ContactStride(self.dev) if self.pinned is None else None
        # natural_takeoff: no stop event; stance ends when the ground stops pushing (Test 5)
        self.natural_takeoff = natural_takeoff

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name!r} timestep={self.dev.stepper.dt:g} s>"

    # -- coordinates and the world ----------------------------------------------------------
    def to_mujoco(self, q, qd, w_r: float = 0.0, rotor_angle: float = 0.0):
        """(qpos, qvel) of the thesis's (q, q') with the rotor at absolute speed w_r
        (`Coordinates.to_mujoco`)."""
        return self.coords.to_mujoco(q, qd, w_r, rotor_angle)

    def from_mujoco(self, qpos, qvel):
        """(q, q', w_r) in the thesis's coordinates of MuJoCo's (qpos, qvel)."""
        return self.coords.from_mujoco(qpos, qvel)

    def energy(self, qpos, qvel) -> float:
        """The hopper's total mechanical energy (A.19) with the rotor's spin, J."""
        return self.coords.energy(qpos, qvel)

    def set_ground(self, height: float, x: float = 0.0) -> None:
        """Move the terrain's top to `height` (m) under the foot at x (m)."""
        self.dev.world.set_ground(height, x)

    @property
    def steps_taken(self) -> int:
        """MuJoCo steps of the last stride."""
        return self.dev.stepper.steps_taken

    # -- the stride -------------------------------------------------------------------------
    def stride(self, state: State, inputs: Inputs, landing_height: float = 0.0,
               trajectory: bool = False) -> StrideResult:
        """One stride: the seam's contract, `slom_mj.stride.Engine.stride`."""
        with self._owned(), native.stepping() as lib:
            return self._stride(state, inputs, landing_height, trajectory, lib)

    @contextlib.contextmanager
    def _owned(self):
        """The engine for one stride: a second thread striding it at the same time would
        step the same MjData (MuJoCo then warned of a bad acceleration); it is refused."""
        if not self._busy.acquire(blocking=False):
            raise InputError(f"{self!r} is striding in another thread: an engine steps one MjData, so give "
                             "each thread its own (copy.deepcopy(engine), or make_engine again)")
        try:
            yield
        finally:
            self._busy.release()

    def _stride(self, state, inputs, landing_height, trajectory, lib) -> StrideResult:
        p, dev = self.params, self.dev
        check_stride(p, state, inputs, landing_height, trajectory)
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        q, qd = lg.stance_q(p, state.x_foot, state.y_ground, p.L_to, state.theta, state.ldot,
                            state.thetadot)
        qd[0] += state.foot_vx           # a foot that still slides (finite mu)
        qpos, qvel = self.to_mujoco(q, qd, state.w_r)
        dev.world.set_ground(state.y_ground, state.x_foot)
        d.qpos[:], d.qvel[:] = qpos, qvel
        z_foot = dev.sensors.foot()[1]
        if z_foot < state.y_ground - 1e-9:
            raise StateError(f"foot at z={z_foot:.6g} m is below the ground {state.y_ground} m")
        log = StrideLog(dev, trajectory)
        if self.rigid is not None:
            # the rigid take-off impact from MuJoCo's M, the tracked flight, the rigid landing
            # and the pinned stance (contacts stay off): `rigid_stride.py`
            return self.rigid.stride(log, state.w_r, inputs, state.y_ground, landing_height, self.natural_takeoff,
                                     lib)
        # the take-off impact the stop performs, the flight with the leg latched and
        # tracked, and the landing and stance on MuJoCo's contact: `contact_stride.py`
        assert self.contact is not None
        return self.contact.stride(log, state, inputs, landing_height, self.natural_takeoff, lib)

    def drop(self, q, qd, landing_height: float = 0.0, trajectory: bool = False) -> StrideResult:
        """Flight from (q, q') with the leg latched at l = q[2], then landing and stance."""
        with self._owned(), native.stepping() as lib:
            return self._drop(q, qd, landing_height, trajectory, lib)

    def _drop(self, q, qd, landing_height, trajectory, lib) -> StrideResult:
        dev = self.dev
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        check_drop(self.params, q, qd, landing_height, trajectory)
        qpos, qvel = self.to_mujoco(q, qd)
        dev.world.set_ground(landing_height, lg.foot_position(self.params, q)[0])
        dev.world.flags(contact=self.pinned is None, limit=False)
        d.qpos[:], d.qvel[:] = qpos, qvel
        s_target = q[2] - self.params.L_to
        if self.pinned is None:
            dev.world.latch(s_target)
        a0 = dev.stepper.held_accel()
        dev.stepper.write_true_state(qpos, qvel, 0.0, a0)
        log = StrideLog(dev, trajectory)
        if self.rigid is None:
            return land_and_stance(dev, log, -s_target, landing_height, 0.0, self.natural_takeoff, lib)
        return self.rigid.land(log, s_target, landing_height, 0.0, self.natural_takeoff, lib)


class MuJoCoContactEngine(MuJoCoEngine):
    """The engine "mujoco-contact": MuJoCo's own contact decides the stride.  The stop is
    the leg joint's limit, the foot touches the terrain geom placed at each landing height,
    the latch is a joint equality, and the foot slides wherever MuJoCo's friction cone
    (Params.mu; NO_SLIP_FRICTION for inf) cannot hold it: a slip is part of the stride
    (`StrideResult.slip`), not a failure.  `timeconst`: the solref time constant of the
    contact, the stop and the latch, in timesteps (>= 2).  `stance_timestep`: the landing's
    and the stance's own timestep (s; None: the timestep), dividing the timestep into 1 to
    `STANCE_SUBSTEPS_MAX` steps; the contact's time constant is `timeconst` of those steps
    there (the stance is first order in its timestep, the flight second order in its own:
    `benchmarks/stance_timestep.py` weighs accuracy against cost)."""

    def __init__(self, params: Params | None = None, timestep: float = DEFAULT_TIMESTEP,
                 model_file=None, check_warnings: bool = True, natural_takeoff: bool = False,
                 timeconst: float = CONTACT_TIMECONST, stance_timestep=None):
        super().__init__(params, timestep, model_file, check_warnings, natural_takeoff, stance="contact",
                         timeconst=timeconst, stance_timestep=stance_timestep)


STANCE_SUBSTEPS_MAX = 16


def check_stance_timestep(value, timestep: float) -> float:
    """`stance_timestep` checked against the timestep: a number of seconds that divides it
    into 1 to STANCE_SUBSTEPS_MAX steps (InputError naming the value and the rule)."""
    rule = (f"must be a number of seconds dividing the timestep {timestep:g} s into 1 to "
            f"{STANCE_SUBSTEPS_MAX} steps (timestep / n)")
    given = value
    if isinstance(value, decimal.Decimal) and value.is_finite():
        value = float(value)
    if not is_number(value) or not math.isfinite(value) or value <= 0:
        raise InputError(f"MuJoCoContactEngine stance_timestep={given!r}: {rule}")
    n = timestep / float(value)
    if not (1 - 1e-9 <= n <= STANCE_SUBSTEPS_MAX * (1 + 1e-9)) or abs(n - round(n)) > 1e-9 * n:
        raise InputError(f"MuJoCoContactEngine stance_timestep={given!r}: {rule}; it divides it into {n:.6g}")
    return timestep / round(n)


def _options(opt) -> dict:
    """The fields of an MjOption, by name (numbers, and arrays as lists)."""
    out = {}
    for name in dir(opt):
        value = getattr(opt, name)
        if name.startswith("_") or callable(value):
            continue
        out[name] = value.tolist() if isinstance(value, np.ndarray) else value
    return out


def _restore(cls, init_args: dict, options: dict) -> MuJoCoEngine:
    """`MuJoCoEngine.__reduce__`'s rebuild: the engine of `init_args`, with `options` on its model."""
    engine = cls.__new__(cls)
    MuJoCoEngine._setup(engine, **init_args)
    opt = engine.model.opt
    for name, value in options.items():
        if isinstance(getattr(opt, name), np.ndarray):
            getattr(opt, name)[:] = value
        else:
            setattr(opt, name, value)
    return engine
