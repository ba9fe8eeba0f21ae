"""Roll of the rear module on its suspension, paper section 3.3 (eqs 34-36).

One degree of freedom, the rear-module roll φ [rad], driven by the lateral acceleration ay and
the actuator moment Mx (eq 34, with the cabin mass mc where the A matrix prints "mf")::

    (Ir + Ic)·φ'' = −(T²/2)·(Ks·φ + Cs·φ') − Krφ·φ
                    − (mc − b·m/L)·g·hrθ·φ + (mc − b·m/L)·hrθ·ay − (a/L)·m·hr·ay
                    − Mx + (b·m·yfc + (mc·L − b·m)·yc)·g/L·φ

with ``hrθ = hr − hθ`` the height of the rear-module CoG above the tilt bearing. The output is
the load transfer across the rear axle ``ΔFz = −(Ks·φ + Cs·φ')·T/2`` [N]: the change of one
rear wheel's vertical load (the other changes by −ΔFz). Eq 36: ``ΔFz = G5·ay + G6·Mx``.

Each function takes one vehicle (:class:`~tiltgain.params.VehicleParams`: floats) or N
vehicles (:class:`~tiltgain.linear.param_set.ParamSet`: arrays of shape (N, 1)).
"""

from __future__ import annotations

from typing import overload

import numpy as np

from ..params import VehicleParams
from .cabin_moment import gravity_tilt_stiffness
from .param_set import FloatArray, ParamSet
from .rational import RationalRow, coefficients

__all__ = ["bearing_reaction_mass", "rear_cog_above_bearing", "roll_stiffness",
           "rear_suspension"]


@overload
def bearing_reaction_mass(v: VehicleParams) -> float: ...
@overload
def bearing_reaction_mass(v: ParamSet) -> FloatArray: ...
def bearing_reaction_mass(v: VehicleParams | ParamSet) -> float | FloatArray:
    """mc − b·m/L: the vertical reaction at the tilt bearing over g (eq 22) [kg]."""
    lat = v.lateral
    return v.cabin.m_c - lat.b * lat.m / lat.L


@overload
def rear_cog_above_bearing(v: VehicleParams) -> float: ...
@overload
def rear_cog_above_bearing(v: ParamSet) -> FloatArray: ...
def rear_cog_above_bearing(v: VehicleParams | ParamSet) -> float | FloatArray:
    """hrθ = hr − hθ: height of the rear-module CoG above the tilt bearing [m]."""
    return v.cabin.h_r - v.cabin.h_theta


@overload
def roll_stiffness(v: VehicleParams) -> float: ...
@overload
def roll_stiffness(v: ParamSet) -> FloatArray: ...
def roll_stiffness(v: VehicleParams | ParamSet) -> float | FloatArray:
    """Net static roll stiffness of the rear module [N·m/rad]: the constant coefficient of
    eq 34's characteristic polynomial times (Ir + Ic).

    Springs and roll bar minus the destabilising gravity terms of eq 34; must be > 0 for the
    rear module to stand up.
    """
    c, s = v.cabin, v.suspension
    h_r_theta = rear_cog_above_bearing(v)
    rz = bearing_reaction_mass(v)
    return (c.T ** 2 / 2.0 * s.K_s + s.K_r_phi + rz * v.model.g * h_r_theta
            - gravity_tilt_stiffness(v))


def rear_suspension(v: VehicleParams | ParamSet) -> RationalRow:
    """G5 = ΔFz/ay and G6 = ΔFz/Mx of eq 36 over the roll mode's denominator.

    With the states (φ, φ') of eq 35, ``φ = (b_ay·ay + b_Mx·Mx)/den(s)`` and
    ``ΔFz = −(T/2)·(Ks + Cs·s)·φ``, where ``den = s² + T²·Cs/(2·I)·s + k/I``, I = Ir + Ic and
    k the net :func:`roll_stiffness`.

    Parameters
    ----------
    v : VehicleParams or ParamSet

    Returns
    -------
    RationalRow
        Numerators [N per m/s²] and [N per N·m], first order, over the second-order roll mode.
    """
    lat, c, s = v.lateral, v.cabin, v.suspension
    inertia = s.I_r + s.I_c
    b_ay = (bearing_reaction_mass(v) * rear_cog_above_bearing(v)
            - lat.a / lat.L * lat.m * c.h_r) / inertia
    b_mx = -1.0 / inertia
    c0, c1 = -c.T * s.K_s / 2.0, -c.T * s.C_s / 2.0  # ΔFz = c0·φ + c1·φ'
    den = coefficients(1.0, c.T ** 2 * s.C_s / (2.0 * inertia), roll_stiffness(v) / inertia)
    nums = np.stack([coefficients(c1 * b_ay, c0 * b_ay), coefficients(c1 * b_mx, c0 * b_mx)],
                    axis=-2)
    return RationalRow(nums, den)
