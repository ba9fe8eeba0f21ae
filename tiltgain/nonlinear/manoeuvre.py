"""Manoeuvres: the demand signal of one run of the non-linear model.

A :class:`Manoeuvre` names the input it drives, ``a_yd`` (the lateral acceleration demand
[m/s^2]) or ``steering_wheel`` (the steering-wheel angle [rad]), the duration of the run [s]
and a signal: a step or ramp-step, a piecewise-linear profile, a sine or a linear chirp. The
forward speed is not part of a manoeuvre; it is held constant and given with the run.
Manoeuvre files are read by :mod:`tiltgain.io.manoeuvre_file`; this module does no I/O.

Time ``t`` [s] counts from the start of the run. Every signal is 0 before it starts and
right-continuous where it jumps (an ideal step has its amplitude at ``t = start``).

Each signal is defined once, by a function of time over plain floats in
:mod:`tiltgain.nonlinear.signal_values` (the integrator's right-hand side calls it thousands of
times a run, and they compile unchanged with numba, :mod:`tiltgain.nonlinear.compiled`); a
signal's ``at(t)`` calls its function and ``value(t)`` samples that at an array of times.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import cached_property
from typing import Any, ClassVar

import numpy as np

from .signal_values import chirp_at, chirp_phase, piecewise_at, sine_at, step_at

__all__ = ["INPUTS", "INPUT_DOCS", "Manoeuvre", "Signal", "StepSignal", "PiecewiseSignal",
           "SineSignal", "ChirpSignal"]

INPUTS = {"a_yd": "m/s^2", "steering_wheel": "rad"}
"""Input name -> the unit of its amplitudes (and of :meth:`Manoeuvre.value`)."""

INPUT_DOCS = {"a_yd": "lateral acceleration demand", "steering_wheel": "steering-wheel angle"}

# --------------------------------------------------------------------------------------------
# Signals: pure functions of time, in the unit of the input.


def _sampled(at: Callable[[float], float], t: Any) -> np.ndarray:
    """``at`` at every element of ``t`` [s], in the shape of ``t`` (0-d for a scalar)."""
    t = np.asarray(t, dtype=float)
    return np.fromiter((at(x) for x in t.ravel().tolist()), dtype=float,
                       count=t.size).reshape(t.shape)


@dataclass(frozen=True)
class StepSignal:
    """An ideal step (``rise = 0``) or a ramp-step of the demand.

    Attributes
    ----------
    amplitude : float
        Value after the step [m/s² or rad, the unit of the input].
    start : float
        Time the step, or its ramp, starts [s].
    rise : float
        Duration of the linear ramp from 0 to the amplitude [s]; 0 is an ideal step.
    """

    amplitude: float
    start: float
    rise: float
    type: ClassVar[str] = "step"

    def at(self, t: float) -> float:
        """The demand at time ``t`` [s] (:func:`step_at`)."""
        return step_at(t, self.amplitude, self.start, self.rise)

    def value(self, t: np.ndarray) -> np.ndarray:
        """The demand at times ``t`` [s]."""
        return _sampled(self.at, t)

    def breakpoints(self) -> tuple[float, ...]:
        """Times where the value or its slope jumps [s]."""
        return (self.start, self.start + self.rise)

    def settled_from(self) -> float | None:
        """Time from which the value stays constant [s]."""
        return self.start + self.rise

    def final(self) -> float | None:
        """The constant value after :meth:`settled_from`."""
        return self.amplitude

    def scaled(self, factor: float) -> StepSignal:
        """The same step with its amplitude multiplied by ``factor``."""
        return replace(self, amplitude=self.amplitude * factor)

    def to_dict(self) -> dict[str, Any]:
        """Plain data: the type and the keys of the file [SI]."""
        return {"type": self.type, "amplitude": self.amplitude, "start_s": self.start,
                "rise_s": self.rise}


@dataclass(frozen=True)
class PiecewiseSignal:
    """A piecewise-linear profile through given points.

    0 before the first point (whose value is then 0, unless its time is 0), linear between
    points, the last value held after the last point.

    Attributes
    ----------
    points : tuple of (float, float)
        ``(time [s], value [m/s² or rad])`` pairs, times strictly increasing, first time >= 0.
    """

    points: tuple[tuple[float, float], ...]
    type: ClassVar[str] = "piecewise"

    @property
    def times(self) -> np.ndarray:
        """Times of the points [s]."""
        return np.array([p[0] for p in self.points])

    @property
    def values(self) -> np.ndarray:
        """Values of the points [m/s² or rad]."""
        return np.array([p[1] for p in self.points])

    @cached_property
    def _knots(self) -> tuple[list[float], list[float]]:
        return [float(p[0]) for p in self.points], [float(p[1]) for p in self.points]

    def at(self, t: float) -> float:
        """The demand at time ``t`` [s] (:func:`piecewise_at`)."""
        times, values = self._knots
        return piecewise_at(t, times, values)

    def value(self, t: np.ndarray) -> np.ndarray:
        """The demand at times ``t`` [s]."""
        return _sampled(self.at, t)

    def breakpoints(self) -> tuple[float, ...]:
        """Times where the value or its slope jumps [s]: every point."""
        return tuple(p[0] for p in self.points)

    def settled_from(self) -> float | None:
        """Time from which the value stays constant [s]: the first point of the last level."""
        k = len(self.points) - 1
        while k > 0 and self.points[k - 1][1] == self.points[k][1]:
            k -= 1
        return self.points[k][0]

    def final(self) -> float | None:
        """The constant value after :meth:`settled_from`: the last point's."""
        return self.points[-1][1]

    def scaled(self, factor: float) -> PiecewiseSignal:
        """The same profile with every value multiplied by ``factor``."""
        return replace(self, points=tuple((t, v * factor) for t, v in self.points))

    def to_dict(self) -> dict[str, Any]:
        """Plain data: the type and the points as ``[time [s], value]`` lists [SI]."""
        return {"type": self.type, "points": [[t, v] for t, v in self.points]}


