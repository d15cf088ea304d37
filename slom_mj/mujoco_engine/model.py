"""The MJCF model built from `Params`.

`models/slom.xml` holds the robot; `build_spec` writes every physical number from the one
parameters dataclass into it through MjSpec, so `--set` reaches the model.  Its joints are
`JOINTS`, in that order (`coordinates.py` maps them to the thesis's coordinates).
"""
from __future__ import annotations

import math
import os
from importlib import resources
from pathlib import Path

import mujoco
import numpy as np

from ..errors import InputError, is_number
from ..params import Params
from .options import CONTACT_TIMECONST, DEFAULT_TIMESTEP, NO_SLIP_FRICTION, TIMECONST_RANGE, TIMESTEP_RANGE

JOINTS = ("root_x", "root_z", "pitch", "rotor", "leg")   # in the model's order


def _install_warning_handler() -> None:
    """MuJoCo's warnings go to Python logging (logger "slom_mj.mujoco"), not to a
    MUJOCO_LOG.TXT in the working folder; a handler the user installed is kept.  In a
    stride a warning also raises `MuJoCoWarningError`.  Installed where the engines first
    build a model (every MuJoCo path of the package goes through this module)."""
    import logging
    if mujoco.get_mju_user_warning() is None:
        log = logging.getLogger("slom_mj.mujoco")
        mujoco.set_mju_user_warning(lambda message: log.warning("MuJoCo: %s", message))


_install_warning_handler()


class ModelError(InputError):
    """The model file is missing or malformed, or the parameters make it invalid."""


class ModelWarning(UserWarning):
    """The model file's physical numbers differ from Params: Params is used."""


def model_path() -> Path:
    """models/scene.xml (the robot of slom.xml in its world) beside the code that runs."""
    return Path(str(resources.files("slom_mj.models") / "scene.xml"))


def _file_numbers(spec: mujoco.MjSpec) -> dict:
    """The physical numbers as the file gives them, under the Params field they stand for."""
    torso, rotor, leg = spec.body("torso"), spec.body("rotor"), spec.body("leg")
    joint = spec.joint("leg")
    return {
        "m_b - m_r (body 'torso' mass)": (torso.mass, lambda p: p.m_b - p.m_r),
        "I_b (body 'torso' inertia)": (torso.inertia[1], lambda p: p.I_b),
        "m_r (body 'rotor' mass)": (rotor.mass, lambda p: p.m_r),
        "I_r (body 'rotor' inertia)": (rotor.inertia[1], lambda p: p.I_r),
        "m_l (body 'leg' mass)": (leg.mass, lambda p: p.m_l),
        "I_l (body 'leg' inertia)": (leg.inertia[1], lambda p: p.I_l),
        "h (body 'leg' centre of mass)": (leg.ipos[0], lambda p: p.h),
        "L_to (body 'leg' position)": (-leg.pos[0], lambda p: p.L_to),
        "d (body 'leg' offset)": (-leg.pos[2], lambda p: p.d),
        "K_s (joint 'leg' stiffness)": (joint.stiffness[0], lambda p: p.K_s),
        "delta (joint 'leg' springref)": (joint.springref, lambda p: p.delta),
        "g (option gravity)": (-spec.option.gravity[2], lambda p: p.g),
        "tau_max (actuator 'wheel_motor' ctrlrange)": (spec.actuator("wheel_motor").ctrlrange[1],
                                                       lambda p: p.tau_max),
    }


def _check_file(spec: mujoco.MjSpec, path: Path, params: Params) -> None:
    """Warn (ModelWarning, naming the element) where the file was edited (its number is not
    Params' default) and the parameters in use say otherwise: the build writes `params`
    over the file, so that edit has no effect unless the parameters come from the file
    (`params_from_model`)."""
    import warnings
    default = Params()
    for what, (value, of) in _file_numbers(spec).items():
        value = float(value)
        if not (math.isclose(value, of(default), rel_tol=1e-9, abs_tol=1e-12)
                or math.isclose(value, of(params), rel_tol=1e-9, abs_tol=1e-12)):
            warnings.warn(f"{path.name}: {what} is {value:g} in the file but {of(params):g} in "
                          "the parameters; the model uses the parameters (read the file's numbers "
                          "with params_from_model, or change them with --set or Params.replace)",
                          ModelWarning, stacklevel=3)


