"""What a sweep gives: the rows of the look-up table, their statuses, and the Schedule.

The one status vocabulary of the package (:data:`STATUSES`), the table's columns and units,
:class:`ScheduleRow` and :class:`Schedule`, and the criterion's frequency grid. Plain data; no
I/O (the writers in :mod:`tiltgain.io` take a Schedule).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..argument_rules import frequency_band
from ..config import Config
from ..errors import ModelError
from ..linear.param_set import FloatArray

if TYPE_CHECKING:
    from .between import BetweenCheck
    from .feasibility import Boundary, FeasibleFrom

__all__ = ["STATUSES", "ROW_STATUSES", "STATUS_CODES", "DTC_LAW", "DTC_DESCRIPTION", "ScheduleRow",
           "COLUMNS", "COLUMN_UNITS", "Schedule", "frequency_grid", "check_row", "level_db"]

STATUSES = ("ok", "held", "least-rise", "infeasible", "unstable")
"""Row statuses, the one vocabulary of sweeps, studies and tables (a code is its index):

``ok``
    meets the criterion;
``held``, ``least-rise``
    do not, and carry the gain the ``sweep.infeasible`` policy chose;
``infeasible``
    left undecided (policy ``fail``, or ``hold`` with no speed to hold): never in a table;
``unstable``
    the linear model cannot be used there, or under the ``coupled`` servo the steering loop
    is unstable at the chosen gain (a study's vehicle; a sweep raises ModelError)."""

ROW_STATUSES = STATUSES[:4]
"""The statuses a schedule row can have (a sweep refuses an unstable model)."""

STATUS_CODES = {status: code for code, status in enumerate(ROW_STATUSES)}
"""Numeric status of the C header, DCM, CDFX and A2L outputs: the index into
:data:`STATUSES` (a study's chunks store the same indices, ``unstable`` included)."""

DTC_LAW = "kinematic"
"""Steer demand law of the paper's DTC baseline: eq 6, δd = L·ayd/V², i.e. δf = Rw·δw."""

DTC_DESCRIPTION = ("DTC: the paper's direct tilt control, mechanical steering δf = Rw·δw "
                   "(kinematic steer demand law, eq 6) with Kδθ = 0")
"""What every ``*_dtc`` column, plot line and ratio compares against."""


@dataclass(frozen=True)
class ScheduleRow:
    """One speed of the look-up table. Units in brackets.

    Attributes
    ----------
    speed_kmh, speed_ms : float
        Forward speed [km/h], [m/s].
    K_dtheta : float
        Chosen steering gain Kδθ [rad/rad].
    K_delta_d, K_theta_d : float
        Demand gains Kδd = δd/ayd and Kθd = θd/ayd [rad/(m/s²)].
    status : str
        One of :data:`STATUSES`: ``"ok"``; ``"held"`` or ``"least-rise"`` (the policy's gain)
        when no gain up to k_max meets the criterion or the steady-state ay/ayd is <= 0;
        ``"infeasible"`` when the policy left the row undecided.
    ay_steady_state : float
        Steady-state ay/ayd [1]; 1 under the compensated law.
    ay_peak_rise_dtc_db, ay_peak_freq_dtc_hz : float
        The paper's DTC (mechanical steering δf = Rw·δw, i.e. the kinematic law of eq 6, with
        Kδθ = 0, whatever the schedule's law): peak of |ay/ayd| over the band relative to
        DTC's own steady-state value [dB], and where [Hz].
    ay_peak_rise_db, ay_peak_freq_hz : float
        The same at the chosen gain [dB], [Hz].
    criterion_excess_db : float
        How far the criterion is exceeded at the chosen gain [dB]: <= tol when ok, the
        excess that remains otherwise (at the held gain when held): never <= tol (so never
        negative) for a row that is not ok; where the row fails on its steady state
        (<= 0) or its model, tol + :data:`~tiltgain.design.rows.NOT_MET_DB`
        (:func:`~tiltgain.design.rows.row_excess_db`). For ``no-rise`` it equals
        ay_peak_rise_db where that is an excess.
    dfz_peak_dtc, dfz_peak_freq_dtc_hz : float
        Peak |ΔFz/ayd| over the band of the paper's DTC (as above) [N/(m/s²)] and where [Hz].
    dfz_peak, dfz_peak_freq_hz : float
        The same at the chosen gain [N/(m/s²)], [Hz].
    """

    speed_kmh: float
    speed_ms: float
    K_dtheta: float
    K_delta_d: float
    K_theta_d: float
    status: str
    ay_steady_state: float
    ay_peak_rise_dtc_db: float
    ay_peak_freq_dtc_hz: float
    ay_peak_rise_db: float
    ay_peak_freq_hz: float
    criterion_excess_db: float
    dfz_peak_dtc: float
    dfz_peak_freq_dtc_hz: float
    dfz_peak: float
    dfz_peak_freq_hz: float

    @property
    def load_transfer_ratio(self) -> float:
        """Peak |ΔFz/ayd| at the chosen gain over that of DTC [1]."""
        return self.dfz_peak / self.dfz_peak_dtc


COLUMNS: tuple[str, ...] = tuple(ScheduleRow.__dataclass_fields__)
"""Column order of the table outputs."""

COLUMN_UNITS: dict[str, str] = {
    "speed_kmh": "km/h", "speed_ms": "m/s", "K_dtheta": "rad/rad",
    "K_delta_d": "rad/(m/s^2)", "K_theta_d": "rad/(m/s^2)", "status": "",
    "ay_steady_state": "1", "ay_peak_rise_dtc_db": "dB", "ay_peak_freq_dtc_hz": "Hz",
    "ay_peak_rise_db": "dB", "ay_peak_freq_hz": "Hz", "criterion_excess_db": "dB",
    "dfz_peak_dtc": "N/(m/s^2)",
    "dfz_peak_freq_dtc_hz": "Hz", "dfz_peak": "N/(m/s^2)", "dfz_peak_freq_hz": "Hz",
}
"""Unit of every column (``"1"``: dimensionless)."""


@dataclass(frozen=True)
class Schedule:
    """The result of a sweep.

    Attributes
    ----------
    config : Config
        What was swept (parameters and settings).
    freq_hz : ndarray
        The criterion's frequency grid [Hz].
    rows : tuple of ScheduleRow
    reports : tuple of str
        Plain-language remarks: speeds where the steady state fails, rows that do not meet
        the criterion and what the policy did, the check between breakpoints.
    check : BetweenCheck or None
        The criterion on a dense speed grid with the interpolated schedule.
    boundaries : tuple of Boundary
        The feasibility boundaries next to the rows (:mod:`tiltgain.design.boundary`), in
        increasing speed: where some gain starts or stops meeting the criterion, and the gain
        there; :attr:`boundary` is V*.
    boundaries_searched : bool
        Whether ``boundaries`` were searched (a sweep's schedule; not a robust one's).
    printed : tuple of str
        Notes on what an option of the run did not do (``--refine`` stopped by
        ``--max-rows`` before V*), printed after ``reports`` but not written into the tables.
    """

    config: Config
    freq_hz: FloatArray
    rows: tuple[ScheduleRow, ...]
    reports: tuple[str, ...]
    check: BetweenCheck | None = None
    boundaries: tuple[Boundary, ...] = ()
    boundaries_searched: bool = False
    printed: tuple[str, ...] = ()

    @property
    def feasible_from(self) -> FeasibleFrom:
        """V* and K* as every output writes them (:func:`~.feasibility.feasible_from`), with
        the 'none' cases."""
        from .feasibility import feasible_from

        return feasible_from(self.config, [r.speed_kmh for r in self.rows],
                             [r.status == "ok" for r in self.rows], self.boundaries,
                             self.boundaries_searched)

    @property
    def boundary(self) -> Boundary | None:
        """V* and K*: the lowest speed from which some gain in 0..k_max meets the criterion
        (the lowest lower boundary, below every ok row), or None (no row meets it, it is met
        down to the lowest speed searched, or nothing was searched): :attr:`feasible_from`'s
        boundary."""
        lower = [b for b in self.boundaries if b.infeasible_side == "below"]
        if not lower or self.feasible_from.state != "found":
            return None
        return lower[0]

    @property
    def all_ok(self) -> bool:
        """True when every row's status is ok."""
        return all(r.status == "ok" for r in self.rows)

    @property
    def undecided(self) -> tuple[ScheduleRow, ...]:
        """Rows with status infeasible: no table may be written while there are any."""
        return tuple(r for r in self.rows if r.status == "infeasible")

    def column(self, name: str) -> FloatArray:
        """One column as an array (status excluded)."""
        return np.array([getattr(r, name) for r in self.rows], dtype=float)


def frequency_grid(band: tuple[float, float], points_per_decade: int) -> np.ndarray:
    """Log-spaced grid over ``band`` [Hz], both ends included, >= ``points_per_decade``.

    Raises
    ------
    ConfigError
        Naming ``band`` or ``points_per_decade``: a band a vehicle file's ``sweep.band`` may
        not be (:func:`tiltgain.argument_rules.frequency_band`: 0 < fmin < fmax, finite,
        inside :data:`tiltgain.params.BAND_RANGE_HZ`), a density that is not a whole number
        in the range of ``sweep.points_per_decade``.
    """
    lo, hi = frequency_band(band, points_per_decade)
    n = int(np.ceil(np.log10(hi / lo) * points_per_decade - 1e-9)) + 1
    return np.logspace(np.log10(lo), np.log10(hi), max(n, 2))


def check_row(row: ScheduleRow) -> None:
    """Refuse a row with a non-finite number: no NaN or inf may reach a table.

    Raises
    ------
    ModelError
        Naming the speed and the column (and so the block it comes from).
    """
    for name in COLUMNS:
        value = getattr(row, name)
        if name != "status" and not math.isfinite(value):
            raise ModelError(f"at {row.speed_kmh:g} km/h the sweep gives {name} = {value} "
                             f"({_COLUMN_BLOCKS.get(name, 'closed loop')}); no table was "
                             "written")


_COLUMN_BLOCKS = {"K_delta_d": "steer demand law", "K_theta_d": "steer demand law",
                  "ay_steady_state": "steady-state closed loop",
                  "K_dtheta": "optimiser", "criterion_excess_db": "optimiser"}


def level_db(x: float) -> float:
    """A level in dB rounded to 1e-6 dB, so that rounding noise (1e-15 dB) reads as 0."""
    return round(float(x), 6) + 0.0
