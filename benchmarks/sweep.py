"""Sweep speed on Dask: the same Monte Carlo workload on a LocalCluster of 1 and of 2 worker processes, and
the cost of a task that does nothing (scheduling, pickling, the round trip to a worker process).

The workload is `tasks` batches of `batch` closed-loop simulations (the thesis's point-to-point move, 3 s at
1 kHz). Each cluster first runs one batch per worker (the compiled kernel is loaded from numba's cache), so
the timing holds work only. The baselines are the same batches run one after another in this process, and the
same batches on a plain process pool of 1 and of 2 processes without Dask: that pool's speed-up is what the
two cores of this machine give to two processes at all, the ceiling for Dask's.

Run: python benchmarks/sweep.py [--json] [--tasks N] [--batch B].
"""

from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor

from common import print_table

from armtwin import load_robot
from armtwin.sweep import Move, Uncertainty, dask_client, montecarlo
from armtwin.sweep.tasks import montecarlo_batch


def _nothing(x):
    return x


def _timed_sweep(workers: int, robot, tasks: int, batch: int) -> tuple[float, float]:
    """(wall s of the workload, s per empty task) on a fresh LocalCluster of `workers` processes."""
    with dask_client(workers=workers) as client:
        montecarlo(client, robot, workers * batch, batch=batch, seed=99)  # warm every worker
        sweep = montecarlo(client, robot, tasks * batch, batch=batch, seed=1)
        assert len(sweep.rows) == tasks * batch
        n = 200
        start = time.perf_counter()
        client.gather(client.map(_nothing, range(n), pure=False))
        overhead = (time.perf_counter() - start) / n
    return sweep.wall_s, overhead


def _batch(robot, args_batch: int, k: int) -> int:
    return len(montecarlo_batch(robot, Move(), Uncertainty(), list(range(k * args_batch, (k + 1) * args_batch))))


def _timed_pool(processes: int, robot, tasks: int, batch: int) -> float:
    """Wall s of the same batches on a plain process pool (no scheduler), after one warm batch per process."""
    with ProcessPoolExecutor(max_workers=processes) as pool:
        list(pool.map(_batch, [robot] * processes, [batch] * processes, range(processes)))
        start = time.perf_counter()
        done = sum(pool.map(_batch, [robot] * tasks, [batch] * tasks, range(tasks)))
        wall = time.perf_counter() - start
    assert done == tasks * batch
    return wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--json", action="store_true", help="print one JSON line")
    parser.add_argument("--tasks", type=int, default=16)
    parser.add_argument("--batch", type=int, default=12)
    args = parser.parse_args()
    robot = load_robot()
    montecarlo_batch(robot, Move(), Uncertainty(), [0])  # compile or load the kernel here too
    start = time.perf_counter()
    for k in range(args.tasks):
        montecarlo_batch(robot, Move(), Uncertainty(), list(range(k * args.batch, (k + 1) * args.batch)))
    serial = time.perf_counter() - start
    one, overhead_one = _timed_sweep(1, robot, args.tasks, args.batch)
    two, overhead_two = _timed_sweep(2, robot, args.tasks, args.batch)
    pool_one = _timed_pool(1, robot, args.tasks, args.batch)
    pool_two = _timed_pool(2, robot, args.tasks, args.batch)
    simulations = args.tasks * args.batch
    result = {
        "simulations": simulations,
        "tasks": args.tasks,
        "in_process_s": serial,
        "workers_1_s": one,
        "workers_2_s": two,
        "speedup_2_over_1": one / two,
        "speedup_2_over_in_process": serial / two,
        "per_simulation_ms_in_process": 1000.0 * serial / simulations,
        "empty_task_overhead_ms_1_worker": 1000.0 * overhead_one,
        "empty_task_overhead_ms_2_workers": 1000.0 * overhead_two,
        "task_overhead_ms_vs_in_process": 1000.0 * (one - serial) / args.tasks,
        "pool_1_process_s": pool_one,
        "pool_2_processes_s": pool_two,
        "pool_speedup_2_over_1": pool_one / pool_two,
        "dask_share_of_pool_speedup": (one / two) / (pool_one / pool_two),
    }
    if args.json:
        print(json.dumps(result))
    else:
        print_table("Monte Carlo sweep on Dask: 2 workers against 1 and against this process, same run", result)


if __name__ == "__main__":
    main()
