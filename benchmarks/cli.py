"""CLI start-up: wall time and CPU time (user + sys of the child) of `armtwin fk`, `ik`, `simulate` and
`tp check`, cold (no compiled kernels on disk: numba compiles them, and the command says so) and warm (the
kernels load from the disk cache), against a bare `python -c "import numpy"` in the same run (what any numpy
program pays before it does anything), each warm time also as a ratio to it.

Run: make bench, or python benchmarks/cli.py [--json] [--repeats N] [--no-bytecode-cache]. Each command gets
an empty cache folder of its own (NUMBA_CACHE_DIR), so its first run is cold and the cache of the installed
package is left alone. Python writes and reads its bytecode cache (__pycache__) as on any installation, also
where the environment sets PYTHONDONTWRITEBYTECODE; --no-bytecode-cache keeps that setting (then every run
compiles armtwin's sources anew: about 0.1 s more per command). The best of the warm runs counts, for wall
and CPU time each: on a shared machine the CPU time is the steadier of the two.

--before SRC (the src folder of another checkout, e.g. a git worktree of an earlier commit) also times that
armtwin warm, each of its runs beside one of this armtwin's in turn, so both see the same load, and reports
`*_before_warm_s`, `*_before_warm_cpu_s` and the ratio `*_warm_cpu_vs_before`.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from common import print_table

ROOT = Path(__file__).resolve().parents[1]
COMMANDS = {
    "fk": ["fk", "0", "-30", "10", "0", "-45", "0"],
    "ik": ["ik", "1500", "0", "1000", "180", "0", "0"],
    "simulate": ["simulate", "point-to-point", "--duration", "1"],
    "tp_check": ["tp", "check", str(ROOT / "src" / "armtwin" / "programs" / "PRESS_CYCLE.LS")],
}
#: The start-up target of a warm command (s).
WARM_TARGET_S = 1.5


@dataclass(frozen=True)
class Run:
    """One finished process: its wall time (s), its CPU time (user + sys, s) and its stderr."""

    wall_s: float
    cpu_s: float
    stderr: str


def run(argv: list[str], env: dict) -> Run:
    """Run one process to its end and time it."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    done = subprocess.run(argv, env=env, capture_output=True, text=True, timeout=600)
    elapsed = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(argv)} failed ({done.returncode}): {done.stderr.strip()}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return Run(elapsed, cpu, done.stderr)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--json", action="store_true", help="print one JSON line")
    parser.add_argument("--repeats", type=int, default=3, help="warm runs per command (the best counts)")
    parser.add_argument("--no-bytecode-cache", action="store_true",
                        help="keep PYTHONDONTWRITEBYTECODE as the environment has it")
    parser.add_argument("--before", type=Path, help="src folder of an earlier armtwin to time beside this one")
    args = parser.parse_args()
    armtwin = [sys.executable, "-m", "armtwin"]
    base = dict(os.environ)
    if not args.no_bytecode_cache:
        base.pop("PYTHONDONTWRITEBYTECODE", None)
    result: dict = {"bytecode_cached": "PYTHONDONTWRITEBYTECODE" not in base}
    numpy_runs = [run([sys.executable, "-c", "import numpy"], base) for _ in range(args.repeats)]
    result["python_import_numpy_s"] = min(r.wall_s for r in numpy_runs)
    result["python_import_numpy_cpu_s"] = min(r.cpu_s for r in numpy_runs)
    for name, words in COMMANDS.items():
        with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as before_cache:
            env = dict(base, NUMBA_CACHE_DIR=cache)  # each command starts cold: nothing compiled yet
            cold = run(armtwin + words, env)
            if args.before is None:
                warm = [run(armtwin + words, env) for _ in range(args.repeats)]
            else:
                before_env = dict(base, NUMBA_CACHE_DIR=before_cache, PYTHONPATH=str(args.before.resolve()))
                run(armtwin + words, before_env)  # its cold run
                pairs = [(run(armtwin + words, before_env), run(armtwin + words, env)) for _ in range(args.repeats)]
                warm = [after for _, after in pairs]
                result[f"{name}_before_warm_s"] = min(b.wall_s for b, _ in pairs)
                result[f"{name}_before_warm_cpu_s"] = min(b.cpu_s for b, _ in pairs)
        result[f"{name}_cold_s"] = cold.wall_s
        result[f"{name}_cold_cpu_s"] = cold.cpu_s
        result[f"{name}_cold_announced"] = "compiling" in cold.stderr
        result[f"{name}_warm_s"] = min(r.wall_s for r in warm)
        result[f"{name}_warm_cpu_s"] = min(r.cpu_s for r in warm)
        result[f"{name}_warm_vs_numpy"] = result[f"{name}_warm_s"] / result["python_import_numpy_s"]
        result[f"{name}_warm_silent"] = not any("compiling" in r.stderr for r in warm)
        if args.before is not None:
            result[f"{name}_warm_cpu_vs_before"] = result[f"{name}_warm_cpu_s"] / result[f"{name}_before_warm_cpu_s"]
    warm_times = [v for k, v in result.items() if k.endswith("_warm_s") and "_before_" not in k]
    result["slowest_warm_s"] = max(warm_times)
    result["slowest_warm_cpu_s"] = max(v for k, v in result.items() if k.endswith("_warm_cpu_s") and "_before_" not in k)
    result["warm_within_target"] = max(warm_times) <= WARM_TARGET_S
    if args.json:
        print(json.dumps(result))
    else:
        print_table("armtwin CLI start-up, cold (compiling) and warm (cached kernels), same run", result, 2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
