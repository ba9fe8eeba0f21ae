"""The non-linear model as it was integrated before the fast path, kept as a reference.

This is the code of ``tiltgain/nonlinear/vehicle.py``, ``tyres.py`` and ``hydraulics.py`` at
commit eb404fb (only renamed): the equations of motion evaluated through the parameter
dataclasses, the tyre and valve laws as plain functions, and ``scipy.integrate.solve_ivp`` with
LSODA. Production code never imports it (an import-linter contract in ``pyproject.toml``
enforces that); it is the independent slow implementation that ``tests/test_fast_model.py``
compares :meth:`~tiltgain.nonlinear.vehicle.NonlinearVehicle.equations` and
:func:`~tiltgain.nonlinear.vehicle.simulate` with, and the baseline of
``benchmarks/bench_simulate.py``. Do not change the physics here: a change of the model is made
in the production modules and shows up as a difference against this one.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import SolverError
from ..linear.controller import ControllerGains
from ..params import FrontTyreParams, HydraulicParams, RearTyreParams, VehicleParams
from ..units import ms_to_kmh
from .commands import Command
from .trajectory import Trajectory
from .vehicle import N_STATES, NonlinearVehicle, State

__all__ = ["ReferenceVehicle", "reference_simulate"]


@dataclass(frozen=True)
class _Demands:
    """The demands of :data:`~tiltgain.nonlinear.vehicle.Demands` by name, as before."""

    delta_w: float
    a_yd: float
    delta_d: float
    delta_f: float
    theta_d: float


def _front_side_force(p: FrontTyreParams, alpha: float, gamma: float, f_z: float) -> float:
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


def _rear_cornering_stiffness(p: RearTyreParams, f_z: float, scale: float = 1.0) -> float:
    """Eq 75: ``Cα(Fz) = scale·c1·c2·Fz0·sin(2·atan(Fz/Fz0))`` [N/rad].

    ``scale`` = 1 is eq 75 as printed; :func:`rear_stiffness_scale` gives the factor that makes
    Cα at the static load equal the linear model's.
    """
    if f_z <= 0.0:
        return 0.0
    return scale * p.c1 * p.c2 * p.F_z0 * math.sin(2.0 * math.atan(f_z / p.F_z0))


def _rear_side_force(p: RearTyreParams, alpha: float, gamma: float, f_z: float,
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
    c_alpha = _rear_cornering_stiffness(p, f_z, scale)
    c_alpha0 = _rear_cornering_stiffness(p, p.F_z0, scale)
    shift = p.C_gamma * f_z * gamma / c_alpha                      # eq 81
    alpha_eq = (c_alpha / c_alpha0) * (p.F_z0 / f_z) * (alpha + shift)   # eq 80
    alpha_eq = max(-1.5, min(1.5, alpha_eq))   # keep tan finite (saturated long before)
    x = math.tan(alpha_eq)                                          # eq 74 (no horizontal shift)
    d0 = p.mu0 * p.F_z0                                             # eq 76
    b0 = c_alpha0 / (p.C * d0)                                      # eq 77
    bx = b0 * x
    f_y0 = d0 * math.sin(p.C * math.atan(bx - p.E * (bx - math.atan(bx))))   # eq 78
    return f_z / p.F_z0 * f_y0                                      # eq 79


def _orifice(dp: float, transition: float) -> float:
    """√Δp with its sign, laminar below ``transition`` [Pa]: Δp/√(|Δp| + transition) [√Pa]."""
    return dp / math.sqrt(abs(dp) + transition)


def _valve_flows(h: HydraulicParams, x_v: float, p1: float, p2: float, transition: float,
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
        return (h.C_e * x_v * _orifice(h.P_s - p1, transition),
                h.C_e * x_v * _orifice(p2, transition))
    return (h.C_e * x_v * _orifice(p1, transition),
            h.C_e * x_v * _orifice(h.P_s - p2, transition))


def _supply_flow(x_v: float, q1: float, q2: float) -> float:
    """Flow drawn from the supply [m³/s]: into chamber 1 (xv > 0) or chamber 2 (xv < 0)."""
    return q1 if x_v >= 0.0 else -q2


def _chamber_rates(h: HydraulicParams, q1: float, q2: float, p1: float, p2: float, x_p: float,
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


class ReferenceVehicle(NonlinearVehicle):
    """:class:`~tiltgain.nonlinear.vehicle.NonlinearVehicle`'s constants with the old
    right-hand side."""

    def evaluate(self, t: float, y: Any, command: Command,
                 ) -> tuple[list[float], dict[str, Any]]:
        """State derivative and every algebraic quantity at (t, y).

        Returns
        -------
        dy : list of float
        out : dict
            Demands, ay, loads (clipped and free), ΔFz, xv, ΔPL, actuator power, Mx.
        """
        p = self.params
        lat, hyd, sus = p.lateral, p.hydraulics, p.suspension
        v, r, a_f, a_r, th, th_d, p1, p2, phi, phi_d, z_h, z_h_d = y
        u = self.speed
        dem = _Demands(*command(t, th))
        x_v = hyd.K_xv * (dem.theta_d - th)
        x_v = 1.0 if x_v > 1.0 else (-1.0 if x_v < -1.0 else x_v)

        # Tyre slip (eqs 9-10, non-linear) and relaxation (eq 18).
        slip_f = dem.delta_f - math.atan2(v + lat.a * r, u)
        slip_r = lat.K_delta_r * th - math.atan2(v - lat.b * r, u)
        # lateral.tyre_lag (added after eb404fb): which axles are lagged, read here on its own
        sigma_f = 0.0 if lat.tyre_lag == "rear-only" else lat.sigma_f
        sigma_r = 0.0 if lat.tyre_lag == "front-only" else lat.sigma_r
        if sigma_f > 0:
            da_f = u / sigma_f * (slip_f - a_f)
        else:
            a_f, da_f = slip_f, 0.0
        if sigma_r > 0:
            da_r = u / sigma_r * (slip_r - a_r)
        else:
            a_r, da_r = slip_r, 0.0

        # Rear wheel loads from the suspension: compression of each side from heave and roll
        # (the right side compresses when φ > 0), damped by direction of travel.
        half = 0.5 * p.cabin.T
        roll = half * math.sin(phi)
        roll_d = half * math.cos(phi) * phi_d
        z_r, z_r_d = z_h + roll, z_h_d + roll_d
        z_l, z_l_d = z_h - roll, z_h_d - roll_d
        c_r = self.c_compression if z_r_d > 0 else self.c_rebound
        c_l = self.c_compression if z_l_d > 0 else self.c_rebound
        right_free = self.rear_load + sus.K_s * z_r + c_r * z_r_d
        left_free = self.rear_load + sus.K_s * z_l + c_l * z_l_d
        right = right_free if right_free > 0 else 0.0
        left = left_free if left_free > 0 else 0.0

        # Side forces, lateral and yaw motion (eqs 7-8 with eqs 65-81).
        f_front = _front_side_force(p.front_tyre, a_f, th, self.front_load)
        f_left = _rear_side_force(p.rear_tyre, a_r, phi, left, self.rear_scale)
        f_right = _rear_side_force(p.rear_tyre, a_r, phi, right, self.rear_scale)
        f_front_y = f_front * math.cos(dem.delta_f)
        f_rear = f_left + f_right
        a_y = (f_front_y + f_rear) / lat.m
        dv = a_y - u * r
        dr = (lat.a * f_front_y - lat.b * f_rear) / lat.I_z

        # Cabin about the tilt axis (eq 21 at large angles) and the piston (eq 51).
        g = self.g
        m_ext = (self.k_gravity * math.sin(th)
                 - a_y * (self.arm_cabin * math.cos(th) + self.arm_front))
        x_p, v_p = th / hyd.b_theta, th_d / hyd.b_theta
        force = hyd.A_p * (p1 - p2) - hyd.B_p * v_p
        if self.loaded:
            dd_th = (force / hyd.b_theta + m_ext) / (sus.I_c + hyd.M_t / hyd.b_theta ** 2)
        else:
            dd_th = hyd.b_theta * force / hyd.M_t
        m_x = sus.I_c * dd_th - m_ext
        q1, q2 = _valve_flows(hyd, x_v, p1, p2, self.transition)
        dp1, dp2 = _chamber_rates(hyd, q1, q2, p1, p2, x_p, v_p)

        # Rear-module roll (eq 34 at large angles), suspension moment from the wheel loads.
        moment = half * math.cos(phi) * ((left - self.rear_load) - (right - self.rear_load))
        dd_phi = (moment - sus.K_r_phi * phi
                  - self.rz * g * self.h_rt * math.sin(phi)
                  + (self.rz * self.h_rt - self.rear_arm) * a_y * math.cos(phi)
                  - m_x + self.k_gravity_roll * math.sin(phi)) / self.roll_inertia

        # Heave: the rear suspension carries the rear axle's share of the weight, M·g = 2·Fz0.
        dd_z = (2.0 * self.rear_load - left - right) / self.heave_mass

        dy = [dv, dr, da_f, da_r, th_d, dd_th, dp1, dp2, phi_d, dd_phi, z_h_d, dd_z]
        out = {"demands": dem, "a_y": a_y, "F_z_left": left, "F_z_right": right,
               "F_z_left_free": left_free, "F_z_right_free": right_free,
               "x_v": x_v, "dP_L": p1 - p2, "power": hyd.A_p * (p1 - p2) * v_p,
               "Q_s": _supply_flow(x_v, q1, q2), "M_x": m_x}
        return dy, out


class _Stop(Exception):
    """Raised inside the right-hand side to stop an integration (time limit, non-finite)."""


def reference_simulate(v: VehicleParams, speed: float, command: Command, duration: float,
                       breakpoints: Sequence[float] = (), label: str = "",
                       gains: ControllerGains | None = None, context: str = "",
                       time_limit: float | None = None, method: str = "LSODA",
                       tolerances: tuple[float, float] | None = None) -> Trajectory:
    """Integrate the reference model from rest, as :func:`~tiltgain.nonlinear.vehicle.simulate`
    did before the fast path: scipy's ``solve_ivp`` with LSODA, a right-hand side that calls
    :meth:`ReferenceVehicle.evaluate`, the outputs evaluated again at each sample.

    ``method`` and ``tolerances`` (rtol, atol for every state) replace LSODA and the file's
    tolerances, e.g. ``"DOP853", (1e-11, 1e-12)`` for a tight reference.

    Parameters
    ----------
    v : VehicleParams
    speed : float
        Forward speed [m/s].
    command : Command
        The control law, e.g. :func:`sdtc_command`.
    duration : float
        Length of the run [s].
    breakpoints : sequence of float
        Times where the command jumps or kinks; the integrator restarts there.
    label : str
        Name of the run, e.g. the gain.
    gains : ControllerGains, optional
        Recorded in the trajectory (zeros for open-loop commands).
    context : str
        What is being run, for error messages (e.g. the vehicle and manoeuvre files).
    time_limit : float, optional
        Longest wall-clock time of the integration [s]; default
        :data:`~tiltgain.nonlinear.limits.TIME_LIMIT_S`.

    Returns
    -------
    Trajectory
        Sampled at ``nonlinear.sample_rate``.

    Raises
    ------
    ConfigError
        If the run is too large (:func:`~tiltgain.nonlinear.limits.check_run`).
    SolverError
        If the integrator fails, a state becomes non-finite, or the integration takes longer
        than ``time_limit``; the message names ``context``, the speed and the gain.
    """
    import time

    from scipy.integrate import solve_ivp

    from .limits import TIME_LIMIT_S, check_run

    opts = v.nonlinear
    check_run(opts, duration, source=context or "simulate")
    model = ReferenceVehicle(v, speed)
    limit = TIME_LIMIT_S if time_limit is None else float(time_limit)
    deadline = time.monotonic() + limit
    where = ", ".join(x for x in (context, f"{ms_to_kmh(speed):g} km/h", label) if x)
    calls = [0]
    n = int(round(duration * opts.sample_rate)) + 1
    t_out = np.linspace(0.0, duration, n)
    edges = sorted({0.0, float(duration), *(float(b) for b in breakpoints
                                             if 0.0 < b < duration)})
    scale = np.array([1.0, 1.0, 0.1, 0.1, 1.0, 1.0, v.hydraulics.P_s, v.hydraulics.P_s,
                      0.1, 1.0, 0.01, 0.1])
    atol = opts.rtol * 1e-3 * scale
    rtol = opts.rtol
    if tolerances is not None:
        rtol, atol = tolerances[0], np.full(N_STATES, tolerances[1])
    # LSODA for both actuator models: on the loaded model it is 1.6-2.1 times faster than
    # RK45 at the same rtol and max_step, and closer to a tight reference (docs/nonlinear.md).

    def rhs(t: float, y: np.ndarray) -> list[float]:
        dy = model.evaluate(t, y, command)[0]
        calls[0] += 1
        if calls[0] % 256 == 0 and time.monotonic() > deadline:
            raise _Stop(f"{where}: the integration took longer than {limit:g} s (wall clock) "
                        f"and was stopped at t = {t:.4g} s of {duration:g} s; the model is "
                        f"too stiff for nonlinear.max_step = {opts.max_step:g} s and "
                        f"nonlinear.rtol = {opts.rtol:g}, or the run is too long")
        if not all(math.isfinite(x) for x in dy):
            raise _Stop(f"{where}: the non-linear model gave a non-finite state derivative at "
                        f"t = {t:.4g} s (the vehicle file's values drive it out of range)")
        return dy

    def rolled_over(t: float, y: np.ndarray) -> float:
        return float(model.roll_over_angle - abs(y[State.PHI]))

    rolled_over.terminal = True  # type: ignore[attr-defined]  # read by solve_ivp

    y = model.initial_state()
    states = np.empty((n, N_STATES))
    states[0] = y
    stop = None
    for t0, t1 in zip(edges[:-1], edges[1:], strict=True):
        inside = (t_out > t0) & (t_out <= t1)
        t_eval = t_out[inside]
        if not t_eval.size or t_eval[-1] != t1:
            t_eval = np.append(t_eval, t1)     # the segment's end state starts the next one
        try:
            with np.errstate(all="ignore"):
                sol = solve_ivp(rhs, (t0, t1), y, method=method, t_eval=t_eval,
                                events=rolled_over, rtol=rtol, atol=atol,
                                max_step=opts.max_step)
        except _Stop as exc:
            raise SolverError(str(exc)) from None
        except (ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
            raise SolverError(f"{where}: the integrator failed between {t0:g} and {t1:g} s "
                              f"({type(exc).__name__}: {str(exc)[:120]})") from None
        if not sol.success:
            raise SolverError(f"{where}: the non-linear model failed to integrate between "
                              f"{t0:g} and {t1:g} s: {sol.message} (nonlinear.max_step = "
                              f"{opts.max_step:g} s, nonlinear.rtol = {opts.rtol:g})")
        got = min(int(inside.sum()), sol.y.shape[1])
        states[np.flatnonzero(inside)[:got]] = sol.y[:, :got].T
        if sol.status == 1:                    # rolled over: the run ends here
            stop = float(sol.t_events[0][0])
            keep = t_out <= stop
            return _trajectory(model, command, t_out[keep], states[keep], label, gains, stop)
        y = sol.y[:, -1]
    return _trajectory(model, command, t_out, states, label, gains, stop)


def _trajectory(model: ReferenceVehicle, command: Command, t: np.ndarray, states: np.ndarray,
                label: str, gains: ControllerGains | None, rolled_over_at: float | None,
                ) -> Trajectory:
    names = ("delta_w", "a_yd", "delta_d", "delta_f", "theta_d")
    series = {k: np.empty(len(t)) for k in (*names, "a_y", "F_z_left", "F_z_right",
                                            "F_z_left_free", "F_z_right_free", "x_v", "dP_L",
                                            "power", "Q_s")}
    for i, (ti, yi) in enumerate(zip(t, states, strict=True)):
        _, out = model.evaluate(float(ti), yi, command)
        dem = out.pop("demands")
        out.pop("M_x")
        for k in names:
            series[k][i] = getattr(dem, k)
        for k, value in out.items():
            series[k][i] = value
    gains = gains or ControllerGains(0.0, 0.0, 0.0)
    return Trajectory(label=label, gains=gains, speed=model.speed,
                      supply_pressure=model.params.hydraulics.P_s,
                      rolled_over_at=rolled_over_at, t=t,
                      theta=states[:, State.THETA].copy(), phi=states[:, State.PHI].copy(),
                      F_z_front=np.full(len(t), model.front_load),
                      dF_z=0.5 * (series["F_z_left"] - series["F_z_right"]), **series)
