"""Time the default sweep against the brute-force python-control scan, and the command line.

Run from the repository root after installing the project, on a quiet machine:

    python benchmarks/bench_sweep.py

Prints measured figures (best and median) and their ratios against the speed targets of
issue 14 (the in-process sweep with the check between breakpoints, its speed-up over the
python-control scan of ``design/brute_force.py`` measured in the same run) and issue 18
(`tiltgain --help`, the whole ``tiltgain sweep`` command with plots, best and median of 5, and
the same with the figures drawn in the same process); asserts nothing. Quote the figures only
from a quiet machine (the load is printed). With ``BASELINE_SRC`` set to a folder holding the
code before (``git archive eb404fb tiltgain configs | tar -x -C /tmp/base``), `--help` and the
sweep are also timed on it.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _timing import (
    baseline_env,
    best_and_median,
    interleaved_process_timings,
    load_line,
    process_timing,
    target_line,
    timing,
)

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "clever.yaml"

SWEEP_TARGET_S = 0.003
SPEEDUP_TARGET = 4000
HELP_TARGET_S = 0.15   # issue 18
COMMAND_TARGET_S = 1.2   # issue 18


def main() -> None:
    from tiltgain import load_config, sweep
    from tiltgain.design.between import between_check
    from tiltgain.design.brute_force import between_check_per_speed, brute_force_gain

    print(load_line())
    cfg = load_config(CONFIG)
    sweep(cfg)  # warm-up: first calls pay numpy's lazy initialisation
    fast, fast_med = best_and_median(20, lambda: sweep(cfg))
    no_check, no_check_med = best_and_median(20, lambda: sweep(cfg, check_step_kmh=0))
    schedule = sweep(cfg)
    check, check_med = best_and_median(20, lambda: between_check(cfg, schedule.rows,
                                                                 schedule.freq_hz))
    check_slow, _ = best_and_median(1, lambda: between_check_per_speed(cfg, schedule.rows,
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
    w = 58
    print(f"{f'default sweep(), {n} speeds, with the check (best / median of 20):':<{w}} "
          f"{1e3 * fast:7.2f} / {1e3 * fast_med:.2f} ms   target <= {1e3 * SWEEP_TARGET_S:g} ms "
          f"({fast / SWEEP_TARGET_S:.2f} of target)")
    print(f"{'  without the check between breakpoints:':<{w}} "
          f"{1e3 * no_check:7.2f} / {1e3 * no_check_med:.2f} ms")
    print(f"{'  the check alone (111 speeds, one batched pass):':<{w}} "
          f"{1e3 * check:7.2f} / {1e3 * check_med:.2f} ms   python-control per speed "
          f"{check_slow:.2f} s ({check_slow / check:.0f} x)")
    print(f"{'brute-force python-control scan, same speeds (once):':<{w}} {slow:7.2f} s")
    print(f"{'speed-up of sweep() over the scan (best):':<{w}} {slow / fast:7.0f} x   "
          f"target >= {SPEEDUP_TARGET} x   ({slow / fast / SPEEDUP_TARGET:.2f} of target)")
    print(load_line())
    label = f"`{' '.join(Path(c).name for c in help_cmd)}`, whole process"
    print(target_line(label, help_time, HELP_TARGET_S))
    print(target_line("`tiltgain sweep` with plots, whole process", full, COMMAND_TARGET_S))
    print(f"{'  the same, drawn in the same process:':<58} {inline}")
    print(f"{'`tiltgain sweep --no-plots`, whole process:':<58} {tables}")
    if base:
        print(f"{'`--help` on the baseline (BASELINE_SRC):':<58} {got['help before']}")
        print(f"{'`tiltgain sweep` with plots on the baseline:':<58} {got['before']}   "
              f"({got['before'].best / full.best:.1f}x)")
    if os.environ.get("OMP_NUM_THREADS") != "1":
        print("(OMP_NUM_THREADS is not 1: numpy may use several cores)")


if __name__ == "__main__":
    main()
