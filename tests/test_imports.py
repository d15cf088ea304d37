"""No import cycle anywhere in the package: the graph of module-level imports (read from the
source, every statement outside a function) has no cycle, and every module imports on its
own in a fresh interpreter (a cycle once made `import slom_mj.reference_compiled` fail with
"cannot import name ... from partially initialized module").

The package installs plain files: the top-level controllers/ and models/ become
slom_mj.controllers and slom_mj.models through pyproject.toml's package-dir, with no
symbolic link in the checkout or the wheel."""
import ast
import importlib.util
import os
import shutil
import stat
import subprocess
import sys
import zipfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import slom_mj
import slom_mj.controllers
import slom_mj.models

PACKAGE = Path(slom_mj.__file__).resolve().parent
ROOT = Path(__file__).resolve().parent.parent
# where each package's files are: in a checkout controllers/ and models/ sit beside slom_mj/
PACKAGES = {"slom_mj": PACKAGE,
            "slom_mj.controllers": Path(slom_mj.controllers.__file__).resolve().parent,
            "slom_mj.models": Path(slom_mj.models.__file__).resolve().parent}


def _modules() -> dict[str, Path]:
    """Every module of the package by dotted name (controllers and models included)."""
    out = {}
    for package, folder in PACKAGES.items():
        for path in sorted(folder.rglob("*.py")):
            rel = path.relative_to(folder).with_suffix("")
            parts = [*package.split("."), *rel.parts]
            if parts[-1] == "__init__":
                parts = parts[:-1]
            if "__pycache__" not in parts:
                out[".".join(parts)] = path
    return out


def _top_level_imports(tree: ast.Module):
    """Import statements that run when the module is imported: those outside any function
    (inside if/try blocks too); imports inside functions run later, on a call."""
    stack = list(tree.body)
    while stack:
        node = stack.pop()
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node
        elif not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            stack.extend(ast.iter_child_nodes(node))


def _every_import(tree: ast.Module):
    """Every import statement, those inside functions too (they run on a call, but a lower
    layer that imports upward, however late, ties the layers into one loop)."""
    for node in ast.walk(tree):
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node


