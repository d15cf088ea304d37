"""The tracked flight steps, the touchdown prediction, the pinned stance and the whole pinned
stride at MuJoCo's C speed: `phase2.c` (`Stepper.tracked_step`, `touchdown.predict_touchdown`,
`flight.phase3`, the stance's step loop `pinned.stance_loop`, the compliant stance's steps
`contact_steps.land_python` and `_stance_python`, `rigid_stride`'s stride and drop landing, and
`contact_stride`'s whole compliant stride), built once with the system's C compiler against the MuJoCo library the
`mujoco` package ships, loaded with ctypes.  Each call works on the (model, data) pair it
is given, so threads with their own MjData share the library.

`stepping()` switches MuJoCo's built-in timers off (nothing here reads `MjData.timer`) for
as long as any engine in the process is inside a stride, and restores them after.  Where
no compiler is found or the build fails, `library()` is None and the engine runs the same
computation in Python (bit-identical, slower), saying so once in the log.  The library is
cached per source and MuJoCo version: in the package folder if it is writable, else in
$XDG_CACHE_HOME/slom_mj (~/.cache/slom_mj).
"""
from __future__ import annotations

import ctypes
import glob
import hashlib
import logging
import os
import shutil
import subprocess
import tempfile
import threading
from pathlib import Path

import mujoco

from .model import PHASE2_HEADER

STANCE_OUT_SIZE = 24           # the numbers phase2.c's slom_pinned_stance returns (its S_N)
TOUCHDOWN_SIZE = 13            # the numbers phase2.c's slom_predict_touchdown reads (its T_N)
STRIDE_SIZES = (24, 59, 35)    # phase2.c's slom_stride_sizes: its P_N, R_N and R_S (rigid_stride's layouts)
CONTACT_SIZES = (9, 20)        # phase2.c's slom_contact_sizes: its K_N and C_N (landing's K_N and C_N)
LAND_SIZES = (15, 54)          # phase2.c's slom_land_sizes: its KL_N and L_SIZE (landing's KL_N and L_SIZE)
CONTACT_STRIDE_SIZES = (35, 83)  # phase2.c's slom_contact_stride_sizes: its X_N and Q_N (contact_stride's layouts)
SOURCE = Path(__file__).with_name("phase2.c")
_log = logging.getLogger(__name__)
_lock = threading.RLock()
_state: dict = dict(loaded=False, lib=None, users=0, saved_time=None)


def mujoco_library() -> str:
    """The MuJoCo shared library of the installed `mujoco` package."""
    found = sorted(glob.glob(os.path.join(os.path.dirname(mujoco.__file__), "libmujoco.so*")))
    if not found:
        raise FileNotFoundError(f"no libmujoco.so* beside {mujoco.__file__}")
    return found[0]


def _cache_dirs() -> list[Path]:
    xdg = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return [Path(__file__).with_name("_native"), Path(xdg) / "slom_mj"]