def _check_model_path(path: Path) -> None:
    """A model file is a regular file: a folder, a fifo or a device is named as what it is
    (a fifo would block the parser until something writes to it)."""
    import stat
    try:
        mode = path.stat().st_mode
    except FileNotFoundError:
        raise ModelError(f"model file {str(path)!r} does not exist") from None
    except OSError as exc:
        raise ModelError(f"model file {str(path)!r}: cannot read it ({exc.strerror})") from None
    if stat.S_ISDIR(mode):
        raise ModelError(f"model file {str(path)!r} is a folder, not an MJCF file")
    if not stat.S_ISREG(mode):
        kind = "a fifo" if stat.S_ISFIFO(mode) else "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode) \
            else "a socket" if stat.S_ISSOCK(mode) else "not a regular file"
        raise ModelError(f"model file {str(path)!r} is {kind}, not an MJCF file: give the path of one")


def _check_includes(path: Path, main_dir: Path, depth: int = 0) -> None:
    """Every file an <include> names, checked as the model file is (a fifo there would block
    the parser; a folder or a device read as an empty file): where it resolves, beside the
    including file or the main one, it must be a regular file."""
    import re
    try:   # read as MuJoCo's lenient parser does (its comments may hold "--"): the tags, comments cut
        text = re.sub(r"<!--.*?-->", "", path.read_text(errors="replace"), flags=re.S)
    except OSError:
        return                                  # MuJoCo's parser names what is wrong with it
    for name in re.findall(r"""<include\b[^>]*?\bfile\s*=\s*["']([^"']*)["']""", text):
        if not name or depth > 16:
            continue
        for where in dict.fromkeys((path.parent / name, main_dir / name)):
            if os.path.lexists(where):
                try:
                    _check_model_path(where)
                except ModelError as exc:
                    raise ModelError(f"model file {str(path)!r}: its <include file={name!r}>: {exc}") from None
                _check_includes(where, main_dir, depth + 1)
                break


def load_spec(path: Path | str | None = None) -> tuple[mujoco.MjSpec, Path]:
    """The model file (default: models/scene.xml) as an MjSpec, checked for the elements the
    engines need."""
    if path is not None and not isinstance(path, (str, os.PathLike)):
        raise ModelError(f"model file {path!r}: give the path of an MJCF file (a str or a Path)")
    if path is not None and not str(path).strip():
        raise ModelError(f"model file {str(path)!r}: give the path of an MJCF file")
    path = Path(path) if path is not None else model_path()
    _check_model_path(path)
    _check_includes(path, path.parent)
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except Exception as exc:  # mujoco raises ValueError with the parser's message
        raise ModelError(f"model file {str(path)!r} is malformed: {' '.join(str(exc).split())}") from None
    _required(spec, path)
    _check_frame(spec, path)
    return spec, path


def params_from_model(path=None, base: Params | None = None, strict: bool = True) -> Params:
    """The physical numbers of an MJCF model file (default: the project's own
    models/scene.xml, which gives Params()), the rest from `base`: so an edited file can be
    the model, on every engine.  Which numbers are read: `params_from_file` (and
    models/README.md).  A file that differs in anything else the engines simulate is refused
    (ModelError naming each field), or, with strict=False, named in a ModelWarning (for a
    file that is also a MuJoCo engine's model_file)."""
    from ..errors import check_flag
    from ..params import ParameterError, check_params
    check_params(base, "base")
    check_flag(strict, "params_from_model strict")
    if path is not None and not isinstance(path, (str, os.PathLike)):
        raise ParameterError(f"params_from_model path={path!r}: must be the path of an MJCF file (a str or a Path)")
    return params_from_file(None if path is None else os.fspath(path), base, strict)


