"""The non-linear model's integration: error against a tight reference, and time.

Reproduces the accuracy table of docs/nonlinear.md (section "Integration"):

    python docs/scripts/integrator_accuracy.py

For each bundled manoeuvre at Kδθ = 0.4, at 30 km/h and at 108 km/h, three runs of the same
equations: the tight reference (the reference right-hand side of
``tiltgain.nonlinear.reference`` through scipy's DOP853 at rtol 1e-11, atol 1e-12), the
reference as the model was integrated before (scipy's LSODA, ``reference_simulate``), and
``tiltgain.nonlinear.vehicle.simulate`` (the fast right-hand side through the pure-Python
Dormand-Prince integrator). Errors are the largest difference of ay, θ and ΔFz over the run,
relative to the reference's peak; times are the best of 3 per 4 s simulated, on whatever
machine runs it.

Then the metrics' sensitivity to the integrator settings: for step-ayd and figure-of-eight at
30 km/h and Kδθ = 0, 0.2, 0.4, the largest relative change of any metric of
``manoeuvre_metrics`` when ``nonlinear.rtol`` is halved, and when ``nonlinear.max_step`` is
halved (the claims next to both settings in configs/clever.yaml).
"""

from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path

import numpy as np

from tiltgain import load_config, load_manoeuvre
from tiltgain.nonlinear.commands import sdtc_command
from tiltgain.nonlinear.metrics import manoeuvre_metrics
from tiltgain.nonlinear.reference import reference_simulate
from tiltgain.nonlinear.runs import controller_settings, run_manoeuvre
from tiltgain.nonlinear.vehicle import simulate
from tiltgain.units import kmh_to_ms

ROOT = Path(__file__).resolve().parents[2]
OUTPUTS = ("a_y", "theta", "dF_z")
TIGHT = {"method": "DOP853", "tolerances": (1e-11, 1e-12)}


def errors(run, ref) -> list[float]:
    """Largest |run − ref| over the time both exist, relative to ref's peak, per output."""
    n = min(len(run.t), len(ref.t))
    return [float(np.max(np.abs(getattr(run, k)[:n] - getattr(ref, k)[:n]))
                  / np.max(np.abs(getattr(ref, k)[:n]))) for k in OUTPUTS]


def best_time(func, simulated: float) -> float:
    """Best of 3 wall times of ``func()`` per 4 s simulated [s]."""
    times = []
    for _ in range(3):
        t0 = time.perf_counter()
        func()
        times.append(time.perf_counter() - t0)
    return min(times) * 4.0 / simulated


def main() -> None:
    cfg = load_config(ROOT / "configs" / "clever.yaml")
    v = cfg.vehicle
    print(f"{'manoeuvre':<16} {'km/h':>4}  {'LSODA (before): error ay / θ / ΔFz':<36} "
          f"{'time':>7}   {'Dormand-Prince (now)':<26} {'time':>7}   now − before")
    for kmh in (30.0, 108.0):
        speed = kmh_to_ms(kmh)
        for name in ("step-ayd", "severe-step", "sine-ayd", "figure-of-eight"):
            man = load_manoeuvre(ROOT / "configs" / "manoeuvres" / f"{name}.yaml")
            gains = controller_settings(cfg, speed, [0.4])[0].gains
            steering = man.input == "steering_wheel"

            def old(man=man, gains=gains, speed=speed, steering=steering, **how):
                command = sdtc_command(v, speed, gains, man.signal.at, steering)
                return reference_simulate(v, speed, command, man.duration, man.breakpoints(),
                                          gains=gains, **how)

            def new(man=man, gains=gains, speed=speed, steering=steering):
                command = sdtc_command(v, speed, gains, man.signal.at, steering)
                return simulate(v, speed, command, man.duration, man.breakpoints(),
                                gains=gains)

            tight = old(**TIGHT)
            before, now = old(), new()
            simulated = float(now.t[-1])
            t_before, t_now = best_time(old, simulated), best_time(new, simulated)
            e_before, e_now, diff = errors(before, tight), errors(now, tight), errors(now, before)
            print(f"{name:<16} {kmh:>4g}  {' / '.join(f'{e:.1e}' for e in e_before):<36} "
                  f"{t_before:6.3f}s   {' / '.join(f'{e:.1e}' for e in e_now):<26} "
                  f"{t_now:6.3f}s   {' / '.join(f'{e:.1e}' for e in diff)}")

    print()
    settings_sensitivity(cfg)


def _metric_values(cfg, man, speed: float, gain: float) -> dict[str, float]:
    run = run_manoeuvre(cfg, man, speed, controller_settings(cfg, speed, [gain]))[0]
    return {k: float(x) for k, x in dataclasses.asdict(manoeuvre_metrics(run, man)).items()
            if isinstance(x, (int, float)) and not isinstance(x, bool) and k != "K_dtheta"}


def _halved(cfg, key: str):
    nl = cfg.vehicle.nonlinear
    nl = dataclasses.replace(nl, **{key: 0.5 * getattr(nl, key)})
    return dataclasses.replace(cfg, vehicle=dataclasses.replace(cfg.vehicle, nonlinear=nl))


def settings_sensitivity(cfg) -> None:
    """Largest relative change of a metric when rtol or max_step is halved."""
    speed = kmh_to_ms(30.0)
    nl = cfg.vehicle.nonlinear
    print(f"metrics at 30 km/h, largest relative change (rtol = {nl.rtol:g}, "
          f"max_step = {nl.max_step:g} s):")
    for name in ("step-ayd", "figure-of-eight"):
        man = load_manoeuvre(ROOT / "configs" / "manoeuvres" / f"{name}.yaml")
        for gain in (0.0, 0.2, 0.4):
            base = _metric_values(cfg, man, speed, gain)
            line = []
            for key in ("rtol", "max_step"):
                other = _metric_values(_halved(cfg, key), man, speed, gain)
                worst, which = 0.0, ""
                for k, x in base.items():
                    change = abs(other[k] - x) / abs(x) if x else abs(other[k])
                    if math.isfinite(change) and change > worst:
                        worst, which = change, k
                line.append(f"halving {key}: {worst:.1e} ({which or '-'})")
            print(f"  {name:<16} K_dtheta = {gain:<4g} {'   '.join(line)}")


if __name__ == "__main__":
    main()
