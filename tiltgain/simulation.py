"""Running a manoeuvre through the non-linear model for one or more controller settings.

A setting is either a fixed steering gain Kδθ (with the steer demand law's Kδd and Kθd at the
speed) or a schedule read from ``schedule.csv``, whose three gains are interpolated at the
speed exactly as the C header does it.
"""

from __future__ import annotations

from dataclasses import dataclass

from .config import Config
from .manoeuvre import Manoeuvre
from .nonlinear_model import Gains, gains_at, sdtc_command, simulate
from .schedule_table import ScheduleTable
from .trajectory import Trajectory


@dataclass(frozen=True)
class ControllerSetting:
    """The gains of one run and how they were chosen.

    Attributes
    ----------
    label : str
        E.g. ``"K_dtheta = 0.4"`` or ``"schedule: K_dtheta = 0.392"``.
    gains : Gains
    """

    label: str
    gains: Gains


def controller_settings(config: Config, speed_kmh: float, gains=(),
                        schedule: ScheduleTable | None = None) -> list[ControllerSetting]:
    """The runs to make: the schedule's gains at this speed (if given), then each fixed gain.

    Parameters
    ----------
    config : Config
    speed_kmh : float
        Forward speed [km/h].
    gains : sequence of float
        Fixed steering gains Kδθ [rad/rad].
    schedule : ScheduleTable, optional
    """
    out = []
    if schedule is not None:
        k, kd, kt = schedule.at(speed_kmh)
        out.append(ControllerSetting(f"schedule: K_dtheta = {k:.4g}", Gains(k, kd, kt)))
    for k in gains:
        out.append(ControllerSetting(f"K_dtheta = {k:g}",
                                     gains_at(config.vehicle, speed_kmh / 3.6, k)))
    return out


def run_manoeuvre(config: Config, manoeuvre: Manoeuvre, speed_kmh: float,
                  settings: list[ControllerSetting]) -> list[Trajectory]:
    """Simulate the manoeuvre once per setting, from rest, at a constant speed.

    Parameters
    ----------
    config : Config
    manoeuvre : Manoeuvre
    speed_kmh : float
        Forward speed [km/h].
    settings : list of ControllerSetting

    Returns
    -------
    list of Trajectory
        One per setting, in order.
    """
    speed = speed_kmh / 3.6
    steering = manoeuvre.input == "steering_wheel"
    runs = []
    for setting in settings:
        command = sdtc_command(config.vehicle, speed, setting.gains, manoeuvre.value_at,
                               steering)
        runs.append(simulate(config.vehicle, speed, command, manoeuvre.duration,
                             manoeuvre.breakpoints(), setting.label, setting.gains))
    return runs
