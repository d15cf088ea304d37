"""How close each engine's stride is to its floor, measured side by side in one run.

* reference: the compiled stride against the scipy path it ports (the same strides,
  interleaved, medians of rounds);
* mujoco and mujoco-contact: each stride against the C floor of its own steps: every
  stepping call of a stride, on every model it steps (flight and, for mujoco, the pinned
  stance), is recorded with the full state before it, then replayed from those states as
  bare calls with timers off: mj_step(nstep=...), and the C loop of the tracked flight
  steps (phase2.c's slom_tracked_steps: mj_step1 and mj_step2 with each step's leg force
  and wheel torque between them, whose work is part of the step), 20 strides and 20
  replays a round, the median of the rounds' ratios; also the same stride stepped in
  Python; and the compliant stride's cost over the rigid one's (their rounds interleaved);
* --table: the full basin table (every controller of chapters 3-5, four disturbances) at
  --resolution on each engine, from an empty store, on --workers workers: wall times.

    python benchmarks/floors.py [--rounds 7] [--table] [--resolution 0.001] [--workers 2]
                                                                     -> one JSON object
"""
from __future__ import annotations

import argparse
import ctypes
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import mujoco
import numpy as np

from slom_mj.mujoco_engine import MuJoCoEngine, contact_stride, flight, landing, native, pinned, rigid_stride
from slom_mj.params import Params
from slom_mj.reference import ReferenceEngine, ScipyReferenceEngine
from slom_mj.stride import Inputs, State
from _flags import positive_float, positive_int, quick_sets



def cases():
    """The reference fixed points at Delta s = 0.05 and 0.15 m, and from the first a
    rotor stride (triangle profile) onto a 5 cm lower ground."""
    from slom_mj.analysis import nominal_fixed_point
    x5 = nominal_fixed_point(ReferenceEngine(), ds=0.05)[1].x
    x15 = nominal_fixed_point(ReferenceEngine(), ds=0.15)[1].x
    return [(State(*x5), Inputs(0.05), 0.0, "step"), (State(*x15), Inputs(0.15), 0.0, "step"),
            (State(*x5, w_r=10.0), Inputs(0.05, 1.0), -0.05, "triangle")]


def _time(fn, n: int) -> float:
    t = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t) / n


def reference(rounds: int) -> dict:
    out = []
    for state, inputs, H, profile in cases():
        p = Params(torque_profile=profile)
        fast, slow = ReferenceEngine(p), ScipyReferenceEngine(p)
        fast.stride(state, inputs, H)
        f_t, s_t = [], []
        for _ in range(rounds):   # interleaved: both see the same machine noise
            f_t.append(_time(lambda: fast.stride(state, inputs, H), 200))
            s_t.append(_time(lambda: slow.stride(state, inputs, H), 5))
        a, b = fast.stride(state, inputs, H), slow.stride(state, inputs, H)
        diff = float(np.max(np.abs(np.r_[a.state.x, a.state.w_r] - np.r_[b.state.x, b.state.w_r])))
        fm, sm = statistics.median(f_t), statistics.median(s_t)
        out.append(dict(ds=inputs.ds, tau=inputs.tau, H=H, profile=profile, compiled_ms=1e3 * fm,
                        scipy_ms=1e3 * sm, speedup=sm / fm, max_state_difference=diff))
    speedup = statistics.median(c["speedup"] for c in out)
    return dict(cases=out, median_speedup=speedup, target_speedup=50.0, meets_target=speedup >= 50.0)


