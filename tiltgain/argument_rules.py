"""The rules of the arguments the entry points take besides the vehicle file, one each:
a steering gain Kδθ (:func:`steering_gain`, :func:`steering_gains`), one forward speed
(:func:`one_speed`, over :func:`tiltgain.params.forward_speed`, the rule of every speed), a
frequency grid (:func:`frequencies`), a frequency band (:func:`frequency_band`) and a steer
demand law (:func:`steer_demand_law`).

Each check takes the name its error gives: the command line passes its option (``--gain``),
a function the name of its parameter (``gains``, ``K_dtheta``)."""

from __future__ import annotations

import dataclasses
import math
import numbers
from typing import TYPE_CHECKING

from .params import BAND_RANGE_HZ, Bound, SweepSettings, between, forward_speed

if TYPE_CHECKING:
    import numpy as np
    import numpy.typing as npt

__all__ = ["CHIRP_SCALE", "STEERING_GAIN", "band_problem", "check_chirps", "check_speed",
           "check_time_limit", "chirp_amplitude", "frequencies", "frequency_band", "one_number",
           "one_speed", "steer_demand_law", "steering_gain", "steering_gains"]


def _k_max_bound() -> Bound:
    bound: Bound = next(f for f in dataclasses.fields(SweepSettings) if f.name == "k_max"
                        ).metadata["bound"]
    return bound


STEERING_GAIN = between(_k_max_bound().low, _k_max_bound().high, zero=True)
"""Steering gains Kδθ a run may be given [rad/rad]: 0 (direct tilt control) or inside the
range ``sweep.k_max`` may take."""




def steer_demand_law(law: object, name: str = "law") -> str:
    """A steer demand law: one of :data:`tiltgain.choices.STEER_DEMAND_LAWS` (the rule of the
    vehicle file's ``controller.steer_demand`` and of ``--steer-demand``).

    Raises
    ------
    ConfigError
        Naming ``name`` and the laws there are.
    """
    from .choices import STEER_DEMAND_LAWS
    from .errors import ConfigError

    if not isinstance(law, str) or law not in STEER_DEMAND_LAWS:
        raise ConfigError(name, "", f"must be one of {', '.join(STEER_DEMAND_LAWS)}; got "
                                    f"{_shown(law)}")
    return law


def _real(x: object) -> float | None:
    """``x`` as a float when it is one real number (a number, or a numeric array, list or tuple
    of size 1), else None (a string, a bool, an array of another size, anything else)."""
    if isinstance(x, bool):
        return None
    if isinstance(x, numbers.Real):
        return float(x)
    if not (hasattr(x, "__array__") or isinstance(x, (list, tuple))):
        return None
    import numpy as np

    try:
        a = np.asarray(x)
    except (TypeError, ValueError):
        return None
    return float(a.reshape(-1)[0]) if a.size == 1 and a.dtype.kind in "iuf" else None


def _shown(x: object) -> str:
    """A value that is not a number, as a message shows it."""
    return repr(x) if isinstance(x, (str, bytes)) else repr(str(x)[:40])


def one_number(x: object, name: str, rule: str) -> float:
    """``x`` as a float when it is one real number (a number, or an array of one), which may
    be NaN or inf; else a ConfigError naming ``name`` that states ``rule`` (e.g. ``"must be in
    [0.01, 10]"``) and the value."""
    from .errors import ConfigError

    value = _real(x)
    if value is None:
        raise ConfigError(name, "", f"{rule}, got {_shown(x)}")
    return value


def steering_gain(k: object, name: str = "K_dtheta") -> float:
    """Steering gain Kδθ [rad/rad], checked against :data:`STEERING_GAIN`: the one rule of
    every entry point that takes a gain (``--gain``, ``gains=``, ``K_dtheta``).

    Parameters
    ----------
    k : float
        The gain (a number, or an array of one).
    name : str
        What the error names (``"--gain"`` on the command line, the argument's name below).

    Raises
    ------
    ConfigError
        Naming ``name`` when ``k`` is not a number, not finite, or neither 0 nor in range.
    """
    from .errors import ConfigError

    value = _real(k)
    if value is None or not STEERING_GAIN.contains(value):
        got = _shown(k) if value is None else f"{value:.6g}"
        raise ConfigError(name, "", f"must be {STEERING_GAIN.text} rad/rad, got {got}")
    return value


