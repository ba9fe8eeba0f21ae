"""Read and validate a manoeuvre file (YAML) into a :class:`~.nonlinear.manoeuvre.Manoeuvre`.

The file follows the rules of the vehicle file (:mod:`tiltgain.io.inputs.vehicle_file`): every
key of the signal type is required and no other key is allowed, every value carries its unit spelled
exactly as declared (nothing is converted), values are finite, duplicate keys are refused, and
every problem raises a one-line :class:`~tiltgain.errors.ConfigError` naming the file (and
line), the dotted key and what is wrong. ``docs/manoeuvres.md`` describes the format and the
manoeuvres bundled in ``configs/manoeuvres/``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ...errors import ConfigError
from ...nonlinear.manoeuvre import (
    INPUT_DOCS,
    INPUTS,
    ChirpSignal,
    Manoeuvre,
    PiecewiseSignal,
    Signal,
    SineSignal,
    StepSignal,
)
from ...params import DURATION_RANGE, FREQUENCY_RANGE, Bound, between
from .free_text import MAX_DESCRIPTION_LENGTH, MAX_NAME_LENGTH, printable_text
from .quantities import format_value, parse_bounded, parse_quantity
from .yaml_reader import read_yaml, shorten, where_in

__all__ = ["SIGNAL_TYPES", "DURATION_RANGE", "TIME_RANGE", "FREQUENCY_RANGE", "AMPLITUDE_RANGES",
           "MAX_POINTS", "load_manoeuvre", "parse_manoeuvre", "check_scaled"]

_TOP_KEYS = ("name", "description", "input", "duration", "signal")
_TOP_DOCS = {
    "name": "a non-empty text naming the manoeuvre",
    "description": "a text saying what the manoeuvre is and where it comes from",
    "input": f"one of {', '.join(INPUTS)}",
    "duration": "length of the run [s]",
    "signal": "a mapping with the signal's type and its keys",
}

AMPLITUDE = "amplitude"
"""Placeholder unit of a signal key: the unit of the manoeuvre's input."""

# Plausible ranges (assumptions of this tool, listed in docs/manoeuvres.md): wide enough for
# any manoeuvre of a narrow vehicle, narrow enough that the runs stay bounded and finite
# (DURATION_RANGE and FREQUENCY_RANGE are tiltgain.params', shared with compare_models).
TIME_RANGE = between(0.001, 600, zero=True)
"""Start times, rise times and profile times [s]: 0, or at least 1 ms (a time closer to 0 is
no different for the vehicle, and subnormal ones stall the integrator)."""
MIN_SPACING = 0.001
"""Least time between two points of a profile [s]."""
AMPLITUDE_RANGES = {"a_yd": between(-50, 50), "steering_wheel": between(-20, 20)}
"""Demand values by input: ±50 m/s² (5 g), ±20 rad (about three turns of the wheel)."""
MAX_POINTS = 10_000
"""Most points of a piecewise profile."""

# type -> ((key, unit, check, meaning), ...); points are checked by _parse_points.
_SIGNAL_KEYS: dict[str, tuple[tuple[str, str, Bound | None, str], ...]] = {
    "step": (
        ("amplitude", AMPLITUDE, None, "value of the demand after the step"),
        ("start", "s", TIME_RANGE, "time the step (or its ramp) starts"),
        ("rise", "s", TIME_RANGE, "time to ramp from 0 to the amplitude, 0 for an ideal step"),
    ),
    "piecewise": (
        ("points", "", None, "list of at least two [time, value] pairs, e.g. [0.5 s, 3 m/s^2]"),
    ),
    "sine": (
        ("amplitude", AMPLITUDE, None, "peak value of the sine"),
        ("frequency", "Hz", FREQUENCY_RANGE, "frequency of the sine"),
        ("start", "s", TIME_RANGE, "time the sine starts"),
    ),
    "chirp": (
        ("amplitude", AMPLITUDE, None, "peak value of the chirp"),
        ("f0", "Hz", FREQUENCY_RANGE, "frequency at the start of the chirp"),
        ("f1", "Hz", FREQUENCY_RANGE, "frequency at the end of the chirp"),
        ("start", "s", TIME_RANGE, "time the chirp starts"),
        ("length", "s", DURATION_RANGE, "time the chirp takes to sweep from f0 to f1"),
    ),
}
SIGNAL_TYPES = tuple(_SIGNAL_KEYS)




def _quantity(source: str, body: Any, key: str, dotted: str, unit: str, bound: Bound) -> float:
    """Parse ``body[key]`` as a number with exactly ``unit``, checked against ``bound``."""
    x, problem = parse_bounded(body[key], unit, bound)
    if problem or x is None:
        raise ConfigError(where_in(source, body, key), dotted, problem or "bad value")
    return x