def import_graph(inside_functions: bool = False) -> dict[str, set[str]]:
    mods = _modules()
    graph: dict[str, set[str]] = {m: set() for m in mods}
    statements = _every_import if inside_functions else _top_level_imports
    for name, path in mods.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node in statements(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            else:
                base = package.split(".")
                if node.level:
                    base = base[: len(base) - node.level + 1]
                    target = ".".join(base + ([node.module] if node.module else []))
                else:
                    target = node.module
                targets = [f"{target}.{a.name}" if f"{target}.{a.name}" in mods else target
                           for a in node.names]
            graph[name].update(t for t in targets if t in mods and t != name)
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, on, stack, out, counter = {}, {}, set(), [], [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_the_module_import_graph_has_no_cycle():
    graph = import_graph()
    assert len(graph) > 50 and "slom_mj.reference.engine" in graph["slom_mj.reference"]
    assert _cycles(graph) == []


def test_no_layer_imports_upward_even_inside_a_function():
    """The graph of every import, those inside functions counted, has no cycle: the
    parameters know nothing of MuJoCo (reading a model file's numbers lives with the model),
    the engine registry reads the MuJoCo engines' option ranges from the MuJoCo engine, and
    the design cache finds the controllers' files without importing them."""
    graph = import_graph(inside_functions=True)
    assert "slom_mj.mujoco_engine.file_params" in graph["slom_mj.cli"]       # a function-level import, counted
    assert not any(m.startswith("slom_mj.mujoco_engine") for m in graph["slom_mj.params"])
    assert _cycles(graph) == []


def test_the_registry_and_the_options_do_not_load_mujoco():
    """The engine registry and the MuJoCo engines' options import without MuJoCo (the
    package's names load on first use)."""
    code = ("import sys, slom_mj.engines, slom_mj.mujoco_engine.options, slom_mj.params; "
            "print('mujoco' in sys.modules)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and r.stdout.strip() == "False", (r.stdout, r.stderr)


def test_the_cycle_check_finds_a_cycle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def test_every_module_imports_on_its_own_in_a_fresh_interpreter():
    names = [m for m in _modules() if not m.endswith("__main__")]

    def fresh(name):
        proc = subprocess.run([sys.executable, "-c", f"import {name}"], capture_output=True, text=True,
                              timeout=300)
        return name, proc.returncode, proc.stderr.strip().splitlines()[-1:] if proc.returncode else []
    with ThreadPoolExecutor(2) as pool:
        failed = [r for r in pool.map(fresh, names) if r[1] != 0]
    assert failed == []


def _links(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_symlink())


def test_controllers_and_models_are_the_checkouts_own():
    """In a checkout, slom_mj.controllers and slom_mj.models are the folders beside slom_mj/
    (a finder in slom_mj/__init__.py maps exactly these two names), whatever else is
    installed; the checkout's other folders are not made part of the package."""
    if (PACKAGE.parent / "controllers" / "__init__.py").is_file():
        assert PACKAGES["slom_mj.controllers"] == PACKAGE.parent / "controllers"
        assert PACKAGES["slom_mj.models"] == PACKAGE.parent / "models"
        for other in ("tests", "benchmarks", "docs", "slom_mj"):
            assert importlib.util.find_spec(f"slom_mj.{other}") is None, other
    assert (PACKAGES["slom_mj.models"] / "scene.xml").is_file()


def test_the_wheel_has_controllers_and_models_as_plain_files(tmp_path):
    """The wheel holds slom_mj/controllers and slom_mj/models (package-dir maps the top-level
    folders there) and no symbolic link, nor does the checkout's slom_mj/.  The wheel is
    built from a copy, so that nothing is written into the checkout; where no bdist_wheel
    command is installed (setuptools before 70.1 without the wheel package), the tree
    setuptools' build_py makes, which is what the wheel packs, is checked instead."""
    assert _links(ROOT / "slom_mj") == []
    src = tmp_path / "src"
    src.mkdir()
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy2(ROOT / name, src / name)
    for name in ("slom_mj", "controllers", "models"):
        shutil.copytree(ROOT / name, src / name, symlinks=True,
                        ignore=shutil.ignore_patterns("__pycache__", "_native"))
    env = dict(os.environ, PIP_DISABLE_PIP_VERSION_CHECK="1")
    if importlib.util.find_spec("wheel") or importlib.util.find_spec("setuptools.command.bdist_wheel"):
        out = tmp_path / "dist"
        r = subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation",
                            "-w", str(out), str(src)], capture_output=True, text=True, timeout=300, env=env)
        assert r.returncode == 0, r.stderr
        [wheel] = out.glob("slom_mj-*.whl")
        with zipfile.ZipFile(wheel) as z:
            names = set(z.namelist())
            links = [i.filename for i in z.infolist() if stat.S_ISLNK(i.external_attr >> 16)]
    else:
        lib = tmp_path / "lib"
        r = subprocess.run([sys.executable, "-c", "from setuptools import setup; setup()", "-q",
                            "build_py", "--build-lib", str(lib)], capture_output=True, text=True, timeout=300,
                           cwd=src, env=env)
        assert r.returncode == 0, r.stderr
        names = {p.relative_to(lib).as_posix() for p in lib.rglob("*")}
        links = _links(lib)
    for name in ("slom_mj/__init__.py", "slom_mj/controllers/__init__.py", "slom_mj/controllers/catalog.py",
                 "slom_mj/models/__init__.py", "slom_mj/models/scene.xml", "slom_mj/models/slom.xml",
                 "slom_mj/models/stance.xml"):
        assert name in names, name
    assert not any(n.startswith(("controllers/", "models/")) for n in names)
    assert links == []