def steering_gains(gains: object, name: str = "gains", most: int | None = None,
                   ) -> tuple[float, ...]:
    """Steering gains Kδθ [rad/rad], each checked by :func:`steering_gain`.

    ``gains`` is a sequence or an array of gains, or one gain; a string is one value (and not
    a number), never split into its characters. None is no gain.

    Raises
    ------
    ConfigError
        Naming ``name``: a gain that :func:`steering_gain` refuses, or more than ``most``.
    """
    from .errors import ConfigError

    if gains is None:
        return ()
    if isinstance(gains, (str, bytes)) or _real(gains) is not None and not hasattr(
            gains, "__len__"):
        items: list[object] = [gains]
    elif hasattr(gains, "__array__"):
        import numpy as np

        items = list(np.asarray(gains).reshape(-1))
    elif hasattr(gains, "__iter__"):
        items = list(gains)
    else:
        items = [gains]
    if most is not None and len(items) > most:
        raise ConfigError(name, "", f"given {len(items)} times; at most {most} gains are "
                                    "allowed in one run")
    return tuple(steering_gain(k, name) for k in items)


def one_speed(speed: object, name: str = "speed") -> float:
    """One forward speed u [m/s] of a function documented for one speed: a number or an array
    of one (a scalar is an array of one), checked by :func:`tiltgain.params.forward_speed`.

    Raises
    ------
    ConfigError
        Naming ``name``: an array of more (or no) speeds, or a speed that is not a finite
        number > 0.
    """
    from .errors import ConfigError

    value = _real(speed)
    if value is None:
        size = _size(speed)
        if size is not None and size != 1:
            raise ConfigError(name, "", "must be one forward speed [m/s] (a number or an array "
                                        f"of one), got an array of {size}")
        raise ConfigError(name, "", f"must be a finite forward speed > 0 m/s, got "
                                    f"{_shown(speed)}")
    return forward_speed(value, name)


def _size(x: object) -> int | None:
    """How many numbers ``x`` holds, when it is an array or a sequence of numbers."""
    import numpy as np

    try:
        a = np.asarray(x)
    except (TypeError, ValueError):
        return None
    return int(a.size) if a.dtype.kind in "iuf" else None


def frequencies(freq_hz: npt.ArrayLike, name: str = "freq_hz") -> npt.NDArray[np.float64]:
    """A frequency grid [Hz]: a number or an array, flattened; at least one frequency, each
    finite and > 0 (the responses are evaluated at s = 2πjf; f = 0 is the steady state, which
    the functions give apart).

    Raises
    ------
    ConfigError
        Naming ``name``: an empty grid, a non-number, or the first frequency that is not a
        finite number > 0.
    """
    import numpy as np

    from .errors import ConfigError

    rule = "must be frequencies [Hz], each a finite number > 0"
    try:
        values = np.asarray(freq_hz)
    except (TypeError, ValueError):
        raise ConfigError(name, "", f"{rule}, got {_shown(freq_hz)}") from None
    if values.dtype.kind not in "iuf":
        raise ConfigError(name, "", f"{rule}, got {_shown(freq_hz)}")
    values = values.astype(float).reshape(-1)
    if values.size == 0:
        raise ConfigError(name, "", f"{rule}, got none")
    bad = ~(np.isfinite(values) & (values > 0))
    if np.any(bad):
        k = int(np.flatnonzero(bad)[0])
        raise ConfigError(name, "", f"{rule}, got {values[k]:g} (frequency {k + 1} of "
                                    f"{values.size})")
    return values


def band_problem(lo: float, hi: float) -> str | None:
    """What is wrong with a frequency band [Hz] from ``lo`` to ``hi``, or None: the rule of a
    vehicle file's ``sweep.band``/``sweep.plot_band`` (``--band``, ``--freq-range``) and of
    :func:`frequency_band`: 0 < fmin < fmax, both finite, inside
    :data:`tiltgain.params.BAND_RANGE_HZ`."""
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
        return f"needs 0 < fmin < fmax, got {lo:g} and {hi:g} Hz"
    low, high = BAND_RANGE_HZ
    if not (low <= lo and hi <= high):
        return f"must lie in [{low:g}, {high:g}] Hz, got {lo:g} and {hi:g} Hz"
    return None