def _text(source: str, data: Any, key: str, non_empty: bool, limit: int) -> str:
    raw = data[key]
    if not isinstance(raw, str) or (non_empty and not raw.strip()):
        wanted = "a non-empty text" if non_empty else "a text"
        raise ConfigError(where_in(source, data, key), key, f"must be {wanted}, got {shorten(raw)}")
    return printable_text(raw, where_in(source, data, key), key, limit,
                          line_breaks=key == "description")


def _before_end(source: str, body: Any, key: str, x: float, duration: float) -> None:
    """Refuse a signal that starts at or after the end of the run."""
    if not x < duration:
        raise ConfigError(where_in(source, body, key), f"signal.{key}",
                          f"must be before the end of the run (duration "
                          f"{format_value(duration)} s), got {format_value(x)} s")


def _parse_points(source: str, body: Any, input_name: str, duration: float,
                  ) -> tuple[tuple[float, float], ...]:
    """Validate ``signal.points``: ``[[time, value], ...]``."""
    raw = body["points"]
    unit = INPUTS[input_name]
    where = where_in(source, body, "points")
    example = f"e.g. [[0 s, 0 {unit}], [1 s, 3 {unit}]]"
    if isinstance(raw, list) and len(raw) > MAX_POINTS:
        raise ConfigError(where, "signal.points", f"has {len(raw)} points; at most "
                                                  f"{MAX_POINTS} are allowed")
    if not isinstance(raw, list) or len(raw) < 2:
        raise ConfigError(where, "signal.points",
                          f"expected a list of at least two [time, value] pairs ({example}), "
                          f"got {shorten(raw)}")
    points: list[tuple[float, float]] = []
    for i, item in enumerate(raw):
        dotted = f"signal.points[{i}]"
        if not isinstance(item, list) or len(item) != 2:
            raise ConfigError(where, dotted, f"expected a [time, value] pair like "
                                             f"[0.5 s, 3 {unit}], got {shorten(item)}")
        time, problem = parse_quantity(item[0], "s")
        if problem or time is None:
            raise ConfigError(where, dotted, f"time {problem}")
        problem = TIME_RANGE.violation(time, "s")
        if problem:
            raise ConfigError(where, dotted, f"time {problem}")
        value, problem = parse_quantity(item[1], unit)
        if problem is None and value is not None:
            problem = AMPLITUDE_RANGES[input_name].violation(value, unit)
        if problem or value is None:
            raise ConfigError(where, dotted, f"value {problem}")
        assert time is not None and value is not None  # a value or a problem
        if i == 0 and not time >= 0:
            raise ConfigError(where, dotted, f"time must be >= 0, got {format_value(time)} s")
        if i == 0 and not time < duration:
            raise ConfigError(where, dotted, f"time must be before the end of the run "
                                             f"(duration {format_value(duration)} s), "
                                             f"got {format_value(time)} s")
        if i == 0 and time > 0 and value != 0:
            raise ConfigError(where, dotted, f"a profile that starts after 0 s must start at 0 "
                                             f"(the demand is 0 before its first point), got "
                                             f"{format_value(value)} {unit} at "
                                             f"{format_value(time)} s; add a "
                                             f"point [0 s, ...] or make this value 0")
        # 1 ms as written: 0.009 - 0.008 is 1 ms, though 0.008 + 0.001 > 0.009 in floats
        if points and not time - points[-1][0] >= MIN_SPACING * (1 - 1e-9):
            raise ConfigError(where, dotted, f"time must be at least "
                                             f"{format_value(MIN_SPACING)} s after the previous "
                                             f"point's ({format_value(points[-1][0])} s), "
                                             f"got {format_value(time)} s "
                                             "(times must increase by at least 1 ms)")
        points.append((time, value))
    return tuple(points)


