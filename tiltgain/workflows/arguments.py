"""What the workflows check of their own arguments before anything is computed (the vehicle
file and the options that override it are checked where they are read): the steering gains a
run is asked for, its speed, the scale of its manoeuvre or chirps, the chirps' frequencies and
length, its wall-clock limit.

Each check takes the name its error gives: the command line passes the option (``--gain``),
the workflow its parameter (``gains``); the rule is one. The rules the models' own entry
points apply too (a run's speed, its wall-clock limit, the chirps) are
:mod:`tiltgain.argument_rules`', imported here."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from pathlib import Path

from ..argument_rules import (
    check_chirps,
    check_speed,
    check_time_limit,
    one_number,
    steering_gains,
)
from ..errors import ConfigError

__all__ = ["MAX_GAINS", "check_gains", "check_gains_given", "check_speed",
           "check_simulation_scale", "check_chirps", "check_time_limit", "check_tolerance",
           "check_count", "check_files_given"]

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


def check_tolerance(value: float | None, name: str = "rtol") -> float | None:
    """A tolerance of ``check --tolerance`` (``--rtol``, ``--atol``): None (the columns'
    own) or a finite number >= 0.

    Raises
    ------
    ConfigError
        Naming ``name``.
    """
    if value is None:
        return None
    number = one_number(value, name, "must be a finite number >= 0")
    if not (math.isfinite(number) and number >= 0):
        raise ConfigError(name, "", f"must be a finite number >= 0, got {number:g}")
    return number


def check_count(value: object, name: str, least: int = 0) -> int:
    """A count (plots to draw, rows to show): a whole number >= ``least`` (an int, not a
    bool or a float).

    Raises
    ------
    ConfigError
        Naming ``name``.
    """
    import numbers

    rule = f"must be a whole number >= {least}"
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ConfigError(name, "", f"{rule}, got {str(value)[:40]!r}")
    if int(value) < least:
        raise ConfigError(name, "", f"{rule}, got {int(value)}")
    return int(value)


def check_files_given(files: object, name: str, what: str) -> tuple[str | Path, ...]:
    """One or more files (a sequence of paths; one path, a str or a Path, is one file, never
    split into its characters).

    Raises
    ------
    ConfigError
        Naming ``name`` when there is none (``what`` says what to give).
    """
    if isinstance(files, (str, Path)):
        return (files,)
    items = tuple(files) if isinstance(files, Iterable) and not isinstance(files, bytes) \
        else ()
    if not items:
        raise ConfigError(name, "", f"give at least one {what}")
    for item in items:
        if not isinstance(item, (str, Path)):
            raise ConfigError(name, "", f"must be paths of {what}s, got {str(item)[:40]!r}")
    return items
