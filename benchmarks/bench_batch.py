"""Time the one core on many vehicles and on a dense grid, against python-control.

Run from the repository root after installing the project, on a quiet machine:

    python benchmarks/bench_batch.py

Prints measured figures (best and median) against the targets of issue 14: variant sweeps per
second on one core (1000 variants, OMP_NUM_THREADS=1), and the ``monotone`` sweep at 800
points per decade (time and peak memory, measured with tracemalloc), each beside the
python-control scan of ``design/brute_force.py`` measured in the same run. Asserts nothing.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core: numpy's own loops are serial anyway
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from _timing import best_and_median, load_line, peak_memory  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "clever.yaml"

VARIANTS_TARGET = 3000      # variant sweeps per second, one core
MONOTONE_TIME_TARGET = 0.1  # s
MONOTONE_MEMORY_TARGET = 20e6  # bytes


def variants(cfg, n: int, seed: int = 1):
    from tiltgain.linear.param_set import ParamSet

    rng = np.random.default_rng(seed)
    return ParamSet.from_values(cfg.vehicle, {
        "lateral.sigma_f": rng.uniform(0.1, 0.25, n), "lateral.sigma_r": rng.uniform(0.3, 0.6, n),
        "hydraulics.K_xv": rng.uniform(0.6, 1.0, n), "lateral.m": rng.uniform(388, 428, n)})


def main() -> None:
    from tiltgain import Override, load_config, sweep
    from tiltgain.design.batch import batch_sweep
    from tiltgain.design.brute_force import brute_force_gain

    print(load_line(), f"OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS')}")
    cfg = load_config(CONFIG)
    n_speeds = len(cfg.sweep.speeds)
    w = 62
    # The python-control baseline, measured here: the scan of one vehicle at two speeds.
    t0 = time.perf_counter()
    for v in cfg.sweep.speeds_ms[2:4]:
        brute_force_gain(cfg, v)
    per_speed = (time.perf_counter() - t0) / 2
    print(f"{'python-control scan (design/brute_force.py), per speed:':<{w}} {per_speed:7.2f} s"
          f"   ({1 / (per_speed * n_speeds):.3f} vehicle sweeps/s)")

    batch_sweep(cfg)
    one, one_med = best_and_median(20, lambda: batch_sweep(cfg))
    print(f"{f'one vehicle, {n_speeds} speeds, the core without the check (best/median):':<{w}} "
          f"{1e3 * one:7.2f} / {1e3 * one_med:.2f} ms")

    many = variants(cfg, 1000)
    b = batch_sweep(cfg, many)
    per, per_med = (x / many.size for x in best_and_median(3, lambda: batch_sweep(cfg, many)))
    rate = 1 / per
    print(f"{'variant sweeps, one core (1000 variants, best/median of 3):':<{w}} {rate:7.0f} / "
          f"{1 / per_med:.0f} /s   target >= {VARIANTS_TARGET}/s   "
          f"({rate / VARIANTS_TARGET:.2f} of target; {per_speed * n_speeds / per:.0f} x the "
          "python-control scan)")
    held = float(np.mean(b.status_text() == "held"))
    print(f"{'  (rows that miss the criterion, held by sweep.infeasible):':<{w}} "
          f"{100 * held:7.1f} %")
    least = load_config(CONFIG, [Override("sweep.infeasible", "least-rise")])
    per_lr, _ = best_and_median(3, lambda: batch_sweep(least, many))
    print(f"{'  the same batch under least-rise (those rows bisected):':<{w}} "
          f"{many.size / per_lr:7.0f} /s")

    # monotone is offered on eq 57 only (not on the default's coupled servo): docs/optimiser.md
    dense = load_config(CONFIG, [Override("sweep.criterion", "monotone"),
                                 Override("sweep.points_per_decade", "800"),
                                 Override("hydraulics.actuator", "first-order")])
    sweep(dense, check_step_kmh=0)
    m_time, m_med = best_and_median(3, lambda: sweep(dense, check_step_kmh=0))
    m_peak = peak_memory(lambda: sweep(dense, check_step_kmh=0))
    print(f"{'monotone sweep() at 800 points per decade (best/median of 3):':<{w}} "
          f"{m_time:7.3f} / {m_med:.3f} s   target <= {MONOTONE_TIME_TARGET:g} s   "
          f"({m_time / MONOTONE_TIME_TARGET:.2f} of target)")
    print(f"{'  its peak memory (tracemalloc):':<{w}} {m_peak / 1e6:7.1f} MB   target <= "
          f"{MONOTONE_MEMORY_TARGET / 1e6:g} MB   ({m_peak / MONOTONE_MEMORY_TARGET:.2f} of "
          f"target; all F(F-1)/2 pair bounds would be {1.7e6 * 5 * 16 / 1e6:.0f} MB per speed)")
    c_time, c_med = best_and_median(3, lambda: sweep(dense))
    c_peak = peak_memory(lambda: sweep(dense))
    print(f"{'  the same with the check between breakpoints:':<{w}} {c_time:7.3f} / "
          f"{c_med:.3f} s, peak {c_peak / 1e6:.1f} MB")


if __name__ == "__main__":
    main()
