"""Shared by the benchmark scripts."""

from __future__ import annotations

import time


def best_of(n: int, func) -> float:
    """Smallest wall time of n calls of ``func`` [s]."""
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        func()
        times.append(time.perf_counter() - t0)
    return min(times)
