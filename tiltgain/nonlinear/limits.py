"""Bounds on the work of one non-linear run, checked before it starts.

A run writes ``duration × nonlinear.sample_rate`` samples and takes at least
``duration / nonlinear.max_step`` integrator steps; a signal faster than the sample rate can
show is aliased. :func:`check_run` refuses a run that would exceed any of these limits, with a
one-line :class:`~tiltgain.errors.ConfigError` naming the keys to change, before any memory
is allocated or any step is taken. :data:`TIME_LIMIT_S` bounds the wall-clock time of one
integration (:func:`tiltgain.nonlinear.vehicle.simulate` enforces it).

All limits are choices of this tool (assumptions), far above what the bundled manoeuvres
need: step-ayd at 200 Hz writes 801 samples and takes about 250 steps (200 or more of at most
20 ms).
"""

from __future__ import annotations

from ..errors import ConfigError
from ..params import NonlinearOptions

__all__ = ["MAX_SAMPLES", "MAX_STEPS", "SAMPLES_PER_PERIOD", "TIME_LIMIT_S", "check_run"]

MAX_SAMPLES = 200_000
"""Most samples of one run's time series (600 s at 333 Hz; about 60 MB of arrays)."""
MAX_STEPS = 1_000_000
"""Most integrator steps one run may need at ``nonlinear.max_step``."""
SAMPLES_PER_PERIOD = 8
"""Fewest samples per period of the fastest input frequency."""
TIME_LIMIT_S = 300.0
"""Longest wall-clock time of one integration [s] before it is stopped (exit 3)."""


def _g(x: float) -> str:
    return f"{x:.6g}"


def check_run(opts: NonlinearOptions, duration: float, max_frequency: float = 0.0,
              source: str = "", key: str = "duration") -> None:
    """Refuse a run whose size the model cannot handle.

    Parameters
    ----------
    opts : NonlinearOptions
        ``sample_rate`` [Hz] and ``max_step`` [s] of the vehicle file.
    duration : float
        Length of the run [s].
    max_frequency : float
        Highest frequency of the input [Hz] (0 for steps and profiles).
    source, key : str
        Where the duration (or frequency) came from, for the message (a manoeuvre file and
        its key, or a command-line option).

    Raises
    ------
    ConfigError
        If the run would write more than :data:`MAX_SAMPLES` samples, take more than
        :data:`MAX_STEPS` steps, have fewer than two samples, or sample its fastest
        frequency fewer than :data:`SAMPLES_PER_PERIOD` times a period.
    """
    samples = duration * opts.sample_rate
    if not samples <= MAX_SAMPLES:
        raise ConfigError(source, key, f"{_g(duration)} s at nonlinear.sample_rate "
                                       f"{_g(opts.sample_rate)} Hz gives {_g(samples)} samples;"
                                       f" at most {MAX_SAMPLES} are allowed (shorten the run "
                                       "or lower the sample rate)")
    if not samples >= 1:
        raise ConfigError(source, key, f"{_g(duration)} s at nonlinear.sample_rate "
                                       f"{_g(opts.sample_rate)} Hz is less than one sample "
                                       "period; make the run longer")
    steps = duration / opts.max_step
    if not steps <= MAX_STEPS:
        raise ConfigError(source, key, f"{_g(duration)} s with nonlinear.max_step "
                                       f"{_g(opts.max_step)} s needs {_g(steps)} steps or more; "
                                       f"at most {MAX_STEPS} are allowed")
    if max_frequency > 0 and not max_frequency * SAMPLES_PER_PERIOD <= opts.sample_rate:
        raise ConfigError(source, key if key != "duration" else "signal",
                          f"a frequency of {_g(max_frequency)} Hz needs nonlinear.sample_rate "
                          f">= {_g(max_frequency * SAMPLES_PER_PERIOD)} Hz "
                          f"({SAMPLES_PER_PERIOD} samples a period), got "
                          f"{_g(opts.sample_rate)} Hz")
