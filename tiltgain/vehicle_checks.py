"""Cross-checks of a vehicle: the conditions on more than one of its parameters.

Each parameter has its own plausible range (:mod:`tiltgain.params`); a vehicle is more than a
set of values in range: its wheelbase is the sum of the two axle distances, the cabin is part
of the vehicle's mass, the valve cannot pass more than its supply pressure allows. These
checks are pure functions of parameter values [SI], array-native: given N values of each
parameter (a scalar is an array of one) they say, vehicle by vehicle, whether it is one. The
vehicle file reader applies them to the file's values (``validate`` refuses a file that fails
one, exit 2), and the workflows that sample vehicles (``study``, ``sweep --robust``,
``sensitivity``) apply them to every sampled vehicle: a sample that fails is not a vehicle,
so it gets a status naming the check, never a gain.

Nothing here reads files.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .params import VehicleParams

__all__ = ["CrossCheck", "CROSS_CHECKS", "KEYS", "vehicle_values", "failed_check",
           "first_problem"]

Values = Mapping[str, Any]
"""Dotted key -> value [SI] (a float, or an array of one value per vehicle)."""


@dataclass(frozen=True)
class CrossCheck:
    """One condition a vehicle must meet.

    Attributes
    ----------
    name : str
        Short name, as a study table's ``vehicle_check`` column gives it, e.g. ``"L=a+b"``.
    key : str
        The dotted key a failure is reported on (the value a user would change).
    reads : tuple of str
        Every dotted key the check reads, ``key`` first: a vehicle file's error names where
        each was set when they come from different files (a variant and its base).
    fails : callable
        ``fails(values) -> ndarray of bool``: True where a vehicle fails the check.
    problem : callable
        ``problem(values) -> str``: what is wrong, for one vehicle (scalar values).
    """

    name: str
    key: str
    reads: tuple[str, ...]
    fails: Callable[[Values], np.ndarray]
    problem: Callable[[Values], str]


def _f(x: float) -> str:
    return f"{float(x):g}"


def _zero_load_gain(v: Values) -> Any:
    """C_e·√P_s [m^3/s], the valve's flow gain with no load (eq 41 with ΔP = P_s)."""
    return np.asarray(v["hydraulics.C_e"]) * np.sqrt(np.asarray(v["hydraulics.P_s"]))


def _a(v: Values, key: str) -> np.ndarray:
    return np.asarray(v[key], dtype=float)


CROSS_CHECKS: tuple[CrossCheck, ...] = (
    CrossCheck(
        "L=a+b", "lateral.L", ("lateral.L", "lateral.a", "lateral.b"),
        lambda v: np.abs(_a(v, "lateral.a") + _a(v, "lateral.b") - _a(v, "lateral.L"))
        > 1e-3 * _a(v, "lateral.L"),
        lambda v: (f"must equal a + b = {_f(v['lateral.a'] + v['lateral.b'])} m (within "
                   f"0.1%), got {_f(v['lateral.L'])} m")),
    CrossCheck(
        "a_c<L", "cabin.a_c", ("cabin.a_c", "lateral.L"),
        lambda v: _a(v, "cabin.a_c") >= _a(v, "lateral.L"),
        lambda v: (f"must be less than the wheelbase L = {_f(v['lateral.L'])} m, got "
                   f"{_f(v['cabin.a_c'])} m")),
    CrossCheck(
        "a_theta<L", "cabin.a_theta", ("cabin.a_theta", "lateral.L"),
        lambda v: _a(v, "cabin.a_theta") >= _a(v, "lateral.L"),
        lambda v: (f"must be less than the wheelbase L = {_f(v['lateral.L'])} m, got "
                   f"{_f(v['cabin.a_theta'])} m")),
    CrossCheck(
        "m_c<m", "cabin.m_c", ("cabin.m_c", "lateral.m"),
        lambda v: _a(v, "cabin.m_c") >= _a(v, "lateral.m"),
        lambda v: (f"must be less than the total mass m = {_f(v['lateral.m'])} kg, got "
                   f"{_f(v['cabin.m_c'])} kg")),
    CrossCheck(
        "K_q<=C_e*sqrt(P_s)", "hydraulics.K_q",
        ("hydraulics.K_q", "hydraulics.C_e", "hydraulics.P_s"),
        lambda v: _a(v, "hydraulics.K_q") > _zero_load_gain(v) * (1 + 1e-9),
        lambda v: (f"cannot exceed the zero-load flow gain C_e·√P_s = "
                   f"{float(_zero_load_gain(v)):.4g} m^3/s, got "
                   f"{float(v['hydraulics.K_q']):.4g} m^3/s")),
    CrossCheck(
        "m=m_c+m_r", "lateral.m", ("lateral.m", "cabin.m_c", "cabin.m_r"),
        lambda v: np.abs(_a(v, "cabin.m_c") + _a(v, "cabin.m_r") - _a(v, "lateral.m"))
        > 0.1 * _a(v, "lateral.m"),
        lambda v: (f"differs from m_c + m_r = {_f(v['cabin.m_c'] + v['cabin.m_r'])} kg by more "
                   "than 10%")),
)
"""The cross-checks, in the order they are reported (the first that fails is named)."""

KEYS = tuple(dict.fromkeys(key for check in CROSS_CHECKS for key in check.reads))
"""The parameters the cross-checks read (their ``reads``)."""


def vehicle_values(vehicle: VehicleParams, keys: tuple[str, ...] = KEYS) -> dict[str, float]:
    """The values [SI] of ``keys`` (dotted) of one vehicle."""
    out = {}
    for key in keys:
        section, name = key.split(".")
        out[key] = float(getattr(getattr(vehicle, section), name))
    return out


def failed_check(values: Values) -> np.ndarray:
    """Index into :data:`CROSS_CHECKS` of the first check each vehicle fails, -1 where it
    passes them all.

    Parameters
    ----------
    values : mapping
        Every key of :data:`KEYS` [SI]: floats, or arrays of one value per vehicle (they
        broadcast).

    Returns
    -------
    ndarray of int8
        Shape of the broadcast values (``()`` for floats).
    """
    shape = np.broadcast_shapes(*(np.shape(values[k]) for k in KEYS))
    first = np.full(shape, -1, dtype=np.int8)
    with np.errstate(invalid="ignore", over="ignore"):
        for i, check in enumerate(CROSS_CHECKS):
            bad = np.broadcast_to(np.asarray(check.fails(values), dtype=bool), shape)
            first = np.where((first < 0) & bad, np.int8(i), first)
    return first


def first_problem(values: Values) -> tuple[CrossCheck, str] | None:
    """(check, problem) of the first cross-check one vehicle (floats) fails, or None."""
    i = int(failed_check(values))
    if i < 0:
        return None
    check = CROSS_CHECKS[i]
    scalar = {k: float(v) for k, v in values.items() if math.isfinite(float(v))}
    return check, check.problem(scalar)
