"""slom_mj: the springy-legged offset-mass (SLOM) hopper of A. Sayyad's thesis *Dynamics and
Control of a Single Legged Offset Mass Hopping System*, in MuJoCo and as an exact rigid-body
model, with return maps, fixed points, hop-to-hop controllers and basins of attraction.

    >>> from slom_mj import nominal_fixed_point, linearize
    >>> rmap, fp = nominal_fixed_point("reference")        # Delta s = 0.05 m (Table 2.3)
    >>> lin = linearize(rmap, fp.x, fp.u)                   # (2.20)

The names below are the public surface; the engines are imported when first asked for
(`slom_mj.MuJoCoEngine` loads MuJoCo).
"""
from __future__ import annotations

import importlib
import logging
import os
import sys
from importlib import metadata

# a library logs and lets the application decide where it goes (MuJoCo's warnings among it)
logging.getLogger(__name__).addHandler(logging.NullHandler())


class _CheckoutFolders:
    """slom_mj.controllers and slom_mj.models are the top-level folders controllers/ and
    models/ (pyproject.toml maps them with package-dir): a wheel installs them inside
    slom_mj/, and the editable install's import hook maps them.  A checkout imported from
    its own folder (its root the working directory, as the tests run, or on PYTHONPATH) has
    them beside slom_mj/, not inside, and the editable hook may be another checkout's.  This
    finder, first on sys.meta_path and only in such a checkout, answers for exactly these
    two names with the checkout's own folders; every other name is left to the usual
    search."""

    def __init__(self, root: str):
        self.root = root

    def find_spec(self, name, path=None, target=None):
        head, _, sub = name.partition(".")
        if head != __name__ or sub not in _FOLDERS:
            return None
        import importlib.util
        folder = os.path.join(self.root, sub)
        return importlib.util.spec_from_file_location(name, os.path.join(folder, "__init__.py"),
                                                      submodule_search_locations=[folder])


_FOLDERS = ("controllers", "models")


def _checkout_subpackages() -> None:
    here = os.path.dirname(os.path.abspath(__file__))
    root = os.path.dirname(here)
    if (not os.path.isdir(os.path.join(here, "controllers"))
            and os.path.isfile(os.path.join(root, "controllers", "__init__.py"))
            and not any(isinstance(f, _CheckoutFolders) for f in sys.meta_path)):
        sys.meta_path.insert(0, _CheckoutFolders(root))


_checkout_subpackages()


def _quiet_interrupt_while_a_tool_loads() -> None:
    """`python -m slom_mj.TOOL` or a console script (slom-...): a Ctrl-C while the tool's
    modules are still importing (numpy, scipy, MuJoCo, matplotlib take seconds) ends it with
    "interrupted" and status 130, as a Ctrl-C inside the tool does, not a traceback.  The
    tool's entry (`program.entry`) puts Python's own handler back before its work starts;
    a library user's process (a notebook, a script) is never touched."""
    import signal
    argv0 = sys.argv[0] if sys.argv else ""
    if argv0 != "-m" and not os.path.basename(argv0).startswith("slom-"):
        return
    if signal.getsignal(signal.SIGINT) is not signal.default_int_handler:
        return

    def interrupted(signum, frame):
        try:
            sys.stderr.write("interrupted\n")
            sys.stderr.flush()
        except (OSError, ValueError, AttributeError):
            pass
        os._exit(130)

    try:
        signal.signal(signal.SIGINT, interrupted)
    except ValueError:            # not the main thread: nothing to do
        pass


_quiet_interrupt_while_a_tool_loads()

GYM_ID = "slom_mj/Hopper-v0"


def _register_env(gymnasium) -> None:
    if GYM_ID not in gymnasium.registry:
        gymnasium.register(id=GYM_ID, entry_point="slom_mj.envs:HopperEnv")


class _RegisterOnGymnasium:
    """A one-shot import hook: when gymnasium is imported after slom_mj, the environment's id
    is registered as it loads (Gymnasium 1 has no plugin entry points), without slom_mj
    importing gymnasium itself (0.35 s) or the environment."""

    def find_spec(self, name, path=None, target=None):
        if name != "gymnasium":
            return None
        sys.meta_path.remove(self)
        import importlib.util
        spec = importlib.util.find_spec(name)
        if spec is None or spec.loader is None or not hasattr(spec.loader, "exec_module"):
            return spec
        loader = spec.loader

        class Loader:
            def create_module(self, s):
                return loader.create_module(s)

            def exec_module(self, module):
                loader.exec_module(module)
                _register_env(module)
        spec.loader = Loader()
        return spec


def _gymnasium_id() -> None:
    """Register slom_mj/Hopper-v0 wherever gymnasium is loaded, now or later."""
    if "gymnasium" in sys.modules:
        _register_env(sys.modules["gymnasium"])
    elif not any(isinstance(f, _RegisterOnGymnasium) for f in sys.meta_path):
        sys.meta_path.insert(0, _RegisterOnGymnasium())


_gymnasium_id()

try:
    __version__ = metadata.version("slom_mj")
except metadata.PackageNotFoundError:  # running from a checkout that is not installed
    __version__ = "0+unknown"

_LAZY = {
    "Params": "params", "ParameterError": "params", "parse_set": "params",
    "State": "stride", "Inputs": "stride", "StrideResult": "stride", "Trajectory": "stride",
    "Engine": "stride", "StateError": "stride", "SimulationError": "stride", "StrideFailed": "stride",
    "make_engine": "engines", "ENGINES": "engines",
    "ReferenceEngine": "reference", "ScipyReferenceEngine": "reference", "MuJoCoEngine": "mujoco_engine",
    "params_from_model": "mujoco_engine",
    "ReturnMap": "analysis", "FixedPoint": "analysis", "FixedPointError": "analysis",
    "Linearization": "linearization", "fixed_point": "analysis", "linearize": "linearization",
    "nominal_fixed_point": "analysis", "fixed_point_sweep": "linearization",
    "to_dataframe": "tables", "read_runs": ("basin", "read_runs"),
    "Terrain": "terrain", "DISTURBANCES": "terrain",
    "run": "closed_loop", "open_loop": "closed_loop", "ClosedLoopResult": "closed_loop",
    "OpenLoopResult": "closed_loop",
    "build_controller": ("controllers", "build"), "design_model": "controllers",
    "CONTROLLERS": "controllers", "ThesisDesignWarning": "errors",
    "branch": ("continuation", "branch"), "optimise_design": ("design", "optimise"),
    "thesis": None, "controllers": None, "continuation": None, "nondim": None, "design": None,
}
__all__ = sorted(_LAZY) + ["__version__"]


def __getattr__(name: str):
    if name not in _LAZY:
        raise AttributeError(f"module 'slom_mj' has no attribute {name!r}")
    where = _LAZY[name]
    if where is None:
        return importlib.import_module(f".{name}", __name__)
    module, attr = where if isinstance(where, tuple) else (where, name)
    value = getattr(importlib.import_module(f".{module}", __name__), attr)
    globals()[name] = value
    return value


def __dir__():
    return __all__
