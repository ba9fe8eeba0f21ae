"""The SDTC controller of figure 3: demand laws (eqs 5-6) and the steering feedback (eq 58).

The driver's steering-wheel angle δw and the speed V give a lateral acceleration demand ayd
(eq 5). From it the controller derives a steer demand ``δd = Kδd·ayd`` and a tilt demand
``θd = Kθd·ayd``, and steers the front wheel by ::

    δf = δd − Kδθ·(θd − θ)

so that the wheel steers less (or counter-steers) while the cabin lags its tilt demand. With
the tilt loop ``θ = T·θd`` this is ``δf/ayd = Kδd − Kδθ·Kθd·(1 − T)``, the garbled eq 58
(``G11 = δf/δd = 1 − (Kθd·Kδθ/Kδd)·τs/(1 + τs)`` for the first-order T). Kδθ = 0 is the
original direct tilt control (DTC).

Steer demand laws
-----------------
``kinematic``
    Eq 6: ``Kδd = L/V²`` and ``Kθd = Kθ/g``.
``compensated``
    ``Kθd = Kθ/g`` and Kδd chosen at each speed so that the steady-state ay equals ayd:
    ``Kδd = (1 − G2(0)·Kθd)/G1(0)``, from the steady-state gains of the lateral dynamics.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .lateral_dynamics import lateral_dynamics
from .params import VehicleParams


@dataclass(frozen=True)
class DemandGains:
    """Demand gains of the controller at one speed.

    Attributes
    ----------
    K_delta_d : float
        Steer demand gain Kδd = δd/ayd [rad/(m/s²)].
    K_theta_d : float
        Tilt demand gain Kθd = θd/ayd [rad/(m/s²)].
    """

    K_delta_d: float
    K_theta_d: float


def lateral_acceleration_demand(delta_w, speed: float, v: VehicleParams):
    """Eq 5: ayd = δw·Rw·V²/L [m/s²].

    Parameters
    ----------
    delta_w : float or ndarray
        Steering-wheel angle [rad].
    speed : float
        Forward speed V [m/s].
    v : VehicleParams
    """
    return np.asarray(delta_w) * v.controller.R_w * speed ** 2 / v.lateral.L


def demand_gains(v: VehicleParams, speed: float, law: str | None = None) -> DemandGains:
    """Kδd and Kθd at one speed under a steer demand law.

    Parameters
    ----------
    v : VehicleParams
    speed : float
        Forward speed V [m/s].
    law : {"kinematic", "compensated"}, optional
        Defaults to ``v.controller.steer_demand``.

    Returns
    -------
    DemandGains
    """
    law = law or v.controller.steer_demand
    k_theta_d = v.controller.K_theta / v.model.g
    if law == "kinematic":
        return DemandGains(K_delta_d=v.lateral.L / speed ** 2, K_theta_d=k_theta_d)
    if law == "compensated":
        g1_0, g2_0 = lateral_dynamics(v.lateral, speed).dc_gain()[0]
        return DemandGains(K_delta_d=float((1.0 - g2_0 * k_theta_d) / g1_0),
                           K_theta_d=k_theta_d)
    raise ValueError(f"unknown steer demand law {law!r}")


def front_steer_per_demand(gains: DemandGains, k_dtheta: float, tilt_loop: np.ndarray):
    """δf/ayd = Kδd − Kδθ·Kθd·(1 − T) at the frequencies where T was evaluated.

    Parameters
    ----------
    gains : DemandGains
    k_dtheta : float
        Steering gain Kδθ [rad/rad].
    tilt_loop : ndarray
        T = θ/θd evaluated at some complex frequencies.

    Returns
    -------
    ndarray
        δf/ayd [rad/(m/s²)], complex.
    """
    return gains.K_delta_d - k_dtheta * gains.K_theta_d * (1.0 - np.asarray(tilt_loop))
