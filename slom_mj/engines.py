"""Engine registry: the names the CLIs accept."""
from __future__ import annotations

from .params import Params

ENGINES = ("reference", "mujoco", "reference-scipy")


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
    raise ValueError(f"unknown engine {name!r}; choose one of {', '.join(ENGINES)}")
