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
_UMASK = os.umask(0o022)
os.umask(_UMASK)                # read once, at import (umask has no read-only call)


@contextmanager
def replacing(path: str, mode: str = "w", newline: str | None = None):
    """A file object for `path`; on a clean exit the new content replaces the file at once,
    on an exception the target is untouched and the temporary file removed.  ``-`` gives
    standard output (text modes only)."""
    if path == STDOUT:
        if "b" in mode:
            raise InputError("binary output cannot go to standard output: give a file name")
        yield sys.stdout
        sys.stdout.flush()
        return
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{os.path.basename(path)}.", suffix=".tmp")
    try:
        with os.fdopen(fd, mode, newline=newline) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~_UMASK)     # as open() would make it (mkstemp makes 0600)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def save_figure(fig, path: str, **kw) -> None:
    """A matplotlib figure saved whole or not at all, in the format its name's suffix names
    (nothing is appended to the name)."""
    fmt = os.path.splitext(path)[1].lstrip(".").lower() or "png"
    with replacing(path, "wb") as fh:
        fig.savefig(fh, format=fmt, **kw)