def _parse_signal(source: str, data: Any, input_name: str, duration: float) -> Signal:
    body = data["signal"]
    swhere = where_in(source, data, "signal")
    if not isinstance(body, dict):
        types = ", ".join(SIGNAL_TYPES)
        raise ConfigError(swhere, "signal", f"must be a mapping with a type ({types}) and its "
                                            f"keys, got {shorten(body)}")
    if "type" not in body:
        raise ConfigError(swhere, "signal.type", f"missing (one of {', '.join(SIGNAL_TYPES)})")
    kind = body["type"]
    if not isinstance(kind, str) or kind not in _SIGNAL_KEYS:
        raise ConfigError(where_in(source, body, "type"), "signal.type",
                          f"must be one of {', '.join(SIGNAL_TYPES)}; got {shorten(kind)}")
    spec = _SIGNAL_KEYS[kind]
    names = ["type", *(k for k, *_ in spec)]
    for key in body:
        if key not in names:
            raise ConfigError(where_in(source, body, key), f"signal.{key}",
                              f"unknown key (keys of a {kind} signal: {', '.join(names)})")
    amplitude_unit = INPUTS[input_name]
    for key, unit, _check, doc in spec:
        if key not in body:
            unit = amplitude_unit if unit == AMPLITUDE else unit
            shown = f" [{unit}]" if unit else ""
            raise ConfigError(swhere, f"signal.{key}", f"missing ({doc}{shown})")

    if kind == "piecewise":
        return PiecewiseSignal(_parse_points(source, body, input_name, duration))
    values = {}
    for key, unit, bound, _doc in spec:
        if unit == AMPLITUDE:
            unit, bound = amplitude_unit, AMPLITUDE_RANGES[input_name]
        assert bound is not None
        values[key] = _quantity(source, body, key, f"signal.{key}", unit, bound)
    _before_end(source, body, "start", values["start"], duration)
    if kind == "step":
        return StepSignal(**values)
    if kind == "sine":
        return SineSignal(**values)
    return ChirpSignal(**values)


def parse_manoeuvre(data: Any, source: str) -> Manoeuvre:
    """Validate plain data (as read from a manoeuvre file) and build a :class:`Manoeuvre`.

    Parameters
    ----------
    data : mapping
        The file's content (mappings from :func:`~tiltgain.io.inputs.yaml_reader.read_yaml`
        carry the line of each key, which then appears in error messages).
    source : str
        Name of the file, used in error messages.

    Raises
    ------
    ConfigError
        On the first problem found, naming file (and line), dotted key and problem.
    """
    if not isinstance(data, dict):
        raise ConfigError(source, "", f"must be a mapping with the keys {', '.join(_TOP_KEYS)}, "
                                      f"got {type(data).__name__}")
    for key in data:
        if key not in _TOP_KEYS:
            raise ConfigError(where_in(source, data, key), str(key),
                              f"unknown key (expected: {', '.join(_TOP_KEYS)})")
    for key in _TOP_KEYS:
        if key not in data:
            raise ConfigError(source, key, f"missing ({_TOP_DOCS[key]})")
    name = _text(source, data, "name", non_empty=True, limit=MAX_NAME_LENGTH)
    description = _text(source, data, "description", non_empty=False,
                        limit=MAX_DESCRIPTION_LENGTH)
    input_name = data["input"]
    if not isinstance(input_name, str) or input_name not in INPUTS:
        options = "; ".join(f"{k} ({INPUT_DOCS[k]} [{u}])" for k, u in INPUTS.items())
        raise ConfigError(where_in(source, data, "input"), "input",
                          f"must be one of {options}; got {shorten(input_name)}")
    duration = _quantity(source, data, "duration", "duration", "s", DURATION_RANGE)
    signal = _parse_signal(source, data, input_name, duration)
    return Manoeuvre(name=name, description=description, input=input_name, duration=duration,
                     signal=signal, source=source)


def load_manoeuvre(path: str | Path) -> Manoeuvre:
    """Read and validate a manoeuvre file.

    Parameters
    ----------
    path : str or Path
        The YAML manoeuvre file, e.g. ``configs/manoeuvres/step-ayd.yaml``.

    Returns
    -------
    Manoeuvre

    Raises
    ------
    ConfigError
        Naming the file, line, dotted key and problem.
    """
    return parse_manoeuvre(read_yaml(path), str(path))


def check_scaled(manoeuvre: Manoeuvre, factor: float, origin: str = "--scale") -> None:
    """Refuse a scale factor that takes the manoeuvre's demand out of its plausible range.

    Raises
    ------
    ConfigError
        Naming ``origin``, the scaled peak and the range of the input.
    """
    sig = manoeuvre.signal
    if isinstance(sig, PiecewiseSignal):
        peak = max(abs(v) for _, v in sig.points)
    else:
        peak = abs(sig.amplitude)
    bound = AMPLITUDE_RANGES[manoeuvre.input]
    scaled = peak * abs(factor)
    if not bound.contains(scaled):
        raise ConfigError(origin, "", f"takes the peak demand of {manoeuvre.source} to "
                                      f"{scaled:.6g} {manoeuvre.unit}, outside {bound.text} "
                                      f"{manoeuvre.unit}")
