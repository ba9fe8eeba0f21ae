"""The time histories of one simulated manoeuvre at one controller setting.

Produced by the non-linear model (:mod:`tiltgain.nonlinear.vehicle`), consumed by the metrics,
the writers and the plots. Arrays share the time axis ``t``; units in brackets.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from ..linear.controller import ControllerGains

__all__ = ["Trajectory"]


@dataclass(frozen=True)
class Trajectory:
    """One run of the non-linear model.

    Attributes
    ----------
    label : str
        How the gain was chosen, e.g. ``"K_dtheta = 0.4"`` or ``"schedule"``.
    gains : ControllerGains
        Controller gains used: Kδθ [rad/rad], Kδd and Kθd [rad/(m/s²)].
    speed : float
        Forward speed, held constant [m/s].
    supply_pressure : float
        Hydraulic supply pressure Ps [Pa].
    rolled_over_at : float or None
        When the rear module rolled past its stability angle [s]; the run ends there.
        None if it did not.
    t : ndarray
        Time [s].
    delta_w : ndarray
        Steering-wheel angle [rad] (ayd·L/(Rw·V²) when the manoeuvre gives ayd).
    a_yd : ndarray
        Lateral acceleration demand [m/s²].
    delta_d, delta_f : ndarray
        Steer demand and applied front steer [rad].
    theta_d, theta : ndarray
        Tilt demand and cabin tilt relative to the rear module [rad].
    phi : ndarray
        Rear-module roll [rad].
    a_y : ndarray
        Lateral acceleration of the CoG [m/s²].
    F_z_front, F_z_left, F_z_right : ndarray
        Vertical wheel loads [N], never negative.
    F_z_left_free, F_z_right_free : ndarray
        Rear loads the suspension would give without lift [N]; negative means the wheel lifts.
    dF_z : ndarray
        Rear load transfer (F_z_left − F_z_right)/2 [N] (left is outer in a right turn).
    x_v : ndarray
        Spool position, fraction of full opening [1], |x_v| <= 1.
    dP_L : ndarray
        Load pressure P1 − P2 [Pa].
    power : ndarray
        Mechanical power the actuator delivers to the cabin, Ap·ΔPL·xp' [W].
    Q_s : ndarray
        Flow drawn from the hydraulic supply [m³/s] (Ps·Q_s is the power it draws).
    """

    label: str
    gains: ControllerGains
    speed: float
    supply_pressure: float
    rolled_over_at: float | None
    t: np.ndarray
    delta_w: np.ndarray
    a_yd: np.ndarray
    delta_d: np.ndarray
    delta_f: np.ndarray
    theta_d: np.ndarray
    theta: np.ndarray
    phi: np.ndarray
    a_y: np.ndarray
    F_z_front: np.ndarray
    F_z_left: np.ndarray
    F_z_right: np.ndarray
    F_z_left_free: np.ndarray
    F_z_right_free: np.ndarray
    dF_z: np.ndarray
    x_v: np.ndarray
    dP_L: np.ndarray
    power: np.ndarray
    Q_s: np.ndarray

    @property
    def lifted_left(self) -> np.ndarray:
        """True where the left rear wheel is off the ground."""
        return self.F_z_left_free < 0

    @property
    def lifted_right(self) -> np.ndarray:
        """True where the right rear wheel is off the ground."""
        return self.F_z_right_free < 0

    @classmethod
    def series_names(cls) -> tuple[str, ...]:
        """Names of the array attributes, in order (``t`` first)."""
        return tuple(f.name for f in fields(cls) if f.type in ("np.ndarray", np.ndarray))
