"""What a user waits for when the main job starts: the interpreter, the imports, the pool and
the search, each a median of interleaved rounds in one run.

    python benchmarks/startup.py [--rounds 3] [--quick]      -> one JSON object

The job is the README's main one (`python -m slom_mj.basin`: the classical LQR against the
four steps on the MuJoCo and reference engines), on the machine's cores and on one process;
its search time is the `wall_s` it reports itself, so the rest of its wall time is the
interpreter, the imports and the process pool (with --workers 1: no pool).  --quick: one
round of a small job (the LQR on the reference engine at 1 cm): that the benchmark runs.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from _flags import positive_int, quick_sets

JOB = ["-m", "slom_mj.basin", "--json"]
QUICK_JOB = ["-m", "slom_mj.basin", "--json", "--engine", "reference", "--resolution", "0.01"]


def timed(args: list[str]) -> tuple[float, dict | None]:
    t = time.perf_counter()
    r = subprocess.run([sys.executable, *args], capture_output=True, text=True, check=True)
    wall = time.perf_counter() - t
    out = json.loads(r.stdout) if r.stdout.strip().startswith("{") else None
    return wall, out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rounds", type=positive_int, default=3)
    ap.add_argument("--quick", action="store_true", help="one round of a small job (seconds)")
    args = ap.parse_args(argv)
    quick_sets(ap, args, "rounds", argv=argv)
    rounds = 1 if args.quick else args.rounds
    job = QUICK_JOB if args.quick else JOB
    cases = {"interpreter": ["-c", "pass"],
             "imports": ["-c", "import slom_mj.basin.cli"],
             "job": job,
             "job_one_process": job + ["--workers", "1"]}
    walls: dict[str, list[float]] = {k: [] for k in cases}
    search: dict[str, list[float]] = {"job": [], "job_one_process": []}
    for _ in range(rounds):                    # interleaved: the machine's load falls on all alike
        for name, a in cases.items():
            wall, out = timed(a)
            walls[name].append(wall)
            if out is not None:
                search[name].append(float(out["wall_s"]))
    med = {k: statistics.median(v) for k, v in walls.items()}
    s = {k: statistics.median(v) for k, v in search.items()}
    print(json.dumps(dict(
        benchmark="startup", quick=args.quick, rounds=rounds, cores=os.cpu_count(),
        job=" ".join(["python", *job]),
        interpreter_s=med["interpreter"], imports_s=med["imports"] - med["interpreter"],
        job_wall_s=med["job"], job_search_s=s["job"],
        job_pool_and_rest_s=med["job"] - med["imports"] - s["job"],
        one_process_wall_s=med["job_one_process"], one_process_search_s=s["job_one_process"],
        target_warm_wall_s=3.0)))


if __name__ == "__main__":
    from slom_mj.program import script
    raise SystemExit(script(main))
