"""Time the default sweep against the brute-force python-control scan, and the command line.

Run from the repository root after installing the project:

    python benchmarks/bench_sweep.py

Prints the figures and their ratios against the speed targets of the sweep (the in-process
sweep, its speed-up over python-control, `tiltgain --help`, the whole command with its plots,
best and median of 5, and the same with the figures drawn in the same process); it asserts
nothing. Quote the whole-process figures only from a quiet machine (the first and last lines
give the load). With ``BASELINE_SRC`` set to a folder holding the code before (``git archive
eb404fb tiltgain configs | tar -x -C /tmp/base``), `--help` and the sweep are also timed on it.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _timing import (
    baseline_env,
    best_of,
    interleaved_process_timings,
    load_line,
    process_timing,
    target_line,
    timing,
)

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "clever.yaml"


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
    help_time = timing(5, lambda: subprocess.run(help_cmd, check=True,
                                                 stdout=subprocess.DEVNULL))
    with tempfile.TemporaryDirectory() as tmp:
        plots = ["sweep", str(CONFIG), "--out", f"{tmp}/out", "-q"]
        process_timing(1, plots)         # warm-up: file caches
        variants = {"now": (plots, None), "inline": (plots, {"TILTGAIN_PLOT_WORKER": "0"}),
                    "tables": (["sweep", str(CONFIG), "--out", f"{tmp}/t", "-q", "--no-plots"],
                               None)}
        base = baseline_env()
        if base:
            variants["help before"] = (["--help"], base)
            variants["before"] = (["sweep", str(Path(base["PYTHONPATH"]) / "configs"
                                            / "clever.yaml"), "--out", f"{tmp}/old", "-q"], base)
        got = interleaved_process_timings(5, variants)
        full, inline, tables = got["now"], got["inline"], got["tables"]

    n = len(speeds)
    print(f"{f'default sweep, {n} speeds, in-process (best of 20):':<52} {1e3 * fast:8.2f} ms  "
          f"target <= 20 ms    ({fast / 0.020:.2f} of target)")
    print(f"{'the same without the check between breakpoints:':<52} {1e3 * no_check:8.2f} ms")
    print(f"{'check between breakpoints (111 speeds), batched:':<52} {1e3 * check:8.2f} ms  "
          f"per-speed reference {1e3 * check_slow:.1f} ms ({check_slow / check:.0f} x)")
    print(f"{'brute-force python-control scan, same speeds:':<52} {slow:8.2f} s")
    print(f"{'speed-up of the sweep over the scan:':<52} {slow / fast:8.0f} x   "
          f"target >= 100 x    ({slow / fast / 100:.1f} times the target)")
    print(load_line())
    label = f"`{' '.join(Path(c).name for c in help_cmd)}`, whole process"
    print(target_line(label, help_time, 0.15))
    print(target_line("`tiltgain sweep` with plots, whole process", full, 1.2))
    print(f"{'  the same, drawn in the same process:':<58} {inline}")
    print(f"{'`tiltgain sweep --no-plots`, whole process:':<58} {tables}")
    if base:
        print(f"{'`--help` on the baseline (BASELINE_SRC):':<58} {got['help before']}")
        print(f"{'`tiltgain sweep` with plots on the baseline:':<58} {got['before']}   "
              f"({got['before'].best / full.best:.1f}x)")


if __name__ == "__main__":
    main()
