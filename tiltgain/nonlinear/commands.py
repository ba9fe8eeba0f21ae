"""Control laws: what drives the non-linear model at each instant.

A :data:`Command` maps time and the cabin tilt to the :data:`Demands` of that instant: the SDTC
controller of figure 3 fed by a manoeuvre (:func:`sdtc_command`), or the front steer and tilt
demand given directly (:func:`open_loop_command`, section 5's chirps). Called from the
integrator's right-hand side, so over plain floats; the result is a plain tuple.
"""

from __future__ import annotations

from collections.abc import Callable

from ..linear.controller import ControllerGains, front_steer, lateral_acceleration_demand
from ..params import VehicleParams

__all__ = ["Demands", "Command", "sdtc_command", "open_loop_command"]

Demands = tuple[float, float, float, float, float]
"""What the controller (or an open-loop test signal) asks for at one instant, in this order:
steering-wheel angle δw [rad], lateral acceleration demand ayd [m/s²], steer demand δd [rad],
front steer applied δf [rad] and tilt demand θd [rad] (the first five of
:data:`~tiltgain.nonlinear.vehicle.OUTPUTS`)."""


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
        return delta_w, a_yd, delta_d, delta_f, theta_d

    return command


def open_loop_command(delta_f: Callable[[float], float], theta_d: Callable[[float], float],
                      ) -> Command:
    """Front steer and tilt demand given directly (the inputs of eq 59; no controller)."""

    def command(t: float, theta: float) -> Demands:
        d = float(delta_f(t))
        return 0.0, 0.0, d, d, float(theta_d(t))

    return command
