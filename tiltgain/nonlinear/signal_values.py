"""The manoeuvre signals as functions of time over plain floats (the values of
:mod:`tiltgain.nonlinear.manoeuvre`'s signals).

Written once: a signal's ``at(t)`` calls its function here, the Python integrator's right-hand
side calls it thousands of times a run, and :mod:`tiltgain.nonlinear.kernels` compiles the same
functions with numba. Time ``t`` [s] counts from the start of the run; the value is in the
unit of the input (m/s² or rad). No I/O.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence
from typing import Any

__all__ = ["step_at", "piecewise_at", "sine_at", "chirp_phase", "chirp_at"]


def step_at(t: float, amplitude: float, start: float, rise: float) -> float:
    """A step (``rise = 0``) or ramp-step at time ``t`` [s] (:class:`StepSignal`)."""
    if rise == 0:
        return amplitude if t >= start else 0.0
    x = (t - start) / rise
    return amplitude * (0.0 if x < 0.0 else (1.0 if x > 1.0 else x))


def _bisect_right(times: Sequence[float], t: float) -> int:
    """``bisect.bisect_right(times, t)`` (numba: ``numpy.searchsorted(side="right")``)."""
    return bisect.bisect_right(times, t)


def piecewise_at(t: float, times: Sequence[float], values: Sequence[float]) -> float:
    """The piecewise-linear profile through ``(times, values)`` at time ``t`` [s]
    (:class:`PiecewiseSignal`: linear between points, as ``numpy.interp``)."""
    if t < times[0]:
        return 0.0
    j = _bisect_right(times, t) - 1
    if j >= len(times) - 1:
        return values[len(times) - 1]
    if t == times[j]:
        return values[j]
    slope = (values[j + 1] - values[j]) / (times[j + 1] - times[j])
    return slope * (t - times[j]) + values[j]


def sine_at(t: float, amplitude: float, frequency: float, start: float) -> float:
    """The sine of :class:`SineSignal` at time ``t`` [s]."""
    tau = t - start
    return amplitude * math.sin(2 * math.pi * frequency * tau) if tau >= 0 else 0.0


def _square(x: Any) -> Any:
    """``x**2``: for a float the C library's ``pow(x, 2)`` (not always ``x*x`` to the last
    bit), for an array numpy's square (numba: the C library's ``pow`` too)."""
    return x**2


def chirp_phase(tau: Any, f0: float, f1: float, length: float) -> Any:
    """Phase of the linear chirp in cycles, ``f0·τ + (f1 − f0)·τ²/(2·length)`` [1], at
    ``τ = t − start`` [s] (a float or an array)."""
    return f0 * tau + (f1 - f0) * _square(tau) / (2 * length)


def chirp_at(t: float, amplitude: float, f0: float, f1: float, start: float, length: float,
             ) -> float:
    """The chirp of :class:`ChirpSignal` at time ``t`` [s]."""
    tau = t - start
    if 0 <= tau <= length:
        return amplitude * math.sin(2 * math.pi * chirp_phase(tau, f0, f1, length))
    return 0.0
