"""The non-linear time-domain model of the vehicle (paper sections 4, 5 and 7).

The same vehicle as the linear model (same file, same blocks), with what the linearisation
drops put back:

- tyre saturation: Magic Formula front tyre with camber thrust, similarity-method rear tyres each
  on its own load (:mod:`tiltgain.nonlinear.tyres`), transient slip with the relaxation lengths;
- kinematics: slip angles by the non-linear eqs 9-10, the front force resolved through δf,
  large tilt and roll angles (sin/cos in the gravity and lever-arm terms);
- hydraulics: orifice flow with supply pressure, spool saturation, chamber volumes and oil
  compressibility (:mod:`tiltgain.nonlinear.hydraulics`), piston mass and damping; the piston
  carries the cabin (``nonlinear.actuator_load: cabin``), which the linear model neglects;
- suspension: separate compression and rebound damping, a heave degree of freedom of the rear
  module (which takes up the unequal damper forces), and a rear wheel that lifts when its load
  would become negative (the load is held at zero and the lift is recorded); the run stops
  when the rear module rolls past its static stability angle atan(T/(2·hr)) on the outer
  wheel: the vehicle has rolled over.

It keeps the paper's simplifications of the cabin and roll equations (21 and 34): the side
forces in the moment balances are distributed as in eqs 24-25, the cabin and rear-module
inertias are decoupled as in eqs 21 and 34, the front load is static, the rear steer is
Kδr·θ and the forward speed is held. At small amplitude, with the unloaded actuator, it reduces
to the linear model with the tyre and valve gains it has at rest (:func:`linear_equivalent`);
``tests/test_nonlinear.py`` shows the error falling with the amplitude.

State vector: v [m/s], r [rad/s], α'f, α'r [rad], θ [rad], θ' [rad/s], P1, P2 [Pa],
φ [rad], φ' [rad/s], zh [m] (rear heave, down), zh' [m/s].
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import SolverError
from ..linear.cabin_moment import gravity_tilt_stiffness, tilt_geometry
from ..linear.controller import ControllerGains, front_steer, lateral_acceleration_demand
from ..linear.suspension import bearing_reaction_mass, rear_cog_above_bearing
from ..params import VehicleParams
from ..units import ms_to_kmh
from .hydraulics import chamber_rates, null_flow_gain, supply_flow, valve_flows
from .trajectory import Trajectory
from .tyres import front_side_force, rear_cornering_stiffness, rear_side_force, rear_stiffness_scale

__all__ = ["State", "N_STATES", "Demands", "Command", "sdtc_command", "open_loop_command",
           "NonlinearVehicle", "simulate", "linear_equivalent"]


class State:
    """Indices of the state vector (see the module docstring for the units)."""

    V = 0            # lateral velocity v [m/s]
    R = 1            # yaw rate r [rad/s]
    ALPHA_F = 2      # front transient slip α'f [rad]
    ALPHA_R = 3      # rear transient slip α'r [rad]
    THETA = 4        # cabin tilt θ [rad]
    THETA_RATE = 5   # θ' [rad/s]
    P1 = 6           # chamber pressure P1 [Pa]
    P2 = 7           # chamber pressure P2 [Pa]
    PHI = 8          # rear-module roll φ [rad]
    PHI_RATE = 9     # φ' [rad/s]
    HEAVE = 10       # rear heave zh, down [m]
    HEAVE_RATE = 11  # zh' [m/s]


N_STATES = 12


@dataclass(frozen=True)
class Demands:
    """What the controller (or an open-loop test signal) asks for at one instant.

    Attributes
    ----------
    delta_w : float
        Steering-wheel angle [rad].
    a_yd : float
        Lateral acceleration demand [m/s²].
    delta_d : float
        Steer demand [rad].
    delta_f : float
        Front steer applied [rad].
    theta_d : float
        Tilt demand [rad].
    """

    delta_w: float
    a_yd: float
    delta_d: float
    delta_f: float
    theta_d: float


Command = Callable[[float, float], Demands]
"""A control law: ``command(t [s], θ [rad]) -> Demands``."""


def sdtc_command(v: VehicleParams, speed: float, gains: ControllerGains,
                 demand: Callable[[float], float], demand_is_steering_wheel: bool) -> Command:
    """The SDTC controller of figure 3 driven by a demand signal.

    Parameters
    ----------
    v : VehicleParams
    speed : float
        Forward speed [m/s].
    gains : ControllerGains
    demand : callable
        ``demand(t)``: ayd [m/s²], or the steering-wheel angle [rad] if
        ``demand_is_steering_wheel`` (then ayd follows from eq 5).
    demand_is_steering_wheel : bool
    """
    to_ayd = float(lateral_acceleration_demand(1.0, speed, v))

    def command(t: float, theta: float) -> Demands:
        value = float(demand(t))
        if demand_is_steering_wheel:
            delta_w, a_yd = value, value * to_ayd
        else:
            delta_w, a_yd = value / to_ayd, value
        delta_d, theta_d, delta_f = front_steer(gains, a_yd, theta)
        return Demands(delta_w, a_yd, delta_d, delta_f, theta_d)

    return command


def open_loop_command(delta_f: Callable[[float], float], theta_d: Callable[[float], float],
                      ) -> Command:
    """Front steer and tilt demand given directly (the inputs of eq 59; no controller)."""

    def command(t: float, theta: float) -> Demands:
        d, td = float(delta_f(t)), float(theta_d(t))
        return Demands(0.0, 0.0, d, d, td)

    return command


class NonlinearVehicle:
    """Equations of motion at one forward speed, with every constant precomputed.

    Parameters
    ----------
    v : VehicleParams
    speed : float
        Forward speed u [m/s], held constant.
    """

    def __init__(self, v: VehicleParams, speed: float):
        self.params = v
        self.speed = float(speed)
        lat, cab, sus = v.lateral, v.cabin, v.suspension
        g = v.model.g
        geo = tilt_geometry(v)
        bm_l = lat.b * lat.m / lat.L
        self.g = g
        self.front_load = bm_l * g                                  # static, eq 24 share
        self.rear_load = lat.a * lat.m * g / (2.0 * lat.L)          # per rear tyre
        self.k_gravity = gravity_tilt_stiffness(v)                  # [N·m/rad], eq 31
        self.arm_cabin = cab.m_c * geo.z_c_theta                    # ay lever arms of eq 32
        self.arm_front = bm_l * geo.z_theta
        self.rz = bearing_reaction_mass(v)                          # bearing reaction / g
        self.h_rt = rear_cog_above_bearing(v)
        self.rear_arm = lat.a / lat.L * lat.m * cab.h_r
        self.roll_inertia = sus.I_r + sus.I_c
        mean = sus.C_s
        ratio = v.nonlinear.rebound_ratio
        self.c_compression = 2.0 * mean / (1.0 + ratio)
        self.c_rebound = ratio * self.c_compression
        self.rear_scale = rear_stiffness_scale(v.rear_tyre, self.rear_load, lat.C_alpha_r)
        self.heave_mass = 2.0 * self.rear_load / g    # what the rear suspension carries
        self.roll_over_angle = math.atan(0.5 * cab.T / cab.h_r)
        self.loaded = v.nonlinear.actuator_load == "cabin"
        self.transition = v.nonlinear.orifice_transition

    # ----------------------------------------------------------------------------------------
    def initial_state(self) -> np.ndarray:
        """At rest, straight ahead: chambers at half the supply pressure."""
        y = np.zeros(N_STATES)
        y[State.P1] = y[State.P2] = 0.5 * self.params.hydraulics.P_s
        return y

    def evaluate(self, t: float, y, command: Command):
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
        dem = command(t, th)
        x_v = hyd.K_xv * (dem.theta_d - th)
        x_v = 1.0 if x_v > 1.0 else (-1.0 if x_v < -1.0 else x_v)

        # Tyre slip (eqs 9-10, non-linear) and relaxation (eq 18).
        slip_f = dem.delta_f - math.atan2(v + lat.a * r, u)
        slip_r = lat.K_delta_r * th - math.atan2(v - lat.b * r, u)
        if lat.sigma_f > 0:
            da_f = u / lat.sigma_f * (slip_f - a_f)
        else:
            a_f, da_f = slip_f, 0.0
        if lat.sigma_r > 0:
            da_r = u / lat.sigma_r * (slip_r - a_r)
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
        f_front = front_side_force(p.front_tyre, a_f, th, self.front_load)
        f_left = rear_side_force(p.rear_tyre, a_r, phi, left, self.rear_scale)
        f_right = rear_side_force(p.rear_tyre, a_r, phi, right, self.rear_scale)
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
        q1, q2 = valve_flows(hyd, x_v, p1, p2, self.transition)
        dp1, dp2 = chamber_rates(hyd, q1, q2, p1, p2, x_p, v_p)

        # Rear-module roll (eq 34 at large angles), suspension moment from the wheel loads.
        moment = half * math.cos(phi) * ((left - self.rear_load) - (right - self.rear_load))
        dd_phi = (moment - sus.K_r_phi * phi
                  - self.rz * g * self.h_rt * math.sin(phi)
                  + (self.rz * self.h_rt - self.rear_arm) * a_y * math.cos(phi)
                  - m_x + self.k_gravity * math.sin(phi)) / self.roll_inertia

        # Heave: the rear suspension carries the rear axle's share of the weight, M·g = 2·Fz0.
        dd_z = (2.0 * self.rear_load - left - right) / self.heave_mass

        dy = [dv, dr, da_f, da_r, th_d, dd_th, dp1, dp2, phi_d, dd_phi, z_h_d, dd_z]
        out = {"demands": dem, "a_y": a_y, "F_z_left": left, "F_z_right": right,
               "F_z_left_free": left_free, "F_z_right_free": right_free,
               "x_v": x_v, "dP_L": p1 - p2, "power": hyd.A_p * (p1 - p2) * v_p,
               "Q_s": supply_flow(x_v, q1, q2), "M_x": m_x}
        return dy, out


class _Stop(Exception):
    """Raised inside the right-hand side to stop an integration (time limit, non-finite)."""


def simulate(v: VehicleParams, speed: float, command: Command, duration: float,
             breakpoints=(), label: str = "", gains: ControllerGains | None = None,
             context: str = "", time_limit: float | None = None) -> Trajectory:
    """Integrate the non-linear model from rest.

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
    model = NonlinearVehicle(v, speed)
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
    # LSODA for both actuator models: on the loaded model it is 1.6-2.1 times faster than
    # RK45 at the same rtol and max_step, and closer to a tight reference (docs/nonlinear.md).
    method = "LSODA"

    def rhs(t, y):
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

    def rolled_over(t, y):
        return model.roll_over_angle - abs(y[State.PHI])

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
                                events=rolled_over, rtol=opts.rtol, atol=atol,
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


