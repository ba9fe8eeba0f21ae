"""Non-linear tyre side forces, paper section 4.1 (eqs 65-81).

Front: the motorcycle tyre's simplified Magic Formula (eqs 65-71, Table 3) with camber thrust.
Rear: car tyres by Pacejka's similarity method (eqs 72-81, Table 4), each on its own load, with
the camber of the rolling rear module (eq 81). Slip and camber angles [rad], loads and forces
[N]. A tyre with no load (Fz <= 0) gives no force.

The laws sit in the integrator's inner loop, so each is written once, over plain floats:
:func:`front_force` and :func:`rear_force` take the load, the angles and a tuple of constants
that :func:`front_tyre` and :func:`rear_tyre` compute once from the parameters. Plain functions
of floats and tuples, they run as they are in Python and compile unchanged with numba
(:mod:`tiltgain.nonlinear.compiled`); :func:`front_side_force` and :func:`rear_side_force` are
the same laws called with the parameters.

Small-slip limits (what the linear model sees): the front gives ``Cα·α + Cγ·γ`` with
``Cα = C_alpha·Fz`` and ``Cγ = C_gamma·Fz``; the rear gives ``Cα(Fz)·(α + Cγ/Cα·γ)``.
"""

from __future__ import annotations

import math

from ..params import FrontTyreParams, RearTyreParams

__all__ = ["FrontTyre", "RearTyre", "front_tyre", "rear_tyre", "front_force", "rear_force",
           "front_side_force", "rear_side_force", "rear_cornering_stiffness",
           "rear_stiffness_scale"]

FrontTyre = tuple[float, float, float, float, float, float]
"""The constants of eqs 65-71: ``(C = d8, d4, d6, d7, C_alpha, C_gamma)``."""
RearTyre = tuple[float, float, float, float, float, float, float, float]
"""The constants of eqs 72-81: ``(scale·c1·c2·Fz0, Fz0, C_gamma, C, E, Cα(Fz0), D0, B0)``."""


def front_tyre(p: FrontTyreParams) -> FrontTyre:
    """The constants of eqs 65-71 for :func:`front_force`.

    Parameters
    ----------
    p : FrontTyreParams
    """
    return (p.d8, p.d4, p.d6, p.d7, p.C_alpha, p.C_gamma)        # C = d8: eq 66


def front_force(alpha: float, gamma: float, f_z: float, tyre: FrontTyre) -> float:
    """Eqs 65-71: side force of the front tyre [N].

    Parameters
    ----------
    alpha : float
        Transient slip angle α' [rad].
    gamma : float
        Camber angle γ [rad] (the cabin tilt).
    f_z : float
        Vertical load [N].
    tyre : FrontTyre
        From :func:`front_tyre`.
    """
    c, d4, d6, d7, c_a, c_g = tyre
    if f_z <= 0.0:
        return 0.0
    d = d4 * f_z / (1.0 + d7 * gamma * gamma)                    # eq 67
    c_alpha = c_a * f_z
    b = c_alpha / (c * d)                                         # eq 68
    s_v = d6 * f_z * gamma                                        # eq 70
    s_h = c_g * f_z * gamma / c_alpha - s_v / c_alpha             # eqs 69, 71
    return d * math.sin(c * math.atan(b * (alpha + s_h))) + s_v   # eq 65


def front_side_force(p: FrontTyreParams, alpha: float, gamma: float, f_z: float) -> float:
    """:func:`front_force` [N] with the tyre's parameters ``p`` in place of its constants."""
    return front_force(alpha, gamma, f_z, front_tyre(p))


def _stiffness_factor(p: RearTyreParams, scale: float) -> float:
    """``scale·c1·c2·Fz0`` of eq 75 [N/rad]."""
    return scale * p.c1 * p.c2 * p.F_z0


def rear_cornering_stiffness(p: RearTyreParams, f_z: float, scale: float = 1.0) -> float:
    """Eq 75: ``Cα(Fz) = scale·c1·c2·Fz0·sin(2·atan(Fz/Fz0))`` [N/rad].

    ``scale`` = 1 is eq 75 as printed; :func:`rear_stiffness_scale` gives the factor that makes
    Cα at the static load equal the linear model's.
    """
    if f_z <= 0.0:
        return 0.0
    return _stiffness_factor(p, scale) * math.sin(2.0 * math.atan(f_z / p.F_z0))


def rear_stiffness_scale(p: RearTyreParams, static_load: float, c_alpha_r: float) -> float:
    """The factor on eq 75 that ``rear_tyre.stiffness`` asks for.

    Parameters
    ----------
    p : RearTyreParams
    static_load : float
        Static load of one rear tyre [N].
    c_alpha_r : float
        The linear model's rear cornering stiffness per tyre [N/rad].

    Returns
    -------
    float
        1 for ``"c1"``; Cαr / Cα_eq75(static load) for ``"table-1"``.
    """
    if p.stiffness == "c1":
        return 1.0
    return c_alpha_r / rear_cornering_stiffness(p, static_load)


def rear_tyre(p: RearTyreParams, scale: float = 1.0) -> RearTyre:
    """The constants of eqs 72-81 for :func:`rear_force`.

    Parameters
    ----------
    p : RearTyreParams
    scale : float
        Factor on eq 75 (see :func:`rear_stiffness_scale`).
    """
    c_alpha0 = rear_cornering_stiffness(p, p.F_z0, scale)
    d0 = p.mu0 * p.F_z0                                               # eq 76
    return (_stiffness_factor(p, scale), p.F_z0, p.C_gamma, p.C, p.E, c_alpha0, d0,
            c_alpha0 / (p.C * d0))                                    # eq 77


def rear_force(alpha: float, gamma: float, f_z: float, tyre: RearTyre) -> float:
    """Eqs 72-81: side force of one rear tyre [N].

    Parameters
    ----------
    alpha : float
        Transient slip angle α' [rad].
    gamma : float
        Camber angle [rad] (the rear-module roll φ).
    f_z : float
        Vertical load of this tyre [N].
    tyre : RearTyre
        From :func:`rear_tyre`.
    """
    k, f_z0, c_g, shape, curv, c_alpha0, d0, b0 = tyre
    if f_z <= 0.0:
        return 0.0
    c_alpha = k * math.sin(2.0 * math.atan(f_z / f_z0))              # eq 75
    shift = c_g * f_z * gamma / c_alpha                               # eq 81
    a_eq = (c_alpha / c_alpha0) * (f_z0 / f_z) * (alpha + shift)      # eq 80
    # Keep tan finite (saturated long before); NaN goes to the limit, as min/max would.
    a_eq = a_eq if a_eq < 1.5 else 1.5
    a_eq = a_eq if a_eq > -1.5 else -1.5
    bx = b0 * math.tan(a_eq)                                          # eq 74, no horizontal shift
    f_y0 = d0 * math.sin(shape * math.atan(bx - curv * (bx - math.atan(bx))))   # eq 78
    return f_z / f_z0 * f_y0                                          # eq 79


def rear_side_force(p: RearTyreParams, alpha: float, gamma: float, f_z: float,
                    scale: float = 1.0) -> float:
    """:func:`rear_force` [N] with the tyre's parameters ``p`` (and the factor ``scale`` on eq
    75, :func:`rear_stiffness_scale`) in place of its constants."""
    return rear_force(alpha, gamma, f_z, rear_tyre(p, scale))
