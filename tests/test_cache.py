"""The disk cache of designs (slom_mj.cache): a design read back is the computed one to the
bit; an entry of another request, another code, or torn, is never used; the cache off, or a
folder that cannot be written, changes nothing but the speed; and processes that write and
read one entry at once never see half of it."""
from __future__ import annotations

import json
import multiprocessing as mp
import subprocess
import sys

import numpy as np
import pytest

from slom_mj import cache
from slom_mj.controllers import registry
from slom_mj.params import Params

ENGINE_DESIGN = registry._engine_design.__wrapped__     # without the once-a-process memo


@pytest.fixture
def folder(tmp_path, monkeypatch):
    monkeypatch.setenv("SLOM_MJ_CACHE", str(tmp_path / "cache"))
    return tmp_path / "cache" / "design"


@pytest.fixture
def computed(monkeypatch):
    """Counts the fixed-point searches (the designs computed, not read)."""
    import slom_mj.analysis as analysis
    calls = []
    real = analysis.nominal_fixed_point

    def counting(*a, **k):
        calls.append(a[0])
        return real(*a, **k)
    monkeypatch.setattr(analysis, "nominal_fixed_point", counting)
    return calls


def _numbers(design) -> list:
    return [design.A.tolist(), design.B.tolist(), design.x_bar.tolist(), design.u_bar.tolist()]


@pytest.mark.parametrize("source, inputs", [("reference", ("ds",)), ("mujoco", ("ds", "tau"))])
def test_a_design_read_back_is_the_computed_one_to_the_bit(folder, computed, source, inputs):
    p = Params()
    first, rmap1 = ENGINE_DESIGN(source, p, inputs)
    assert computed == [source] and len(list(folder.glob("*.json"))) == 1
    second, rmap2 = ENGINE_DESIGN(source, p, inputs)
    assert computed == [source]                       # read, not computed
    assert _numbers(second) == _numbers(first)        # floats compared exactly
    assert (second.inputs, second.source) == (first.inputs, first.source)
    # the return map the recipes stride on is the same map about the same nominal input
    assert (rmap2.inputs, rmap2.nominal, rmap2.engine.name) == (rmap1.inputs, rmap1.nominal, rmap1.engine.name)


def test_another_request_or_other_code_is_another_entry(folder, computed, monkeypatch):
    ENGINE_DESIGN("reference", Params(), ("ds",))
    ENGINE_DESIGN("reference", Params(K_s=2100.0), ("ds",))
    ENGINE_DESIGN("reference", Params(), ("tau",))
    assert len(computed) == 3 and len(list(folder.glob("*.json"))) == 3
    monkeypatch.setattr(cache, "fingerprint", lambda: "other code")
    ENGINE_DESIGN("reference", Params(), ("ds",))
    assert len(computed) == 4 and len(list(folder.glob("*.json"))) == 4


def test_the_fingerprint_follows_every_source_file(monkeypatch, tmp_path):
    """A copy of the package with one byte of a model file changed has another fingerprint."""
    import shutil
    import slom_mj
    from slom_mj import controllers, models
    root = tmp_path / "copy"
    for module in (slom_mj, controllers, models):
        src = __import__("pathlib").Path(module.__file__).parent
        shutil.copytree(src, root / module.__name__.split(".")[-1],
                        ignore=shutil.ignore_patterns("__pycache__", "_native"))
    code = ("import sys; sys.path.insert(0, %r); import slom_mj, slom_mj.cache as c; "
            "assert slom_mj.__file__.startswith(%r); print(c.fingerprint())" % (str(root), str(root)))
    before = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    xml = root / "models" / "stance.xml"
    xml.write_text(xml.read_text().replace("<!--", "<!-- ", 1))
    after = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert before.strip() and after.strip() and before != after


def test_the_fingerprint_follows_numbas_settings():
    """numba's settings from the environment (here its optimisation level) name other code."""
    import os
    code = "import slom_mj.cache as c; print(c.fingerprint())"
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    runs = [subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                           env=dict(env, **extra)).stdout for extra in ({}, {}, {"NUMBA_OPT": "0"})]
    assert runs[0].strip() and runs[0] == runs[1] != runs[2]


