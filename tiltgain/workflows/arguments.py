"""What the workflows check of their own arguments before anything is computed (the vehicle
file and the options that override it are checked where they are read): the steering gains a
run is asked for, its speed, the scale of its manoeuvre or chirps, the chirps' frequencies and
length, its wall-clock limit.

Each check takes the name its error gives: the command line passes the option (``--gain``),
the workflow its parameter (``gains``); the rule is one."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

from ..argument_rules import one_number, steering_gains
from ..errors import ConfigError
from ..params import SPEED_RANGE_KMH
from ..units import kmh_to_ms

__all__ = ["MAX_GAINS", "check_gains", "check_gains_given", "check_speed",
           "check_simulation_scale", "check_chirps", "check_time_limit"]

MAX_GAINS = 20
"""Most steering gains of one run (``--gain`` given repeatedly)."""


def check_gains(gains: object, option: str = "--gain") -> tuple[float, ...]:
    """Steering gains Kδθ [rad/rad]: each 0 or inside the range ``sweep.k_max`` may take
    (:func:`tiltgain.argument_rules.steering_gain`), at most :data:`MAX_GAINS`.

    ``gains`` is a sequence or an array, one number, or None (no gain); a string is one
    value, which is not a number.

    Returns
    -------
    tuple of float
        The gains, as floats.

    Raises
    ------
    ConfigError
        Naming ``option``; also for two gains that are one in the outputs (6 significant
        digits, as their labels and the gain columns write them): each gain once.
    """
    chosen = steering_gains(gains, option, most=MAX_GAINS)
    seen: dict[str, float] = {}
    for k in chosen:
        text = f"{k:g}"
        if text in seen:
            raise ConfigError(option, "", f"{seen[text]!r} and {k!r} are both {text} in the "
                                          "outputs (6 significant digits): give each gain once")
        seen[text] = k
    return chosen


def check_gains_given(gains: Sequence[float], schedule: str | Path | None,
                      names: tuple[str, str] = ("--gain",
                                                "--schedule schedule.csv and/or --gain K"),
                      ) -> None:
    """A simulation has something to run: a schedule and/or fixed gains.

    Raises
    ------
    ConfigError
        Naming the gains (``names``: their name, and how to give a schedule or gains).
    """
    if schedule is None and not len(gains):
        raise ConfigError(names[0], "", f"give the gains: {names[1]}")


def check_speed(speed: float, name: str = "speed", kmh: bool = False) -> float:
    """A run's forward speed inside :data:`tiltgain.params.SPEED_RANGE_KMH`.

    Parameters
    ----------
    speed : float
        The speed [m/s], or [km/h] with ``kmh`` (an option's value).
    name : str
        What the error names (``--speed``, ``speed``).
    kmh : bool
        ``speed`` is in km/h.

    Returns
    -------
    float
        The speed [m/s].

    Raises
    ------
    ConfigError
        Naming ``name``, the range and the value (in the unit it was given in).
    """
    lo, hi = SPEED_RANGE_KMH
    if kmh:
        value = one_number(speed, name, rule := f"must be in [{lo:g}, {hi:g}] km/h")
        if not (math.isfinite(value) and lo <= value <= hi):
            raise ConfigError(name, "", f"{rule}, got {value:.6g}")
        return kmh_to_ms(value)
    rule = (f"must be in [{kmh_to_ms(lo):.6g}, {kmh_to_ms(hi):.6g}] m/s ([{lo:g}, {hi:g}] "
            "km/h)")
    value = one_number(speed, name, rule)
    if not (math.isfinite(value) and kmh_to_ms(lo) <= value <= kmh_to_ms(hi)):
        raise ConfigError(name, "", f"{rule}, got {value:.6g} m/s")
    return value


def check_simulation_scale(scale: float, name: str = "--scale") -> None:
    """The factor on a manoeuvre's amplitude: in [0.01, 100] or [-100, -0.01].

    Raises
    ------
    ConfigError
        Naming ``name``.
    """
    value = one_number(scale, name, "must be in [0.01, 100] or [-100, -0.01]")
    if not (math.isfinite(value) and 0.01 <= abs(value) <= 100):
        raise ConfigError(name, "", f"must be in [0.01, 100] or [-100, -0.01], got "
                                    f"{value:.6g}")


def check_chirps(f0: float, f1: float, length: float, scale: float,
                 names: tuple[str, str, str, str] = ("--f0", "--f1", "--length", "--scale"),
                 ) -> None:
    """The chirps of a model comparison: frequencies [Hz] and length [s] in the ranges of a
    manoeuvre file's, the factor on their amplitudes in [0.01, 10].

    Raises
    ------
    ConfigError
        Naming the value's name (``names``: f0's, f1's, length's, scale's).
    """
    from ..io.inputs.manoeuvre_file import DURATION_RANGE, FREQUENCY_RANGE

    for name, value, bound, unit in ((names[0], f0, FREQUENCY_RANGE, "Hz"),
                                     (names[1], f1, FREQUENCY_RANGE, "Hz"),
                                     (names[2], length, DURATION_RANGE, "s")):
        problem = bound.violation(one_number(value, name, f"must be {bound.text} {unit}"), unit)
        if problem:
            raise ConfigError(name, "", problem)
    value = one_number(scale, names[3], "must be in [0.01, 10]")
    if not (math.isfinite(value) and 0.01 <= value <= 10):
        raise ConfigError(names[3], "", f"must be in [0.01, 10], got {value:.6g}")


def check_time_limit(time_limit: float | None, name: str = "time_limit") -> None:
    """The longest wall-clock time of one integration [s]: None (the model's own) or a number
    of seconds > 0 (``TILTGAIN_TIME_LIMIT`` on the command line).

    Raises
    ------
    ConfigError
        Naming ``name``.
    """
    if time_limit is None:
        return
    value = one_number(time_limit, name, "must be a number of seconds > 0")
    if not (math.isfinite(value) and value > 0):
        raise ConfigError(name, "", f"must be a number of seconds > 0, got {value:.6g}")
