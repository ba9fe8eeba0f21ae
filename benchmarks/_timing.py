"""Shared by the benchmark scripts: wall times as best and median of n runs, and targets."""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
import tracemalloc
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Timing:
    """Wall times of repeated runs [s]."""

    times: tuple[float, ...]

    @property
    def best(self) -> float:
        return min(self.times)

    @property
    def median(self) -> float:
        return statistics.median(self.times)

    def __str__(self) -> str:
        return f"best {_s(self.best)}, median {_s(self.median)}"


def _s(x: float) -> str:
    return f"{x * 1e3:.1f} ms" if x < 0.1 else f"{x:.3f} s"


def timing(n: int, func: Callable[[], Any]) -> Timing:
    """Wall times of n calls of ``func``."""
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        func()
        times.append(time.perf_counter() - t0)
    return Timing(tuple(times))


def best_of(n: int, func: Callable[[], Any]) -> float:
    """Smallest wall time of n calls of ``func`` [s]."""
    return timing(n, func).best


def best_and_median(n: int, func: Callable[[], Any]) -> tuple[float, float]:
    """Smallest and median wall time of n calls of ``func`` [s]."""
    t = timing(n, func)
    return t.best, t.median


def peak_memory(func: Callable[[], Any]) -> float:
    """Peak of the memory Python and numpy allocate during one call of ``func`` [bytes]
    (tracemalloc, which numpy reports its arrays to)."""
    tracemalloc.start()
    try:
        func()
        return float(tracemalloc.get_traced_memory()[1])
    finally:
        tracemalloc.stop()


BASELINE_ENV = "BASELINE_SRC"
"""A folder holding an older ``tiltgain`` package (``git archive eb404fb tiltgain configs |
tar -x -C /tmp/base``): when set, the benchmarks also time it as the baseline, in the same
run, with the same Python and packages."""


def baseline_env() -> dict[str, str] | None:
    """The environment that runs the baseline package, or None when none is given."""
    src = os.environ.get(BASELINE_ENV)
    return {"PYTHONPATH": src} if src else None


def process_timing(n: int, args: Sequence[str], env: dict[str, str] | None = None) -> Timing:
    """Wall times of n runs of ``python -m tiltgain ARGS`` as whole processes (output hidden),
    started in the temporary folder: ``-m`` puts the working directory first on the path, which
    must not be a checkout (so that ``PYTHONPATH`` chooses the package)."""
    full_env = {**os.environ, **(env or {})}
    return timing(n, lambda: subprocess.run([sys.executable, "-m", "tiltgain", *args],
                                            check=True, env=full_env, cwd=tempfile.gettempdir(),
                                            stdout=subprocess.DEVNULL))


def interleaved_process_timings(n: int, variants: dict[str, tuple[Sequence[str],
                                                                   dict[str, str] | None]],
                                ) -> dict[str, Timing]:
    """n whole-process runs of each variant (``label: (args, env)``), taken in turn, so that
    a change of the machine's load falls on every variant alike."""
    times: dict[str, list[float]] = {label: [] for label in variants}
    for _ in range(n):
        for label, (args, env) in variants.items():
            times[label].append(process_timing(1, args, env).best)
    return {label: Timing(tuple(t)) for label, t in times.items()}


def target_line(label: str, measured: Timing, target: float, extra: str = "") -> str:
    """One line: what, best and median, the target and whether the best meets it."""
    verdict = "met" if measured.best <= target else f"NOT met by {_s(measured.best - target)}"
    return (f"{label:<58} {measured!s:<32} target <= {_s(target)}: {verdict}"
            + (f"   {extra}" if extra else ""))


def load_line() -> str:
    """The machine's load averages, to say whether the figures are quotable (below ~1)."""
    one, five, fifteen = os.getloadavg()
    note = "" if one < 1.0 else "   (loaded: do not quote these figures)"
    return f"load average {one:.2f} {five:.2f} {fifteen:.2f}, {os.cpu_count()} cores{note}"