class _Recorder:
    """Wraps mujoco.mj_step and the native library's tracked steps (slom_tracked_steps):
    keeps, per call, the model stepped, its full state, its flags and integrator, the
    terrain position (on the flight model) and nstep (None for the tracked steps, whose
    count the userdata holds).  A stride of the "mujoco" engine steps two models (flight:
    models/slom.xml; stance: models/stance.xml), one of "mujoco-contact" only the first."""

    SPEC = mujoco.mjtState.mjSTATE_FULLPHYSICS | mujoco.mjtState.mjSTATE_USER

    def __init__(self, e: MuJoCoEngine, lib):
        self.e, self.calls, self.real, self.lib = e, [], mujoco.mj_step, lib
        self.real_tracked = lib.slom_tracked_steps
        self.tracked_steps = 0

    def _keep(self, m, d, nstep):
        s = np.empty(mujoco.mj_stateSize(m, self.SPEC))
        mujoco.mj_getState(m, d, s, self.SPEC)
        g = self.e.dev.world.g_terrain if m is self.e.model else None
        self.calls.append((m, s, (m.opt.disableflags, m.opt.integrator), None if g is None else m.geom_pos[g].copy(),
                           nstep))

    def __call__(self, m, d, nstep=1):
        self._keep(m, d, nstep)
        return self.real(m, d, nstep)

    def tracked(self, m_ptr, d_ptr, out):
        e = self.e
        self._keep(e.model, e.data, None)
        code = self.real_tracked(m_ptr, d_ptr, out)
        self.tracked_steps += int(out[0])
        return code

    def __enter__(self):
        mujoco.mj_step = self
        self.lib.slom_tracked_steps = self.tracked
        return self

    def __exit__(self, *exc):
        mujoco.mj_step = self.real
        self.lib.slom_tracked_steps = self.real_tracked


def mujoco_floor(rounds: int, name: str = "mujoco") -> dict:
    """The stride of the MuJoCo engine `name` against the C floor of the stepping calls it
    makes, on every model it steps."""
    from slom_mj.engines import make_engine
    e = make_engine(name)
    state, inputs = State(1.39919415, 2.9190179, 0.14547024), Inputs(0.05)
    e.stride(state, inputs)
    lib = native.library()
    if lib is None:
        raise RuntimeError("the native library did not build: no C floor to measure")
    # the stride, the stances' loops and phase 3 in Python, so that their stepping calls are seen
    pinned.C_STANCE = landing.C_STANCE = flight.C_PHASE3 = rigid_stride.C_STRIDE = contact_stride.C_STRIDE = False
    try:
        with _Recorder(e, lib) as rec:
            e.stride(state, inputs)
    finally:
        pinned.C_STANCE = landing.C_STANCE = flight.C_PHASE3 = rigid_stride.C_STRIDE = contact_stride.C_STRIDE = True
    datas = {id(e.model): e.data}
    if e.pinned is not None:
        datas[id(e.pinned.model)] = e.pinned.data
    steps = {"flight": rec.tracked_steps}
    for m, *_, nstep in rec.calls:
        if nstep is not None:
            key = "flight" if m is e.model else "stance"
            steps[key] = steps.get(key, 0) + nstep
    out = (ctypes.c_double * 1)()

    def replay() -> float:
        total = 0.0
        with native.stepping():
            for m, s, flags, pos, nstep in rec.calls:
                d = datas[id(m)]
                mujoco.mj_setState(m, d, s, rec.SPEC)
                m.opt.disableflags, m.opt.integrator = flags
                if pos is not None:
                    m.geom_pos[e.dev.world.g_terrain] = pos
                if nstep is None:
                    ptrs = ctypes.c_void_p(m._address), ctypes.c_void_p(d._address)
                    t = time.perf_counter()
                    lib.slom_tracked_steps(*ptrs, out)
                else:
                    t = time.perf_counter()
                    mujoco.mj_step(m, d, nstep)
                total += time.perf_counter() - t
        return total

    stride_t, python_t, floor_t = [], [], []
    for _ in range(rounds):
        # 20 strides, then 20 replays of their floor: a round's ratio, both run warm and
        # side by side (the machine's speed drifts between rounds)
        stride_t.append(_time(lambda: e.stride(state, inputs), 20))
        floor_t.append(statistics.median(replay() for _ in range(20)))
        native._state["lib"] = None            # the stride stepped in Python, for comparison
        try:
            python_t.append(_time(lambda: e.stride(state, inputs), 5))
        finally:
            native._state["lib"] = lib
    s, py, fl = (statistics.median(x) for x in (stride_t, python_t, floor_t))
    ratio = statistics.median(a / b for a, b in zip(stride_t, floor_t))    # each round's own ratio
    return dict(engine=name, steps=steps, stepping_calls=len(rec.calls), stride_ms=1e3 * s,
                python_loops_ms=1e3 * py, floor_ms=1e3 * fl, ratio_to_floor=ratio,
                python_loops_ratio_to_floor=py / fl, native_library=True, target_ratio=1.1,
                meets_target=ratio <= 1.1)


