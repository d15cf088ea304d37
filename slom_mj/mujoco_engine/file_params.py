"""The physical numbers a model file holds, as `Params` (`params_from_model`), and what it
holds besides that the engines do not read (`unread_edits`: refused, or named in a
warning): the file's compiled physics against the project's own file with the numbers read
written in, field by field."""
from __future__ import annotations

import math
import os
from pathlib import Path

import mujoco
import numpy as np

from ..errors import InputError
from ..params import Params
from .mjcf import ModelError, ModelWarning, _visual_geometry, load_spec, model_path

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
    geoms, the rigid leg's length L_L (the rod) and the body's L_UB (the housing)."""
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
    "body": ("body_pos", "body_quat", "body_ipos", "body_iquat", "body_mass", "body_inertia", "body_gravcomp"),
    "jnt": ("jnt_type", "jnt_axis", "jnt_pos", "jnt_range", "jnt_limited", "jnt_stiffness", "jnt_margin",
            "jnt_solref", "jnt_solimp", "jnt_actfrclimited", "jnt_actfrcrange", "jnt_actgravcomp"),
    "dof": ("dof_damping", "dof_armature", "dof_frictionloss"),
    "geom": ("geom_type", "geom_size", "geom_pos", "geom_quat", "geom_friction", "geom_priority", "geom_condim",
             "geom_margin", "geom_gap", "geom_solref", "geom_solimp", "geom_contype", "geom_conaffinity"),
    "actuator": ("actuator_gear", "actuator_ctrlrange", "actuator_ctrllimited", "actuator_forcerange",
                 "actuator_forcelimited", "actuator_gainprm", "actuator_biasprm", "actuator_dynprm",
                 "actuator_dyntype", "actuator_gaintype", "actuator_biastype", "actuator_trntype",
                 "actuator_trnid", "actuator_actlimited", "actuator_actrange", "actuator_actearly"),
    "eq": ("eq_type", "eq_obj1id", "eq_obj2id", "eq_solref", "eq_solimp", "eq_data", "eq_active0"),
}
_COUNTS = {"body": "nbody", "jnt": "njnt", "dof": "nv", "geom": "ngeom", "actuator": "nu", "eq": "neq"}
# every field of the model's options (the solver's iterations and tolerances too): the
# engines take them all from the project's file
_OPTION = mujoco.MjOption()
_OPTIONS = tuple(name for name in dir(_OPTION) if not name.startswith("_") and not callable(getattr(_OPTION, name)))
_MODEL_ARRAYS = ("qpos0", "qpos_spring")     # the joints' reference and spring positions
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
    for field in _MODEL_ARRAYS:
        x, y = getattr(a, field), getattr(b, field)
        if x.shape != y.shape or not np.allclose(x, y, rtol=1e-9, atol=1e-12):
            out.append(field)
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
