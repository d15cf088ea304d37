"""The project's own error types, by layer.

`InputError` (a `ValueError`) is what the library raises for a bad argument: its message
names the Python argument (or the field), the value and the rule.  Each module's errors
derive from it (`ParameterError`, `StateError`, `TerrainError`, `BandError`, ...).  The
command-line tools print these, and their own `CLIError`, as one line; any other exception
is a bug and is shown as a traceback."""
from __future__ import annotations


class InputError(ValueError):
    """A bad argument to the library, named in the message with its value and the rule."""


def is_number(v) -> bool:
    """A real number: int, float or a numpy scalar of either, not a bool."""
    import numbers
    return isinstance(v, numbers.Real) and not isinstance(v, bool) and type(v).__name__ != "bool_"