def _trajectory(model: NonlinearVehicle, command: Command, t: np.ndarray, states: np.ndarray,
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


def linear_equivalent(v: VehicleParams) -> VehicleParams:
    """The linear model's parameters as the non-linear model has them at rest.

    Front tyre: Cαf = C_alpha·Fzf and Cθf = C_gamma·Fzf at the static front load; rear:
    Cαr = Cα(Fz) of eq 75 at the static rear load (equal to the file's under
    ``rear_tyre.stiffness: table-1``); valve: Kq = the orifice's flow gain at the null. The
    unloaded actuator of the linear model is the full eq 56. Rear camber thrust has no place in
    the linear model, so compare with ``rear_tyre.C_gamma = 0``.
    """
    model = NonlinearVehicle(v, 1.0)
    lat = dataclasses.replace(
        v.lateral,
        C_alpha_f=v.front_tyre.C_alpha * model.front_load,
        C_theta_f=v.front_tyre.C_gamma * model.front_load,
        C_alpha_r=rear_cornering_stiffness(v.rear_tyre, model.rear_load, model.rear_scale))
    hyd = dataclasses.replace(v.hydraulics,
                              K_q=null_flow_gain(v.hydraulics, v.nonlinear.orifice_transition))
    mod = dataclasses.replace(v.model, actuator="full")
    return dataclasses.replace(v, lateral=lat, hydraulics=hyd, model=mod)
