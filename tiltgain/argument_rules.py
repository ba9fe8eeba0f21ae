"""The rules of the arguments the entry points take besides the vehicle file, one each:
a steering gain Kδθ (:func:`steering_gain`, :func:`steering_gains`), one forward speed
(:func:`one_speed`, over :func:`tiltgain.params.forward_speed`, the rule of every speed) and a
frequency grid (:func:`frequencies`).

Each check takes the name its error gives: the command line passes its option (``--gain``),
a function the name of its parameter (``gains``, ``K_dtheta``)."""

from __future__ import annotations

import dataclasses
import numbers
from typing import TYPE_CHECKING

from .params import Bound, SweepSettings, between, forward_speed

if TYPE_CHECKING:
    import numpy as np
    import numpy.typing as npt

__all__ = ["STEERING_GAIN", "frequencies", "one_number", "one_speed", "steering_gain",
           "steering_gains"]


def _k_max_bound() -> Bound:
    bound: Bound = next(f for f in dataclasses.fields(SweepSettings) if f.name == "k_max"
                        ).metadata["bound"]
    return bound


STEERING_GAIN = between(_k_max_bound().low, _k_max_bound().high, zero=True)
"""Steering gains Kδθ a run may be given [rad/rad]: 0 (direct tilt control) or inside the
range ``sweep.k_max`` may take."""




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
