"""Non-linear tyre side forces, paper section 4.1 (eqs 65-81).

Front: the motorcycle tyre's simplified Magic Formula (eqs 65-71, Table 3) with camber thrust.
Rear: car tyres by Pacejka's similarity method (eqs 72-81, Table 4), each on its own load, with
the camber of the rolling rear module (eq 81). Slip and camber angles [rad], loads and forces
[N]. A tyre with no load (Fz <= 0) gives no force.

The laws sit in the integrator's inner loop, so each is written once, over plain floats, as a
closure that :func:`front_tyre` and :func:`rear_tyre` build from the parameters (their constants
bound once, no attribute look-ups per call); :func:`front_side_force` and :func:`rear_side_force`
are the same laws called with the parameters.

Small-slip limits (what the linear model sees): the front gives ``Cα·α + Cγ·γ`` with
``Cα = C_alpha·Fz`` and ``Cγ = C_gamma·Fz``; the rear gives ``Cα(Fz)·(α + Cγ/Cα·γ)``.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from ..params import FrontTyreParams, RearTyreParams

__all__ = ["TyreLaw", "front_tyre", "rear_tyre", "front_side_force", "rear_side_force",
           "rear_cornering_stiffness", "rear_stiffness_scale"]

TyreLaw = Callable[[float, float, float], float]
"""``law(alpha [rad], gamma [rad], f_z [N]) -> side force [N]``."""


def front_tyre(p: FrontTyreParams) -> TyreLaw:
    """Eqs 65-71 as a function ``(α', γ, Fz) -> Fy`` [rad, rad, N -> N].

    Parameters
    ----------
    p : FrontTyreParams
    """
    c = p.d8                                              # eq 66
    d4, d6, d7, c_a, c_g = p.d4, p.d6, p.d7, p.C_alpha, p.C_gamma
    sin, atan = math.sin, math.atan

    def force(alpha: float, gamma: float, f_z: float) -> float:
        if f_z <= 0.0:
            return 0.0
        d = d4 * f_z / (1.0 + d7 * gamma * gamma)         # eq 67
        c_alpha = c_a * f_z
        b = c_alpha / (c * d)                              # eq 68
        s_v = d6 * f_z * gamma                             # eq 70
        s_h = c_g * f_z * gamma / c_alpha - s_v / c_alpha  # eqs 69, 71
        return d * sin(c * atan(b * (alpha + s_h))) + s_v  # eq 65

    return force


def front_side_force(p: FrontTyreParams, alpha: float, gamma: float, f_z: float) -> float:
    """Eqs 65-71: side force of the front tyre [N] (:func:`front_tyre` called once).

    Parameters
    ----------
    p : FrontTyreParams
    alpha : float
        Transient slip angle α' [rad].
    gamma : float
        Camber angle γ [rad] (the cabin tilt).
    f_z : float
        Vertical load [N].
    """
    return front_tyre(p)(alpha, gamma, f_z)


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


def rear_tyre(p: RearTyreParams, scale: float = 1.0) -> TyreLaw:
    """Eqs 72-81 as a function ``(α', γ, Fz) -> Fy`` of one rear tyre [rad, rad, N -> N].

    Parameters
    ----------
    p : RearTyreParams
    scale : float
        Factor on eq 75 (see :func:`rear_stiffness_scale`).
    """
    k = _stiffness_factor(p, scale)
    f_z0, c_g, shape, curv = p.F_z0, p.C_gamma, p.C, p.E
    c_alpha0 = rear_cornering_stiffness(p, f_z0, scale)
    d0 = p.mu0 * f_z0                                                # eq 76
    b0 = c_alpha0 / (shape * d0)                                     # eq 77
    sin, atan, tan = math.sin, math.atan, math.tan

    def force(alpha: float, gamma: float, f_z: float) -> float:
        if f_z <= 0.0:
            return 0.0
        c_alpha = k * sin(2.0 * atan(f_z / f_z0))                     # eq 75
        shift = c_g * f_z * gamma / c_alpha                           # eq 81
        a_eq = (c_alpha / c_alpha0) * (f_z0 / f_z) * (alpha + shift)  # eq 80
        # Keep tan finite (saturated long before); NaN goes to the limit, as min/max would.
        a_eq = a_eq if a_eq < 1.5 else 1.5
        a_eq = a_eq if a_eq > -1.5 else -1.5
        bx = b0 * tan(a_eq)                                           # eq 74, no horizontal shift
        f_y0 = d0 * sin(shape * atan(bx - curv * (bx - atan(bx))))    # eq 78
        return f_z / f_z0 * f_y0                                      # eq 79

    return force


def rear_side_force(p: RearTyreParams, alpha: float, gamma: float, f_z: float,
                    scale: float = 1.0) -> float:
    """Eqs 72-81: side force of one rear tyre [N] (:func:`rear_tyre` called once).

    Parameters
    ----------
    p : RearTyreParams
    alpha : float
        Transient slip angle α' [rad].
    gamma : float
        Camber angle [rad] (the rear-module roll φ).
    f_z : float
        Vertical load of this tyre [N].
    scale : float
        Factor on eq 75 (see :func:`rear_stiffness_scale`).
    """
    return rear_tyre(p, scale)(alpha, gamma, f_z)
