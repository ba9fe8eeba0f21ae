"""Valve, actuator and tilt position loop, paper section 3.4 (eqs 37-57).

Linearised valve flow ``QL = Kq·xv + Kc·ΔPL`` (eq 37), oil compressibility in the total
volume Vt (eq 50) and the piston force balance ``Mt·xp'' = Ap·ΔPL − Bp·xp'`` (eq 51, external
load neglected as in the paper) give the spool-to-piston transfer function (eq 54)::

    G9 = xp/xv = (Kq/Ap) / ( Vt·Mt/(4βe·Ap²)·s³ + (Vt·Bp/(4βe·Ap²) − Kc·Mt/Ap²)·s²
                             + (1 − Bp·Kc/Ap²)·s )

The tilt loop of figure 11 feeds the tilt error through the spool gain Kxv and the actuator
ratio bθ: ``θ/θd = G9·Kxv·bθ/(1 + G9·Kxv·bθ)`` (eq 56). Dropping the hydraulic resonance leaves
the first-order lag ``G9a = 1/(1 + τ·s)`` with (eq 57)::

    τ = (Ap² − Bp·Kc) / (Kq·Kxv·Ap·bθ)

Tilt servo models
-----------------
``model.actuator`` names the tilt servo T = θ/θd the vehicle system uses; each is one function
of :data:`TILT_SERVOS`, taking the whole vehicle (one, or N as a ParamSet), so a model may use
any section (the cabin inertia reflected onto the piston, say) and may depend on speed through
its leading axes. A new model is one function here and its name in
``tiltgain.params.ACTUATOR_MODELS``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import overload

from ..params import HydraulicParams, VehicleParams
from .param_set import FloatArray, ParamSet, SectionValues
from .rational import Rational, coefficients

__all__ = ["valve_actuator", "tilt_time_constant", "first_order_servo", "hydraulic_servo",
           "TILT_SERVOS", "tilt_servo"]

Hydraulics = HydraulicParams | SectionValues


def valve_actuator(h: Hydraulics) -> Rational:
    """G9 = xp/xv of eq 54 [m per unit spool opening].

    Parameters
    ----------
    h : HydraulicParams or SectionValues
        One vehicle's hydraulics (floats) or N vehicles' (arrays of shape (N, 1)).

    Returns
    -------
    Rational
        Third order with a free integrator.
    """
    ap2 = h.A_p ** 2
    den = coefficients(h.V_t * h.M_t / (4.0 * h.beta_e * ap2),
                       h.V_t * h.B_p / (4.0 * h.beta_e * ap2) - h.K_c * h.M_t / ap2,
                       1.0 - h.B_p * h.K_c / ap2,
                       0.0)
    return Rational(coefficients(h.K_q / h.A_p), den)


@overload
def tilt_time_constant(h: HydraulicParams) -> float: ...
@overload
def tilt_time_constant(h: SectionValues) -> FloatArray: ...
def tilt_time_constant(h: Hydraulics) -> float | FloatArray:
    """τ of eq 57 [s]."""
    return (h.A_p ** 2 - h.B_p * h.K_c) / (h.K_q * h.K_xv * h.A_p * h.b_theta)


def first_order_servo(v: VehicleParams | ParamSet) -> Rational:
    """``first-order``: T = G9a = 1/(1 + τ·s), eq 57, the paper's design model."""
    tau = tilt_time_constant(v.hydraulics)
    return Rational(coefficients(0.0 * tau, 1.0), coefficients(tau, 1.0))


def hydraulic_servo(v: VehicleParams | ParamSet) -> Rational:
    """``full``: the loop of eq 56 closed around the third-order G9 of eq 54."""
    h = v.hydraulics
    g9 = valve_actuator(h)
    loop = g9.num[..., -1] * h.K_xv * h.b_theta  # Kq/Ap·Kxv·bθ
    den = g9.den.copy()
    den[..., -1] += loop
    return Rational(coefficients(0.0 * loop, 0.0, 0.0, loop), den)


TiltServo = Callable[[VehicleParams | ParamSet], Rational]

TILT_SERVOS: dict[str, TiltServo] = {"first-order": first_order_servo,
                                     "full": hydraulic_servo}
"""The tilt servo models T = θ/θd by their ``model.actuator`` name."""


def tilt_servo(v: VehicleParams | ParamSet) -> Rational:
    """T = θ/θd of the vehicle's ``model.actuator`` (unit steady-state gain: the loop
    integrates the tilt error).

    Parameters
    ----------
    v : VehicleParams or ParamSet
        For a ParamSet the base's choice applies to every vehicle.

    Returns
    -------
    Rational
        Leading axes () for one vehicle, (N, 1) for a ParamSet.
    """
    model = v.base.model.actuator if isinstance(v, ParamSet) else v.model.actuator
    try:
        servo = TILT_SERVOS[model]
    except KeyError:
        raise ValueError(f"unknown tilt servo model {model!r}; expected one of "
                         f"{tuple(TILT_SERVOS)}") from None
    return servo(v)
