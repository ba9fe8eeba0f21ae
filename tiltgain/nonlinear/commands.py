"""Control laws: what drives the non-linear model at each instant.

A :data:`Command` maps time and the cabin tilt to the :data:`Demands` of that instant: the SDTC
controller of figure 3 fed by a manoeuvre (:func:`sdtc_command`), or the front steer and tilt
demand given directly (:func:`open_loop_command`, section 5's chirps). Called from the
integrator's right-hand side, so over plain floats; the result is a plain tuple.
"""

from __future__ import annotations

from collections.abc import Callable

from ..linear.controller import ControllerGains, lateral_acceleration_demand, steer_law
from ..params import VehicleParams
from .manoeuvre import ChirpSignal, PiecewiseSignal, Signal, SineSignal, StepSignal

SIGNALS = (StepSignal, PiecewiseSignal, SineSignal, ChirpSignal)

__all__ = ["Demands", "Command", "SdtcCommand", "sdtc_command", "sdtc_demands",
           "open_loop_command"]

Demands = tuple[float, float, float, float, float]
"""What the controller (or an open-loop test signal) asks for at one instant, in this order:
steering-wheel angle δw [rad], lateral acceleration demand ayd [m/s²], steer demand δd [rad],
front steer applied δf [rad] and tilt demand θd [rad] (the first five of
:data:`~tiltgain.nonlinear.vehicle.OUTPUTS`)."""


Command = Callable[[float, float], Demands]
"""A control law: ``command(t [s], θ [rad]) -> Demands``."""


class SdtcCommand:
    """The SDTC controller of figure 3 driven by a manoeuvre's signal: a :data:`Command`.

    Parameters
    ----------
    to_ayd : float
        ayd per unit steering-wheel angle at the speed (eq 5) [(m/s²)/rad].
    gains : ControllerGains
    demand : Signal or callable
        The demand: a manoeuvre's signal (:mod:`tiltgain.nonlinear.manoeuvre`), its ``at``, or
        any function of time ``demand(t [s])``.
    demand_is_steering_wheel : bool
        The demand is the steering-wheel angle [rad] (ayd follows from eq 5), not ayd
        [m/s²].

    Attributes
    ----------
    signal : Signal or None
        The manoeuvre's signal when the demand is one (or its ``at``): then the compiled model
        (:mod:`tiltgain.nonlinear.compiled`) can run the same controller.
    """

    __slots__ = ("to_ayd", "K_delta_d", "K_theta_d", "K_dtheta", "signal",
                 "demand_is_steering_wheel", "_at")

    def __init__(self, to_ayd: float, gains: ControllerGains,
                 demand: Signal | Callable[[float], float], demand_is_steering_wheel: bool):
        self.to_ayd = float(to_ayd)
        self.K_delta_d, self.K_theta_d = gains.K_delta_d, gains.K_theta_d
        self.K_dtheta = gains.K_dtheta
        owner = getattr(demand, "__self__", demand)
        known = isinstance(owner, SIGNALS) and (owner is demand or demand == owner.at)
        self.signal: Signal | None = owner if known else None  # type: ignore[assignment]
        self.demand_is_steering_wheel = bool(demand_is_steering_wheel)
        self._at: Callable[[float], float] = owner.at if known else demand  # type: ignore

    def __call__(self, t: float, theta: float) -> Demands:
        return sdtc_demands(float(self._at(t)), self.to_ayd, self.demand_is_steering_wheel,
                            self.K_delta_d, self.K_theta_d, self.K_dtheta, theta)


def sdtc_command(v: VehicleParams, speed: float, gains: ControllerGains,
                 demand: Signal | Callable[[float], float], demand_is_steering_wheel: bool,
                 ) -> SdtcCommand:
    """The SDTC controller of figure 3 driven by a manoeuvre's signal.

    Parameters
    ----------
    v : VehicleParams
    speed : float
        Forward speed [m/s].
    gains : ControllerGains
    demand : Signal or callable
        ayd [m/s²], or the steering-wheel angle [rad] if ``demand_is_steering_wheel``
        (then ayd follows from eq 5): a manoeuvre's signal, or a function of time
        ``demand(t [s])`` (see :class:`SdtcCommand`).
    demand_is_steering_wheel : bool
    """
    return SdtcCommand(float(lateral_acceleration_demand(1.0, speed, v)), gains, demand,
                       demand_is_steering_wheel)


def sdtc_demands(value: float, to_ayd: float, demand_is_steering_wheel: bool,
                 K_delta_d: float, K_theta_d: float, K_dtheta: float, theta: float) -> Demands:
    """The SDTC controller of figure 3 at one instant, over plain floats.

    Parameters
    ----------
    value : float
        The demand now: ayd [m/s²], or the steering-wheel angle [rad] if
        ``demand_is_steering_wheel`` (then ayd follows from eq 5).
    to_ayd : float
        ayd per unit steering-wheel angle at the speed (eq 5) [(m/s²)/rad].
    demand_is_steering_wheel : bool
    K_delta_d, K_theta_d, K_dtheta : float
        The gains (:class:`~tiltgain.linear.controller.ControllerGains`).
    theta : float
        Cabin tilt θ [rad].
    """
    if demand_is_steering_wheel:
        delta_w, a_yd = value, value * to_ayd
    else:
        delta_w, a_yd = value / to_ayd, value
    delta_d, theta_d, delta_f = steer_law(K_delta_d, K_theta_d, K_dtheta, a_yd, theta)
    return delta_w, a_yd, delta_d, delta_f, theta_d


def open_loop_command(delta_f: Callable[[float], float], theta_d: Callable[[float], float],
                      ) -> Command:
    """Front steer and tilt demand given directly (the inputs of eq 59; no controller)."""

    def command(t: float, theta: float) -> Demands:
        d = float(delta_f(t))
        return 0.0, 0.0, d, d, float(theta_d(t))

    return command