@dataclass(frozen=True)
class SineSignal:
    """A sine that starts at ``start``: ``amplitude·sin(2π·frequency·(t − start))``.

    Attributes
    ----------
    amplitude : float
        Peak value [m/s² or rad].
    frequency : float
        Frequency [Hz].
    start : float
        Time the sine starts [s]; the value is 0 before.
    """

    amplitude: float
    frequency: float
    start: float
    type: ClassVar[str] = "sine"

    def at(self, t: float) -> float:
        """The demand at time ``t`` [s] (:func:`sine_at`)."""
        return sine_at(t, self.amplitude, self.frequency, self.start)

    def value(self, t: np.ndarray) -> np.ndarray:
        """The demand at times ``t`` [s]."""
        return _sampled(self.at, t)

    def breakpoints(self) -> tuple[float, ...]:
        """Times where the value or its slope jumps [s]: the start."""
        return (self.start,)

    def settled_from(self) -> float | None:
        """None: a sine never settles."""
        return None

    def final(self) -> float | None:
        """None: a sine has no final value."""
        return None

    def scaled(self, factor: float) -> SineSignal:
        """The same sine with its amplitude multiplied by ``factor``."""
        return replace(self, amplitude=self.amplitude * factor)

    def to_dict(self) -> dict[str, Any]:
        """Plain data: the type and the keys of the file [SI]."""
        return {"type": self.type, "amplitude": self.amplitude, "frequency_hz": self.frequency,
                "start_s": self.start}


@dataclass(frozen=True)
class ChirpSignal:
    """A linear chirp from ``f0`` to ``f1`` over ``length`` seconds from ``start``.

    ``amplitude·sin(2π·(f0·τ + (f1 − f0)·τ²/(2·length)))`` for ``0 <= τ = t − start <=
    length``, 0 before and after; the instantaneous frequency is ``f0 + (f1 − f0)·τ/length``.

    Attributes
    ----------
    amplitude : float
        Peak value [m/s² or rad].
    f0, f1 : float
        Frequency at the start and at the end of the sweep [Hz]; ``f1 < f0`` sweeps down.
    start : float
        Time the chirp starts [s].
    length : float
        Duration of the sweep [s].
    """

    amplitude: float
    f0: float
    f1: float
    start: float
    length: float
    type: ClassVar[str] = "chirp"

    def phase(self, t: Any) -> Any:
        """Phase of the sweep in cycles, ``f0·τ + (f1 − f0)·τ²/(2·length)`` [1] (any τ; a float
        or an array)."""
        return chirp_phase(t - self.start, self.f0, self.f1, self.length)

    def frequency_at(self, t: np.ndarray) -> np.ndarray:
        """Instantaneous frequency ``f0 + (f1 − f0)·τ/length`` [Hz]; NaN outside the sweep."""
        tau = np.asarray(t, dtype=float) - self.start
        f = self.f0 + (self.f1 - self.f0) * tau / self.length
        return np.where((tau >= 0) & (tau <= self.length), f, np.nan)

    def at(self, t: float) -> float:
        """The demand at time ``t`` [s] (:func:`chirp_at`)."""
        return chirp_at(t, self.amplitude, self.f0, self.f1, self.start, self.length)

    def value(self, t: np.ndarray) -> np.ndarray:
        """The demand at times ``t`` [s]."""
        return _sampled(self.at, t)

    def breakpoints(self) -> tuple[float, ...]:
        """Times where the value or its slope jumps [s]: start and end of the sweep."""
        return (self.start, self.start + self.length)

    def settled_from(self) -> float | None:
        """None: a chirp is an oscillation test and has no settled value."""
        return None

    def final(self) -> float | None:
        """None: a chirp has no final value (it ends on 0, but does not settle to it)."""
        return None

    def scaled(self, factor: float) -> ChirpSignal:
        """The same chirp with its amplitude multiplied by ``factor``."""
        return replace(self, amplitude=self.amplitude * factor)

    def to_dict(self) -> dict[str, Any]:
        """Plain data: the type and the keys of the file [SI]."""
        return {"type": self.type, "amplitude": self.amplitude, "f0_hz": self.f0,
                "f1_hz": self.f1, "start_s": self.start, "length_s": self.length}


