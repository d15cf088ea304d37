"""Engine registry: the names the CLIs accept.

ENGINES are the models compared throughout: the exact rigid-body model ("reference"),
MuJoCo integrating the rigid-body dynamics with the rigid impact law and the pinned foot
("mujoco"), and MuJoCo's own contact, stop, latch and slip ("mujoco-contact").
ENGINE_CHOICES adds "reference-scipy", the reference model's readable scipy path, which the
compiled default reproduces to 1e-12 (for checking it, and where numba is missing).
RIGID_ENGINES are those whose foot is a pin (a slip ends their stride)."""
from __future__ import annotations

from .errors import InputError
from .params import Params

ENGINES = ("reference", "mujoco", "mujoco-contact")
ENGINE_CHOICES = ENGINES + ("reference-scipy",)
RIGID_ENGINES = ("reference", "reference-scipy", "mujoco")


def make_engine(name: str, params: Params | None = None, **options):
    params = params or Params()
    if name in ("reference", "reference-scipy"):
        from .reference import ReferenceEngine
        return ReferenceEngine(params, **options, backend="compiled" if name == "reference" else "scipy")
    if name == "mujoco":
        from .mujoco_engine import MuJoCoEngine
        return MuJoCoEngine(params, **options)
    if name == "mujoco-contact":
        from .mujoco_engine import MuJoCoContactEngine
        return MuJoCoContactEngine(params, **options)
    raise InputError(f"unknown engine {name!r}; choose one of {', '.join(ENGINE_CHOICES)}")