def contact_to_mujoco(rounds: int) -> float:
    """The compliant stride's time over the rigid one's, from the same state: the median of
    rounds of 20 strides each, the engines alternating."""
    from slom_mj.engines import make_engine
    state, inputs = State(1.39919415, 2.9190179, 0.14547024), Inputs(0.05)
    rigid, contact = make_engine("mujoco"), make_engine("mujoco-contact")
    rigid.stride(state, inputs), contact.stride(state, inputs)
    ratios = []
    for k in range(rounds):
        pair = (rigid, contact) if k % 2 == 0 else (contact, rigid)
        t = {id(e): _time(lambda e=e: e.stride(state, inputs), 20) for e in pair}
        ratios.append(t[id(contact)] / t[id(rigid)])
    return statistics.median(ratios)


def table(engine: str, resolution: float, workers: int) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "table.jsonl")
        t = time.perf_counter()
        r = subprocess.run([sys.executable, "-m", "slom_mj.basin", "--controller", "all", "--engine", engine,
                            "--resolution", str(resolution), "--workers", str(workers), "--json",
                            "--out", out], capture_output=True, text=True)
        wall = time.perf_counter() - t
        if r.returncode not in (0, 1):
            raise RuntimeError(r.stderr[-2000:])
        rows = json.loads(r.stdout)["rows"]
        strides = sum(row.get("strides", 0) for row in rows)
    return dict(engine=engine, wall_s=wall, rows=len(rows), runs=sum(row["runs"] for row in rows),
                strides=strides, rows_data=[{k: row[k] for k in ("controller", "disturbance", "height", "gaps", "runs", "strides")}
                                            for row in rows])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rounds", type=positive_int, default=7)
    ap.add_argument("--quick", action="store_true", help="one round (seconds): that the benchmark runs")
    ap.add_argument("--table", action="store_true", help="also time the full basin table on both engines")
    ap.add_argument("--resolution", type=positive_float, default=0.001)
    ap.add_argument("--workers", type=positive_int, default=2)
    args = ap.parse_args(argv)
    quick_sets(ap, args, "rounds", argv=argv)
    if args.quick:
        args.rounds = 1
    out = dict(benchmark="floors", reference=reference(args.rounds), mujoco=mujoco_floor(args.rounds),
               mujoco_contact=mujoco_floor(args.rounds, "mujoco-contact"))
    # the compliant stride's cost beside the rigid MuJoCo stride's, their rounds interleaved
    # (the two engines' own measurements above run minutes apart, while the machine's speed moves)
    out["contact_to_mujoco_stride"] = contact_to_mujoco(args.rounds)
    if args.table:
        out["table"] = {e: table(e, args.resolution, args.workers) for e in ("reference", "mujoco")}
        total = sum(t["wall_s"] for t in out["table"].values())
        out["table_total_s"] = total
        out["table_targets"] = dict(total_s=300, reference_s=30,
                                    meets=total <= 300 and out["table"]["reference"]["wall_s"] <= 30)
    print(json.dumps(out))


if __name__ == "__main__":
    from slom_mj.program import script
    raise SystemExit(script(main))
