"""Roll of the rear module on its suspension, paper section 3.3 (eqs 34-36).

One degree of freedom, the rear-module roll φ [rad], driven by the lateral acceleration ay and
the actuator moment Mx (eq 34, with the cabin mass mc where the A matrix prints "mf")::

    (Ir + Ic)·φ'' = −(T²/2)·(Ks·φ + Cs·φ') − Krφ·φ
                    − (mc − b·m/L)·g·hrθ·φ + (mc − b·m/L)·hrθ·ay − (a/L)·m·hr·ay
                    − Mx + (b·m·yfc + (mc·L − b·m)·yc)·g/L·φ

with ``hrθ = hr − hθ`` the height of the rear-module CoG above the tilt bearing. The output is
the load transfer across the rear axle ``ΔFz = −(Ks·φ + Cs·φ')·T/2`` [N]: the change of one
rear wheel's vertical load (the other changes by −ΔFz). Eq 36: ``ΔFz = G5·ay + G6·Mx``.
"""

from __future__ import annotations

import numpy as np

from ..params import VehicleParams
from .cabin_moment import gravity_tilt_stiffness
from .lti import StateSpace

__all__ = ["bearing_reaction_mass", "rear_cog_above_bearing", "roll_stiffness",
           "rear_suspension"]


def bearing_reaction_mass(v: VehicleParams) -> float:
    """mc − b·m/L: the vertical reaction at the tilt bearing over g (eq 22) [kg]."""
    lat = v.lateral
    return v.cabin.m_c - lat.b * lat.m / lat.L


def rear_cog_above_bearing(v: VehicleParams) -> float:
    """hrθ = hr − hθ: height of the rear-module CoG above the tilt bearing [m]."""
    return v.cabin.h_r - v.cabin.h_theta


def roll_stiffness(v: VehicleParams) -> float:
    """Net static roll stiffness of the rear module, −(I_r + I_c)·A[1, 0] [N·m/rad].

    Springs and roll bar minus the destabilising gravity terms of eq 34; must be > 0 for the
    rear module to stand up.
    """
    c, s = v.cabin, v.suspension
    h_r_theta = rear_cog_above_bearing(v)
    rz = bearing_reaction_mass(v)
    return (c.T ** 2 / 2.0 * s.K_s + s.K_r_phi + rz * v.model.g * h_r_theta
            - gravity_tilt_stiffness(v))


def rear_suspension(v: VehicleParams) -> StateSpace:
    """State-space form of eq 35: states (φ [rad], φ' [rad/s]).

    Parameters
    ----------
    v : VehicleParams

    Returns
    -------
    StateSpace
        Inputs ``("a_y", "M_x")`` [m/s², N·m], output ``("dF_z",)`` [N].
    """
    lat, c, s = v.lateral, v.cabin, v.suspension
    inertia = s.I_r + s.I_c
    h_r_theta = rear_cog_above_bearing(v)
    rz = bearing_reaction_mass(v)
    A = np.array([[0.0, 1.0],
                  [-roll_stiffness(v) / inertia, -c.T ** 2 * s.C_s / (2.0 * inertia)]])
    B = np.array([[0.0, 0.0],
                  [(rz * h_r_theta - lat.a / lat.L * lat.m * c.h_r) / inertia, -1.0 / inertia]])
    C = -np.array([[c.T * s.K_s / 2.0, c.T * s.C_s / 2.0]])
    D = np.zeros((1, 2))
    return StateSpace(A, B, C, D, inputs=("a_y", "M_x"), outputs=("dF_z",))
