"""Engine registry: the names the CLIs accept.

ENGINES are the two models compared throughout (the exact rigid-body model and MuJoCo);
ENGINE_CHOICES adds "reference-scipy", the reference model's readable scipy path, which the
compiled default reproduces to 1e-12 (for checking it, and where numba is missing)."""
from __future__ import annotations

from .params import Params

ENGINES = ("reference", "mujoco")
ENGINE_CHOICES = ENGINES + ("reference-scipy",)


def make_engine(name: str, params: Params | None = None, **options):
    params = params or Params()
    if name == "reference":
        from .reference import ReferenceEngine
        return ReferenceEngine(params, **options)
    if name == "reference-scipy":
        from .reference import ScipyReferenceEngine
        return ScipyReferenceEngine(params, **options)
    if name == "mujoco":
        from .mujoco_engine import MuJoCoEngine
        return MuJoCoEngine(params, **options)
    raise ValueError(f"unknown engine {name!r}; choose one of {', '.join(ENGINE_CHOICES)}")
