"""The MJCF model built from `Params`.

`models/slom.xml` holds the robot; `build_spec` loads it (`mjcf.load_spec`, which checks the
file) and writes every physical number from the one parameters dataclass into it through
MjSpec, so `--set` reaches the model.
"""
from __future__ import annotations

import math
from pathlib import Path

import mujoco

from ..errors import is_number
from ..params import Params
from .mjcf import ModelError, ModelWarning, _check_file, _visual_geometry, load_spec
from .options import CONTACT_TIMECONST, DEFAULT_TIMESTEP, NO_SLIP_FRICTION, TIMECONST_RANGE, TIMESTEP_RANGE

COLLIDING_GEOMS = ("terrain", "foot")   # the only geoms that touch (build_spec switches the rest off)


def foot_friction(params: Params) -> float:
    """The foot contact's sliding friction in the model: Params.mu, or NO_SLIP_FRICTION for inf
    and for any finite mu above it (a cone of 100 already holds every stride of this hopper
    that a larger one does, and one near 1e300 overflows MuJoCo's solver: its strides ended
    as a non-finite state that did not name mu)."""
    return NO_SLIP_FRICTION if params.mu > NO_SLIP_FRICTION else float(params.mu)


def build_spec(params: Params, path: Path | str | None = None, timestep: float = DEFAULT_TIMESTEP,
               timeconst: float = CONTACT_TIMECONST) -> mujoco.MjSpec:
    """Load models/slom.xml and write every physical number from `params` into it; the
    contact, the stop and the latch get the solref time constant `timeconst` timesteps."""
    given = path is not None
    spec, path = load_spec(path)
    _check_file(spec, path, params)
    if given:
        _warn_unread_edits(spec, path, params)
    lo, hi = TIMESTEP_RANGE
    if not (is_number(timestep) and lo <= timestep <= hi):
        raise ModelError(f"timestep={timestep!r} s: must be a number of seconds in [{lo:g}, {hi:g}]")
    lo, hi = TIMECONST_RANGE
    if not (is_number(timeconst) and lo <= timeconst <= hi):
        raise ModelError(f"timeconst={timeconst!r}: must be a number of timesteps in [{lo:g}, {hi:g}] "
                         "(MuJoCo's contact is unstable with a time constant below two timesteps)")
    p = params
    if not math.isclose(spec.option.timestep, timestep, rel_tol=1e-12) and \
            not math.isclose(spec.option.timestep, DEFAULT_TIMESTEP, rel_tol=1e-12):
        import warnings
        warnings.warn(f"{path.name}: option timestep is {spec.option.timestep:g} s in the file but the engine steps "
                      f"at {timestep:g} s (its timestep option, make_engine(..., timestep=...)); the engine's is used",
                      ModelWarning, stacklevel=3)
    spec.option.timestep = timestep
    # Near-rigid, inelastic contact and stop: a time constant of two timesteps, critically
    # damped, stops the foot within one step and loses the rigid-impact energy (models/README.md).
    tc = float(timeconst) * timestep
    for name in ("terrain", "foot"):
        spec.geom(name).solref = [tc, 1.0]
    # the foot is the only part that touches the ground (the thesis's hopper): the torso's and
    # the leg's hulls, there for the model stepped on its own, are switched off
    for g in spec.geoms:
        if g.name not in COLLIDING_GEOMS:
            g.contype, g.conaffinity = 0, 0
    spec.joint("leg").solref_limit = [tc, 1.0]
    spec.equality("latch").solref = [tc, 1.0]
    # Params.mu is the foot's friction (the foot's priority makes its own values the contact's)
    spec.geom("foot").friction[0] = foot_friction(params)
    spec.option.gravity = [0.0, 0.0, -p.g]
    # userdata: the tracked steps' header and their per-step leg targets and torques
    # (phase2.c); phase 2 lasts at most T_a
    spec.nuserdata = PHASE2_HEADER + 2 * (math.ceil(p.T_a / timestep) + 4)
    torso, rotor, leg = spec.body("torso"), spec.body("rotor"), spec.body("leg")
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
    j.range = [-float(f"{p.ds_max + 0.1:.12g}"), 0.0]   # 0.1 m of room past the largest retraction
    _visual_geometry(spec, p)
    spec.actuator("wheel_motor").ctrlrange = [-p.tau_max, p.tau_max]
    return spec


PHASE2_HEADER = 12   # the tracked steps' userdata header in phase2.c (U_HEADER)


def _inertia_from_geoms(spec: mujoco.MjSpec) -> bool:
    """Whether the compiler derives a body's inertia from its geoms (a model file may ask)."""
    how = spec.compiler.inertiafromgeom
    if how == mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_TRUE:
        return True
    return how == mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_AUTO and not all(
        b.explicitinertial for b in spec.bodies[1:])


def _warn_unread_edits(spec: mujoco.MjSpec, path: Path, params: Params) -> None:
    """A model file given to an engine that holds what the parameters do not say (a body's
    gravity compensation, the solver's iterations, ...): MuJoCo steps it, but nothing else
    of the engine knows it, so a ModelWarning names each field."""
    import warnings
    from .file_params import _write_read_numbers, unread_edits
    mine = spec.copy()
    _write_read_numbers(mine, params)       # the numbers read (warned of above) are the parameters'
    edits = unread_edits(mine, params)
    if edits:
        shown = ", ".join(edits[:8]) + (f" and {len(edits) - 8} more" if len(edits) > 8 else "")
        warnings.warn(f"{path.name}: differs from the hopper of the parameters in {shown}: MuJoCo steps the file "
                      "as it is, but the engine's own formulas (its impacts, the touchdown prediction, the "
                      "designs made on it) do not know these", ModelWarning, stacklevel=4)


def build_model(params: Params, path=None, timestep: float = DEFAULT_TIMESTEP,
                timeconst: float = CONTACT_TIMECONST, physics_only: bool = False) -> mujoco.MjModel:
    """The compiled model.  physics_only: without what only a picture needs (the geoms that
    touch nothing, the cameras, the lights), as the engines step it: MuJoCo then places 2
    geoms a step instead of 13, and its dynamics are the same to the bit (every inertia is
    written from Params; a file whose inertias come from its geoms keeps them all)."""
    spec = build_spec(params, path, timestep, timeconst)
    if physics_only and not _inertia_from_geoms(spec):
        for g in [g for g in spec.geoms if g.name not in COLLIDING_GEOMS]:
            spec.delete(g)
        for element in [*spec.cameras, *spec.lights]:
            spec.delete(element)
    try:
        return spec.compile()
    except Exception as exc:
        raise ModelError(f"the parameters make the model invalid: {exc}") from None
