"""Print how the schedule depends on each assumed value (the tables in docs/vehicle-file.md).

Run from the repository root:  python docs/scripts/sensitivity.py
"""

from __future__ import annotations

from pathlib import Path

from tiltgain import Override, load_config, sweep
from tiltgain.linear.tilt_actuator import tilt_time_constant

CONFIG = Path(__file__).resolve().parents[2] / "configs" / "clever.yaml"
SPEEDS = "20,30,60,120"


def gains(*overrides: Override) -> list[str]:
    # Rows that miss the criterion keep the least-rise gain here, so that the table shows the
    # optimiser's answer (the bundled file holds them instead: sweep.infeasible = hold).
    cfg = load_config(CONFIG, [Override("sweep.speeds", SPEEDS),
                               Override("sweep.infeasible", "least-rise"), *overrides])
    return [f"{r.K_dtheta:.3f}{'' if r.status == 'ok' else '*'}" for r in sweep(cfg).rows]


def main() -> None:
    base = load_config(CONFIG)
    v = base.vehicle
    print(f"Kδθ [rad/rad] at {SPEEDS} km/h; * = no gain meets the criterion (least worst rise, "
          "i.e.\n`--infeasible least-rise`; the bundled file holds such rows instead)\n")
    print("| change | " + " | ".join(f"{s} km/h" for s in SPEEDS.split(",")) + " |")
    print("|---" * (1 + len(SPEEDS.split(","))) + "|")
    print("| none (bundled file) | " + " | ".join(gains()) + " |")
    cases = [
        ("lateral.sigma_f", v.lateral.sigma_f, "m"),
        ("lateral.sigma_r", v.lateral.sigma_r, "m"),
        ("hydraulics.K_xv", v.hydraulics.K_xv, "1/rad"),
        ("controller.K_theta", v.controller.K_theta, "rad"),
    ]
    for key, value, unit in cases:
        for factor in (0.8, 1.2):
            new = value * factor
            label = f"{key} = {new:.4g} {unit} ({factor - 1:+.0%})"
            print(f"| {label} | " + " | ".join(gains(Override(key, f"{new!r}"))) + " |")
    print("| lateral.sigma_r = 0 (third-order G1, G2) | "
          + " | ".join(gains(Override("lateral.sigma_r", "0"))) + " |")
    print("| suspension.K_r_phi = 2000 N*m/rad | "
          + " | ".join(gains(Override("suspension.K_r_phi", "2000"))) + " |")
    print("| controller.R_w = 0.1 rad/rad | "
          + " | ".join(gains(Override("controller.R_w", "0.1"))) + " |")
    print("| hydraulics.actuator = full | "
          + " | ".join(gains(Override("hydraulics.actuator", "full"))) + " |")
    print("| controller.steer_demand = kinematic | "
          + " | ".join(gains(Override("controller.steer_demand", "kinematic"))) + " |")
    print("| sweep.points_per_decade = 1000 | "
          + " | ".join(gains(Override("sweep.points_per_decade", "1000"))) + " |")
    print(f"\ntau (eq 57) = {tilt_time_constant(v.hydraulics):.4f} s at K_xv = "
          f"{v.hydraulics.K_xv:g} 1/rad\n")
    default = sweep(base).column("K_dtheta")
    for key, value in (("hydraulics.actuator", "full"), ("sweep.points_per_decade", "200"),
                       ("sweep.points_per_decade", "1000")):
        other = sweep(load_config(CONFIG, [Override(key, value)])).column("K_dtheta")
        print(f"{key} = {value}: largest change of Kδθ over the {len(default)} default speeds "
              f"{abs(other - default).max():.2g}")


if __name__ == "__main__":
    main()
