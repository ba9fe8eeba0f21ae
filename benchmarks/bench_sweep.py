"""Time the default sweep against the brute-force python-control scan, and the command line.

Run from the repository root after installing the project:

    python benchmarks/bench_sweep.py

Prints the figures and their ratios against the speed targets of the sweep (the in-process
sweep, its speed-up over python-control, `tiltgain --help`, the whole command); it asserts
nothing.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _timing import best_of

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "clever.yaml"


def command(*args: str) -> None:
    subprocess.run([sys.executable, "-m", "tiltgain", *args], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def main() -> None:
    from tiltgain import load_config, sweep
    from tiltgain.design.brute_force import brute_force_gain


    cfg = load_config(CONFIG)
    sweep(cfg)  # warm-up: first calls pay numpy's lazy initialisation
    fast = best_of(20, lambda: sweep(cfg))
    no_check = best_of(20, lambda: sweep(cfg, check_step_kmh=0))
    from tiltgain.design.between import between_check
    from tiltgain.design.brute_force import between_check_per_speed
    schedule = sweep(cfg)
    check = best_of(20, lambda: between_check(cfg, schedule.rows, schedule.freq_hz))
    check_slow = best_of(3, lambda: between_check_per_speed(cfg, schedule.rows,
                                                            schedule.freq_hz))
    speeds = cfg.sweep.speeds_ms
    t0 = time.perf_counter()
    for v in speeds:
        brute_force_gain(cfg, v)
    slow = time.perf_counter() - t0

    script = Path(sys.executable).with_name("tiltgain")
    exe = str(script) if script.exists() else shutil.which("tiltgain")
    help_cmd = [exe, "--help"] if exe else [sys.executable, "-m", "tiltgain", "--help"]
    help_time = best_of(5, lambda: subprocess.run(help_cmd, check=True,
                                                  stdout=subprocess.DEVNULL))
    with tempfile.TemporaryDirectory() as tmp:
        full = best_of(3, lambda: command("sweep", str(CONFIG), "--out", f"{tmp}/out", "-q"))
        tables = best_of(3, lambda: command("sweep", str(CONFIG), "--out", f"{tmp}/t", "-q",
                                            "--no-plots"))

    n = len(speeds)
    print(f"{f'default sweep, {n} speeds, in-process (best of 20):':<52} {1e3 * fast:8.2f} ms  "
          f"target <= 20 ms    ({fast / 0.020:.2f} of target)")
    print(f"{'the same without the check between breakpoints:':<52} {1e3 * no_check:8.2f} ms")
    print(f"{'check between breakpoints (111 speeds), batched:':<52} {1e3 * check:8.2f} ms  "
          f"per-speed reference {1e3 * check_slow:.1f} ms ({check_slow / check:.0f} x)")
    print(f"{'brute-force python-control scan, same speeds:':<52} {slow:8.2f} s")
    print(f"{'speed-up of the sweep over the scan:':<52} {slow / fast:8.0f} x   "
          f"target >= 100 x    ({slow / fast / 100:.1f} times the target)")
    label = f"`{' '.join(Path(c).name for c in help_cmd)}`, whole process (best of 5):"
    print(f"{label:<52} {help_time:8.3f} s   target <= 0.5 s   ({help_time / 0.5:.2f} of target)")
    print(f"{'`tiltgain sweep` with plots, whole process (best of 3):':<52} {full:8.2f} s   "
          f"target <= 1.5 s   ({full / 1.5:.2f} of target)")
    print(f"{'`tiltgain sweep --no-plots`, whole process (best of 3):':<52} {tables:8.2f} s")


if __name__ == "__main__":
    main()
