"""The API reference (docs/api.md) is complete: every name it asks autodoc for exists and
has a docstring (autodoc drops a member without one, silently: 11 were missing), every
public name of `slom_mj` is in it, and every public method and property of a public class
has a docstring."""
import importlib
import inspect
import re
from pathlib import Path

import slom_mj

API = Path(__file__).resolve().parent.parent / "docs" / "api.md"
DIRECTIVE = re.compile(r"\.\. (autoclass|autofunction|autodata|autoexception):: (\S+)"
                       r"((?:\n   :members: [^\n]*(?:\n      [^\n]*)*)?)")


def _entries():
    out = []
    for kind, target, members in DIRECTIVE.findall(API.read_text()):
        names = [m.strip() for m in members.replace(":members:", "").replace("\n", " ").split(",") if m.strip()]
        out.append((kind, target, names))
    return out


def _resolve(path: str):
    parts = path.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        for p in parts[i:]:
            obj = getattr(obj, p)
        return obj
    raise ImportError(path)


def _doc(cls, name: str) -> str:
    """The docstring autodoc would show for a member (a property's from its getter)."""
    static = inspect.getattr_static(cls, name)
    f = static.fget if isinstance(static, property) else getattr(static, "__func__", static)
    return (getattr(f, "__doc__", None) or "").strip()


def test_every_name_the_reference_asks_for_exists_and_has_a_docstring():
    entries = _entries()
    assert len(entries) > 40
    missing = []
    for kind, target, members in entries:
        obj = _resolve(target)
        if kind != "autodata" and not (obj.__doc__ or "").strip():
            missing.append(target)
        for m in members:
            if not hasattr(obj, m) or not _doc(obj, m):
                missing.append(f"{target}.{m}")
    assert missing == []


def _public_methods(cls):
    for name, value in vars(cls).items():
        if name.startswith("_"):
            continue
        if isinstance(value, (property, staticmethod, classmethod)) or inspect.isfunction(value):
            yield name


def test_every_public_name_is_in_the_reference_with_its_methods_documented():
    documented = {id(_resolve(t)) for _, t, _ in _entries()}
    absent, undocumented = [], []
    for name in slom_mj.__all__:
        if name.startswith("__"):
            continue
        obj = getattr(slom_mj, name)
        if inspect.ismodule(obj):
            continue
        if id(obj) not in documented:
            absent.append(name)
        if inspect.isclass(obj):
            undocumented += [f"{name}.{m}" for m in _public_methods(obj) if not _doc(obj, m)]
    assert absent == [] and undocumented == []


def test_the_check_finds_what_autodoc_would_drop():
    class Bare:
        def method(self):
            return 1

        @property
        def value(self):
            return 2
    assert list(_public_methods(Bare)) == ["method", "value"]
    assert _doc(Bare, "method") == "" and _doc(Bare, "value") == ""
