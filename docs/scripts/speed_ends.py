"""Print the numbers docs/model.md quotes about the two ends of figure 32.

Run from the repository root:  python docs/scripts/speed_ends.py

1. Low speed: the path decomposition of ay/ayd at 10-30 km/h (the b·ṙ zero at V/b, the poles
   of the lateral dynamics with the tyre lags, the size of each path at the worst frequency,
   and how far Kδθ = 0 .. 1 lowers the rise).
2. High speed: the sensitivity of Kδθ at 30 and 120 km/h to each assumed parameter and to the
   tyre stiffnesses, under both steer demand laws (each parameter ×0.8 and ×1.2).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from tiltgain import Override, load_config
from tiltgain.design.sweep import frequency_grid, gain_choice
from tiltgain.linear.closed_loop import vehicle_response
from tiltgain.linear.lateral_dynamics import lateral_dynamics
from tiltgain.linear.tilt_actuator import tilt_time_constant
from tiltgain.linear.vehicle_system import vehicle_blocks

CONFIG = Path(__file__).resolve().parents[2] / "configs" / "clever.yaml"

PARAMETERS = (("lateral.sigma_f", "m"), ("lateral.sigma_r", "m"), ("hydraulics.K_xv", "1/rad"),
              ("controller.K_theta", "rad"), ("lateral.C_alpha_f", "N/rad"),
              ("lateral.C_alpha_r", "N/rad"), ("lateral.K_delta_r", "rad/rad"))


def _value(cfg, dotted: str) -> float:
    section, key = dotted.split(".")
    return float(getattr(getattr(cfg.vehicle, section), key))


def gain_at(cfg, kmh: float) -> float:
    s = cfg.sweep
    freq = frequency_grid(s.band, s.points_per_decade)
    return gain_choice(cfg, vehicle_response(cfg.vehicle, kmh / 3.6, freq)).gain


def low_speed(cfg) -> None:
    s = cfg.sweep
    freq = frequency_grid(s.band, s.points_per_decade)
    lat = cfg.vehicle.lateral
    print("low speed (compensated law unless stated):")
    for kmh in (10, 20, 30):
        v = kmh / 3.6
        sys_ = lateral_dynamics(lat, v)
        poles = sorted(sys_.poles(), key=lambda p: abs(p))
        print(f"  {kmh} km/h: zero of b·r' at V/b = {v / lat.b:.2f} rad/s "
              f"({v / lat.b / (2 * math.pi):.2f} Hz); tyre-lag corners V/σf = "
              f"{v / lat.sigma_f / (2 * math.pi):.2f} Hz, V/σr = "
              f"{v / lat.sigma_r / (2 * math.pi):.2f} Hz; lateral poles "
              + ", ".join(f"{abs(p) / (2 * math.pi):.2f} Hz (ζ {-p.real / abs(p):.2f})"
                          for p in poles if p.imag >= 0))
        for law in ("compensated", "kinematic"):
            r = vehicle_response(cfg.vehicle, v, freq, law)
            ref = 20 * math.log10(abs(r.ay_steady))
            rises = {k: float(np.max(20 * np.log10(np.abs(r.ay(k)))) - ref)
                     for k in (0.0, 0.45, 1.0)}
            worst = int(np.argmax(np.abs(r.ay(0.0))))   # where DTC peaks
            b = vehicle_blocks(cfg.vehicle, v)
            omega = np.array([0.0, 2 * math.pi * freq[worst]])
            g = b.lateral.at(omega).T   # [frequency, (G1, G2)]
            t = b.tilt.at(omega)
            kd, kt = r.gains.K_delta_d, r.gains.K_theta_d
            steer_path = abs(g[1, 0] * kd)
            tilt_path = abs(t[1] * g[1, 1] * kt)
            feedback_per_gain = abs(g[1, 0] * kt * (1 - t[1]))
            print(f"    {law:<11} rise above DC at Kδθ = 0 / 0.45 / 1: "
                  + " / ".join(f"{rises[k]:.2f}" for k in (0.0, 0.45, 1.0))
                  + f" dB; at {freq[worst]:.2f} Hz |P11·Kδd| = {steer_path:.3f}, "
                  f"|P12·Kθd| = {tilt_path:.3f}, |P11·Kθd·(1 − T)| = {feedback_per_gain:.3f} "
                  "per unit Kδθ (DC: "
                  f"{abs(g[0, 0] * kd):.3f}, {abs(g[0, 1] * kt):.3f})")


def high_speed(path) -> None:
    print("sensitivity of Kδθ to ×0.8 / ×1.2 of each parameter "
          "(tau from eq 57 follows K_xv):")
    for law in ("compensated", "kinematic"):
        base = load_config(path, [Override("controller.steer_demand", law, "script")])
        k30, k120 = gain_at(base, 30), gain_at(base, 120)
        print(f"  {law}: K(30) = {k30:.3f}, K(120) = {k120:.3f}, "
              f"tau = {tilt_time_constant(base.vehicle.hydraulics):.3f} s")
        for dotted, unit in PARAMETERS:
            x0 = _value(base, dotted)
            cells = []
            for f in (0.8, 1.2):
                cfg = load_config(path, [Override("controller.steer_demand", law, "script"),
                                         Override(dotted, f"{x0 * f!r} {unit}", "script")])
                cells.append(f"K(30) {gain_at(cfg, 30):.3f}, K(120) {gain_at(cfg, 120):.3f}")
            print(f"    {dotted:<20} {x0:<9.4g} ×0.8: {cells[0]};  ×1.2: {cells[1]}")


def main() -> None:
    cfg = load_config(CONFIG)
    low_speed(cfg)
    high_speed(CONFIG)


if __name__ == "__main__":
    main()
