"""N vehicles as arrays of parameters: the input of the array-native linear model.

A :class:`ParamSet` is a base vehicle (:class:`~tiltgain.params.VehicleParams`) whose numeric
parameters may be replaced by arrays of one value per vehicle. Its sections read like the
vehicle's: ``p.lateral.m`` is an array of shape (N, 1) [kg] where ``v.lateral.m`` is a float,
so that every block of :mod:`tiltgain.linear` is one function that takes either a vehicle (and
gives floats) or a ParamSet (and gives arrays over vehicles, broadcast against speeds along
the second axis). A single vehicle is ``ParamSet.single(v)``, an array of one.

Choices (``hydraulics.actuator``, ``controller.steer_demand``) are not arrays: all vehicles of a
ParamSet share the base's. Nothing here reads files. All quantities SI.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, TypeVar

import numpy as np
import numpy.typing as npt

from ..params import SECTIONS, VehicleParams

_T = TypeVar("_T")

__all__ = ["FloatArray", "ParamSet", "SectionValues", "numeric_keys"]

FloatArray = npt.NDArray[np.float64]
"""A float64 array (of any shape)."""


def numeric_keys() -> tuple[str, ...]:
    """Dotted keys of every numeric parameter of the vehicle (not the sweep settings)."""
    keys = []
    for section, cls in SECTIONS.items():
        if section == "sweep":
            continue
        for f in dataclasses.fields(cls):
            if f.metadata.get("kind") in ("quantity", "number"):
                keys.append(f"{section}.{f.name}")
    return tuple(keys)


_NUMERIC = frozenset(numeric_keys())


def _lookup(v: VehicleParams, key: str) -> Any:
    section, name = key.split(".")
    return getattr(getattr(v, section), name)


class SectionValues:
    """One section of a :class:`ParamSet`: each numeric parameter as an array of shape (N, 1).

    ``p.lateral.m`` [kg] is the vehicles' masses as a column, ready to broadcast against
    speeds along the second axis. A name that is not a numeric parameter of the section
    raises AttributeError.
    """

    def __init__(self, params: ParamSet, section: str):
        self._params = params
        self._section = section

    @property
    def params(self) -> ParamSet:
        """The ParamSet this section belongs to."""
        return self._params

    def __getattr__(self, name: str) -> FloatArray:
        key = f"{self._section}.{name}"
        if key not in _NUMERIC:
            raise AttributeError(f"{key!r} is not a numeric vehicle parameter")
        col = self._params.column(key)
        self.__dict__[name] = col  # found without __getattr__ from now on
        return col


@dataclass(frozen=True)
class ParamSet:
    """N vehicles that share a base file and differ in some numeric parameters.

    Attributes
    ----------
    base : VehicleParams
        The values (and the choices: actuator model, steer demand law) of every parameter
        not in ``values``.
    values : dict
        Dotted key -> array of shape (N,) [SI], for the parameters that vary.
    size : int
        N.
    """

    base: VehicleParams
    values: Mapping[str, FloatArray]
    size: int
    _columns: dict[str, FloatArray] = field(default_factory=dict, init=False, repr=False,
                                            compare=False)
    _derived: dict[str, Any] = field(default_factory=dict, init=False, repr=False,
                                     compare=False)

    @classmethod
    def single(cls, vehicle: VehicleParams) -> ParamSet:
        """One vehicle."""
        return cls(vehicle, {}, 1)

    @classmethod
    def from_values(cls, base: VehicleParams, values: Mapping[str, Any]) -> ParamSet:
        """``base`` with the given dotted keys replaced by arrays of equal length."""
        arrays = {k: np.asarray(v, dtype=float).reshape(-1) for k, v in values.items()}
        for k in arrays:
            if k not in _NUMERIC:
                raise ValueError(f"{k!r} is not a numeric vehicle parameter")
        sizes = {a.size for a in arrays.values()}
        if len(sizes) > 1:
            raise ValueError(f"parameter arrays differ in length: {sorted(sizes)}")
        return cls(base, arrays, sizes.pop() if sizes else 1)

    def get(self, key: str) -> FloatArray:
        """The values of one dotted key for all N vehicles, shape (N,)."""
        if key in self.values:
            return self.values[key]
        return np.full(self.size, float(_lookup(self.base, key)))

    def column(self, key: str) -> FloatArray:
        """:meth:`get` as a read-only column of shape (N, 1), made once per key."""
        col = self._columns.get(key)
        if col is None:
            if key in self.values:
                col = self.values[key][:, None]
            else:
                col = np.full((self.size, 1), float(_lookup(self.base, key)))
            col.flags.writeable = False
            self._columns[key] = col
        return col

    def derived(self, key: str, make: Callable[[], _T]) -> _T:
        """``make()``, computed once per ParamSet and ``key``: for what depends on the
        parameters only (e.g. the blocks of section 3 that do not depend on speed)."""
        if key not in self._derived:
            self._derived[key] = make()
        out: _T = self._derived[key]
        return out

    def vehicle(self, i: int) -> VehicleParams:
        """Vehicle ``i`` as a :class:`VehicleParams`."""
        v = self.base
        by_section: dict[str, dict[str, float]] = {}
        for key, col in self.values.items():
            section, name = key.split(".")
            by_section.setdefault(section, {})[name] = float(col[i])
        for section, changes in by_section.items():
            v = dataclasses.replace(v, **{section: dataclasses.replace(getattr(v, section),
                                                                        **changes)})
        return v

    def take(self, index: npt.ArrayLike) -> ParamSet:
        """The vehicles at ``index`` (an integer array)."""
        index = np.asarray(index, dtype=int)
        return ParamSet(self.base, {k: v[index] for k, v in self.values.items()}, index.size)

    # The sections, read like a VehicleParams' (arrays of shape (N, 1)).
    @cached_property
    def lateral(self) -> SectionValues:
        """Lateral parameters (section 3.1) [SI], each of shape (N, 1)."""
        return SectionValues(self, "lateral")

    @cached_property
    def cabin(self) -> SectionValues:
        """Cabin and tilt-axis parameters (section 3.2) [SI], each of shape (N, 1)."""
        return SectionValues(self, "cabin")

    @cached_property
    def suspension(self) -> SectionValues:
        """Rear suspension parameters (section 3.3) [SI], each of shape (N, 1)."""
        return SectionValues(self, "suspension")

    @cached_property
    def hydraulics(self) -> SectionValues:
        """Valve and actuator parameters (section 3.4) [SI], each of shape (N, 1)."""
        return SectionValues(self, "hydraulics")

    @cached_property
    def controller(self) -> SectionValues:
        """Controller parameters (eqs 5-6) [SI], each of shape (N, 1)."""
        return SectionValues(self, "controller")

    @cached_property
    def model(self) -> SectionValues:
        """Numeric model options (g) [SI], each of shape (N, 1)."""
        return SectionValues(self, "model")
