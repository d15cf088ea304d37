"""Writing an output file whole or not at all.

Every file the tools write (tables, maps, figures, the report's pages) goes through
`replacing`: the content is written to a temporary file beside the target and renamed over
it only when it is complete, so an interrupt, a full disk or a crash mid-write leaves the old
file (or none), never a torn one.  Where an option offers it, the name ``-`` is standard
output, written in place."""
from __future__ import annotations

import os
import sys
import tempfile
from contextlib import contextmanager

from .errors import InputError

STDOUT = "-"
UMASK = _UMASK = os.umask(0o022)   # UMASK: for the other writers (video)
os.umask(_UMASK)                # read once, at import (umask has no read-only call)


@contextmanager
def replacing(path: str, mode: str = "w", newline: str | None = None):
    """A file object for `path`; on a clean exit the new content replaces the file at once,
    on an exception the target is untouched and the temporary file removed.  ``-`` gives
    standard output (text modes only)."""
    if mode not in ("w", "wb"):
        raise InputError(f"replacing mode={mode!r}: 'w' (text) or 'wb' (binary): it writes a new file")
    if not isinstance(path, str) or not path:
        raise InputError(f"replacing path={path!r}: give a file name")
    if path == STDOUT:
        if "b" in mode:
            raise InputError("binary output cannot go to standard output: give a file name")
        yield sys.stdout
        sys.stdout.flush()
        return
    target = writable_target(path)
    folder = os.path.dirname(target)
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{os.path.basename(path)}.", suffix=".tmp")
    try:
        with os.fdopen(fd, mode, newline=newline) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~_UMASK)     # as open() would make it (mkstemp makes 0600)
        os.replace(tmp, target)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        if isinstance(exc, OSError) and exc.filename is None and not isinstance(exc, BrokenPipeError):
            # a write into the temporary file (a full disk): name the output, which is untouched
            raise OSError(exc.errno, f"{exc.strerror or exc} while writing it (the file is as it was)",
                          path) from None
        raise


def writable_target(path: str) -> str:
    """The file `replacing` writes for `path`: through a symbolic link to the file it names
    (the link stays a link), and only a regular file or a new name: a device (/dev/null), a
    named pipe, a socket or a folder is refused, since renaming over it would replace it."""
    import stat
    target = os.path.realpath(path)
    folder = os.path.dirname(target)
    if not os.path.isdir(folder):
        raise InputError(f"output {path!r}: its folder {folder!r} does not exist")
    try:
        st = os.stat(target)
    except FileNotFoundError:
        return target
    if stat.S_ISDIR(st.st_mode):
        raise InputError(f"output {path!r} is a folder: give a file name")
    if not stat.S_ISREG(st.st_mode):
        raise InputError(f"output {path!r}{'' if target == os.path.abspath(path) else f' (-> {target!r})'} "
                         "is not a regular file (a device, pipe or socket): writing would replace it; "
                         "give a file name")
    return target


def save_figure(fig, path: str, **kw) -> None:
    """A matplotlib figure saved whole or not at all, in the format its name's suffix names
    (nothing is appended to the name)."""
    fmt = os.path.splitext(path)[1].lstrip(".").lower() or "png"
    with replacing(path, "wb") as fh:
        fig.savefig(fh, format=fmt, **kw)


def strict(obj):
    """`obj` with every non-finite float written as the string "inf", "-inf" or "nan" (and
    numpy scalars and arrays as plain numbers and lists), so that it is JSON by the standard:
    Python's json would write Infinity and NaN, which JSON does not have and JavaScript's
    JSON.parse refuses.  float("inf") reads the strings back."""
    import math
    if isinstance(obj, dict):
        bad = [k for k in obj if isinstance(k, float) and not math.isfinite(k)]
        if bad:
            raise InputError(f"json_text: the key {bad[0]!r} is not a finite number (JSON's keys are text; "
                             "a nan or inf key has no JSON form)")
        return {k: strict(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [strict(v) for v in obj]
    if hasattr(obj, "tolist") and not isinstance(obj, (str, bytes)):   # numpy scalars, arrays
        return strict(obj.tolist())
    if isinstance(obj, float) and not math.isfinite(obj):
        return "nan" if math.isnan(obj) else ("inf" if obj > 0 else "-inf")
    return obj


def json_text(obj, **kw) -> str:
    """Strict JSON text of `obj` (see `strict`): what every tool's --json prints."""
    import json
    try:
        plain = strict(obj)
    except RecursionError:
        raise InputError("json_text: the object contains itself (or nests too deep for JSON)") from None
    try:
        return json.dumps(plain, allow_nan=False, **kw)
    except (TypeError, ValueError) as exc:   # a set, a complex number, a key that is not text
        raise InputError(f"json_text: {exc} (JSON holds numbers, text, lists and objects with text "
                         "keys)") from None
