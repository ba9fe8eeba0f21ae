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

The lag of eq 18 is ``α' = α/P`` with ``P = 1 + τ·s``, τ = σ/V, so the axle's cornering
stiffness becomes ``cf/Pf`` (cf = Cαf) and ``cr/Pr`` (cr = 2·Cαr). Eliminating v and r from
eqs 11-12 (m·(v' + V·r) = Fyf + Fyr, Iz·r' = a·Fyf − b·Fyr) and multiplying through by
Pf·Pr gives eq 19 in closed form, with L = a + b (only a and b enter eqs 9-12)::

    Δ(s)  = m·Iz·Pf·Pr·s² + (s/V)·[(m·a² + Iz)·cf·Pr + (m·b² + Iz)·cr·Pf]
            + cf·cr·L²/V² − m·(a·cf·Pr − b·cr·Pf)
    G1·Δ  = cf·(Iz·Pr·s² + (L·b·cr/V)·s + L·cr)
    G2·Δ  = Iz·s²·(Cθf·Pf·Pr + cr·Kδr·Pf) + (L·cr/V)·s·(a·cf·Kδr + b·Cθf·Pf)
            + L·cr·(Cθf·Pf − Kδr·cf)

Which axles are lagged is the vehicle file's ``lateral.tyre_lag`` (:func:`relaxation_lengths`,
the one place that reads it, for this model and the non-linear one): ``both-axles`` (eqs 16-17
as printed) makes G1 and G2 fourth order; ``front-only`` (τr = 0) or ``rear-only`` (τf = 0)
third order, the paper's "third order transfer functions G1 and G2"; a relaxation length of 0
removes that axle's lag as well, and with neither lag the model is the two-state bicycle
(docs/model.md explains the readings and which one each preset uses). The coefficients are
sums of products of the parameters, with no cancellation as σ → 0 (the leading ones tend to 0
and the lower order is reached continuously), so the evaluation keeps its precision for any
relaxation length. At s = 0, ``G1(0) = 1/(L/V² + K)`` and ``G2(0) = −(Kδr − Cθf/Cαf)·G1(0)``
with K the :func:`understeer_gradient`.

The block is written once, for one vehicle (floats) or for N vehicles (a
:class:`~tiltgain.linear.param_set.ParamSet` section, arrays of shape (N, 1)) at one speed or
at S speeds (shape (S,)).
"""

from __future__ import annotations

from typing import TypeVar, overload

import numpy as np

from ..params import LateralParams, forward_speed
from .param_set import FloatArray, SectionValues
from .rational import RationalRow, coefficients

__all__ = ["lateral_dynamics", "relaxation_lengths", "understeer_gradient"]

Lateral = LateralParams | SectionValues
"""The lateral parameters of one vehicle (floats) or of N vehicles (arrays (N, 1))."""


@overload
def relaxation_lengths(p: LateralParams) -> tuple[float, float]: ...
@overload
def relaxation_lengths(p: SectionValues) -> tuple[FloatArray, FloatArray]: ...
def relaxation_lengths(p: Lateral) -> tuple[float, float] | tuple[FloatArray, FloatArray]:
    """The relaxation lengths (σf, σr) of eq 18 that the models apply [m].

    ``lateral.tyre_lag`` chooses the axles whose slip force is lagged: ``both-axles`` gives
    the file's σf and σr, ``front-only`` (σf, 0), ``rear-only`` (0, σr). A length of 0 means
    no lag on that axle (α' = α). The linear model (:func:`lateral_dynamics`) and the
    non-linear one (:mod:`tiltgain.nonlinear.vehicle`) both take their σ from here.
    """
    if isinstance(p, LateralParams):
        return _lagged(p.tyre_lag, p.sigma_f, p.sigma_r)
    return _lagged(p.params.base.lateral.tyre_lag, p.sigma_f, p.sigma_r)


_S = TypeVar("_S", float, FloatArray)


def _lagged(reading: str, front: _S, rear: _S) -> tuple[_S, _S]:
    if reading == "front-only":
        return front, 0.0 * rear
    if reading == "rear-only":
        return 0.0 * front, rear
    return front, rear


def lateral_dynamics(p: Lateral, speed: float | FloatArray) -> RationalRow:
    """G1 = ay/δf and G2 = ay/θ (eq 19) over their common denominator Δ(s).

    Parameters
    ----------
    p : LateralParams or SectionValues
        One vehicle's lateral parameters (floats), or N vehicles' (arrays of shape (N, 1)).
    speed : float or ndarray
        Forward speed V [m/s] (> 0), or speeds of shape (S,).

    Raises
    ------
    ConfigError
        Naming the speed, if one is not a finite number > 0
        (:func:`tiltgain.params.forward_speed`).

    Returns
    -------
    RationalRow
        Numerators of shape (..., 2, 5) (G1 first) and the denominator (..., 5), highest
        power first [m/s² per rad]; leading axes () for one vehicle at one speed, (N, S) for
        arrays. Without a relaxation length the leading coefficients are 0.
    """
    V = np.asarray(forward_speed(speed), dtype=float)
    cf, cr, ct, k = p.C_alpha_f, 2.0 * p.C_alpha_r, p.C_theta_f, p.K_delta_r
    a, b, m, iz = p.a, p.b, p.m, p.I_z
    L = a + b                    # the axle distance of eqs 9-12 (the file's L is checked equal)
    sigma_f, sigma_r = relaxation_lengths(p)               # lateral.tyre_lag
    tf, tr = sigma_f / V, sigma_r / V                      # τ = σ/V [s], eq 18
    front, rear = (m * a * a + iz) * cf, (m * b * b + iz) * cr
    den = coefficients(m * iz * tf * tr,
                       m * iz * (tf + tr),
                       m * iz + (front * tr + rear * tf) / V,
                       (front + rear) / V - m * (a * cf * tr - b * cr * tf),
                       cf * cr * L * L / (V * V) - m * (a * cf - b * cr))
    g1 = coefficients(0.0,
                      cf * iz * tr,
                      cf * iz,
                      cf * L * b * cr / V,
                      cf * L * cr)
    lc = L * cr
    g2 = coefficients(iz * ct * tf * tr,
                      iz * (ct * (tf + tr) + cr * k * tf),
                      iz * (ct + cr * k) + lc * b * ct * tf / V,
                      lc * (a * cf * k + b * ct) / V + lc * ct * tf,
                      lc * (ct - k * cf))
    return RationalRow(np.stack(np.broadcast_arrays(g1, g2), axis=-2), den)


@overload
def understeer_gradient(p: LateralParams) -> float: ...
@overload
def understeer_gradient(p: SectionValues) -> FloatArray: ...
def understeer_gradient(p: Lateral) -> float | FloatArray:
    """Steady-state understeer term m·(b/Cαf − a/(2·Cαr))/L [rad/(m/s²)].

    The steady state of eqs 11-12 is ``ay·(L/V² + K) = δf − (Kδr − Cθf/Cαf)·θ`` with K this
    gradient; > 0 is understeer.
    """
    return p.m * (p.b / p.C_alpha_f - p.a / (2.0 * p.C_alpha_r)) / p.L
