"""Comparison of parameter variants of a vehicle: what differs, and what it does to the schedule.

:func:`parameter_changes` lists the resolved values that differ between a base vehicle file and
its variants (only those, with the change in percent). :func:`compare_schedules` sets the
sweeps of the files side by side at every speed: the steering gain Kδθ and its status, the peak
load transfer |ΔFz/ayd| and the rise of |ay/ayd| at the scheduled gain, each with its
difference from the base, and which file is the worst.

The worst file at a speed is the one whose row is infeasible (does not meet the criterion), then
the one with the largest peak |ΔFz/ayd| at the scheduled gain (the load transfer across the
rear axle is what lifts a wheel), then the largest ay rise. Pure: no I/O.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from ..config import Config
from .sweep import Schedule, ScheduleRow

__all__ = ["ParameterChange", "FileAtSpeed", "SpeedComparison", "VariantComparison",
           "parameter_changes", "compare_schedules", "percent_change"]


def percent_change(base: Any, value: Any) -> float | None:
    """``100·(value − base)/base`` [%] for numbers; None when not numbers or base is 0."""
    numbers = (int, float)
    if isinstance(base, bool) or isinstance(value, bool):
        return None
    if not (isinstance(base, numbers) and isinstance(value, numbers)) or base == 0:
        return None
    change = 100.0 * (float(value) - float(base)) / abs(float(base))
    return change if math.isfinite(change) else None


@dataclass(frozen=True)
class ParameterChange:
    """One resolved value that differs between the base and at least one variant.

    Attributes
    ----------
    key : str
        Dotted key, e.g. ``"cabin.m_c"``.
    unit : str
        Its unit (SI; km/h for speeds; ``""`` for choices and plain numbers).
    base : Any
        The base's value [unit].
    values : tuple
        Each variant's value [unit], in the order the variants were given.
    """

    key: str
    unit: str
    base: Any
    values: tuple[Any, ...]

    def changes_pct(self) -> tuple[float | None, ...]:
        """Each variant's change from the base [%] (None: not a number, or base 0)."""
        return tuple(percent_change(self.base, v) for v in self.values)


def parameter_changes(base: Config, variants: Sequence[Config]) -> tuple[ParameterChange, ...]:
    """The resolved values in which any variant differs from the base, in file order.

    Parameters
    ----------
    base : Config
    variants : sequence of Config

    Returns
    -------
    tuple of ParameterChange
    """
    ref = base.resolved()
    units = base.units()
    others = [v.resolved() for v in variants]
    out = []
    for section, body in ref.items():
        for key, value in body.items():
            values = tuple(o[section][key] for o in others)
            if any(v != value for v in values):
                out.append(ParameterChange(f"{section}.{key}", units[section][key], value,
                                           values))
    return tuple(out)


@dataclass(frozen=True)
class FileAtSpeed:
    """One file's row at one speed, with its differences from the base's row.

    Attributes
    ----------
    K_dtheta : float
        Scheduled steering gain Kδθ [rad/rad].
    status : str
        ``"ok"`` or ``"infeasible"``.
    dfz_peak : float
        Peak |ΔFz/ayd| over the band at the scheduled gain [N/(m/s²)].
    ay_peak_rise_db : float
        Peak rise of |ay/ayd| above its steady-state value at the scheduled gain [dB].
    d_K_dtheta, d_dfz_peak, d_ay_peak_rise_db : float or None
        The same minus the base's at this speed (None where the base has no such speed).
    """

    K_dtheta: float
    status: str
    dfz_peak: float
    ay_peak_rise_db: float
    d_K_dtheta: float | None
    d_dfz_peak: float | None
    d_ay_peak_rise_db: float | None

    @property
    def d_dfz_peak_pct(self) -> float | None:
        """Change of the peak |ΔFz/ayd| from the base's [%]."""
        if self.d_dfz_peak is None:
            return None
        return percent_change(self.dfz_peak - self.d_dfz_peak, self.dfz_peak)


@dataclass(frozen=True)
class SpeedComparison:
    """All files at one speed.

    Attributes
    ----------
    speed_kmh : float
        Forward speed [km/h].
    files : tuple of FileAtSpeed or None
        One entry per file, the base first; None for a file whose sweep lacks this speed.
    worst : int
        Index into ``files`` of the worst file (see the module's description).
    """

    speed_kmh: float
    files: tuple[FileAtSpeed | None, ...]
    worst: int


@dataclass(frozen=True)
class VariantComparison:
    """The base and its variants side by side.

    Attributes
    ----------
    labels : tuple of str
        A short name for each file, the base first.
    schedules : tuple of Schedule
        Each file's sweep, the base first.
    parameters : tuple of ParameterChange
        The values that differ (only those).
    speeds : tuple of SpeedComparison
        Every speed of any file, increasing.
    """

    labels: tuple[str, ...]
    schedules: tuple[Schedule, ...]
    parameters: tuple[ParameterChange, ...]
    speeds: tuple[SpeedComparison, ...]

    def worst_counts(self) -> dict[str, int]:
        """How many speeds each file is the worst at."""
        counts = dict.fromkeys(self.labels, 0)
        for s in self.speeds:
            counts[self.labels[s.worst]] += 1
        return counts


def _rank(entry: FileAtSpeed) -> tuple[int, float, float]:
    return (entry.status != "ok", entry.dfz_peak, entry.ay_peak_rise_db)


def compare_schedules(base: Schedule, variants: Sequence[Schedule],
                      labels: Sequence[str]) -> VariantComparison:
    """Set the sweeps of a base vehicle file and its variants side by side.

    Parameters
    ----------
    base : Schedule
        The sweep of the base vehicle file.
    variants : sequence of Schedule
        The sweeps of the variants.
    labels : sequence of str
        A name for each file, the base first (``len(variants) + 1`` of them).

    Returns
    -------
    VariantComparison
    """
    schedules = (base, *variants)
    if len(labels) != len(schedules):
        raise ValueError(f"{len(labels)} labels for {len(schedules)} files")
    by_speed: list[dict[float, ScheduleRow]] = [
        {round(r.speed_kmh, 9): r for r in s.rows} for s in schedules]
    speeds = sorted(set().union(*by_speed))
    out = []
    for v in speeds:
        ref = by_speed[0].get(v)
        entries: list[FileAtSpeed | None] = []
        for rows in by_speed:
            row = rows.get(v)
            if row is None:
                entries.append(None)
                continue
            entries.append(FileAtSpeed(
                K_dtheta=row.K_dtheta, status=row.status, dfz_peak=row.dfz_peak,
                ay_peak_rise_db=row.ay_peak_rise_db,
                d_K_dtheta=None if ref is None else row.K_dtheta - ref.K_dtheta,
                d_dfz_peak=None if ref is None else row.dfz_peak - ref.dfz_peak,
                d_ay_peak_rise_db=None if ref is None
                else row.ay_peak_rise_db - ref.ay_peak_rise_db))
        present = [i for i, e in enumerate(entries) if e is not None]
        worst = max(present, key=lambda i: _rank(entries[i]))  # type: ignore[arg-type]
        out.append(SpeedComparison(speed_kmh=v, files=tuple(entries), worst=worst))
    changes = parameter_changes(base.config, [s.config for s in variants])
    return VariantComparison(labels=tuple(labels), schedules=schedules, parameters=changes,
                             speeds=tuple(out))
