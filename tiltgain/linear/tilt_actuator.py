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
``hydraulics.actuator`` names the tilt servo the vehicle system uses. Each is written once
here, from the one valve-and-piston polynomial ``Q(s)`` of eqs 54-55 (:func:`piston_polynomial`)::

    G9  = xp/xv = 4βe·Ap·Kq / Q(s)                    (eq 54, times 4βe·Ap²/4βe·Ap²)
    G10 = xp/FL = (Vt·s − 4βe·Kc) / Q(s)              (eq 55)
    Q(s) = M·Vt·s³ + (Bp·Vt − 4βe·Kc·M)·s² + 4βe·(Ap² − Bp·Kc)·s

with the mass M on the piston:

``first-order``
    G9a = 1/(1 + τ·s) of eq 57, the paper's design model (:func:`first_order_servo`).
``full``
    Eq 56 as printed: the loop closed around G9 with the piston alone, M = Mt, unloaded.
``second-order``
    Eq 56 with the cabin's roll inertia reflected onto the piston, M = Mt + Ic·bθ²: the
    oil-column mode the paper drops is then at about 5 Hz, not 272 Hz.
``coupled``
    Eqs 54-55 with the piston load of eq 33, ``FL = −bθ·Mx``, ``Mx = G3·θ + G4·ay`` and
    ``ay = G1·δf + G2·θ`` (:func:`coupled_servo`): θ = Tθ·θd + Tδ·δf, with (H = bθ·Kxv·G9,
    W = bθ²·G10)::

        Tθ = H / (1 + H + W·(G3 + G4·G2)),    Tδ = −W·G4·G1 / (1 + H + W·(G3 + G4·G2))

    The cabin inertia (Ic·s² in G3), gravity through the valve's pressure gain (the constant
    term of G3 times Kc in G10) and the lateral acceleration's moment (G4) all load the
    piston. This is what the non-linear model (``nonlinear.actuator_load: cabin``) reduces to
    at small amplitude (``tiltgain linearise``). It depends on speed through G1, G2.

The first three are functions of the vehicle alone (:data:`TILT_SERVOS`); ``coupled`` also
takes the lateral block and the cabin moment. A new model is one function here and its name in
``tiltgain.params.ACTUATOR_MODELS``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import overload

import numpy as np

from ..params import HydraulicParams, VehicleParams
from .param_set import FloatArray, ParamSet, SectionValues
from .rational import Rational, RationalRow, coefficients, poly_add, poly_mul

__all__ = ["valve_actuator", "piston_polynomial", "tilt_time_constant", "first_order_servo",
           "hydraulic_servo", "loaded_servo", "coupled_servo", "COUPLED", "TILT_SERVOS",
           "actuator_model", "tilt_servo"]

Hydraulics = HydraulicParams | SectionValues
Mass = float | FloatArray

COUPLED = "coupled"
"""The ``hydraulics.actuator`` whose servo depends on the vehicle's motion
(:func:`coupled_servo`)."""


def piston_polynomial(h: Hydraulics, mass: Mass | None = None) -> FloatArray:
    """Q(s), the denominator of eqs 54-55 times 4βe·Ap² (highest power first).

    ``M·Vt·s³ + (Bp·Vt − 4βe·Kc·M)·s² + 4βe·(Ap² − Bp·Kc)·s`` with the piston mass M
    (default Mt) [kg].
    """
    m = h.M_t if mass is None else mass
    return coefficients(h.V_t * m, h.V_t * h.B_p - 4.0 * h.beta_e * h.K_c * m,
                        4.0 * h.beta_e * (h.A_p ** 2 - h.B_p * h.K_c), 0.0 * m)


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
    """``full``: the loop of eq 56 closed around the third-order G9 of eq 54 (piston alone)."""
    h = v.hydraulics
    g9 = valve_actuator(h)
    loop = g9.num[..., -1] * h.K_xv * h.b_theta  # Kq/Ap·Kxv·bθ
    den = g9.den.copy()
    den[..., -1] += loop
    return Rational(coefficients(0.0 * loop, 0.0, 0.0, loop), den)


