"""Strides per second of the reference engine at the tolerance the tests use (rtol 1e-10).

    python benchmarks/reference_strides.py [--n 50]     -> one JSON object
"""
import argparse
import json
import statistics
import time

from slom_mj.reference import ReferenceEngine
from slom_mj.stride import Inputs, State


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=50)
    ap.add_argument("--rtol", type=float, default=1e-10)
    args = ap.parse_args(argv)
    engine = ReferenceEngine(rtol=args.rtol)
    state = State(1.39924, 2.91937, 0.14544)
    engine.stride(state, Inputs(0.05))  # warm up
    times = []
    for _ in range(args.n):
        t = time.perf_counter()
        engine.stride(state, Inputs(0.05))
        times.append(time.perf_counter() - t)
    med = statistics.median(times)
    print(json.dumps(dict(benchmark="reference_strides", rtol=args.rtol, n=args.n,
                          median_ms=1e3 * med, min_ms=1e3 * min(times),
                          strides_per_s=1.0 / med, target_ms=15.0, meets_target=med <= 0.015)))


if __name__ == "__main__":
    main()
