"""The linear model as python-control systems, built from the blocks' own coefficients.

:func:`plant` (eq 59) and :func:`closed_loop` (eqs 58-64) take the coefficients of
:func:`~tiltgain.linear.vehicle_system.vehicle_blocks` and combine them with python-control's
own transfer-function algebra, following the equations literally; python-control then
evaluates them independently of :mod:`tiltgain.linear.rational` (what users, the slow
reference :mod:`tiltgain.design.brute_force` and the cross-checks use). python-control is
imported only here, inside the functions.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..argument_rules import one_speed, steering_gain
from ..params import VehicleParams
from .controller import ControllerGains, controller_gains, front_steer_per_demand
from .rational import Rational
from .vehicle_system import vehicle_blocks

__all__ = ["to_control", "plant", "closed_loop"]


def to_control(r: Rational) -> Any:
    """One transfer function (coefficients without leading axes) as ``control.tf``."""
    import control

    return control.tf(np.trim_zeros(r.num, "f") if np.any(r.num) else r.num[-1:],
                      np.trim_zeros(r.den, "f"))


def _blocks(v: VehicleParams, speed: float) -> dict[str, Any]:
    """The blocks at ``speed`` as python-control transfer functions."""
    b = vehicle_blocks(v, speed)
    return {"g1": to_control(b.lateral[0]), "g2": to_control(b.lateral[1]),
            "g3": to_control(b.g3), "g4": to_control(b.g4),
            "g5": to_control(b.suspension[0]), "g6": to_control(b.suspension[1]),
            "t": to_control(b.tilt),
            "ts": None if b.tilt_steer is None else to_control(b.tilt_steer)}


def _plant(g: dict[str, Any]) -> tuple[tuple[Any, Any], tuple[Any, Any]]:
    if g["ts"] is not None:   # coupled servo: θ = Tθ·θd + Tδ·δf, ΔFz = a·ay + G3·G6·θ
        load = g["g5"] + g["g4"] * g["g6"]
        p11 = g["g1"] + g["g2"] * g["ts"]
        p12 = g["g2"] * g["t"]
        return (p11, p12), (load * p11 + g["g3"] * g["g6"] * g["ts"],
                            load * p12 + g["g3"] * g["g6"] * g["t"])
    p11 = g["g1"]                                                            # eq 60
    p12 = g["t"] * g["g2"]                                                   # eq 61
    p21 = g["g1"] * g["g5"] + g["g1"] * g["g4"] * g["g6"]                    # eq 62
    p22 = (g["t"] * g["g2"] * g["g4"] * g["g6"] + g["t"] * g["g3"] * g["g6"]
           + g["t"] * g["g2"] * g["g5"])                                     # eq 63
    return (p11, p12), (p21, p22)


def plant(v: VehicleParams, speed: float) -> Any:
    """The transfer matrix of eq 59 as a python-control system.

    Parameters
    ----------
    v : VehicleParams
    speed : float
        Forward speed V [m/s].

    Returns
    -------
    control.TransferFunction
        Inputs ``delta_f`` [rad], ``theta_d`` [rad]; outputs ``a_y`` [m/s²], ``dF_z`` [N].

    Raises
    ------
    ConfigError
        Naming ``speed``: not one finite number > 0 (a number or an array of one,
        :func:`tiltgain.argument_rules.one_speed`).
    ModelError
        If a block is unstable at ``speed``.
    """
    import control

    (p11, p12), (p21, p22) = _plant(_blocks(v, one_speed(speed)))
    return control.combine_tf([[p11, p12], [p21, p22]], inputs=["delta_f", "theta_d"],
                              outputs=["a_y", "dF_z"])


def closed_loop(v: VehicleParams, speed: float, K_dtheta: float, law: str | None = None,
                gains: ControllerGains | None = None, with_dfz: bool = True) -> Any:
    """Closed-loop ay/ayd and ΔFz/ayd (eqs 58-64) as a python-control system.

    Parameters
    ----------
    v : VehicleParams
    speed : float
        Forward speed V [m/s].
    K_dtheta : float
        Steering gain Kδθ [rad/rad]; 0 is direct tilt control.
    law : {"kinematic", "compensated"}, optional
        Steer demand law; defaults to the vehicle file's.
    gains : ControllerGains, optional
        Demand gains Kδd, Kθd to use instead of the law's (a table's, say).
    with_dfz : bool
        Also the ΔFz output (else ay alone).

    Returns
    -------
    control.TransferFunction
        Input ``a_yd`` [m/s²]; outputs ``a_y`` [m/s²] and ``dF_z`` [N].

    Raises
    ------
    ConfigError
        Naming ``speed`` or ``K_dtheta`` (:func:`tiltgain.argument_rules.one_speed`,
        :func:`tiltgain.argument_rules.steering_gain`).
    ModelError
        If a block is unstable at ``speed``.
    """
    import control

    speed, K_dtheta = one_speed(speed), steering_gain(K_dtheta)
    g = _blocks(v, speed)
    gains = (gains.with_steering_gain(K_dtheta) if gains is not None
             else controller_gains(v, speed, K_dtheta, law))
    # Eq 58 (δf/ayd = Kδd·G11) and eq 64 (θd = Kθd·ayd), as transfer functions.
    steer = front_steer_per_demand(gains, g["t"], g["ts"])
    if not with_dfz:
        p11, p12 = _plant(g)[0]
        ay = p11 * steer + p12 * gains.K_theta_d
        return control.combine_tf([[ay]], inputs=["a_yd"], outputs=["a_y"])
    (p11, p12), (p21, p22) = _plant(g)
    ay = p11 * steer + p12 * gains.K_theta_d
    dfz = p21 * steer + p22 * gains.K_theta_d
    return control.combine_tf([[ay], [dfz]], inputs=["a_yd"], outputs=["a_y", "dF_z"])