Signal = StepSignal | PiecewiseSignal | SineSignal | ChirpSignal


# --------------------------------------------------------------------------------------------
# The manoeuvre.


@dataclass(frozen=True)
class Manoeuvre:
    """A validated manoeuvre: what the non-linear model is driven with.

    Attributes
    ----------
    name : str
        The manoeuvre's name from the file (with ``" (x<factor>)"`` once :meth:`scaled`).
    description : str
        What it is and where it comes from (may be empty).
    input : str
        ``"a_yd"`` (lateral acceleration demand [m/s²]) or ``"steering_wheel"``
        (steering-wheel angle [rad]).
    duration : float
        Length of the run [s].
    signal : StepSignal, PiecewiseSignal, SineSignal or ChirpSignal
        The demand as a function of time, in the unit of the input.
    source : str
        Path of the file as given (or the name passed to :func:`parse_manoeuvre`).
    """

    name: str
    description: str
    input: str
    duration: float
    signal: Signal
    source: str

    @property
    def unit(self) -> str:
        """Unit of the demand: ``"m/s^2"`` for ``a_yd``, ``"rad"`` for ``steering_wheel``."""
        return INPUTS[self.input]

    def value(self, t: Any) -> np.ndarray:
        """The demand at times ``t`` [s], in SI (m/s² or rad).

        Parameters
        ----------
        t : float or array_like
            Times from the start of the run [s].

        Returns
        -------
        ndarray
            Same shape as ``t`` (0-d for a scalar), dtype float.
        """
        return self.signal.value(np.asarray(t, dtype=float))

    def value_at(self, t: float) -> float:
        """The demand at one time ``t`` [s], as a float (for an ODE right-hand side)."""
        return self.signal.at(t)

    def breakpoints(self) -> tuple[float, ...]:
        """Times in (0, duration) where the demand or its slope jumps [s], sorted.

        An ODE integrator should stop and restart there: step start and end of its rise,
        every piecewise point, the start of a sine or chirp and the end of a chirp.
        """
        return tuple(sorted({float(b) for b in self.signal.breakpoints()
                             if 0 < b < self.duration}))

    def start(self) -> float:
        """Time the demand leaves 0 [s]: it is 0 at every earlier time (the step's start, the
        first point of a profile, the start of a sine or chirp), clipped to the run."""
        return float(min(max(min(self.signal.breakpoints()), 0.0), self.duration))

    def max_frequency(self) -> float:
        """Highest frequency of the demand [Hz]: a sine's, a chirp's larger end, else 0."""
        sig = self.signal
        if isinstance(sig, SineSignal):
            return float(sig.frequency)
        if isinstance(sig, ChirpSignal):
            return float(max(sig.f0, sig.f1))
        return 0.0

    def settled_from(self) -> float | None:
        """Time from which the demand is constant at :meth:`final_value` [s], or None.

        The end of a step's rise, or the first point of a piecewise profile's last level;
        None for sines and chirps and when that time is not before the end of the run.
        """
        t = self.signal.settled_from()
        if t is None or not t < self.duration:
            return None
        return float(t)

    def final_value(self) -> float | None:
        """The demand's constant value at the end of the run [m/s² or rad], or None.

        None when the run does not end on a constant demand (sines, chirps, a ramp or
        profile still moving at ``duration``).
        """
        if self.settled_from() is None:
            return None
        return float(self.signal.final())  # type: ignore[arg-type]  # settled: has a final

    def scaled(self, factor: float) -> Manoeuvre:
        """The same manoeuvre with its amplitudes (piecewise values) multiplied by ``factor``.

        Parameters
        ----------
        factor : float
            Finite and non-zero; negative flips the direction of the turn.

        Raises
        ------
        ValueError
            If ``factor`` is zero or not finite (a command-line option should check its value
            and raise :class:`~tiltgain.errors.ConfigError` first).
        """
        factor = float(factor)
        if not math.isfinite(factor) or factor == 0:
            raise ValueError(f"scale factor must be finite and non-zero, got {factor}")
        return replace(self, name=f"{self.name} (x{factor:g})",
                       signal=self.signal.scaled(factor))

    def to_dict(self) -> dict[str, Any]:
        """Plain, JSON-ready data: name, description, input, unit, duration [s], signal."""
        return {"name": self.name, "description": self.description, "input": self.input,
                "unit": self.unit, "duration_s": self.duration, "signal": self.signal.to_dict()}
