"""What the workflows check of their own arguments before anything is computed (the vehicle
file and the options that override it are checked where they are read): the steering gains a
run is asked for.

Each check takes the name its error gives: the command line passes the option (``--gain``),
the workflow its parameter (``gains``); the rule is one."""

from __future__ import annotations

from ..argument_rules import steering_gains

__all__ = ["MAX_GAINS", "check_gains"]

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
        Naming ``option``.
    """
    return steering_gains(gains, option, most=MAX_GAINS)
