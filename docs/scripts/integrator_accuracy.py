"""RK45 against LSODA for the non-linear model: error against a tight reference, and time.

Reproduces the table of docs/nonlinear.md (section "Integration"):

    python docs/scripts/integrator_accuracy.py

The model chooses its integrator inside ``tiltgain.nonlinear.vehicle.simulate``; this script
replaces scipy's ``solve_ivp`` by a wrapper that overrides the method and tolerances, so that
the same runs go through each integrator. Times are wall times on whatever machine runs it.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import scipy.integrate

from tiltgain import load_config, load_manoeuvre
from tiltgain.nonlinear.runs import controller_settings, run_manoeuvre

ROOT = Path(__file__).resolve().parents[2]
_SOLVE_IVP = scipy.integrate.solve_ivp
OVERRIDE: dict = {}


def _solve_ivp(*args, **kwargs):
    kwargs.update(OVERRIDE)
    return _SOLVE_IVP(*args, **kwargs)


def main() -> None:
    scipy.integrate.solve_ivp = _solve_ivp
    cfg = load_config(ROOT / "configs" / "clever.yaml")
    print(f"{'manoeuvre':<16} {'integrator':<6} {'time per 4 s':>12}  "
          "max error / peak: ay, theta, dFz")
    for name in ("step-ayd", "severe-step", "sine-ayd", "figure-of-eight"):
        man = load_manoeuvre(ROOT / "configs" / "manoeuvres" / f"{name}.yaml")
        settings = controller_settings(cfg, 30.0, [0.4])
        OVERRIDE.clear()
        OVERRIDE.update(method="DOP853", rtol=1e-11, atol=1e-12)
        ref = run_manoeuvre(cfg, man, 30.0, settings)[0]
        for method in ("RK45", "LSODA"):
            OVERRIDE.clear()
            OVERRIDE.update(method=method)
            run_manoeuvre(cfg, man, 30.0, settings)
            t0 = time.perf_counter()
            for _ in range(3):
                run = run_manoeuvre(cfg, man, 30.0, settings)[0]
            wall = (time.perf_counter() - t0) / 3
            n = min(len(run.t), len(ref.t))
            errors = [float(np.max(np.abs(getattr(run, k)[:n] - getattr(ref, k)[:n]))
                            / np.max(np.abs(getattr(ref, k)[:n]))) for k in ("a_y", "theta",
                                                                             "dF_z")]
            print(f"{name:<16} {method:<6} {wall * 4 / float(run.t[-1]):10.3f} s  "
                  + " ".join(f"{e:.1e}" for e in errors))


if __name__ == "__main__":
    main()
