"""Reading a model file: its path checked (a regular file, its <include>s too), loaded as an
MjSpec (`load_spec`) with the hopper's named elements and the engines' frame required, and
its numbers compared with the parameters in use (`_check_file`).  `file_params.py` reads the
file's numbers as `Params`; `model.py` builds the engines' model from `Params` on it.

The file's joints are `JOINTS`, in that order (`coordinates.py` maps them to the thesis's
coordinates).
"""
from __future__ import annotations

import math
import os
from importlib import resources
from pathlib import Path

import mujoco
import numpy as np

from ..errors import InputError
from ..params import Params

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
    if path.suffix != ".xml":       # MuJoCo picks its reader by the name's suffix, in lower case
        raise ModelError(f"model file {str(path)!r}: an MJCF file's name ends in .xml, in lower case (MuJoCo "
                         "reads a file by its suffix); rename it")
    # a link to a model file is the file itself: its includes lie beside the file, not the link
    path = Path(os.path.realpath(path))
    _check_includes(path, path.parent)
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except Exception as exc:  # mujoco raises ValueError with the parser's message
        raise ModelError(f"model file {str(path)!r} is malformed: {' '.join(str(exc).split())}") from None
    _required(spec, path)
    _check_frame(spec, path)
    return spec, path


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
