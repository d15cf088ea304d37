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
# The MuJoCo engines' options, the one rule for the library and the tools: the timestep (s;
# above 2 ms a stance has fewer than 50 steps and the touchdown search loses its order,
# below 10 us a stride takes millions of steps) and the contact's solref time constant
# (timesteps; MuJoCo's contact is unstable below 2, and above 50 the foot sinks centimetres).
TIMESTEP_RANGE = (1e-5, 2e-3)
TIMECONST_RANGE = (2.0, 50.0)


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
        Passed to the engine's constructor: ``timestep`` (s) and ``timeconst`` (timesteps)
        for the MuJoCo engines; ``rtol``, ``atol`` for the reference engines.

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
    if params is not None and not isinstance(params, Params):
        raise InputError(f"params={params!r}: must be a Params (slom_mj.Params(...), or parse_set)")
    params = params or Params()
    if "backend" in options:
        raise InputError("make_engine backend=...: the back-end is in the name: 'reference' (compiled) or "
                         "'reference-scipy'")
    if name == "mujoco" and "timeconst" in options:
        raise InputError("make_engine('mujoco', timeconst=...): the rigid MuJoCo engine has no soft "
                         "contact to tune; timeconst applies to 'mujoco-contact'")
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
