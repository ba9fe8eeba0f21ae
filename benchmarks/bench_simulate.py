"""Time the non-linear model and the commands that run it, against their targets.

Run from the repository root after installing the project:

    python benchmarks/bench_simulate.py

Prints, with best and median of 5 (this machine; quote figures only from a quiet one, load
below about 1, which the first line reports):

- the 4 s step-ayd manoeuvre in-process (target <= 0.05 s), beside the implementation it
  replaced (``tiltgain.nonlinear.reference``: the old right-hand side through scipy's LSODA,
  the honest baseline), with the largest difference of the two runs against the tolerance of
  docs/nonlinear.md;
- the other bundled manoeuvres, both ways;
- one study ``checks:`` entry (a simulation and its metrics, as a study runs it per vehicle);
- ``tiltgain simulate`` step-ayd with plots (target <= 1 s) and ``tiltgain compare-models``
  (target <= 1.5 s) as whole processes, also with the figures drawn in the same process
  (``TILTGAIN_PLOT_WORKER=0``) to show what the drawing child gains.

With ``BASELINE_SRC`` set to a folder holding the code before (``git archive eb404fb tiltgain
configs | tar -x -C /tmp/base``), the whole processes are also timed on it, in the same run.
It asserts nothing.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from _timing import (
    baseline_env,
    interleaved_process_timings,
    load_line,
    process_timing,
    target_line,
    timing,
)

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "clever.yaml"
MANOEUVRES = ROOT / "configs" / "manoeuvres"
TOLERANCE = 5e-5
"""Largest difference from the reference run relative to the peak (docs/nonlinear.md)."""


def worst_difference(run, ref) -> float:
    n = min(len(run.t), len(ref.t))
    return max(float(np.max(np.abs(getattr(run, k)[:n] - getattr(ref, k)[:n]))
                     / np.max(np.abs(getattr(ref, k)[:n]))) for k in ("a_y", "theta", "dF_z"))


def main() -> None:
    from tiltgain import load_config, load_manoeuvre
    from tiltgain.nonlinear.commands import sdtc_command
    from tiltgain.nonlinear.compiled import available
    from tiltgain.nonlinear.metrics import manoeuvre_metrics
    from tiltgain.nonlinear.reference import reference_simulate
    from tiltgain.nonlinear.runs import controller_settings, run_manoeuvre
    from tiltgain.units import kmh_to_ms

    print(load_line())
    compiled = available()
    cfg = load_config(CONFIG)
    v, speed = cfg.vehicle, kmh_to_ms(30.0)
    print("manoeuvres at 30 km/h, one gain, in-process (5 runs each)")
    for k, (name, gain) in enumerate((("step-ayd", 0.4), ("step-ayd", 0.0),
                                      ("severe-step", 0.4), ("sine-ayd", 0.4),
                                      ("figure-of-eight", 0.4))):
        man = load_manoeuvre(MANOEUVRES / f"{name}.yaml")
        settings = controller_settings(cfg, speed, [gain])
        steering = man.input == "steering_wheel"
        command = sdtc_command(v, speed, settings[0].gains, man.signal.at, steering)

        def fast(man=man, settings=settings):
            return run_manoeuvre(cfg, man, speed, settings, engine="python")[0]

        def jit(man=man, settings=settings):
            return run_manoeuvre(cfg, man, speed, settings, engine="compiled")[0]

        def before(man=man, command=command, settings=settings):
            return reference_simulate(v, speed, command, man.duration, man.breakpoints(),
                                      gains=settings[0].gains)

        run, ref = fast(), before()          # warm-up (the reference imports scipy)
        now, old = timing(5, fast), timing(5, before)
        ended = "" if run.rolled_over_at is None else ", rolls over"
        label = f"{name}, K_dtheta = {gain:g} ({float(run.t[-1]):.2f} s simulated{ended})"
        diff = worst_difference(run, ref)
        extra = (f"before {old.best * 1e3:.1f} ms ({old.best / now.best:.1f}x); difference "
                 f"{diff:.1e} of peak (tolerance {TOLERANCE:g})")
        if k == 0:
            print(target_line(label, now, 0.05, extra))
        else:
            print(f"{label:<58} {now!s:<32} {extra}")
        if compiled:
            jit()                            # warm-up: loads the compiled code (numba's cache)
            got = timing(5, jit)
            same = "the same bit for bit" if all(
                np.array_equal(getattr(run, f), getattr(jit(), f))
                for f in ("t", "theta", "phi", "a_y", "F_z_left", "F_z_right")) else "DIFFERENT"
            print(f"{'  the same, --engine compiled:':<58} {got!s:<32} "
                  f"{now.best / got.best:.1f}x the Python integrator; {same}")

    check = load_manoeuvre(MANOEUVRES / "step-ayd.yaml")
    settings = controller_settings(cfg, speed, [0.4])
    per_check = timing(5, lambda: manoeuvre_metrics(
        run_manoeuvre(cfg, check, speed, settings, engine="python")[0], check))
    print(f"{'one study check (step-ayd at 30 km/h and its metrics):':<58} {per_check}")
    if compiled:
        per_jit = timing(5, lambda: manoeuvre_metrics(
            run_manoeuvre(cfg, check, speed, settings, engine="compiled")[0], check))
        print(f"{'  the same, --engine compiled:':<58} {per_jit}")
        code = ("import sys, time\n"
                "from tiltgain import load_config, load_manoeuvre\n"
                "from tiltgain.nonlinear.runs import controller_settings, run_manoeuvre\n"
                "cfg = load_config(sys.argv[1]); man = load_manoeuvre(sys.argv[2])\n"
                "s = controller_settings(cfg, 8.3333, [0.4])\n"
                "t0 = time.perf_counter()\n"
                "run_manoeuvre(cfg, man, 8.3333, s, engine='compiled')\n"
                "print(time.perf_counter() - t0)\n")
        loads = [float(subprocess.run([sys.executable, "-c", code, str(CONFIG),
                                       str(MANOEUVRES / "step-ayd.yaml")], check=True,
                                      capture_output=True, text=True).stdout)
                 for _ in range(3)]
        print(f"{'  its first run in a new process (loads numba and its cache):':<58} "
              f"best {min(loads):.3f} s, median {sorted(loads)[1]:.3f} s (auto: 20 runs or "
              "more)")
    else:
        print("numba not installed (pip install '.[fast]'): no compiled figures")

    with tempfile.TemporaryDirectory() as tmp:
        sim = ["simulate", str(CONFIG), str(MANOEUVRES / "step-ayd.yaml"), "--speed", "30",
               "--gain", "0", "--gain", "0.4", "--out", f"{tmp}/sim", "-q"]
        cmp = ["compare-models", str(CONFIG), "--out", f"{tmp}/cmp", "-q"]
        base = baseline_env()
        for label, args, target in (
                ("`tiltgain simulate` step-ayd, two gains, plots", sim, 1.0),
                ("`tiltgain compare-models`, plots", cmp, 1.5)):
            process_timing(1, args)          # warm-up: file caches
            variants = {"now": (args, None), "inline": (args, {"TILTGAIN_PLOT_WORKER": "0"})}
            if base:
                variants["before"] = ([a.replace(str(ROOT), base["PYTHONPATH"]) for a in args],
                                      base)
            got = interleaved_process_timings(5, variants)
            print(target_line(f"{label}, whole process", got["now"], target))
            print(f"{'  the same, drawn in the same process:':<58} {got['inline']}")
            if base:
                print(f"{'  the same, the baseline (BASELINE_SRC):':<58} {got['before']}   "
                      f"({got['before'].best / got['now'].best:.1f}x)")
    print(load_line())


if __name__ == "__main__":
    main()
