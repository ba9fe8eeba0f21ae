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

:func:`flows` and :func:`rates` are the laws, over plain floats for the integrator's inner loop,
with tuples of constants that :func:`valve` and :func:`chambers` compute once from the
parameters (they run as they are in Python and compile unchanged with numba:
:mod:`tiltgain.nonlinear.compiled`); :func:`valve_flows` and :func:`chamber_rates` are the same
laws called with the parameters.
"""

from __future__ import annotations

import math

from ..params import HydraulicParams

__all__ = ["Valve", "Chambers", "valve", "flows", "valve_flows", "chambers", "rates",
           "chamber_rates", "null_flow_gain"]

Valve = tuple[float, float, float]
"""The valve's constants ``(Ce, Ps, p_t)`` for :func:`flows`."""
Chambers = tuple[float, float, float, float, float]
"""The chambers' constants ``(Kc, Ap, βe, Vt/2, the end-stop volume)`` for :func:`rates`."""


def valve(h: HydraulicParams, transition: float) -> Valve:
    """The constants of the four-way valve for :func:`flows`.

    Parameters
    ----------
    h : HydraulicParams
    transition : float
        Laminar transition pressure drop [Pa].
    """
    return (h.C_e, h.P_s, transition)


def flows(x_v: float, p1: float, p2: float, law: Valve) -> tuple[float, float, float]:
    """The four-way valve's flows [m³/s] from the spool and the chamber pressures.

    Parameters
    ----------
    x_v : float
        Spool position, fraction of full opening, already limited to [−1, 1].
    p1, p2 : float
        Chamber pressures [Pa].
    law : Valve
        From :func:`valve`.

    Returns
    -------
    q1, q2, q_s : float
        The flow into chamber 1, out of chamber 2 and drawn from the supply [m³/s] (into
        chamber 1 for xv >= 0, into chamber 2 otherwise).

    Each metering edge passes ``Ce·xv·Δp/√(|Δp| + p_t)``: eq 38's √Δp with its sign, laminar
    below the transition pressure drop p_t.
    """
    c_e, p_s, p_t = law
    if x_v >= 0.0:
        dp_in, dp_out = p_s - p1, p2                    # supply -> 1, 2 -> tank
    else:
        dp_in, dp_out = p1, p_s - p2                    # 1 -> tank, supply -> 2
    q1 = c_e * x_v * (dp_in / math.sqrt(abs(dp_in) + p_t))
    q2 = c_e * x_v * (dp_out / math.sqrt(abs(dp_out) + p_t))
    return q1, q2, (q1 if x_v >= 0.0 else -q2)


def valve_flows(h: HydraulicParams, x_v: float, p1: float, p2: float, transition: float,
                ) -> tuple[float, float]:
    """:func:`flows` [m³/s] with the valve's parameters ``h`` and the laminar transition
    pressure drop [Pa] in place of its constants: ``(q1, q2)``."""
    q1, q2, _ = flows(x_v, p1, p2, valve(h, transition))
    return q1, q2


def chambers(h: HydraulicParams) -> Chambers:
    """The constants of the actuator chambers for :func:`rates`.

    Parameters
    ----------
    h : HydraulicParams
    """
    v0 = 0.5 * h.V_t
    return (h.K_c, h.A_p, h.beta_e, v0, 0.02 * v0)     # the end stops: a chamber never empties


def rates(q1: float, q2: float, p1: float, p2: float, x_p: float, v_p: float, law: Chambers,
          ) -> tuple[float, float]:
    """P1' and P2' [Pa/s] (eqs 42-49 with the leakage above).

    Parameters
    ----------
    q1, q2 : float
        Valve flows into chamber 1 and out of chamber 2 [m³/s].
    p1, p2 : float
        Chamber pressures [Pa].
    x_p, v_p : float
        Piston position [m] and velocity [m/s].
    law : Chambers
        From :func:`chambers`.
    """
    k_c, a_p, beta, v0, floor = law
    leak = -k_c * (p1 - p2)
    v1 = v0 + a_p * x_p
    v2 = v0 - a_p * x_p
    v1 = floor if floor > v1 else v1
    v2 = floor if floor > v2 else v2
    swept = a_p * v_p
    return beta / v1 * (q1 - swept - leak), beta / v2 * (swept - q2 + leak)


def chamber_rates(h: HydraulicParams, q1: float, q2: float, p1: float, p2: float, x_p: float,
                  v_p: float) -> tuple[float, float]:
    """:func:`rates` [Pa/s] with the actuator's parameters ``h`` in place of its constants."""
    return rates(q1, q2, p1, p2, x_p, v_p, chambers(h))


def null_flow_gain(h: HydraulicParams, transition: float) -> float:
    """dQL/dxv at rest (xv = 0, P1 = P2 = Ps/2) [m³/s]: the Kq a linearisation here would use."""
    return flows(1.0, 0.5 * h.P_s, 0.5 * h.P_s, valve(h, transition))[0]