def params_from_file(path: Path | str | None = None, base: Params | None = None, strict: bool = True) -> Params:
    """The physical numbers the model file holds, as Params (the others from `base`): the
    masses and inertias of the torso, the rotor and the leg, the leg's centre of mass, its
    position on the torso (L_to and the offset d), the leg joint's stiffness and springref
    (K_s, delta), gravity, the wheel's torque range; and, where the file has the visual
    geoms, the rigid leg's length L_L (the rod) and the body's L_UB (the housing).  The
    file's numbers are in its own frame (as written, before the engine moves the torso to
    the origin)."""
    spec, path = load_spec(path)
    torso, rotor, leg = spec.body("torso"), spec.body("rotor"), spec.body("leg")
    joint = spec.joint("leg")
    base = base or Params()
    for body in (torso, rotor, leg):
        if not math.isnan(body.fullinertia[0]):
            raise ModelError(f"model file {str(path)!r}: body {body.name!r} gives its inertia as fullinertia; "
                             "the engines read diaginertia (its y entry, the pitch axis, for a body whose "
                             "principal axes are the body's): write diaginertia")
    L_to = -float(leg.pos[0])
    rod, housing = spec.geom("leg_rod"), spec.geom("housing")
    L_L = float(np.linalg.norm(np.subtract(rod.fromto[3:], rod.fromto[:3]))) if rod is not None else base.L_L
    # the file holds decimals: the lengths derived by a difference are read back at 12 digits
    L_LB = float(f"{L_to - L_L:.12g}")
    L_UB = float(f"{2.0 * float(housing.size[0]) - L_LB:.12g}") if housing is not None else base.L_UB
    values = dict(m_b=float(torso.mass + rotor.mass), I_b=float(torso.inertia[1]), m_r=float(rotor.mass),
                  I_r=float(rotor.inertia[1]), m_l=float(leg.mass), I_l=float(leg.inertia[1]),
                  h=float(leg.ipos[0]), d=-float(leg.pos[2]), K_s=float(joint.stiffness[0]),
                  delta=float(joint.springref), g=-float(spec.option.gravity[2]),
                  tau_max=float(spec.actuator("wheel_motor").ctrlrange[1]), L_L=L_L, L_LB=L_LB, L_UB=L_UB)
    try:
        params = base.replace(**values)
    except InputError as exc:
        raise ModelError(f"model file {str(path)!r}: {exc}") from None
    _refuse_unread_edits(spec, path, params, strict)
    return params


# The compiled fields compared against the project's own file with the numbers read written
# into it: every physical quantity of the bodies, joints, geoms, actuators and the latch, and
# the world's options, except the visual geoms' shapes (the keyframes are free).
_COMPARED = {
    "body": ("body_pos", "body_quat", "body_ipos", "body_iquat", "body_mass", "body_inertia"),
    "jnt": ("jnt_type", "jnt_axis", "jnt_pos", "jnt_range", "jnt_limited", "jnt_stiffness", "jnt_margin",
            "jnt_solref", "jnt_solimp"),
    "dof": ("dof_damping", "dof_armature", "dof_frictionloss"),
    "geom": ("geom_type", "geom_size", "geom_pos", "geom_quat", "geom_friction", "geom_priority", "geom_condim",
             "geom_margin", "geom_gap", "geom_solref", "geom_solimp"),
    "actuator": ("actuator_gear", "actuator_ctrlrange", "actuator_ctrllimited", "actuator_forcerange",
                 "actuator_gainprm", "actuator_biasprm", "actuator_dyntype", "actuator_gaintype",
                 "actuator_biastype"),
    "eq": ("eq_type", "eq_obj1id", "eq_obj2id", "eq_solref", "eq_solimp"),
}
_COUNTS = {"body": "nbody", "jnt": "njnt", "dof": "nv", "geom": "ngeom", "actuator": "nu", "eq": "neq"}
_OPTIONS = ("gravity", "wind", "magnetic", "density", "viscosity", "timestep", "integrator", "cone", "impratio",
            "noslip_iterations", "disableflags", "enableflags", "o_margin", "o_solref", "o_solimp")
_NAMES = {"body": mujoco.mjtObj.mjOBJ_BODY, "jnt": mujoco.mjtObj.mjOBJ_JOINT, "dof": mujoco.mjtObj.mjOBJ_JOINT,
          "geom": mujoco.mjtObj.mjOBJ_GEOM, "actuator": mujoco.mjtObj.mjOBJ_ACTUATOR, "eq": mujoco.mjtObj.mjOBJ_EQUALITY}
_VISUAL = ("housing", "offset_link", "leg_rod", "spring_coil")     # shapes drawn from the lengths read


