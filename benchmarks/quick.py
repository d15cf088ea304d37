"""Every benchmark in its short mode, so that a benchmark that breaks fails CI: runs each
`benchmarks/*.py --quick` (outputs under a temporary folder) and checks that its standard
output is one strict JSON object (no NaN or Infinity).  `.ci/run` runs this.  A benchmark
of an optional extra that is not installed (ppo: stable-baselines3) prints ``"ran": false``
and its reason, listed under not_run.

    python benchmarks/quick.py [--only NAME ...]     -> one JSON object: each benchmark's seconds
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
# the --out a benchmark writes to, where it has one (the quick run writes under a temporary folder)
OUT = {"friction_basins": "friction", "timestep_convergence": "timestep_convergence.png"}


def strict(text: str) -> dict:
    def refuse(name):
        raise ValueError(f"{name} is not JSON")
    value = json.loads(text, parse_constant=refuse)
    if not isinstance(value, dict):
        raise ValueError("not one JSON object")
    return value


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--only", action="append", default=None, help="run only this benchmark (repeatable)")
    args = ap.parse_args(argv)
    # every script but this one; _flags.py is their shared flag types, not a benchmark
    names = sorted(p.stem for p in HERE.glob("*.py") if p.stem != "quick" and not p.stem.startswith("_"))
    if args.only:
        unknown = sorted(set(args.only) - set(names))
        if unknown:
            ap.error(f"no benchmark named {unknown[0]!r}; choose from {', '.join(names)}")
        names = [n for n in names if n in args.only]
    seconds, failed, not_run = {}, [], {}
    env = dict(os.environ, MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            cmd = [sys.executable, str(HERE / f"{name}.py"), "--quick"]
            if name in OUT:
                cmd += ["--out", str(Path(tmp) / OUT[name])]
            t0 = time.perf_counter()
            r = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp, env=env)
            seconds[name] = round(time.perf_counter() - t0, 1)
            try:
                if r.returncode != 0:
                    raise ValueError(f"exit status {r.returncode}")
                result = strict(r.stdout)
                if result.get("ran") is False:     # a benchmark of an optional extra CI does not install
                    not_run[name] = result.get("reason", "")
            except ValueError as exc:
                tail = "\n".join((r.stderr or r.stdout).strip().splitlines()[-5:])
                failed.append(name)
                print(f"benchmark {name} --quick failed ({exc}):\n{tail}", file=sys.stderr)
    print(json.dumps(dict(benchmark="quick", seconds=seconds, failed=failed, not_run=not_run)))
    return 1 if failed else 0


if __name__ == "__main__":
    from slom_mj.program import script
    raise SystemExit(script(main))
