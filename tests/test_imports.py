"""No import cycle anywhere in the package: the graph of module-level imports (read from the
source, every statement outside a function) has no cycle, and every module imports on its
own in a fresh interpreter (a cycle once made `import slom_mj.reference_compiled` fail with
"cannot import name ... from partially initialized module")."""
import ast
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import slom_mj

PACKAGE = Path(slom_mj.__file__).resolve().parent


def _modules() -> dict[str, Path]:
    """Every module of the package by dotted name (controllers and models included)."""
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE).with_suffix("")
        parts = ["slom_mj", *rel.parts]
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


def import_graph() -> dict[str, set[str]]:
    mods = _modules()
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for name, path in mods.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node in _top_level_imports(ast.parse(path.read_text(), str(path))):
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