def _write_read_numbers(spec: mujoco.MjSpec, p: Params) -> None:
    """Write into a spec, in the file's own frame, exactly the numbers params_from_file reads."""
    torso, rotor, leg = spec.body("torso"), spec.body("rotor"), spec.body("leg")
    torso.mass, torso.inertia = p.m_b - p.m_r, [p.I_b] * 3
    rotor.mass, rotor.inertia = p.m_r, [p.I_r] * 3
    leg.mass, leg.inertia, leg.ipos, leg.pos = p.m_l, [p.I_l] * 3, [p.h, 0.0, 0.0], [-p.L_to, 0.0, -p.d]
    spec.joint("leg").stiffness[0] = p.K_s
    spec.joint("leg").springref = p.delta
    spec.option.gravity = [0.0, 0.0, -p.g]
    spec.actuator("wheel_motor").ctrlrange = [-p.tau_max, p.tau_max]
    _visual_geometry(spec, p)


def unread_edits(spec: mujoco.MjSpec, params: Params) -> list[str]:
    """What a model file holds that the engines do not read: its compiled physics against the
    project's own file with `params` (the numbers read from it) written in, field by field."""
    mine, _ = load_spec(model_path())
    _write_read_numbers(mine, params)
    try:
        a, b = spec.compile(), mine.compile()
    except Exception as exc:
        return [f"the file does not compile as a whole ({' '.join(str(exc).split())[:200]})"]
    out = []
    for kind, fields in _COMPARED.items():
        count = _COUNTS[kind]
        if getattr(a, count) != getattr(b, count):
            out.append(f"{getattr(a, count)} {kind} elements where the hopper has {getattr(b, count)}")
            continue
        for field in fields:
            x, y = np.asarray(getattr(a, field)), np.asarray(getattr(b, field))
            if x.shape != y.shape:
                out.append(field)
                continue
            if not len(x):
                continue
            rows = np.flatnonzero(~np.all(np.isclose(x.reshape(len(x), -1), y.reshape(len(y), -1),
                                                     rtol=1e-9, atol=1e-12), axis=1))
            for i in rows:
                ident = int(a.dof_jntid[i]) if kind == "dof" else int(i)
                name = mujoco.mj_id2name(a, _NAMES[kind], ident) or f"#{ident}"
                if kind == "geom" and name in _VISUAL:
                    continue
                out.append(f"{field} of {name!r}")
    for field in _OPTIONS:
        if not np.allclose(getattr(a.opt, field), getattr(b.opt, field), rtol=1e-9, atol=1e-12):
            out.append(f"option {field}")
    return out


def _refuse_unread_edits(spec: mujoco.MjSpec, path: Path, params: Params, strict: bool = True) -> None:
    """ModelError naming the edits `unread_edits` finds; with strict=False a ModelWarning
    (for a file also passed to a MuJoCo engine as its model_file, which steps some of them)."""
    import warnings
    edits = unread_edits(spec, params)
    if edits:
        shown = ", ".join(edits[:8]) + (f" and {len(edits) - 8} more" if len(edits) > 8 else "")
        text = (f"model file {str(path)!r} differs from the hopper in what the engines do not read: "
                f"{shown} (the numbers read are listed in models/README.md; the others are the "
                "project's own, so on every engine built from the parameters alone these edits have no effect)")
        if strict:
            raise ModelError(text)
        warnings.warn(text, ModelWarning, stacklevel=4)


def _required(spec: mujoco.MjSpec, path: Path) -> None:
    need = [("body", spec.body, ("torso", "rotor", "leg")),
            ("joint", spec.joint, JOINTS),
            ("geom", spec.geom, ("terrain", "foot")), ("equality", spec.equality, ("latch",)),
            ("actuator", spec.actuator, ("leg_actuator", "wheel_motor")),
            ("camera", spec.camera, ("track",))]
    missing = [f"{kind} {n!r}" for kind, finder, names in need for n in names if finder(n) is None]
    if missing:
        raise ModelError(f"model file {str(path)!r} is not the hopper's: it has no {', '.join(missing)} "
                         f"(the engines need the bodies {', '.join(need[0][2])}, the joints {', '.join(JOINTS)}, "
                         "the geoms terrain and foot, the equality latch, the actuators leg_actuator and "
                         "wheel_motor and the camera track, by these names; models/README.md)")


