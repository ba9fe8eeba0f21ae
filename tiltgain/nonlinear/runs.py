"""Running a manoeuvre through the non-linear model for one or more controller settings.

A setting is either a fixed steering gain Kδθ (with the steer demand law's Kδd and Kθd at the
speed) or a :class:`~tiltgain.linear.controller.GainTable` (a schedule read from
``schedule.csv``), whose three gains are interpolated at the speed exactly as the C header
does it.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable, Iterable
from dataclasses import dataclass

from ..argument_rules import check_speed, check_time_limit, one_speed, steering_gain, steering_gains
from ..config import Config
from ..errors import ConfigError
from ..linear.controller import ControllerGains, GainTable, controller_gains
from .engine import choose_engine
from .manoeuvre import Manoeuvre
from .trajectory import Trajectory
from .vehicle import sdtc_command, simulate

__all__ = ["ControllerSetting", "controller_settings", "run_manoeuvre"]


@dataclass(frozen=True)
class ControllerSetting:
    """The gains of one run and how they were chosen.

    Attributes
    ----------
    label : str
        E.g. ``"K_dtheta = 0.4"`` or ``"schedule: K_dtheta = 0.4295"``.
    gains : ControllerGains
    """

    label: str
    gains: ControllerGains


def controller_settings(config: Config, speed: float, gains: Iterable[float] = (),
                        schedule: GainTable | None = None) -> list[ControllerSetting]:
    """The runs to make: the schedule's gains at this speed (if given), then each fixed gain.

    Parameters
    ----------
    config : Config
    speed : float
        Forward speed [m/s].
    gains : sequence of float
        Fixed steering gains Kδθ [rad/rad] (one number is one gain).
    schedule : GainTable, optional

    Raises
    ------
    ConfigError
        Naming ``speed`` or ``gains`` (:func:`tiltgain.argument_rules.one_speed`,
        :func:`tiltgain.argument_rules.steering_gains`).
    """
    speed = one_speed(speed)
    gains = steering_gains(gains, "gains")
    out = []
    if schedule is not None:
        scheduled = schedule.at(speed)
        out.append(ControllerSetting(f"schedule: K_dtheta = {scheduled.K_dtheta:.4g}",
                                     scheduled))
    for k in gains:
        out.append(ControllerSetting(f"K_dtheta = {k:g}",
                                     controller_gains(config.vehicle, speed, k)))
    return out


def run_manoeuvre(config: Config, manoeuvre: Manoeuvre, speed: float,
                  settings: list[ControllerSetting], time_limit: float | None = None,
                  progress: Callable[[int, int, str], None] | None = None,
                  engine: str = "auto") -> list[Trajectory]:
    """Simulate the manoeuvre once per setting, from rest, at a constant speed.

    Parameters
    ----------
    config : Config
    manoeuvre : Manoeuvre
    speed : float
        Forward speed [m/s].
    settings : list of ControllerSetting
    time_limit : float, optional
        Longest wall-clock time of each integration [s] (see
        :func:`~tiltgain.nonlinear.vehicle.simulate`).
    progress : callable, optional
        Called as ``progress(i, n, "simulating <label>")`` before each run.
    engine : {"auto", "python", "compiled"}
        The integrator (:func:`~tiltgain.nonlinear.engine.choose_engine` for these runs): the
        trajectories are the same, bit for bit.

    Returns
    -------
    list of Trajectory
        One per setting, in order.

    Raises
    ------
    ConfigError
        Naming ``speed`` (outside :data:`tiltgain.params.SPEED_RANGE_KMH`, as
        :func:`tiltgain.write_simulation`: :func:`tiltgain.argument_rules.check_speed`),
        ``time_limit`` (not a number of seconds > 0), or ``settings[i]`` and the gain a
        setting has wrong (its steering gain under
        :func:`tiltgain.argument_rules.steering_gain`, its demand gains finite), or ``engine``.
    EnvironmentSetupError
        ``engine="compiled"`` without numba.
    """
    speed = check_speed(one_speed(speed), "speed")
    check_time_limit(time_limit, "time_limit")
    for i, setting in enumerate(settings):
        _check_setting(setting, f"settings[{i}]")
    engine = choose_engine(engine, len(settings))
    steering = manoeuvre.input == "steering_wheel"
    runs = []
    for i, setting in enumerate(settings, start=1):
        if progress is not None:
            progress(i, len(settings), f"simulating {setting.label}")
        command = sdtc_command(config.vehicle, speed, setting.gains, manoeuvre.signal,
                               steering)
        runs.append(simulate(config.vehicle, speed, command, manoeuvre.duration,
                             manoeuvre.breakpoints(), setting.label, setting.gains,
                             context=f"{config.source} with {manoeuvre.source}",
                             time_limit=time_limit, rest_until=manoeuvre.start(),
                             engine=engine))
    return runs


def _check_setting(setting: ControllerSetting, name: str) -> None:
    """A setting's steering gain under the one rule (:func:`tiltgain.argument_rules.steering_gain`)
    and its demand gains finite, or a ConfigError naming ``name``."""
    if not isinstance(setting, ControllerSetting):
        raise ConfigError(name, "", "must be a ControllerSetting (controller_settings), got "
                                    f"{type(setting).__name__}")
    steering_gain(setting.gains.K_dtheta, f"{name}.K_dtheta")
    for key in ("K_delta_d", "K_theta_d"):
        value = getattr(setting.gains, key)
        if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(
                value):
            raise ConfigError(f"{name}.{key}", "", f"must be a finite number, got {value!r:.40}")
