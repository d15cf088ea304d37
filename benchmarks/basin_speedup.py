"""Parallel speed-up of the basin sweep: the same sweep with 1 and 2 worker processes, in
one run (target: at least 1.8x on 2 cores).

    python benchmarks/basin_speedup.py [--quick]     -> one JSON object

--quick: one controller at 1 cm (seconds): that the benchmark runs.
"""
import argparse
import json
import os
import subprocess
import sys
import time

SWEEP = ["--engine", "reference", "--controller", "lqr", "--controller", "pole", "--controller", "dsmc-sat",
         "--controller", "current-theta", "--resolution", "0.001", "--json"]


QUICK = ["--engine", "reference", "--controller", "lqr", "--resolution", "0.01", "--json"]


def timed(workers: int, sweep=SWEEP) -> tuple[float, list]:
    t = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "slom_mj.basin", *sweep, "--workers", str(workers)],
                       capture_output=True, text=True, check=True)
    return time.perf_counter() - t, json.loads(r.stdout)["rows"]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="one controller at 1 cm (seconds)")
    args = ap.parse_args(argv)
    sweep = QUICK if args.quick else SWEEP
    t1, rows1 = timed(1, sweep)
    t2, rows2 = timed(2, sweep)
    same = sorted((r["controller"], r["disturbance"], r["height"]) for r in rows1) == \
        sorted((r["controller"], r["disturbance"], r["height"]) for r in rows2)
    print(json.dumps(dict(benchmark="basin_speedup", cores=os.cpu_count(), wall_1_worker_s=t1,
                          wall_2_workers_s=t2, speedup=t1 / t2, target=1.8, same_results=same,
                          quick=args.quick)))


if __name__ == "__main__":
    from slom_mj.program import script
    raise SystemExit(script(main))