def _build(target: Path) -> None:
    cc = shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")
    if cc is None:
        raise RuntimeError("no C compiler (cc or gcc) found")
    lib = mujoco_library()
    include = os.path.join(os.path.dirname(mujoco.__file__), "include")
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(suffix=".so", dir=target.parent)
    os.close(fd)
    try:
        # -ffp-contract=off: no fused multiply-adds, so the arithmetic is Python's
        subprocess.run([cc, "-O2", "-ffp-contract=off", "-shared", "-fPIC", "-I", include,
                        str(SOURCE), "-o", tmp, lib, f"-Wl,-rpath,{os.path.dirname(lib)}"],
                       check=True, capture_output=True, text=True)
        os.replace(tmp, target)          # atomic: a concurrent build never sees half a file
    except subprocess.CalledProcessError as exc:
        raise RuntimeError(f"{cc} failed: {exc.stderr.strip()[-400:]}") from None
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def library():
    """The loaded library (building it on first use), or None where it cannot be built:
    then the engine's Python loop runs instead."""
    with _lock:
        if _state["loaded"]:
            return _state["lib"]
        _state["loaded"] = True
        tag = hashlib.sha1(SOURCE.read_bytes() + mujoco.__version__.encode()).hexdigest()[:12]
        name = f"phase2-{tag}.so"
        errors = []
        for folder in _cache_dirs():
            path = folder / name
            try:
                if not path.exists():
                    _build(path)
                lib = ctypes.CDLL(str(path))
                lib.slom_tracked_header.restype = ctypes.c_int
                if lib.slom_tracked_header() != PHASE2_HEADER:
                    raise RuntimeError(f"{path} has another userdata layout")
                lib.slom_tracked_steps.restype = ctypes.c_int
                lib.slom_tracked_steps.argtypes = [ctypes.c_void_p, ctypes.c_void_p,
                                                   ctypes.POINTER(ctypes.c_double)]
                lib.slom_stance_out_size.restype = ctypes.c_int
                if lib.slom_stance_out_size() != STANCE_OUT_SIZE:
                    raise RuntimeError(f"{path} has another stance output layout")
                lib.slom_pinned_stance.restype = None
                lib.slom_touchdown_size.restype = ctypes.c_int
                if lib.slom_touchdown_size() != TOUCHDOWN_SIZE:
                    raise RuntimeError(f"{path} has another touchdown input layout")
                lib.slom_predict_touchdown.restype = ctypes.c_double
                lib.slom_predict_touchdown.argtypes = [ctypes.c_void_p, ctypes.c_void_p,
                                                       ctypes.POINTER(ctypes.c_double)]
                sizes = (ctypes.c_int * 2)()
                lib.slom_stride_sizes.restype = ctypes.c_int
                r_s = lib.slom_stride_sizes(sizes)
                if (sizes[0], sizes[1], r_s) != STRIDE_SIZES:
                    raise RuntimeError(f"{path} has another stride layout")
                lib.slom_pinned_stride.restype = ctypes.c_int
                lib.slom_pinned_stride.argtypes = [ctypes.c_void_p] * 7
                lib.slom_pinned_land.restype = ctypes.c_int
                lib.slom_pinned_land.argtypes = [ctypes.c_void_p] * 6 + [ctypes.c_double] * 2 + [ctypes.c_void_p]
                lib.slom_contact_sizes.restype = ctypes.c_int
                if lib.slom_contact_sizes(sizes) != CONTACT_SIZES[1] or sizes[0] != CONTACT_SIZES[0]:
                    raise RuntimeError(f"{path} has another contact stance layout")
                lib.slom_contact_stance.restype = None
                lib.slom_contact_stance.argtypes = [ctypes.c_void_p] * 4
                lib.slom_land_sizes.restype = ctypes.c_int
                if lib.slom_land_sizes(sizes) != LAND_SIZES[1] or sizes[0] != LAND_SIZES[0]:
                    raise RuntimeError(f"{path} has another contact landing layout")
                lib.slom_contact_land.restype = None
                lib.slom_contact_land.argtypes = [ctypes.c_void_p] * 4
                lib.slom_contact_stride_sizes.restype = ctypes.c_int
                if lib.slom_contact_stride_sizes(sizes) != CONTACT_STRIDE_SIZES[1] or sizes[0] != CONTACT_STRIDE_SIZES[0]:
                    raise RuntimeError(f"{path} has another compliant stride layout")
                lib.slom_contact_stride.restype = ctypes.c_int
                lib.slom_contact_stride.argtypes = [ctypes.c_void_p] * 6
                lib.slom_phase3.restype = ctypes.c_int
                lib.slom_phase3.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.POINTER(ctypes.c_double),
                                            ctypes.c_double, ctypes.c_double, ctypes.POINTER(ctypes.c_double)]
                _state["lib"] = lib
                return lib
            except (OSError, RuntimeError) as exc:
                errors.append(f"{folder}: {exc}")
        _log.warning("the MuJoCo engine's C steps could not be built (%s): the flight and "
                     "the stance step in Python, bit-identical but slower", "; ".join(errors))
        return None


def _time_callback() -> ctypes.c_void_p:
    """MuJoCo's global timer callback (mjcb_time), which the bindings set at import."""
    if "timer" not in _state:
        _state["timer"] = ctypes.c_void_p.in_dll(ctypes.CDLL(mujoco_library()), "mjcb_time")
    return _state["timer"]


class stepping:
    """While inside (`with stepping() as lib:`): MuJoCo's timers are off.  Nested and
    concurrent users share one switch (counted under a lock).  Yields the library (built
    on first use), or None."""

    def __enter__(self):
        lib = _state["lib"] if _state["loaded"] else library()
        with _lock:
            if _state["users"] == 0:
                timer = _time_callback()
                _state["saved_time"] = timer.value
                timer.value = None
            _state["users"] += 1
        return lib

    def __exit__(self, *exc) -> None:
        with _lock:
            _state["users"] -= 1
            if _state["users"] == 0:
                _time_callback().value = _state["saved_time"]
