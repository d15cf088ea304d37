"""The MuJoCo engine behind the stride seam.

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
  ("mujoco-contact": MuJoCo's contact, stop and latch decide), and the compliant
  engine's take-off and flight phases 1-2;
* `flight.py`: the tracked flight phases, the touchdown on a step boundary;
* `rigid_stride.py`: the pinned mode's stride, from the rigid take-off impact to the
  stance's end (one C call, or the same steps in Python), and its result;
* `pinned.py`: the stance on the pinned-foot model (models/stance.xml);
* `landing.py`: the compliant engine's flight phase 3, landing and stance on MuJoCo's contact;
* `log.py`: the book-keeping of one stride;
* `native.py` and `phase2.c`: the tracked flight steps (mj_step1, the step's leg force and
  wheel torque, mj_step2), the touchdown prediction, phase 3, the pinned stance's step loop
  and the whole pinned stride, in C, built on first use.
"""
from .checks import MuJoCoWarningError
from .engine import MuJoCoContactEngine, MuJoCoEngine
from .coordinates import Coordinates
from .model import CONTACT_TIMECONST, DEFAULT_TIMESTEP, NO_SLIP_FRICTION, ModelError, ModelWarning, build_model, build_spec, model_path

__all__ = ["CONTACT_TIMECONST", "DEFAULT_TIMESTEP", "NO_SLIP_FRICTION", "Coordinates", "ModelError",
           "ModelWarning", "MuJoCoContactEngine", "MuJoCoEngine", "MuJoCoWarningError",
           "build_model", "build_spec", "model_path"]


def _install_warning_handler() -> None:
    """MuJoCo's warnings go to Python logging (logger "slom_mj.mujoco"), not to a
    MUJOCO_LOG.TXT in the working folder; a handler the user installed is kept.  In a
    stride a warning also raises `MuJoCoWarningError`."""
    import logging

    import mujoco
    if mujoco.get_mju_user_warning() is None:
        log = logging.getLogger("slom_mj.mujoco")
        mujoco.set_mju_user_warning(lambda message: log.warning("MuJoCo: %s", message))


_install_warning_handler()
