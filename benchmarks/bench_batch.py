"""Time the batched core against a per-variant loop of the scalar sweep.

Run from the repository root after installing the project:

    python benchmarks/bench_batch.py

Prints measured figures and their ratios against the speed targets of studies at scale
(docs/scale.md); asserts nothing.
The machine is shared: compare the ratios, which move less than the absolute figures.
"""

from __future__ import annotations

import dataclasses
import os

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core: numpy's own loops are serial anyway
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from _timing import best_of  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "clever.yaml"


def variants(cfg, n: int, seed: int = 1):
    from tiltgain.linear.param_set import ParamSet

    rng = np.random.default_rng(seed)
    return ParamSet.from_values(cfg.vehicle, {
        "lateral.sigma_f": rng.uniform(0.1, 0.25, n), "lateral.sigma_r": rng.uniform(0.3, 0.6, n),
        "hydraulics.K_xv": rng.uniform(0.6, 1.0, n), "lateral.m": rng.uniform(388, 428, n)})


def main() -> None:
    from tiltgain import Override, load_config, sweep
    from tiltgain.design.batch import batch_sweep

    cfg = load_config(CONFIG)
    n_speeds = len(cfg.sweep.speeds)
    sweep(cfg)
    batch_sweep(cfg)
    # The batched core decides rows by sweep.infeasible like sweep() but does not run the
    # check between breakpoints: compare with sweep() without it, and show both.
    scalar = best_of(20, lambda: sweep(cfg, check_step_kmh=0))
    scalar_check = best_of(5, lambda: sweep(cfg))
    batched = best_of(20, lambda: batch_sweep(cfg))
    print(f"{f'default sweep, {n_speeds} speeds, scalar path (best of 20):':<58} "
          f"{1e3 * scalar:7.2f} ms   (no check between breakpoints)")
    print(f"{'  the same with the check between breakpoints (best of 5):':<58} "
          f"{1e3 * scalar_check:7.2f} ms")
    print(f"{'default sweep, batched core (best of 20):':<58} {1e3 * batched:7.2f} ms   "
          f"target <= 5 ms   ({batched / 0.005:.2f} of target; {scalar / batched:.1f}x the "
          "scalar path)")

    few = variants(cfg, 40)
    loop = best_of(3, lambda: [sweep(dataclasses.replace(cfg, vehicle=few.vehicle(i)),
                                     check_step_kmh=0)
                               for i in range(few.size)]) / few.size
    many = variants(cfg, 2000)
    b = batch_sweep(cfg, many)
    per = best_of(3, lambda: batch_sweep(cfg, many)) / many.size
    print(f"{'per-variant loop of the scalar sweep (40 variants):':<58} "
          f"{1 / loop:7.0f} variant sweeps/s")
    label = "batched core, one core (2000 variants, best of 3):"
    print(f"{label:<58} {1 / per:7.0f} variant sweeps/s  "
          f"target >= 1000/s  ({1 / per / 1000:.2f} of target; {loop / per:.0f}x the loop)")
    held = float(np.mean(b.status_text() == "held"))
    label = "  (rows that miss the criterion, held by sweep.infeasible):"
    print(f"{label:<58} {100 * held:7.1f} %")
    least = load_config(CONFIG, [Override("sweep.infeasible", "least-rise")])
    per_lr = best_of(3, lambda: batch_sweep(least, many)) / many.size
    label = "  the same batch under least-rise (those rows bisected):"
    print(f"{label:<58} {1 / per_lr:7.0f} variant sweeps/s")

    mono = load_config(CONFIG, [Override("sweep.criterion", "monotone")])
    sweep(mono, check_step_kmh=0)
    m_scalar = best_of(3, lambda: sweep(mono, check_step_kmh=0))
    m_batch = best_of(3, lambda: batch_sweep(mono))
    print(f"{'monotone sweep, scalar path (all pairs, best of 3):':<58} {1e3 * m_scalar:7.1f} ms")
    print(f"{'monotone sweep, batched core (pair subsets, best of 3):':<58} "
          f"{1e3 * m_batch:7.1f} ms   target >= 10x  ({m_scalar / m_batch:.1f}x)")
    dense = load_config(CONFIG, [Override("sweep.criterion", "monotone"),
                                 Override("sweep.points_per_decade", "800")])
    m_dense = best_of(1, lambda: batch_sweep(dense))
    print(f"{'monotone sweep at 800 points per decade, batched core:':<58} {m_dense:7.2f} s   "
          "(the scalar path builds 1.7e6 pairs per speed there)")


if __name__ == "__main__":
    main()