def _loop_gain(h: Hydraulics) -> Mass:
    """bθ·Kxv·4βe·Ap·Kq: the numerator of H = bθ·Kxv·G9 over Q(s)."""
    return h.b_theta * h.K_xv * 4.0 * h.beta_e * h.A_p * h.K_q


def loaded_servo(v: VehicleParams | ParamSet) -> Rational:
    """``second-order``: eq 56 with the cabin inertia reflected onto the piston,
    M = Mt + Ic·bθ², i.e. T = H/(1 + H) over Q(s) of that mass."""
    h = v.hydraulics
    q = piston_polynomial(h, h.M_t + v.suspension.I_c * h.b_theta ** 2)
    k = _loop_gain(h)
    q[..., -1] += k
    return Rational(coefficients(0.0 * k, 0.0, 0.0, k), q)


def coupled_servo(v: VehicleParams | ParamSet, lateral: RationalRow, g3: Rational,
                  g4: Rational) -> tuple[Rational, Rational]:
    """``coupled``: Tθ = θ/θd and Tδ = θ/δf of eqs 54-55 with the piston load of eq 33.

    Parameters
    ----------
    v : VehicleParams or ParamSet
    lateral : RationalRow
        G1 = n1/dL, G2 = n2/dL (eq 19) at the speeds wanted.
    g3, g4 : Rational
        The cabin moment Mx = G3·θ + G4·ay (eq 33; G3 polynomial, G4 a constant).

    Returns
    -------
    (Rational, Rational)
        Tθ and Tδ over one denominator ``dL·(Q + kH) + X·(n3·dL + G4·n2)`` with
        ``X = bθ²·(Vt·s − 4βe·Kc)`` (the load compliance G10 times bθ², over Q), leading axes
        those of the lateral block.
    """
    h = v.hydraulics
    d_l = lateral.den
    n1, n2 = lateral.nums[..., 0, :], lateral.nums[..., 1, :]
    q = piston_polynomial(h)
    k = _loop_gain(h)
    q[..., -1] += k                                            # Q + kH
    x = coefficients(h.b_theta ** 2 * h.V_t, -h.b_theta ** 2 * 4.0 * h.beta_e * h.K_c)
    n3 = g3.num / g3.den[..., -1:]                              # G3 is a polynomial
    k4 = (g4.num[..., -1] / g4.den[..., -1])[..., None]        # G4 is a constant
    moment = poly_add(poly_mul(n3, d_l), k4 * n2)               # (G3 + G4·G2)·dL
    den = poly_add(poly_mul(d_l, q), poly_mul(x, moment))
    t_theta = Rational(np.asarray(k)[..., None] * d_l, den)
    t_delta = Rational(-poly_mul(x, k4 * n1), den)
    return t_theta, t_delta


TiltServo = Callable[[VehicleParams | ParamSet], Rational]

TILT_SERVOS: dict[str, TiltServo] = {"first-order": first_order_servo,
                                     "second-order": loaded_servo,
                                     "full": hydraulic_servo}
"""The tilt servo models T = θ/θd that depend on the vehicle alone, by their
``hydraulics.actuator`` name (``coupled`` is :func:`coupled_servo`)."""


def actuator_model(v: VehicleParams | ParamSet) -> str:
    """The vehicle's ``hydraulics.actuator`` (for a ParamSet, the base's)."""
    return v.base.hydraulics.actuator if isinstance(v, ParamSet) else v.hydraulics.actuator


def tilt_servo(v: VehicleParams | ParamSet) -> Rational:
    """T = θ/θd of the vehicle's ``hydraulics.actuator``, one that does not depend on the
    vehicle's motion (unit steady-state gain: the loop integrates the tilt error).

    Parameters
    ----------
    v : VehicleParams or ParamSet
        For a ParamSet the base's choice applies to every vehicle.

    Returns
    -------
    Rational
        Leading axes () for one vehicle, (N, 1) for a ParamSet.
    """
    model = actuator_model(v)
    try:
        servo = TILT_SERVOS[model]
    except KeyError:
        raise ValueError(f"unknown tilt servo model {model!r}; expected one of "
                         f"{tuple(TILT_SERVOS)} (or {COUPLED!r}, coupled_servo)") from None
    return servo(v)