@pytest.mark.parametrize("damage", ["truncated", "not json", "another request", "wrong shape", "not finite",
                                    "edited number"])
def test_a_damaged_entry_is_computed_again_and_written_whole(folder, computed, damage):
    p = Params()
    good, _ = ENGINE_DESIGN("reference", p, ("ds",))
    (path,) = folder.glob("*.json")
    text = path.read_text()
    entry = json.loads(text)
    if damage == "truncated":
        path.write_text(text[: len(text) // 2])
    elif damage == "not json":
        path.write_text("{nonsense")
    elif damage == "another request":
        entry["request"]["params"] = entry["request"]["params"].replace("2000.0", "2100.0")
        path.write_text(json.dumps(entry))
    elif damage == "wrong shape":
        entry["value"]["A"] = entry["value"]["A"][:2]
        path.write_text(json.dumps(entry))
    elif damage == "edited number":           # valid JSON, the same key and request, one number changed
        entry["value"]["A"][0][0] += 1e-9
        path.write_text(json.dumps(entry))
    else:
        assert repr(float(good.x_bar[0])) in text
        path.write_text(text.replace(repr(float(good.x_bar[0])), "1e999", 1))
    again, _ = ENGINE_DESIGN("reference", p, ("ds",))
    assert len(computed) == 2 and _numbers(again) == _numbers(good)
    assert json.loads(path.read_text()) == json.loads(text)      # rewritten whole


def test_the_cache_off_or_unwritable_changes_nothing_but_the_speed(tmp_path, monkeypatch, computed):
    p = Params()
    monkeypatch.setenv("SLOM_MJ_CACHE", "off")
    off, _ = ENGINE_DESIGN("reference", p, ("ds",))
    blocker = tmp_path / "a file"
    blocker.write_text("")
    monkeypatch.setenv("SLOM_MJ_CACHE", str(blocker))          # a folder that cannot be made
    unwritable, _ = ENGINE_DESIGN("reference", p, ("ds",))
    ENGINE_DESIGN("reference", p, ("ds",))
    assert len(computed) == 3 and _numbers(off) == _numbers(unwritable)
    assert not list(tmp_path.rglob("*.json"))


def _writer(folder: str, value: dict, stop, written) -> None:
    import os
    os.environ["SLOM_MJ_CACHE"] = folder
    while not stop.is_set():
        cache.store("design", {"r": 1}, value)
        with written.get_lock():
            written.value += 1


def test_readers_never_see_half_an_entry_while_processes_write_it(tmp_path, monkeypatch):
    """Two processes rewrite one large entry over and over while this one reads it: once
    the first write is done, every read is the whole entry, never a part of it, nor a gap
    (a torn entry would read as none: correct, but computed again)."""
    monkeypatch.setenv("SLOM_MJ_CACHE", str(tmp_path))
    value = {"A": np.random.default_rng(0).normal(size=(200, 200)).tolist()}
    ctx = mp.get_context("spawn")
    stop, written = ctx.Event(), ctx.Value("i", 0)
    writers = [ctx.Process(target=_writer, args=(str(tmp_path), value, stop, written)) for _ in range(2)]
    for w in writers:
        w.start()
    try:
        while written.value < 1:                      # the first entry is whole
            assert all(w.is_alive() for w in writers), "a writer died"
        reads = 0
        while reads < 100 or written.value < 20:      # until both reads and writes have happened
            assert cache.load("design", {"r": 1}) == value
            reads += 1
            assert all(w.is_alive() for w in writers), "a writer died"
    finally:
        stop.set()
        for w in writers:
            w.join(30)
    assert all(w.exitcode == 0 for w in writers)
    assert cache.load("design", {"r": 1}) == value
    assert not list(tmp_path.rglob("*.tmp"))          # no temporary file left behind
