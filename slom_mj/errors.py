"""The project's own error types, by layer.

`InputError` (a `ValueError`) is what the library raises for a bad argument: its message
names the Python argument (or the field), the value and the rule.  Each module's errors
derive from it (`ParameterError`, `StateError`, `TerrainError`, `BandError`, ...).  The
command-line tools print these, and their own `CLIError`, as one line; any other exception
is a bug and is shown as a traceback."""
from __future__ import annotations


class InputError(ValueError):
    """A bad argument to the library, named in the message with its value and the rule."""


class ArgumentError(InputError):
    """A bad argument as its parts: the Python `argument`, its `value` and the `rule` it
    breaks.  The library says ``argument=value: rule``; a command-line tool says the same
    with its own flag for the argument (``--flag shown: rule``, `as_flag`), so a Python
    caller is told about the argument it passed and a shell user about the option typed.
    `shown`: the value as the option spells it (default: its repr)."""

    def __init__(self, argument: str, value, rule: str, shown: str | None = None):
        self.argument, self.value, self.rule = argument, value, rule
        self.shown = repr(value) if shown is None else shown
        super().__init__(f"{argument}={value!r}: {rule}")

    def as_flag(self, flags: dict[str, str] | None = None) -> str:
        """The message with the argument spelled as a tool's option: `flags` maps argument
        names to options (default: ``--`` and the name, underscores as dashes)."""
        flag = (flags or {}).get(self.argument, "--" + self.argument.replace("_", "-"))
        return f"{flag} {self.shown}: {self.rule}" if self.shown else f"{flag}: {self.rule}"


class CLIError(InputError):
    """A user error worded for the command line (it names the flag): printed as one line,
    exit status 2.  An InputError, so a library caller catches it with the rest."""


class ThesisDesignWarning(UserWarning):
    """A controller designed on the thesis's printed model for another hopper: the printed
    (A, B) and fixed point are the thesis's hopper's, whatever the given parameters say."""


class RenderError(RuntimeError):
    """No OpenGL context for offscreen rendering: names MUJOCO_GL and what to set."""


def import_mujoco_for_rendering() -> None:
    """Import MuJoCo, whose import refuses a MUJOCO_GL it does not know with a RuntimeError of
    its own: as a RenderError that says what to set."""
    try:
        import mujoco  # noqa: F401
    except RuntimeError as exc:
        if "MUJOCO_GL" not in str(exc):
            raise
        raise RenderError(f"{' '.join(str(exc).split())}: set MUJOCO_GL to egl or osmesa (offscreen), glfw "
                          "(a window), or leave it unset, before MuJoCo is imported") from None


def is_number(v) -> bool:
    """A real number: int, float or a numpy scalar of either, not a bool."""
    if type(v) is float or type(v) is int:      # the common case, without the ABC's checks
        return True
    import numbers
    return isinstance(v, numbers.Real) and not isinstance(v, bool) and type(v).__name__ != "bool_"


def check_flag(v, what: str) -> bool:
    """A yes/no argument: True or False (numpy's bool too); else InputError naming it (a
    string such as 'no' is truthy and would mean yes)."""
    if isinstance(v, bool) or (type(v).__module__ == "numpy" and type(v).__name__ in ("bool_", "bool")):
        return bool(v)
    raise InputError(f"{what}={v!r}: must be True or False")


def finite_vector(v, what: str, size=None):
    """`v` as a flat numpy vector of finite numbers (of `size` entries, or one of a tuple of
    sizes, where given); else InputError naming the argument `what`.  The one check of a
    state or input vector."""
    import numpy as np
    sizes = () if size is None else tuple(dict.fromkeys(size)) if isinstance(size, tuple) else (size,)
    expected = (" or ".join(map(str, sizes)) + (" number" if sizes == (1,) else " numbers")) if sizes else \
        "a vector of numbers"
    if v is None or isinstance(v, (str, bytes, dict, set)):
        raise InputError(f"{what}={v!r}: expected {expected}")
    try:
        arr = np.asarray(v, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{what}={v!r}: expected {expected}") from None
    if np.asarray(v).dtype.kind in "bUS":         # booleans or text, which float() would take
        raise InputError(f"{what}={v!r}: expected {expected}, not booleans or text")
    if size is None and arr.ndim != 1:
        raise InputError(f"{what}={arr.tolist()!r}: must be a vector of finite numbers")
    out = np.atleast_1d(arr).ravel()
    if sizes and out.size not in sizes:
        raise InputError(f"{what} of length {out.size}: expected {expected}")
    if not np.all(np.isfinite(out)):
        raise InputError(f"{what}={out.tolist()}: every entry must be a finite number")
    return out