# The engines' coordinates are the file's qpos: the torso's frame is the world's at qpos0,
# the root slides move it along the world's x and z, the pitch turns it about -y.
_FRAME = {"root_x": (mujoco.mjtJoint.mjJNT_SLIDE, (1.0, 0.0, 0.0)),
          "root_z": (mujoco.mjtJoint.mjJNT_SLIDE, (0.0, 0.0, 1.0)),
          "pitch": (mujoco.mjtJoint.mjJNT_HINGE, (0.0, -1.0, 0.0))}


def _check_frame(spec: mujoco.MjSpec, path: Path) -> None:
    """ModelError unless the torso is the hopper's planar root as the engines read it: a
    child of the world at its origin, unrotated, its first joints root_x, root_z and pitch
    along (1, 0, 0), (0, 0, 1) and (0, -1, 0), every joint's ref 0 (so that qpos is (x_b,
    y_b, theta, rotor angle, l - L_to)).  A file laid out otherwise (as before 0.7.0: the
    torso placed and rotated at a standing pose) would slide along its own tilted axes."""
    torso = spec.body("torso")
    wrong = []
    if torso.parent.name != spec.worldbody.name:
        wrong.append(f"body 'torso' is inside body {torso.parent.name!r}, not the worldbody")
    if np.any(np.asarray(torso.pos) != 0.0):
        wrong.append(f"body 'torso' has pos {' '.join(f'{v:g}' for v in torso.pos)} (must be 0 0 0)")
    quat = np.asarray(torso.quat, dtype=float)
    if not np.array_equal(quat, [1.0, 0.0, 0.0, 0.0]) or torso.alt.type != mujoco.mjtOrientation.mjORIENTATION_QUAT:
        wrong.append("body 'torso' is rotated (it must have no quat, euler, axisangle, xyaxes or zaxis)")
    names = [j.name for j in torso.joints]
    if names[:3] != list(_FRAME):
        wrong.append(f"body 'torso' has the joints {', '.join(names) or 'none'} (its first must be root_x, root_z, "
                     "pitch, in this order)")
    for name, (kind, axis) in _FRAME.items():
        j = spec.joint(name)
        a = np.asarray(j.axis, dtype=float)
        if j.type != kind or not np.allclose(a / max(np.linalg.norm(a), 1e-300), axis, rtol=0, atol=1e-12):
            what = "slide" if kind == mujoco.mjtJoint.mjJNT_SLIDE else "hinge"
            wrong.append(f"joint {name!r} must be a {what} along {' '.join(f'{v:g}' for v in axis)}")
    wrong += [f"joint {n!r} has ref {spec.joint(n).ref:g} (must be 0)" for n in JOINTS if spec.joint(n).ref != 0.0]
    if wrong:
        raise ModelError(f"model file {str(path)!r} is not in the engines' frame: {'; '.join(wrong)} (the engines "
                         "read qpos as (x_b, y_b, theta, rotor angle, l - L_to); start a pose from a keyframe, "
                         "as models/slom.xml does)")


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
    spec, path = load_spec(path)
    _check_file(spec, path, params)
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


def _visual_geometry(spec: mujoco.MjSpec, p: Params) -> None:
    """The visual-only geoms follow the lengths too (each is optional in the file)."""
    shapes = {
        "housing": dict(size=[(p.L_UB + p.L_LB) / 2, 0.012, 0.03], pos=[(p.L_UB - p.L_LB) / 2, 0.035, -p.d]),
        "offset_link": dict(fromto=[0, 0, 0, 0, 0, -max(p.d, 1e-3)]),   # d = 0 is admissible
        "leg_rod": dict(fromto=[0, 0, 0, p.L_L, 0, 0]),
        "spring_coil": dict(fromto=[p.L_L, 0, 0, p.L_to, 0, 0]),
    }
    for name, attrs in shapes.items():
        g = spec.geom(name)
        if g is not None:
            for attr, value in attrs.items():
                setattr(g, attr, value)


PHASE2_HEADER = 12   # the tracked steps' userdata header in phase2.c (U_HEADER)


def _inertia_from_geoms(spec: mujoco.MjSpec) -> bool:
    """Whether the compiler derives a body's inertia from its geoms (a model file may ask)."""
    how = spec.compiler.inertiafromgeom
    if how == mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_TRUE:
        return True
    return how == mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_AUTO and not all(
        b.explicitinertial for b in spec.bodies[1:])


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