def _points_per_decade_range() -> tuple[int, int]:
    meta = next(f for f in dataclasses.fields(SweepSettings)
                if f.name == "points_per_decade").metadata
    return int(meta["min"]), int(meta["max"])


def frequency_band(band: object, points_per_decade: object = None, name: str = "band",
                   ) -> tuple[float, float]:
    """A frequency band [Hz], two numbers (fmin, fmax) under :func:`band_problem`, and, when
    given, the density of its grid: a whole number in the range of
    ``sweep.points_per_decade``.

    Raises
    ------
    ConfigError
        Naming ``name`` (``points_per_decade`` for the density).
    """
    from .errors import ConfigError

    usage = "must be two frequencies (fmin, fmax) [Hz]"
    parts: list[object]
    try:
        parts = list(band)  # type: ignore[call-overload]
    except TypeError:
        parts = []
    if isinstance(band, (str, bytes)) or len(parts) != 2:
        raise ConfigError(name, "", f"{usage}, got {_shown(band)}")
    lo_raw, hi_raw = parts
    lo, hi = one_number(lo_raw, name, usage), one_number(hi_raw, name, usage)
    problem = band_problem(lo, hi)
    if problem:
        raise ConfigError(name, "", problem)
    if points_per_decade is not None:
        least, most = _points_per_decade_range()
        if (isinstance(points_per_decade, bool)
                or not isinstance(points_per_decade, numbers.Integral)
                or not least <= int(points_per_decade) <= most):
            raise ConfigError("points_per_decade", "", f"must be a whole number between "
                              f"{least} and {most}, got {_shown(points_per_decade)}")
    return lo, hi


def check_speed(speed: float, name: str = "speed", kmh: bool = False) -> float:
    """A run's forward speed inside :data:`tiltgain.params.SPEED_RANGE_KMH` (the rule of
    every command and workflow that runs at one speed, and of
    :func:`tiltgain.nonlinear.runs.run_manoeuvre`; the model functions take any speed > 0,
    :func:`one_speed`).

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
    from .errors import ConfigError
    from .params import SPEED_RANGE_KMH
    from .units import kmh_to_ms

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


def check_time_limit(time_limit: float | None, name: str = "time_limit") -> None:
    """The longest wall-clock time of one integration [s]: None (the model's own) or a number
    of seconds > 0 (``TILTGAIN_TIME_LIMIT`` on the command line).

    Raises
    ------
    ConfigError
        Naming ``name``.
    """
    from .errors import ConfigError

    if time_limit is None:
        return
    value = one_number(time_limit, name, "must be a number of seconds > 0")
    if not (math.isfinite(value) and value > 0):
        raise ConfigError(name, "", f"must be a number of seconds > 0, got {value:.6g}")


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
    from .errors import ConfigError
    from .params import DURATION_RANGE, FREQUENCY_RANGE

    for name, value, bound, unit in ((names[0], f0, FREQUENCY_RANGE, "Hz"),
                                     (names[1], f1, FREQUENCY_RANGE, "Hz"),
                                     (names[2], length, DURATION_RANGE, "s")):
        problem = bound.violation(one_number(value, name, f"must be {bound.text} {unit}"), unit)
        if problem:
            raise ConfigError(name, "", problem)
    chirp_amplitude(scale, 1.0, names[3], "")


CHIRP_SCALE = (0.01, 10.0)
"""Factors on the paper's chirp amplitudes (45° at the steering wheel, 10° of tilt demand) a
model comparison may run."""


def chirp_amplitude(amplitude: object, reference: float, name: str, unit: str = "rad",
                    ) -> float:
    """A chirp's amplitude: :data:`CHIRP_SCALE` times ``reference`` (the paper's amplitude;
    1 for the factor itself, ``--scale``).

    Raises
    ------
    ConfigError
        Naming ``name``.
    """
    from .errors import ConfigError

    lo, hi = (f * reference for f in CHIRP_SCALE)
    rule = f"must be in [{lo:.6g}, {hi:.6g}]" + (f" {unit}" if unit else "")
    value = one_number(amplitude, name, rule)
    if not (math.isfinite(value) and lo <= value <= hi):
        raise ConfigError(name, "", f"{rule}, got {value:.6g}")
    return value
