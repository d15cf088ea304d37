"""Parallel speed-up of the basin sweep: the same sweep with 1 and 2 worker processes, in
one run (target: at least 1.8x on 2 cores).

    python benchmarks/basin_speedup.py        -> one JSON object
"""
import json
import os
import subprocess
import sys
import time

SWEEP = ["--engine", "reference", "--controller", "lqr", "--controller", "pole", "--controller", "dsmc-sat",
         "--controller", "current-theta", "--resolution", "0.001", "--json"]


def timed(workers: int) -> tuple[float, list]:
    t = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "slom_mj.basin", *SWEEP, "--workers", str(workers)],
                       capture_output=True, text=True, check=True)
    return time.perf_counter() - t, json.loads(r.stdout)["rows"]


def main():
    t1, rows1 = timed(1)
    t2, rows2 = timed(2)
    same = sorted((r["controller"], r["disturbance"], r["height"]) for r in rows1) == \
        sorted((r["controller"], r["disturbance"], r["height"]) for r in rows2)
    print(json.dumps(dict(benchmark="basin_speedup", cores=os.cpu_count(), wall_1_worker_s=t1,
                          wall_2_workers_s=t2, speedup=t1 / t2, target=1.8, same_results=same)))


if __name__ == "__main__":
    main()
