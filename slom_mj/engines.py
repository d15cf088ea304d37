"""Engine registry: the names the CLIs accept, each registered with its factory by the
`engine` decorator (as the controllers are), so the lists below are read off one place.

ENGINES are the models compared throughout: the exact rigid-body model ("reference"),
MuJoCo integrating the rigid-body dynamics with the rigid impact law and the pinned foot
("mujoco"), and MuJoCo's own contact, stop, latch and slip ("mujoco-contact").
ENGINE_CHOICES adds "reference-scipy", the reference model's readable scipy path, which the
compiled default reproduces to 1e-12 (for checking it, and where numba is missing).
RIGID_ENGINES are those whose foot is a pin (a slip ends their stride)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from .errors import InputError, check_flag
from .params import Params, check_params


@dataclass(frozen=True)
class EngineSpec:
    """A registered engine: its name, its factory (params, **options) -> engine, whether its
    foot is a pin (rigid), and whether it is one of the models the tools compare."""

    name: str
    factory: Callable
    rigid: bool
    compared: bool = True


REGISTRY: dict[str, EngineSpec] = {}


def engine(name: str, rigid: bool, compared: bool = True):
    """Decorator: register the factory under `name`."""
    def add(factory):
        if name in REGISTRY:
            raise InputError(f"engine {name!r} is registered twice")
        REGISTRY[name] = EngineSpec(name, factory, rigid, compared)
        return factory
    return add


@engine("reference", rigid=True)
def _reference(params: Params, **options):
    from .reference import ReferenceEngine
    return ReferenceEngine(params, **options, backend="compiled")


@engine("mujoco", rigid=True)
def _mujoco(params: Params, **options):
    if "timeconst" in options:
        raise InputError("make_engine('mujoco', timeconst=...): the rigid MuJoCo engine has no soft "
                         "contact to tune; timeconst applies to 'mujoco-contact'")
    from .mujoco_engine import MuJoCoEngine
    return MuJoCoEngine(params, **options)


@engine("mujoco-contact", rigid=False)
def _mujoco_contact(params: Params, **options):
    from .mujoco_engine import MuJoCoContactEngine
    return MuJoCoContactEngine(params, **options)


@engine("reference-scipy", rigid=True, compared=False)
def _reference_scipy(params: Params, **options):
    from .reference import ReferenceEngine
    return ReferenceEngine(params, **options, backend="scipy")


ENGINES = tuple(n for n, s in REGISTRY.items() if s.compared)
ENGINE_CHOICES = ENGINES + tuple(n for n, s in REGISTRY.items() if not s.compared)
RIGID_ENGINES = tuple(n for n, s in REGISTRY.items() if s.rigid)


def make_engine(name: str, params: Params | None = None, **options):
    """An engine: the one seam every tool strides through ("one stride from this state with
    these inputs over this terrain").

    Parameters
    ----------
    name : str
        ``"reference"`` (the exact rigid-body model, compiled), ``"reference-scipy"`` (the
        same on scipy's DOP853), ``"mujoco"`` (MuJoCo with rigid impacts and the pinned
        stance) or ``"mujoco-contact"`` (MuJoCo's own contact, stop and latch).
    params : Params, optional
        The hopper (default ``Params()``, the thesis's Tables 2.1 and 4.2).
    **options
        Passed to the engine's constructor: ``timestep`` (s) for the MuJoCo engines,
        ``timeconst`` (timesteps) and ``stance_timestep`` (s, dividing the timestep) for
        mujoco-contact; ``rtol``, ``atol`` for the reference engines.

    Returns
    -------
    Engine
        An object with ``stride(state, inputs, landing_height=0.0, trajectory=False)``
        returning a `StrideResult`.

    Raises
    ------
    InputError
        For an unknown name, parameters that are not a `Params`, or a bad option.

    Examples
    --------
    >>> from slom_mj import make_engine, State, Inputs
    >>> res = make_engine("reference").stride(State(1.39925, 2.91929, 0.14549), Inputs(ds=0.05))
    >>> res.status
    'ok'
    """
    check_params(params)
    params = params or Params()
    if "backend" in options:
        raise InputError("make_engine backend=...: the back-end is in the name: 'reference' (compiled) or "
                         "'reference-scipy'")
    if not isinstance(name, str) or name not in REGISTRY:
        raise InputError(f"unknown engine {name!r}; choose one of {', '.join(ENGINE_CHOICES)}")
    allowed = OPTIONS[name]
    for key, value in options.items():
        if key not in allowed and not (name == "mujoco" and key == "timeconst"):   # its own line below
            raise InputError(f"make_engine({name!r}, {key}=...): the {name} engine takes "
                             f"{', '.join(allowed)}")
        if key in FLAGS:
            check_flag(value, f"make_engine({name!r}) {key}")
    return REGISTRY[name].factory(params, **options)


# the options each engine takes (its constructor's keywords; the MuJoCo stance and the
# reference back-end are in the engine's name)
_MUJOCO = ("timestep", "model_file", "check_warnings", "natural_takeoff")
OPTIONS = {"reference": ("rtol", "atol", "method", "natural_takeoff"),
           "reference-scipy": ("rtol", "atol", "method", "natural_takeoff"),
           "mujoco": _MUJOCO, "mujoco-contact": _MUJOCO + ("timeconst", "stance_timestep")}
FLAGS = ("natural_takeoff", "check_warnings")
