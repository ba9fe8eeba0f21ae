"""The gain sweep: at each speed, the minimum Kδθ that meets the criterion (section 7, fig 32).

:func:`sweep` takes a validated :class:`~tiltgain.config.Config` and returns a
:class:`Schedule`: one :class:`ScheduleRow` per speed plus plain-language reports of the speeds
where the steer demand law fails in a steady turn. It does no I/O; the writers and plots take a
Schedule.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config import Config
from ..errors import ModelError
from ..linear.vehicle_system import VehicleResponse, vehicle_response
from ..units import ms_to_kmh
from .optimiser import GainChoice, criterion_bounds, minimum_gain

__all__ = ["ScheduleRow", "Schedule", "COLUMNS", "COLUMN_UNITS", "frequency_grid",
           "gain_choice", "evaluate_row", "check_row", "sweep"]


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
        ``"ok"``, or ``"infeasible"`` when no gain up to k_max meets the criterion or the
        steady-state ay/ayd is <= 0.
    ay_steady_state : float
        Steady-state ay/ayd [1]; 1 under the compensated law.
    ay_peak_rise_dtc_db, ay_peak_freq_dtc_hz : float
        Peak of |ay/ayd| over the band relative to its steady-state value, with Kδθ = 0
        [dB], and where [Hz].
    ay_peak_rise_db, ay_peak_freq_hz : float
        The same at the chosen gain [dB], [Hz].
    criterion_excess_db : float
        How far the criterion is exceeded at the chosen gain [dB]: <= tol when ok, the
        excess that remains when infeasible. For ``no-rise`` it equals ay_peak_rise_db.
    dfz_peak_dtc, dfz_peak_freq_dtc_hz : float
        Peak |ΔFz/ayd| over the band with Kδθ = 0 [N/(m/s²)] and where [Hz].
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
        Plain-language remarks: speeds where the steady state fails, rows that are infeasible.
    """

    config: Config
    freq_hz: np.ndarray
    rows: tuple[ScheduleRow, ...]
    reports: tuple[str, ...]

    @property
    def all_ok(self) -> bool:
        """True when every row's status is ok."""
        return all(r.status == "ok" for r in self.rows)

    def column(self, name: str) -> np.ndarray:
        """One column as an array (status excluded)."""
        return np.array([getattr(r, name) for r in self.rows], dtype=float)


def frequency_grid(band: tuple[float, float], points_per_decade: int) -> np.ndarray:
    """Log-spaced grid over ``band`` [Hz], both ends included, >= ``points_per_decade``."""
    lo, hi = band
    n = int(np.ceil(np.log10(hi / lo) * points_per_decade - 1e-9)) + 1
    return np.logspace(np.log10(lo), np.log10(hi), max(n, 2))


def gain_choice(config: Config, response: VehicleResponse) -> GainChoice:
    """The minimum gain of the configured criterion for one speed's response (section 7).

    Parameters
    ----------
    config : Config
        Its ``sweep`` section gives the criterion, tolerance [dB] and k_max [rad/rad].
    response : VehicleResponse
        The closed-loop response on the criterion grid at one speed.
    """
    s = config.sweep
    bounds = criterion_bounds(s.criterion, response.ay_dtc, response.ay_per_gain,
                              response.ay_steady)
    return minimum_gain(bounds, s.tol, s.k_max)


def evaluate_row(config: Config, response: VehicleResponse) -> tuple[ScheduleRow, GainChoice]:
    """Optimise the gain at one speed and measure the result.

    Parameters
    ----------
    config : Config
    response : VehicleResponse
        The closed-loop response on the criterion grid at this speed (``response.speed``
        [m/s]).
    """
    choice = gain_choice(config, response)
    f = response.freq_hz

    def peak(values: np.ndarray) -> tuple[float, float]:
        k = int(np.argmax(values))
        return float(values[k]), float(f[k])

    with np.errstate(divide="ignore"):
        ref = 20.0 * np.log10(abs(response.ay_steady))
    rise_dtc, f_rise_dtc = peak(20.0 * np.log10(np.abs(response.ay(0.0))) - ref)
    rise, f_rise = peak(20.0 * np.log10(np.abs(response.ay(choice.gain))) - ref)
    dfz_dtc, f_dfz_dtc = peak(np.abs(response.dfz(0.0)))
    dfz, f_dfz = peak(np.abs(response.dfz(choice.gain)))
    ok = choice.feasible and response.ay_steady > 0
    row = ScheduleRow(
        speed_kmh=round(ms_to_kmh(response.speed), 9), speed_ms=response.speed,
        K_dtheta=choice.gain,
        K_delta_d=response.gains.K_delta_d, K_theta_d=response.gains.K_theta_d,
        status="ok" if ok else "infeasible", ay_steady_state=response.ay_steady,
        ay_peak_rise_dtc_db=_db(rise_dtc), ay_peak_freq_dtc_hz=f_rise_dtc,
        ay_peak_rise_db=_db(rise), ay_peak_freq_hz=f_rise,
        criterion_excess_db=_db(choice.rise_db),
        dfz_peak_dtc=dfz_dtc, dfz_peak_freq_dtc_hz=f_dfz_dtc,
        dfz_peak=dfz, dfz_peak_freq_hz=f_dfz)
    check_row(row)
    return row, choice


