"""What a tool computes once and keeps on disk between runs: the engines' designs (the fixed
point and the linearization that a controller is designed on), which every tool's first step
would otherwise recompute with dozens of strides.

An entry is found by a key that names everything its numbers depend on: the request (the
engine, every parameter, the inputs) and the code that computes them (a digest of every
source and model file of the package; the versions of Python, numpy, scipy, MuJoCo and
numba, or numba's absence; the processor and the settings numba compiles for).  A change
to any of them is another key, so an entry is never stale.  Entries are strict JSON,
written whole (to a temporary file in the folder, then renamed over the entry), so a reader
never sees half of one and two processes writing the same entry leave one whole file; an
entry that does not read back as what was asked (torn by a full disk, edited by hand: each
entry carries a digest of its value, so an edit that leaves valid JSON is caught too) is
computed again and written anew.

The folder: $SLOM_MJ_CACHE (``off``: no cache), else $XDG_CACHE_HOME/slom_mj (by default
~/.cache/slom_mj).  A folder that cannot be written leaves the tools as fast as without one.
"""
from __future__ import annotations

import functools
import hashlib
import importlib.util
import json
import logging
import os
import platform
import stat
import sys
import tempfile
from pathlib import Path

_log = logging.getLogger(__name__)
CODE_SUFFIXES = (".py", ".c", ".xml")


def folder() -> Path | None:
    """Where entries live, or None when the cache is off."""
    where = os.environ.get("SLOM_MJ_CACHE")
    if where is not None:
        return None if where.strip().lower() in ("off", "") else Path(where)
    xdg = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(xdg) / "slom_mj"


@functools.lru_cache(maxsize=1)
def fingerprint() -> str:
    """A digest of the code that computes an entry: every source and model file of the
    package (slom_mj, its controllers and models) and the versions of what it runs on."""
    import numpy
    import scipy
    import mujoco
    h = hashlib.sha256()
    numba = importlib.util.find_spec("numba") is not None
    versions = [sys.version, platform.machine(), numpy.__version__, scipy.__version__, mujoco.__version__,
                _version("numba") if numba else "no numba"]
    if numba:   # what numba compiles for: the processor, and its settings from the environment
        from llvmlite import binding
        versions += [binding.get_host_cpu_name(), binding.get_host_cpu_features().flatten(),
                     sorted((k, v) for k, v in os.environ.items() if k.startswith("NUMBA_"))]
    h.update(repr(versions).encode())
    # where the package and its controllers and models are, found without importing them
    # (this module sits below the controllers, which store their designs here)
    roots = [Path(__file__).resolve().parent]
    for name in ("slom_mj.controllers", "slom_mj.models"):
        spec = importlib.util.find_spec(name)
        if spec is None or not spec.submodule_search_locations:
            raise ImportError(f"{name} cannot be found")
        roots.append(Path(list(spec.submodule_search_locations)[0]))
    files = sorted({f for root in roots for f in root.rglob("*") if f.suffix in CODE_SUFFIXES and f.is_file()})
    for f in files:
        h.update(f.name.encode())
        h.update(f.read_bytes())
    return h.hexdigest()


def _version(name: str) -> str:
    from importlib.metadata import PackageNotFoundError, version
    try:
        return version(name)
    except PackageNotFoundError:
        return "unknown"


def _key(kind: str, request: dict) -> str:
    text = json.dumps(dict(kind=kind, code=fingerprint(), request=request), sort_keys=True, allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


def _path(kind: str, request: dict) -> Path | None:
    """The entry's file; None with the cache off, or where the code cannot be read to name it."""
    root = folder()
    if root is None:
        return None
    try:
        return root / kind / f"{_key(kind, request)}.json"
    except (OSError, ImportError) as exc:
        _log.debug("design cache off: the package's code could not be read (%s)", exc)
        return None


ENTRY_MAX = 16 * 2**20     # bytes: the largest entry read (a design's is a few kB)


def load(kind: str, request: dict) -> dict | None:
    """The value stored for `request`, or None (none stored, the cache off, or an entry that
    does not read back whole and for this request)."""
    path = _path(kind, request)
    if path is None:
        return None
    try:
        # a regular file of at most ENTRY_MAX bytes, opened without waiting: a fifo or a link
        # to a device in its place (nothing this cache writes) once hung the tool, or read
        # /dev/zero until the memory ran out; such an entry is computed anew
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        with os.fdopen(fd, "rb") as f:
            info = os.fstat(f.fileno())
            if not stat.S_ISREG(info.st_mode) or info.st_size > ENTRY_MAX:
                return None
            entry = json.loads(f.read(ENTRY_MAX + 1).decode("utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(entry, dict) or entry.get("key") != path.stem or entry.get("request") != request:
        return None
    value = entry.get("value")
    if not isinstance(value, dict):
        return None
    try:
        whole = entry.get("digest") == _digest(value)      # its numbers as they were written
    except (TypeError, ValueError):
        return None
    return value if whole else None


def _digest(value: dict) -> str:
    """A digest of an entry's value (its strict JSON, keys sorted): an entry whose numbers
    were changed after it was written no longer matches the digest written with it."""
    return hashlib.sha256(json.dumps(value, sort_keys=True, allow_nan=False).encode()).hexdigest()


def store(kind: str, request: dict, value: dict) -> None:
    """Keep `value` for `request` (whole or not at all; a folder that cannot be written is
    left alone)."""
    path = _path(kind, request)
    if path is None:
        return
    text = json.dumps(dict(key=path.stem, request=request, value=value, digest=_digest(value)), allow_nan=False)
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=".tmp", dir=path.parent)
        with os.fdopen(fd, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
        tmp = None
    except OSError as exc:
        _log.debug("design cache %s not written: %s", path, exc)
    finally:
        if tmp is not None:
            try:
                os.unlink(tmp)
            except OSError:
                pass
