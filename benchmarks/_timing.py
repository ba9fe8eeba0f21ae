"""Shared by the benchmark scripts."""

from __future__ import annotations

import os
import statistics
import time
import tracemalloc
from collections.abc import Callable
from typing import Any


def best_of(n: int, func: Callable[[], Any]) -> float:
    """Smallest wall time of n calls of ``func`` [s]."""
    return best_and_median(n, func)[0]


def best_and_median(n: int, func: Callable[[], Any]) -> tuple[float, float]:
    """Smallest and median wall time of n calls of ``func`` [s]."""
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        func()
        times.append(time.perf_counter() - t0)
    return min(times), statistics.median(times)


def peak_memory(func: Callable[[], Any]) -> float:
    """Peak of the memory Python and numpy allocate during one call of ``func`` [bytes]
    (tracemalloc, which numpy reports its arrays to)."""
    tracemalloc.start()
    try:
        func()
        return float(tracemalloc.get_traced_memory()[1])
    finally:
        tracemalloc.stop()


def load_line() -> str:
    """The machine's load averages, to say whether the figures are from a quiet machine."""
    one, five, fifteen = os.getloadavg()
    quiet = "quiet" if one < 1.0 else "LOADED: figures not quotable as quiet"
    return f"load average {one:.2f} {five:.2f} {fifteen:.2f} ({quiet}), {os.cpu_count()} cores"
