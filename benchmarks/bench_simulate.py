"""Time the non-linear model on a 4 s manoeuvre (target: <= 1 s wall on these machines).

Run from the repository root after installing the project:

    python benchmarks/bench_simulate.py

Prints the figures and their ratio to the speed target of the non-linear model; it asserts
nothing.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

from _timing import best_of

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "clever.yaml"
MANOEUVRES = ROOT / "configs" / "manoeuvres"


def main() -> None:
    from tiltgain import load_config, load_manoeuvre
    from tiltgain.nonlinear.runs import controller_settings, run_manoeuvre
    from tiltgain.units import kmh_to_ms


    cfg = load_config(CONFIG)
    print(f"{'manoeuvre at 30 km/h, one gain, in-process, best of 5':<64} wall [s]  "
          "of 1 s target")
    for name, gain in (("step-ayd", 0.0), ("step-ayd", 0.4), ("severe-step", 0.4),
                       ("sine-ayd", 0.4), ("figure-of-eight", 0.4)):
        man = load_manoeuvre(MANOEUVRES / f"{name}.yaml")
        settings = controller_settings(cfg, kmh_to_ms(30.0), [gain])
        run = run_manoeuvre(cfg, man, kmh_to_ms(30.0), settings)[0]   # warm-up
        wall = best_of(5, lambda m=man, s=settings: run_manoeuvre(cfg, m, kmh_to_ms(30.0), s))
        simulated = float(run.t[-1])
        ended = "" if run.rolled_over_at is None else ", rolls over"
        label = f"{name}, K_dtheta = {gain:g} ({simulated:.2f} s simulated{ended})"
        print(f"{label:<64} {wall:8.3f}  {wall * 4.0 / simulated:.2f} (per 4 s)")
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "tiltgain", "simulate", str(CONFIG),
               str(MANOEUVRES / "step-ayd.yaml"), "--speed", "30", "--gain", "0", "--gain",
               "0.4", "--out", f"{tmp}/sim", "-q"]
        wall = best_of(3, lambda: subprocess.run(cmd, check=True))
    print(f"{'`tiltgain simulate` step-ayd, two gains, plots, whole process (best of 3)':<64} "
          f"{wall:8.3f}")


if __name__ == "__main__":
    main()
