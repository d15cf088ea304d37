"""The MuJoCo engine behind the stride seam.

* `model.py`: models/slom.xml built from `Params` (MjSpec), and the coordinate map;
* `devices.py`: what the engine does to MuJoCo between steps (the leg force, the latch,
  impacts, event prediction, contact readings);
* `engine.py`: `MuJoCoEngine`, the take-off and flight phases 1-2;
* `landing.py`: flight phase 3, the landing and stance;
* `log.py`: the book-keeping of one stride.
"""
from .devices import MuJoCoWarningError
from .engine import MuJoCoEngine
from .model import DEFAULT_TIMESTEP, Coordinates, ModelError, ModelWarning, build_model, build_spec, model_path

__all__ = ["DEFAULT_TIMESTEP", "Coordinates", "ModelError", "ModelWarning", "MuJoCoEngine", "MuJoCoWarningError",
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
