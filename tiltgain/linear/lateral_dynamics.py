"""Lateral dynamics: bicycle model with tyre relaxation, paper section 3.1 (eqs 7-19).

States ``v`` (lateral velocity [m/s]), ``r`` (yaw rate [rad/s]) and, for each axle whose
relaxation length is not zero, the transient slip angle α' [rad] of eq 18,
``σ/V·dα'/dt + α' = α``. Inputs: front steer δf [rad] and tilt angle θ [rad]. Output: lateral
acceleration of the CoG ``ay = v' + V·r`` [m/s²]. The transfer functions of eq 19 are
``G1 = ay/δf`` and ``G2 = ay/θ``.

Forces (eqs 14-15): front ``Fyf = Cαf·α'f + Cθf·θ`` (camber thrust unlagged, as the paper
says its relaxation length is negligible), rear ``Fyr = 2·Cαr·α'r``. Slip angles, linearised
eqs 9-10 with the rear steer δr = Kδr·θ of eq 11::

    αf = δf − (v + a·r)/V,      αr = Kδr·θ − (v − b·r)/V

With both relaxation lengths set, G1 and G2 are fourth order; with σr = 0 they are third order
(docs/model.md explains the choice).
"""

from __future__ import annotations

import numpy as np

from ..params import LateralParams
from .lti import StateSpace


def lateral_dynamics(p: LateralParams, speed: float) -> StateSpace:
    """State-space model of eqs 11-18 at one forward speed.

    Parameters
    ----------
    p : LateralParams
        Lateral parameters [SI].
    speed : float
        Forward speed V [m/s], > 0.

    Returns
    -------
    StateSpace
        Inputs ``("delta_f", "theta")`` [rad], output ``("a_y",)`` [m/s²].
    """
    V = float(speed)
    lagged = [sigma > 0 for sigma in (p.sigma_f, p.sigma_r)]
    n = 2 + sum(lagged)
    # Geometric slip angle of each axle as a row over states (x) and inputs (u = [δf, θ]).
    slip_x = np.zeros((2, n))
    slip_u = np.zeros((2, 2))
    slip_x[0, :2] = [-1.0 / V, -p.a / V]
    slip_u[0] = [1.0, 0.0]
    slip_x[1, :2] = [-1.0 / V, p.b / V]
    slip_u[1] = [0.0, p.K_delta_r]

    A = np.zeros((n, n))
    B = np.zeros((n, 2))
    # The slip angle that makes the force: the lag state where there is one, else α itself.
    force_x = slip_x.copy()
    force_u = slip_u.copy()
    k = 2
    for axle, sigma in enumerate((p.sigma_f, p.sigma_r)):
        if sigma > 0:
            rate = V / sigma  # [1/s], eq 18: α'/α = (V/σ)/(s + V/σ)
            A[k] = rate * slip_x[axle]
            A[k, k] -= rate
            B[k] = rate * slip_u[axle]
            force_x[axle] = 0.0
            force_x[axle, k] = 1.0
            force_u[axle] = 0.0
            k += 1

    stiffness = np.array([p.C_alpha_f, 2.0 * p.C_alpha_r])
    camber_u = np.array([0.0, p.C_theta_f])
    # Axle forces Fyf, Fyr as rows over x and u.
    fy_x = stiffness[:, None] * force_x
    fy_u = stiffness[:, None] * force_u
    fy_u[0] += camber_u

    total_x, total_u = fy_x.sum(axis=0), fy_u.sum(axis=0)
    A[0] = total_x / p.m
    A[0, 1] -= V  # v' = (Fyf + Fyr)/m − V r   (eq 11)
    B[0] = total_u / p.m
    A[1] = (p.a * fy_x[0] - p.b * fy_x[1]) / p.I_z  # eq 12
    B[1] = (p.a * fy_u[0] - p.b * fy_u[1]) / p.I_z
    C = (total_x / p.m)[None, :]  # ay = (Fyf + Fyr)/m   (eq 14)
    D = (total_u / p.m)[None, :]
    return StateSpace(A, B, C, D, inputs=("delta_f", "theta"), outputs=("a_y",))


def understeer_gradient(p: LateralParams) -> float:
    """Steady-state understeer term m·(b/Cαf − a/(2·Cαr))/L [rad/(m/s²)].

    The steady state of eqs 11-12 is ``ay·(L/V² + K) = δf − (Kδr − Cθf/Cαf)·θ`` with K this
    gradient; > 0 is understeer.
    """
    return p.m * (p.b / p.C_alpha_f - p.a / (2.0 * p.C_alpha_r)) / p.L
