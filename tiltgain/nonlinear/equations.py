"""The equations of motion of the non-linear model, written once (paper sections 3-4 at large
angles, with the tyre and valve laws of :mod:`.tyres` and :mod:`.hydraulics`).

:func:`vehicle_rates` is a function over plain floats and tuples: the Python integrator
(:mod:`tiltgain.nonlinear.integrator`) calls it as it is, and :mod:`tiltgain.nonlinear.kernels`
compiles the same function with numba. The constants come from
:meth:`~tiltgain.nonlinear.vehicle.NonlinearVehicle.constants`; the state and the outputs are
those of :class:`~tiltgain.nonlinear.vehicle.State` and
:data:`~tiltgain.nonlinear.vehicle.OUTPUTS` (SI units). No I/O.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from .hydraulics import Chambers, Valve, flows, rates
from .tyres import FrontTyre, RearTyre, front_force, rear_force

__all__ = ["CONSTANTS", "Constants", "Rates", "Demands", "vehicle_rates"]

Demands = tuple[float, float, float, float, float]
"""δw, ayd, δd, δf, θd (:data:`tiltgain.nonlinear.commands.Demands`)."""

CONSTANTS = ("u", "a", "b", "m", "I_z", "K_delta_r", "lag_f", "lag_r", "K_xv", "A_p", "B_p",
             "b_theta", "M_t", "I_c", "K_s", "K_r_phi", "loaded_inertia", "half_track",
             "rear_load", "front_load", "both_rear_loads", "C_compression", "C_rebound",
             "K_gravity", "arm_cabin", "arm_front", "K_gravity_roll", "rz_g_h", "rear_ay_arm",
             "roll_inertia", "heave_mass", "loaded")
"""Names of :meth:`NonlinearVehicle.constants`' scalars, in order (SI)."""

Constants = tuple[tuple[float, ...], FrontTyre, RearTyre, Valve, Chambers]
Rates = tuple[float, ...]
"""The 12 state derivatives, then the :data:`OUTPUTS`."""


def vehicle_rates(y: Sequence[float], demands: Demands, k: tuple[float, ...], front: FrontTyre,
                  rear: RearTyre, valve_law: Valve, chamber_law: Chambers) -> Rates:
    """The equations of motion: state derivative and outputs at state ``y`` under ``demands``.

    Written once, over plain floats and tuples: the Python integrator calls it as it is, and
    :mod:`tiltgain.nonlinear.compiled` compiles it unchanged with numba.

    Parameters
    ----------
    y : sequence of 12 floats
        The state (:class:`State`).
    demands : Demands
        What the control law asks for now (δw, ayd, δd, δf, θd).
    k : tuple of float
        The constants of :data:`CONSTANTS`, in order.
    front, rear, valve_law, chamber_law : tuple
        The laws' constants (:func:`~tiltgain.nonlinear.tyres.front_tyre`,
        :func:`~tiltgain.nonlinear.tyres.rear_tyre`,
        :func:`~tiltgain.nonlinear.hydraulics.valve`,
        :func:`~tiltgain.nonlinear.hydraulics.chambers`).

    Returns
    -------
    tuple of float
        The 12 derivatives, then :data:`OUTPUTS`.
    """
    (u, a, b, m, i_z, k_dr, lag_f, lag_r, k_xv, a_p, b_p, b_theta, m_t, i_c, k_s, k_r_phi,
     loaded_inertia, half, rear_load, front_load, both_rear, c_comp, c_reb, k_g, arm_cabin,
     arm_front, k_g_roll, rzgh, rear_ay, roll_inertia, heave_mass, loaded) = k
    v, r, a_f, a_r, th, th_d = y[0], y[1], y[2], y[3], y[4], y[5]
    p1, p2, phi, phi_d, z_h, z_h_d = y[6], y[7], y[8], y[9], y[10], y[11]
    delta_w, a_yd, delta_d, delta_f, theta_d = demands
    x_v = k_xv * (theta_d - th)
    x_v = 1.0 if x_v > 1.0 else (-1.0 if x_v < -1.0 else x_v)

    # Tyre slip (eqs 9-10, non-linear) and relaxation (eq 18).
    slip_f = delta_f - math.atan2(v + a * r, u)
    slip_r = k_dr * th - math.atan2(v - b * r, u)
    if lag_f != 0.0:
        da_f = lag_f * (slip_f - a_f)
    else:
        a_f, da_f = slip_f, 0.0
    if lag_r != 0.0:
        da_r = lag_r * (slip_r - a_r)
    else:
        a_r, da_r = slip_r, 0.0

    # Rear wheel loads from the suspension: compression of each side from heave and roll (the
    # right side compresses when φ > 0), damped by direction of travel.
    sin_phi, cos_phi = math.sin(phi), math.cos(phi)
    roll = half * sin_phi
    roll_d = half * cos_phi * phi_d
    z_r, z_r_d = z_h + roll, z_h_d + roll_d
    z_l, z_l_d = z_h - roll, z_h_d - roll_d
    c_r = c_comp if z_r_d > 0 else c_reb
    c_l = c_comp if z_l_d > 0 else c_reb
    right_free = rear_load + k_s * z_r + c_r * z_r_d
    left_free = rear_load + k_s * z_l + c_l * z_l_d
    right = right_free if right_free > 0 else 0.0
    left = left_free if left_free > 0 else 0.0

    # Side forces, lateral and yaw motion (eqs 7-8 with eqs 65-81).
    f_front_y = front_force(a_f, th, front_load, front) * math.cos(delta_f)
    f_rear = rear_force(a_r, phi, left, rear) + rear_force(a_r, phi, right, rear)
    a_y = (f_front_y + f_rear) / m
    dv = a_y - u * r
    dr = (a * f_front_y - b * f_rear) / i_z

    # Cabin about the tilt axis (eq 21 at large angles) and the piston (eq 51).
    m_ext = k_g * math.sin(th) - a_y * (arm_cabin * math.cos(th) + arm_front)
    x_p, v_p = th / b_theta, th_d / b_theta
    d_p = p1 - p2
    force = a_p * d_p - b_p * v_p
    if loaded != 0.0:
        dd_th = (force / b_theta + m_ext) / loaded_inertia
    else:
        dd_th = b_theta * force / m_t
    m_x = i_c * dd_th - m_ext
    q1, q2, q_s = flows(x_v, p1, p2, valve_law)
    dp1, dp2 = rates(q1, q2, p1, p2, x_p, v_p, chamber_law)

    # Rear-module roll (eq 34 at large angles), suspension moment from the wheel loads.
    moment = half * cos_phi * ((left - rear_load) - (right - rear_load))
    dd_phi = (moment - k_r_phi * phi - rzgh * sin_phi + rear_ay * a_y * cos_phi
              - m_x + k_g_roll * sin_phi) / roll_inertia

    # Heave: the rear suspension carries the rear axle's share of the weight, M·g = 2·Fz0.
    dd_z = (both_rear - left - right) / heave_mass

    return (dv, dr, da_f, da_r, th_d, dd_th, dp1, dp2, phi_d, dd_phi, z_h_d, dd_z,
            delta_w, a_yd, delta_d, delta_f, theta_d, a_y, left, right,
            left_free, right_free, x_v, d_p, a_p * d_p * v_p,
            q_s, m_x)
