"""What every benchmark shares: best-of-repeats timing and the result table."""

from __future__ import annotations

import time

import numpy as np


def best_time(fn, repeats: int) -> float:
    """Smallest wall time (s) of `repeats` calls (the least disturbed by other work on the machine)."""
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def best_cpu_time(fn, repeats: int, clock=time.process_time) -> float:
    """Smallest CPU time (s) of this process (or, with clock=time.thread_time, of this thread: the cost on one
    core) over `repeats` calls: on a shared machine a call of a few ms is interrupted more often the longer it
    runs, which the wall time counts and the CPU time does not."""
    best = np.inf
    for _ in range(repeats):
        c0 = clock()
        fn()
        best = min(best, clock() - c0)
    return best


def print_table(title: str, result: dict, digits: int = 2) -> None:
    """The result as a two-column rich table."""
    from rich.console import Console
    from rich.table import Table

    table = Table(title=title)
    table.add_column("measure")
    table.add_column("value", justify="right")
    for key, value in result.items():
        table.add_row(key, f"{value:.{digits}f}" if isinstance(value, float) else str(value))
    Console(width=120).print(table)
