"""The MuJoCo engine behind the stride seam.

* `mjcf.py`: a model file read and checked (its path, its includes, the hopper's elements
  and frame); `file_params.py`: its numbers as `Params`, and what else it holds;
* `model.py`: models/slom.xml built from `Params` (MjSpec);
* `coordinates.py`: the map between MuJoCo's coordinates and the thesis's;
* `devices.py`: `Devices`, the pieces below over the flight model's (model, data);
* `world.py`: the terrain's place under the foot and the constraint switches (contact, stop, latch);
* `stepper.py`: stepping with the leg actuator (deadbeat leg force, tracked steps, save, restore);
* `impacts.py`: the rigid impact from MuJoCo's M and J, and impacts MuJoCo's constraints perform;
* `sensors.py`: the foot's readings (tip position, contact force, depth, friction ratio);
* `checks.py`: the check of a state after steps (finite, no MuJoCo warning), `MuJoCoWarningError`;
* `touchdown.py`: the touchdown prediction of the rigid hopper's passive flight;
* `engine.py`: `MuJoCoEngine` ("mujoco": MuJoCo integrates the rigid-body dynamics, the
  engine applies the rigid impact law and the pin) and `MuJoCoContactEngine`
  ("mujoco-contact": MuJoCo's contact, stop and latch decide): the state written, the
  stride handed to `rigid_stride.py` or `contact_stride.py`;
* `flight.py`: the tracked flight phases, the touchdown on a step boundary;
* `rigid_stride.py`: the pinned mode's stride, from the rigid take-off impact to the
  stance's end (one C call, or the same steps in Python), and its result;
* `pinned.py`: the stance on the pinned-foot model (models/stance.xml);
* `landing.py`: the compliant engine's flight phase 3, landing and stance on MuJoCo's contact;
* `contact_steps.py`: the compliant landing's and stance's steps in Python (phase2.c's loops);
* `contact_stride.py`: the compliant engine's stride, from the take-off impact the stop
  performs to the stance's end (one C call, or the same steps in Python), and its result;
* `log.py`: the book-keeping of one stride;
* `native.py` and `phase2.c`: the tracked flight steps (mj_step1, the step's leg force and
  wheel torque, mj_step2), the touchdown prediction, phase 3, the pinned stance's step loop,
  the whole pinned stride, the compliant landing and stance and the whole compliant stride,
  in C, built on first use.
* `options.py`: the engines' options and their ranges (nothing there loads MuJoCo).

The names below load on first use (PEP 562): importing this package, or its `options`, does
not load MuJoCo.
"""
from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

_WHERE = {"MuJoCoWarningError": "checks", "MuJoCoContactEngine": "engine", "MuJoCoEngine": "engine",
          "Coordinates": "coordinates", "ModelError": "mjcf", "ModelWarning": "mjcf", "build_model": "model",
          "build_spec": "model", "model_path": "mjcf", "params_from_model": "file_params",
          "CONTACT_TIMECONST": "options", "DEFAULT_TIMESTEP": "options", "NO_SLIP_FRICTION": "options"}
__all__ = sorted(_WHERE)

if TYPE_CHECKING:
    from .checks import MuJoCoWarningError
    from .coordinates import Coordinates
    from .engine import MuJoCoContactEngine, MuJoCoEngine
    from .file_params import params_from_model
    from .mjcf import ModelError, ModelWarning, model_path
    from .model import build_model, build_spec
    from .options import CONTACT_TIMECONST, DEFAULT_TIMESTEP, NO_SLIP_FRICTION


def __getattr__(name: str):
    if name not in _WHERE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{_WHERE[name]}", __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_WHERE))