def check_row(row: ScheduleRow) -> None:
    """Refuse a row with a non-finite number: no NaN or inf may reach a table.

    Raises
    ------
    ModelError
        Naming the speed and the column (and so the block it comes from).
    """
    import math

    for name in COLUMNS:
        value = getattr(row, name)
        if name != "status" and not math.isfinite(value):
            raise ModelError(f"at {row.speed_kmh:g} km/h the sweep gives {name} = {value} "
                             f"({_COLUMN_BLOCKS.get(name, 'closed loop')}); no table was "
                             "written")


_COLUMN_BLOCKS = {"K_delta_d": "steer demand law", "K_theta_d": "steer demand law",
                  "ay_steady_state": "steady-state closed loop",
                  "K_dtheta": "optimiser", "criterion_excess_db": "optimiser"}


def _db(x: float) -> float:
    """A level in dB rounded to 1e-6 dB, so that rounding noise (1e-15 dB) reads as 0."""
    return round(float(x), 6) + 0.0


def _reports(config: Config, row: ScheduleRow, choice: GainChoice, freq: np.ndarray,
             ) -> list[str]:
    s, law = config.sweep, config.vehicle.controller.steer_demand
    kmh = f"{row.speed_kmh:g} km/h"
    out = []
    ratio = row.ay_steady_state
    if ratio <= 0:
        out.append(f"{kmh}: in a steady turn the vehicle turns against the demand (steady-state "
                   f"ay/ayd = {ratio:+.3f}) with the {law} steer demand law; no steering gain "
                   "can fix that, so the row is marked infeasible (the compensated law corrects "
                   "it: --steer-demand compensated)")
    elif ratio < s.warn_steady_state:
        out.append(f"{kmh}: in a steady turn the vehicle reaches only {100 * ratio:.0f}% of the "
                   f"demanded lateral acceleration (ay/ayd = {ratio:.3f}, "
                   f"{20 * np.log10(ratio):.1f} dB) with the {law} steer demand law")
    if not choice.feasible and ratio > 0:
        best = (f"the best is the limit k_max = {s.k_max:g}, which"
                if choice.gain >= s.k_max * (1 - 1e-9) else f"the best, {choice.gain:.4g},")
        out.append(f"{kmh}: no steering gain in 0..{s.k_max:g} meets the {s.criterion} criterion "
                   f"within {s.tol:g} dB; {best} still exceeds it by "
                   f"{choice.rise_db - s.tol:.3g} dB at {freq[choice.rise_index]:.3g} Hz")
    return out


def sweep(config: Config) -> Schedule:
    """Run the configured gain sweep.

    Parameters
    ----------
    config : Config
        A validated vehicle file (see :func:`tiltgain.load_config`); its ``sweep`` section
        says which speeds, band, grid, criterion, tolerance and k_max to use.

    Returns
    -------
    Schedule

    Raises
    ------
    ModelError
        If the linear model is unstable at a requested speed.
    """
    s = config.sweep
    freq = frequency_grid(s.band, s.points_per_decade)
    rows, reports = [], []
    for speed in s.speeds_ms:
        row, choice = evaluate_row(config, vehicle_response(config.vehicle, speed, freq))
        rows.append(row)
        reports.extend(_reports(config, row, choice, freq))
    return Schedule(config=config, freq_hz=freq, rows=tuple(rows), reports=tuple(reports))
