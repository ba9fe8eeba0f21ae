"""Print the numbers docs/nonlinear.md and docs/model.md quote about the models' modes,
the valve and the rear camber thrust.

Run from the repository root:  python docs/scripts/nonlinear_facts.py
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from tiltgain import Override, load_config
from tiltgain.linear.controller import controller_gains
from tiltgain.linear.tilt_actuator import tilt_time_constant, valve_actuator
from tiltgain.nonlinear.hydraulics import null_flow_gain
from tiltgain.nonlinear.tyres import rear_cornering_stiffness
from tiltgain.nonlinear.vehicle import (
    NonlinearVehicle,
    open_loop_command,
    sdtc_command,
    simulate,
)

CONFIG = Path(__file__).resolve().parents[2] / "configs" / "clever.yaml"
V30 = 30 / 3.6


def modes(cfg) -> list[tuple[float, float]]:
    """(frequency [Hz], damping ratio) of the oscillatory modes of the non-linear model
    linearised at rest (central differences of its right-hand side)."""
    model = NonlinearVehicle(cfg.vehicle, V30)
    y0 = model.initial_state()
    still = open_loop_command(lambda t: 0.0, lambda t: 0.0)
    jac = np.zeros((y0.size, y0.size))
    for i in range(y0.size):
        h = 1e-6 * max(1.0, abs(y0[i]))
        up, down = y0.copy(), y0.copy()
        up[i] += h
        down[i] -= h
        jac[:, i] = (np.array(model.evaluate(0, up, still)[0])
                     - np.array(model.evaluate(0, down, still)[0])) / (2 * h)
    eig = np.linalg.eigvals(jac)
    modes.real_poles = sorted(-e.real for e in eig if abs(e.imag) <= 1e-9 and abs(e) > 1e-6)
    return sorted((abs(e) / (2 * math.pi), -e.real / abs(e)) for e in eig if e.imag > 1e-9)


def main() -> None:
    cfg = load_config(CONFIG)
    h = cfg.vehicle.hydraulics
    print(f"valve flow gain: the file's Kq = {h.K_q:.4g} m^3/s; orifice at the null "
          f"{null_flow_gain(h, cfg.vehicle.nonlinear.orifice_transition):.4g} m^3/s; "
          f"Table 1's Kq = 5.505e-4 = Ce*sqrt(Ps - dPL) at dPL = "
          f"{(h.P_s - (5.505e-4 / h.C_e) ** 2) / 1e5:.0f} bar")
    pair = [p for p in valve_actuator(h).poles() if abs(p) > 1]
    print(f"eq 56 hydraulic resonance: {abs(pair[0]) / (2 * math.pi):.0f} Hz, "
          f"damping {-pair[0].real / abs(pair[0]):.2f}")
    for load in ("cabin", "none"):
        c = load_config(CONFIG, [Override("nonlinear.actuator_load", load)])
        text = ", ".join(f"{f:.2f} Hz ({z:.2f})" for f, z in modes(c))
        print(f"oscillatory modes at rest, 30 km/h, actuator_load {load}: {text}")
        tilt = modes.real_poles[0]
        print(f"  tilt-loop real pole: {tilt:.4g} 1/s, tau = {1 / tilt:.4g} s "
              f"(eq 57: {tilt_time_constant(c.vehicle.hydraulics):.4g} s)")
    model = NonlinearVehicle(cfg.vehicle, V30)
    c1 = load_config(CONFIG, [Override("rear_tyre.stiffness", "c1")]).vehicle.rear_tyre
    print(f"eq 75 as printed at the static rear load {model.rear_load:.0f} N: "
          f"{rear_cornering_stiffness(c1, model.rear_load) / 1e3:.1f} kN/rad "
          f"(Table 1: {cfg.vehicle.lateral.C_alpha_r / 1e3:.1f})")
    for camber in ("0", "1.0"):
        c = load_config(CONFIG, [Override("rear_tyre.C_gamma", camber)])
        ratios = []
        for kmh in (30, 60, 120):
            speed = kmh / 3.6
            gains = controller_gains(c.vehicle, speed, 0.0)
            run = simulate(c.vehicle, speed, sdtc_command(
                c.vehicle, speed, gains, lambda t: 0.5 * min(t, 1.0), False), 8.0, [1.0])
            ratios.append(f"{kmh} km/h {run.a_y[-1] / 0.5:.3f}")
        print(f"steady ay/ayd (0.5 m/s^2 after a 1 s ramp, 8 s), rear_tyre.C_gamma = "
              f"{camber}: " + ", ".join(ratios))


if __name__ == "__main__":
    main()
