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
"""

from __future__ import annotations

import numpy as np

from ..params import HydraulicParams, ModelOptions
from .lti import Rational


def valve_actuator(h: HydraulicParams) -> Rational:
    """G9 = xp/xv of eq 54 [m per unit spool opening].

    Parameters
    ----------
    h : HydraulicParams

    Returns
    -------
    Rational
        Third order with a free integrator.
    """
    ap2 = h.A_p ** 2
    den = np.array([h.V_t * h.M_t / (4.0 * h.beta_e * ap2),
                    h.V_t * h.B_p / (4.0 * h.beta_e * ap2) - h.K_c * h.M_t / ap2,
                    1.0 - h.B_p * h.K_c / ap2,
                    0.0])
    return Rational(np.array([h.K_q / h.A_p]), den)


def tilt_time_constant(h: HydraulicParams) -> float:
    """τ of eq 57 [s]."""
    return (h.A_p ** 2 - h.B_p * h.K_c) / (h.K_q * h.K_xv * h.A_p * h.b_theta)


def tilt_actuator(h: HydraulicParams, model: ModelOptions) -> Rational:
    """Closed tilt position loop T = θ/θd.

    Parameters
    ----------
    h : HydraulicParams
    model : ModelOptions
        ``model.actuator`` picks ``"first-order"`` (G9a, eq 57) or ``"full"`` (eq 56).

    Returns
    -------
    Rational
        Unit steady-state gain in both cases (the loop has an integrator).
    """
    if model.actuator == "first-order":
        return Rational(np.array([1.0]), np.array([tilt_time_constant(h), 1.0]))
    g9 = valve_actuator(h)
    loop_num = g9.num * h.K_xv * h.b_theta
    den = g9.den.copy()
    den[-1] += loop_num[-1]
    return Rational(loop_num, den)
