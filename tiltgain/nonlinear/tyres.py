"""Non-linear tyre side forces, paper section 4.1 (eqs 65-81).

Front: the motorcycle tyre's simplified Magic Formula (eqs 65-71, Table 3) with camber thrust.
Rear: car tyres by Pacejka's similarity method (eqs 72-81, Table 4), each on its own load, with
the camber of the rolling rear module (eq 81). Scalar functions of plain floats (they sit in the
integrator's inner loop); slip and camber angles [rad], loads and forces [N]. A tyre with no
load (Fz <= 0) gives no force.

Small-slip limits (what the linear model sees): the front gives ``Cα·α + Cγ·γ`` with
``Cα = C_alpha·Fz`` and ``Cγ = C_gamma·Fz``; the rear gives ``Cα(Fz)·(α + Cγ/Cα·γ)``.
"""

from __future__ import annotations

import math

from ..params import FrontTyreParams, RearTyreParams


def front_side_force(p: FrontTyreParams, alpha: float, gamma: float, f_z: float) -> float:
    """Eqs 65-71: side force of the front tyre [N].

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
    if f_z <= 0.0:
        return 0.0
    c = p.d8                                              # eq 66
    d = p.d4 * f_z / (1.0 + p.d7 * gamma * gamma)         # eq 67
    c_alpha = p.C_alpha * f_z
    b = c_alpha / (c * d)                                  # eq 68
    s_v = p.d6 * f_z * gamma                               # eq 70
    s_h = p.C_gamma * f_z * gamma / c_alpha - s_v / c_alpha  # eqs 69, 71
    return d * math.sin(c * math.atan(b * (alpha + s_h))) + s_v   # eq 65


def rear_cornering_stiffness(p: RearTyreParams, f_z: float, scale: float = 1.0) -> float:
    """Eq 75: ``Cα(Fz) = scale·c1·c2·Fz0·sin(2·atan(Fz/Fz0))`` [N/rad].

    ``scale`` = 1 is eq 75 as printed; :func:`rear_stiffness_scale` gives the factor that makes
    Cα at the static load equal the linear model's.
    """
    if f_z <= 0.0:
        return 0.0
    return scale * p.c1 * p.c2 * p.F_z0 * math.sin(2.0 * math.atan(f_z / p.F_z0))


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


def rear_side_force(p: RearTyreParams, alpha: float, gamma: float, f_z: float,
                    scale: float = 1.0) -> float:
    """Eqs 72-81: side force of one rear tyre [N].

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
    if f_z <= 0.0:
        return 0.0
    c_alpha = rear_cornering_stiffness(p, f_z, scale)
    c_alpha0 = rear_cornering_stiffness(p, p.F_z0, scale)
    shift = p.C_gamma * f_z * gamma / c_alpha                      # eq 81
    alpha_eq = (c_alpha / c_alpha0) * (p.F_z0 / f_z) * (alpha + shift)   # eq 80
    alpha_eq = max(-1.5, min(1.5, alpha_eq))   # keep tan finite (saturated long before)
    x = math.tan(alpha_eq)                                          # eq 74 (no horizontal shift)
    d0 = p.mu0 * p.F_z0                                             # eq 76
    b0 = c_alpha0 / (p.C * d0)                                      # eq 77
    bx = b0 * x
    f_y0 = d0 * math.sin(p.C * math.atan(bx - p.E * (bx - math.atan(bx))))   # eq 78
    return f_z / p.F_z0 * f_y0                                      # eq 79
