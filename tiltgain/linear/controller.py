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
    Under the ``coupled`` tilt servo the plant's P11(0), P12(0) replace G1(0), G2(0) and the
    law keeps the steady state at ayd for every Kδθ with a part of Kδd proportional to Kδθ
    (:func:`compensated_per_gain`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, overload

import numpy as np
import numpy.typing as npt

from ..argument_rules import one_speed, steer_demand_law, steering_gain
from ..params import VehicleParams, forward_speed
from .lateral_dynamics import lateral_dynamics
from .param_set import FloatArray, ParamSet

__all__ = ["ControllerGains", "GainTable", "lateral_acceleration_demand", "tilt_demand_gain",
           "steer_demand_gain", "plant_dc", "compensated_per_gain", "demand_gains",
           "schedule_demand_gains", "controller_gains",
           "front_steer", "steer_law", "front_steer_per_demand"]


@dataclass(frozen=True)
class ControllerGains:
    """The three SDTC gains at one speed (figure 3).

    Attributes
    ----------
    K_delta_d : float
        Steer demand gain Kδd = δd/ayd [rad/(m/s²)].
    K_theta_d : float
        Tilt demand gain Kθd = θd/ayd [rad/(m/s²)].
    K_dtheta : float
        Steering gain Kδθ on the tilt error [rad/rad]; 0 is direct tilt control.
    """

    K_delta_d: float
    K_theta_d: float
    K_dtheta: float = 0.0

    def with_steering_gain(self, K_dtheta: float) -> ControllerGains:
        """The same demand gains with steering gain ``K_dtheta`` [rad/rad]."""
        return ControllerGains(self.K_delta_d, self.K_theta_d, float(K_dtheta))


@overload
def lateral_acceleration_demand(delta_w: float, speed: float, v: VehicleParams) -> float: ...
@overload
def lateral_acceleration_demand(delta_w: npt.NDArray[Any], speed: float, v: VehicleParams,
                                ) -> FloatArray: ...
def lateral_acceleration_demand(delta_w: float | npt.NDArray[Any], speed: float,
                                v: VehicleParams) -> float | FloatArray:
    """Eq 5: ayd = δw·Rw·V²/L [m/s²].

    Parameters
    ----------
    delta_w : float or ndarray
        Steering-wheel angle [rad].
    speed : float
        Forward speed V [m/s] (> 0: :func:`tiltgain.params.forward_speed`).
    v : VehicleParams
    """
    out: float | FloatArray = (np.asarray(delta_w) * v.controller.R_w
                               * forward_speed(speed) ** 2 / v.lateral.L)
    return out


def tilt_demand_gain(v: VehicleParams | ParamSet) -> float | FloatArray:
    """Kθd = Kθ/g of eq 6 [rad/(m/s²)], whatever the steer demand law."""
    return v.controller.K_theta / v.model.g


def steer_demand_gain(law: str, v: VehicleParams | ParamSet, speed: float | FloatArray,
                      lateral_dc: FloatArray | None = None) -> float | FloatArray:
    """Kδd of a steer demand law [rad/(m/s²)] at ``speed`` [m/s].

    Parameters
    ----------
    law : {"kinematic", "compensated"}
    v : VehicleParams or ParamSet
    speed : float or ndarray
        Forward speed [m/s] (shape (S,) with a ParamSet: the result is (N, S)), each > 0.
    lateral_dc : ndarray, optional
        G1(0), G2(0) of the lateral dynamics at ``speed`` (last axis), needed by
        ``compensated``; computed when not given.

    Raises
    ------
    ConfigError
        Naming the speed, if one is not a finite number > 0
        (:func:`tiltgain.params.forward_speed`): at 0 eq 6 is L/0 and the compensated law
        0/0; naming ``law`` if it is not a steer demand law
        (:func:`tiltgain.argument_rules.steer_demand_law`).
    """
    speed = forward_speed(speed)
    law = steer_demand_law(law)
    if law == "kinematic":
        return v.lateral.L / speed ** 2                                       # eq 6
    if lateral_dc is None:                                                    # compensated
        lateral_dc = plant_dc(v, speed)[0]
    g1_0, g2_0 = lateral_dc[..., 0], lateral_dc[..., 1]
    return (1.0 - g2_0 * tilt_demand_gain(v)) / g1_0


def plant_dc(v: VehicleParams | ParamSet, speed: float | FloatArray,
             ) -> tuple[FloatArray, FloatArray | None]:
    """P11(0), P12(0) (last axis) and, under the ``coupled`` servo, Tθ(0), Tδ(0).

    Without coupling P11(0), P12(0) are G1(0), G2(0) of the lateral dynamics (T(0) = 1).
    """
    from .tilt_actuator import COUPLED, actuator_model

    if actuator_model(v) != COUPLED:
        return lateral_dynamics(v.lateral, speed).dc_gain(), None
    from .vehicle_system import model_blocks

    b = model_blocks(v, speed)
    assert b.tilt_steer is not None
    lat = b.lateral.dc_gain()
    t0, ts0 = b.tilt.dc_gain(), b.tilt_steer.dc_gain()
    return (np.stack([lat[..., 0] + lat[..., 1] * ts0, lat[..., 1] * t0], axis=-1),
            np.stack([t0, ts0], axis=-1))


def compensated_per_gain(K_theta_d: npt.ArrayLike, plant_dc: FloatArray,
                         tilt_dc: FloatArray) -> FloatArray:
    """Kδd1 of the ``compensated`` law under the ``coupled`` tilt servo [rad/(m/s²)].

    With θ = Tθ·θd + Tδ·δf the tilt error does not vanish in a steady turn (Tθ(0) ≠ 1,
    Tδ(0) ≠ 0 where the valve's Kc lets the cabin's moment droop the tilt), so Kδθ changes the
    steady-state ay. The law keeps ay/ayd(0) = 1 at every Kδθ with Kδd = Kδd0 + Kδθ·Kδd1::

        Kδd0 = (1 − P12(0)·Kθd)/P11(0)
        Kδd1 = (Kθd·(P11(0)·(1 − Tθ(0)) + P12(0)·Tδ(0)) − Tδ(0)) / P11(0)

    Parameters
    ----------
    K_theta_d : array_like
        Kθd [rad/(m/s²)].
    plant_dc : ndarray
        P11(0), P12(0) along the last axis.
    tilt_dc : ndarray
        Tθ(0), Tδ(0) along the last axis.
    """
    p11, p12 = plant_dc[..., 0], plant_dc[..., 1]
    t0, ts0 = tilt_dc[..., 0], tilt_dc[..., 1]
    ktd = np.asarray(K_theta_d, dtype=float)
    return np.asarray((ktd * (p11 * (1.0 - t0) + p12 * ts0) - ts0) / p11)


def demand_gains(v: VehicleParams, speed: float, law: str | None = None) -> ControllerGains:
    """Kδd and Kθd at one speed under a steer demand law (with Kδθ = 0).

    Parameters
    ----------
    v : VehicleParams
    speed : float
        Forward speed V [m/s].
    law : {"kinematic", "compensated"}, optional
        Defaults to ``v.controller.steer_demand``.

    Returns
    -------
    ControllerGains
    """
    law = law or v.controller.steer_demand
    return ControllerGains(K_delta_d=float(steer_demand_gain(law, v, speed)),
                           K_theta_d=float(tilt_demand_gain(v)))


def schedule_demand_gains(v: VehicleParams, speeds: npt.ArrayLike, K_dtheta: npt.ArrayLike,
                          law: str | None = None) -> tuple[FloatArray, FloatArray]:
    """Kδd and Kθd of a law at each speed with its steering gain, as a schedule holds them.

    Under the ``coupled`` servo the compensated law's Kδd is Kδd0 + Kδθ·Kδd1
    (:func:`compensated_per_gain`); otherwise it does not depend on Kδθ.

    Parameters
    ----------
    v : VehicleParams
    speeds : array_like
        Forward speeds V [m/s], shape (S,).
    K_dtheta : array_like
        Steering gain Kδθ at each speed [rad/rad], shape (S,).
    law : {"kinematic", "compensated"}, optional
        Defaults to ``v.controller.steer_demand``.

    Returns
    -------
    K_delta_d, K_theta_d : ndarray
        [rad/(m/s²)], shape (S,).
    """
    law = law or v.controller.steer_demand
    speeds = np.asarray(speeds, dtype=float)
    k = np.asarray(K_dtheta, dtype=float)
    ktd = np.full(speeds.shape, float(tilt_demand_gain(v)))
    if law != "compensated":
        return np.asarray(steer_demand_gain(law, v, speeds), dtype=float), ktd
    dc, tilt = plant_dc(v, speeds)
    kdd = np.asarray(steer_demand_gain(law, v, speeds, dc), dtype=float)
    if tilt is not None:
        kdd = kdd + k * compensated_per_gain(ktd, dc, tilt)
    return kdd, ktd


def controller_gains(v: VehicleParams, speed: float, K_dtheta: float,
                     law: str | None = None) -> ControllerGains:
    """A fixed steering gain Kδθ [rad/rad] with the demand gains of the law at ``speed`` [m/s]
    (:func:`schedule_demand_gains` at one speed: under the ``coupled`` servo the compensated
    law's Kδd depends on Kδθ).

    Raises
    ------
    ConfigError
        Naming ``speed`` or ``K_dtheta`` (:func:`tiltgain.argument_rules.one_speed`,
        :func:`tiltgain.argument_rules.steering_gain`).
    """
    u, k = one_speed(speed), steering_gain(K_dtheta)
    kdd, ktd = schedule_demand_gains(v, [u], [k], law)
    return ControllerGains(float(kdd[0]), float(ktd[0]), k)


def front_steer(gains: ControllerGains, a_yd: float, theta: float) -> tuple[float, float, float]:
    """The controller of figure 3 at one instant: (δd, θd, δf) [rad] for ayd [m/s²] and θ [rad].

    ``δd = Kδd·ayd``, ``θd = Kθd·ayd`` and ``δf = δd − Kδθ·(θd − θ)``.
    """
    return steer_law(gains.K_delta_d, gains.K_theta_d, gains.K_dtheta, a_yd, theta)


def steer_law(K_delta_d: float, K_theta_d: float, K_dtheta: float, a_yd: float, theta: float,
              ) -> tuple[float, float, float]:
    """:func:`front_steer` over plain floats (the form the non-linear model's compiled
    right-hand side calls, :mod:`tiltgain.nonlinear.compiled`): (δd, θd, δf) [rad]."""
    delta_d, theta_d = K_delta_d * a_yd, K_theta_d * a_yd
    return delta_d, theta_d, delta_d - K_dtheta * (theta_d - theta)


def front_steer_per_demand(gains: ControllerGains, tilt_loop: Any,
                           tilt_steer: Any = None) -> Any:
    """Eq 58 in the frequency domain: δf/ayd = Kδd − Kδθ·Kθd·(1 − T).

    Under the ``coupled`` servo (θ = Tθ·θd + Tδ·δf) the steer feeds back on itself through
    the tilt error: δf/ayd = (Kδd − Kδθ·Kθd·(1 − Tθ))/(1 − Kδθ·Tδ).

    Parameters
    ----------
    gains : ControllerGains
    tilt_loop : ndarray or control.TransferFunction
        T = θ/θd (Tθ), evaluated at complex frequencies or as a transfer function.
    tilt_steer : ndarray or control.TransferFunction, optional
        Tδ = θ/δf of the coupled servo, of the same kind.

    Returns
    -------
    ndarray or control.TransferFunction
        δf/ayd [rad/(m/s²)], of the same kind as ``tilt_loop``.
    """
    steer = gains.K_delta_d - gains.K_dtheta * gains.K_theta_d * (1.0 - tilt_loop)
    if tilt_steer is None or gains.K_dtheta == 0:
        return steer
    return steer / (1.0 - gains.K_dtheta * tilt_steer)


@dataclass(frozen=True)
class GainTable:
    """A gain schedule as a controller reads it: the three gains at breakpoint speeds.

    Between breakpoints every gain is interpolated linearly in speed and clamped at the ends,
    exactly as the C header's ``tiltgain_*_at`` functions do it.

    Attributes
    ----------
    speeds : ndarray
        Breakpoint speeds [m/s], strictly increasing.
    K_dtheta : ndarray
        Steering gain Kδθ [rad/rad].
    K_delta_d, K_theta_d : ndarray
        Demand gains Kδd, Kθd [rad/(m/s²)].
    status : tuple of str
        The sweep's status of each row.
    source : str
        Where the table came from (the path as given), for messages.
    provenance : str
        What made it (tool version and vehicle digest: the ``summary`` of the table's
        ``schedule.meta.json``, or the comment line of an older table).
    sha256 : str
        SHA-256 of the table's text as read (the ``table_sha256`` its sidecar records), or
        empty for a table not read from a file: what outputs record of it, beside the file's
        name (never the path, which depends on the working folder and the machine).
    """

    speeds: np.ndarray
    K_dtheta: np.ndarray
    K_delta_d: np.ndarray
    K_theta_d: np.ndarray
    status: tuple[str, ...]
    source: str = ""
    provenance: str = ""
    sha256: str = ""

    def at(self, speed: float) -> ControllerGains:
        """The gains at ``speed`` [m/s]: linear in speed, clamped at the ends.

        ``speed`` is one forward speed under the rule of every speed
        (:func:`tiltgain.argument_rules.one_speed`: a number or an array of one, finite and
        > 0).

        Raises
        ------
        ConfigError
            Naming ``speed``: NaN, inf, text, an array of more (or no) speeds, a speed <= 0.
        """
        u = one_speed(speed)
        k, kd, kt = (float(np.interp(u, self.speeds, col))
                     for col in (self.K_dtheta, self.K_delta_d, self.K_theta_d))
        return ControllerGains(K_delta_d=kd, K_theta_d=kt, K_dtheta=k)
