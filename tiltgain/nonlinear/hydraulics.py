"""Non-linear valve and actuator chambers, paper section 3.4 (eqs 38, 41-49) and section 4.

Per metering edge of the four-way valve the orifice law of eq 38, ``Q = Ce·xv·√Δp``, with Ce
as defined by eq 41 (the nominal flow at half the nominal pressure drop, i.e. per edge). For
``xv > 0`` oil flows from supply into chamber 1 and from chamber 2 to tank; for ``xv < 0`` the
other way round. The spool is limited to |xv| <= 1 (full opening). Below a small pressure drop
``p_t`` the flow turns laminar, ``Q ∝ Δp/√(|Δp| + p_t)``, which keeps dQ/dΔp finite.

Chamber pressures follow oil compressibility in volumes that change with the piston
(eqs 42-49): ``(V1/βe)·P1' = Q1 − Ap·xp' − Q_leak`` and ``(V2/βe)·P2' = Ap·xp' − Q2 + Q_leak``
with ``V1,2 = Vt/2 ± Ap·xp``. ``Q_leak = −Kc·(P1 − P2)`` is a cross-port leakage with the
linear model's pressure gain Kc, so that at rest the valve has the same Kc as the linear model
(the orifice alone has none with a closed spool). Tank pressure is 0.
"""

from __future__ import annotations

import math

from ..params import HydraulicParams


def orifice(dp: float, transition: float) -> float:
    """√Δp with its sign, laminar below ``transition`` [Pa]: Δp/√(|Δp| + transition) [√Pa]."""
    return dp / math.sqrt(abs(dp) + transition)


def valve_flows(h: HydraulicParams, x_v: float, p1: float, p2: float, transition: float,
                ) -> tuple[float, float]:
    """Flows through the valve [m³/s].

    Parameters
    ----------
    h : HydraulicParams
    x_v : float
        Spool position, fraction of full opening, already limited to [−1, 1].
    p1, p2 : float
        Chamber pressures [Pa].
    transition : float
        Laminar transition pressure drop [Pa].

    Returns
    -------
    q1 : float
        Into chamber 1.
    q2 : float
        Out of chamber 2.
    """
    if x_v >= 0.0:
        return (h.C_e * x_v * orifice(h.P_s - p1, transition),
                h.C_e * x_v * orifice(p2, transition))
    return (h.C_e * x_v * orifice(p1, transition),
            h.C_e * x_v * orifice(h.P_s - p2, transition))


def supply_flow(x_v: float, q1: float, q2: float) -> float:
    """Flow drawn from the supply [m³/s]: into chamber 1 (xv > 0) or chamber 2 (xv < 0)."""
    return q1 if x_v >= 0.0 else -q2


def chamber_rates(h: HydraulicParams, q1: float, q2: float, p1: float, p2: float, x_p: float,
                  v_p: float) -> tuple[float, float]:
    """P1' and P2' [Pa/s] (eqs 42-49 with the leakage above).

    Parameters
    ----------
    h : HydraulicParams
    q1, q2 : float
        Valve flows into chamber 1 and out of chamber 2 [m³/s] (:func:`valve_flows`).
    p1, p2 : float
        Chamber pressures [Pa].
    x_p, v_p : float
        Piston position [m] and velocity [m/s].
    """
    leak = -h.K_c * (p1 - p2)
    v0 = 0.5 * h.V_t
    floor = 0.02 * v0    # the end stops: a chamber never empties
    v1 = max(v0 + h.A_p * x_p, floor)
    v2 = max(v0 - h.A_p * x_p, floor)
    swept = h.A_p * v_p
    return h.beta_e / v1 * (q1 - swept - leak), h.beta_e / v2 * (swept - q2 + leak)


def null_flow_gain(h: HydraulicParams, transition: float) -> float:
    """dQL/dxv at rest (xv = 0, P1 = P2 = Ps/2) [m³/s]: the Kq a linearisation here would use."""
    return h.C_e * orifice(0.5 * h.P_s, transition)
