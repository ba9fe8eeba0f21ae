"""The gain sweep: at each speed, the minimum Kδθ that meets the criterion (section 7, fig 32).

:func:`sweep` takes a validated :class:`~tiltgain.config.Config` and returns a
:class:`Schedule`: one :class:`ScheduleRow` per speed plus plain-language reports of the speeds
where the steer demand law fails in a steady turn. It does no I/O; the writers and plots take a
Schedule.

Every row is a decision. Where no gain in 0..k_max meets the criterion (or the steady state
is wrong), the vehicle file's ``sweep.infeasible`` policy decides (:data:`STATUSES`):

``hold`` (default)
    the gain of the nearest speed that meets the criterion — the paper's schedule levels off
    towards low speed (figure 32) — status ``held``; the excess that remains at that gain is
    in ``criterion_excess_db``;
``least-rise``
    the gain that minimises the worst rise (often k_max), status ``least-rise``;
``fail``
    the row is ``infeasible`` and the command writes no table (exit 1).

A row is also ``infeasible`` under ``hold`` when no speed meets the criterion. After the rows,
the interpolated schedule is checked on a dense speed grid (:mod:`.between`); with
``refine`` breakpoints are added where it fails.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..config import Config
from ..errors import ModelError
from ..linear.vehicle_system import VehicleResponse, vehicle_response, vehicle_responses
from ..units import kmh_to_ms, ms_to_kmh
from .between import BetweenCheck, between_check
from .optimiser import GainChoice, criterion_bounds, minimum_gain, worst_rise

__all__ = ["ScheduleRow", "Schedule", "COLUMNS", "COLUMN_UNITS", "STATUSES", "STATUS_CODES",
           "DTC_LAW", "DTC_DESCRIPTION", "frequency_grid", "gain_choice", "dtc_response",
           "dtc_figures", "evaluate_row", "measure_row", "apply_policy", "check_row", "sweep"]

STATUSES = ("ok", "held", "least-rise", "infeasible")
"""Row statuses: ``ok`` meets the criterion; ``held`` and ``least-rise`` do not, and carry the
gain the ``sweep.infeasible`` policy chose; ``infeasible`` rows were left undecided (policy
``fail``, or ``hold`` with no speed to hold) and never reach a table."""

STATUS_CODES = {"ok": 0, "held": 1, "least-rise": 2, "infeasible": 3}
"""Numeric status of the C header, DCM, CDFX and A2L outputs."""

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
        excess that remains otherwise (at the held gain when held). For ``no-rise`` it equals
        ay_peak_rise_db.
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
    """

    config: Config
    freq_hz: np.ndarray
    rows: tuple[ScheduleRow, ...]
    reports: tuple[str, ...]
    check: BetweenCheck | None = None

    @property
    def all_ok(self) -> bool:
        """True when every row's status is ok."""
        return all(r.status == "ok" for r in self.rows)

    @property
    def undecided(self) -> tuple[ScheduleRow, ...]:
        """Rows with status infeasible: no table may be written while there are any."""
        return tuple(r for r in self.rows if r.status == "infeasible")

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


def dtc_response(config: Config, speed: float, freq_hz) -> VehicleResponse:
    """The paper's DTC baseline at one speed: the kinematic law (eq 6), to be read at Kδθ = 0.

    Eq 6's δd = L·ayd/V² with eq 5's ayd = δw·Rw·V²/L is δf = Rw·δw: the original CLEVER's
    mechanical steering. Whatever steer demand law the schedule uses, DTC figures come from
    this response at Kδθ = 0.

    Parameters
    ----------
    config : Config
    speed : float
        Forward speed V [m/s].
    freq_hz : array_like
        Frequencies [Hz].
    """
    return vehicle_response(config.vehicle, speed, freq_hz, law=DTC_LAW)


def _peak(f: np.ndarray, values: np.ndarray) -> tuple[float, float]:
    k = int(np.argmax(values))
    return float(values[k]), float(f[k])


def dtc_figures(dtc: VehicleResponse) -> tuple[float, float, float, float]:
    """DTC's peak rise of |ay/ayd| over its own steady state [dB] and where [Hz], and its
    peak |ΔFz/ayd| [N/(m/s²)] and where [Hz], from :func:`dtc_response` at Kδθ = 0."""
    with np.errstate(divide="ignore"):
        ref = 20.0 * np.log10(abs(dtc.ay_steady))
    rise, f_rise = _peak(dtc.freq_hz, 20.0 * np.log10(np.abs(dtc.ay(0.0))) - ref)
    dfz, f_dfz = _peak(dtc.freq_hz, np.abs(dtc.dfz(0.0)))
    return rise, f_rise, dfz, f_dfz


def evaluate_row(config: Config, response: VehicleResponse, dtc: VehicleResponse | None = None,
                 ) -> tuple[ScheduleRow, GainChoice]:
    """Optimise the gain at one speed and measure the result.

    The row's status is ``"ok"`` or, when the criterion cannot be met, ``"infeasible"`` with
    the least-rise gain; :func:`apply_policy` then decides such rows.

    Parameters
    ----------
    config : Config
    response : VehicleResponse
        The closed-loop response on the criterion grid at this speed (``response.speed``
        [m/s]) under the schedule's steer demand law.
    dtc : VehicleResponse, optional
        The paper's DTC on the same grid (:func:`dtc_response`); computed when not given.
    """
    choice = gain_choice(config, response)
    return measure_row(config, response, choice, dtc), choice


def measure_row(config: Config, response: VehicleResponse, choice: GainChoice,
                dtc: VehicleResponse | None = None) -> ScheduleRow:
    """The table row of one speed at the optimiser's gain (what :func:`evaluate_row` measures).

    Parameters
    ----------
    config : Config
    response : VehicleResponse
        The closed-loop response on the criterion grid at this speed.
    choice : GainChoice
        The gain and whether it meets the criterion.
    dtc : VehicleResponse, optional
        The paper's DTC on the same grid; computed when not given.
    """
    ok = choice.feasible and response.ay_steady > 0
    return _measured_row(config, response, choice.gain, "ok" if ok else "infeasible",
                         choice.rise_db, dtc)


def _measured_row(config: Config, response: VehicleResponse, gain: float, status: str,
                  rise_db: float, dtc: VehicleResponse | None = None) -> ScheduleRow:
    """A row at steering gain ``gain`` [rad/rad] with its peaks (and DTC's) on the grid."""
    f = response.freq_hz
    if dtc is None:
        same = config.vehicle.controller.steer_demand == DTC_LAW
        dtc = response if same else dtc_response(config, response.speed, f)

    def peak(values: np.ndarray) -> tuple[float, float]:
        return _peak(f, values)

    with np.errstate(divide="ignore"):
        ref = 20.0 * np.log10(abs(response.ay_steady))
    rise_dtc, f_rise_dtc, dfz_dtc, f_dfz_dtc = dtc_figures(dtc)
    rise, f_rise = peak(20.0 * np.log10(np.abs(response.ay(gain))) - ref)
    dfz, f_dfz = peak(np.abs(response.dfz(gain)))
    row = ScheduleRow(
        speed_kmh=round(ms_to_kmh(response.speed), 9), speed_ms=response.speed,
        K_dtheta=gain,
        K_delta_d=response.gains.K_delta_d, K_theta_d=response.gains.K_theta_d,
        status=status, ay_steady_state=response.ay_steady,
        ay_peak_rise_dtc_db=_db(rise_dtc), ay_peak_freq_dtc_hz=f_rise_dtc,
        ay_peak_rise_db=_db(rise), ay_peak_freq_hz=f_rise,
        criterion_excess_db=_db(rise_db),
        dfz_peak_dtc=dfz_dtc, dfz_peak_freq_dtc_hz=f_dfz_dtc,
        dfz_peak=dfz, dfz_peak_freq_hz=f_dfz)
    check_row(row)
    return row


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
                   "can fix that, so no gain meets the criterion here (the compensated law "
                   "corrects it: --steer-demand compensated)")
    elif ratio < s.warn_steady_state:
        out.append(f"{kmh}: in a steady turn the vehicle reaches only {100 * ratio:.0f}% of the "
                   f"demanded lateral acceleration (ay/ayd = {ratio:.3f}, "
                   f"{20 * np.log10(ratio):.1f} dB) with the {law} steer demand law")
    if not choice.feasible and ratio > 0:
        best = (f"the least-rise gain is the limit k_max = {s.k_max:g}, which"
                if choice.gain >= s.k_max * (1 - 1e-9)
                else f"the least-rise gain, {choice.gain:.4g},")
        out.append(f"{kmh}: no steering gain in 0..{s.k_max:g} meets the {s.criterion} criterion "
                   f"within {s.tol:g} dB; {best} still exceeds it by "
                   f"{choice.rise_db - s.tol:.3g} dB at {freq[choice.rise_index]:.3g} Hz")
    if row.status == "held":
        out.append(f"{kmh}: held (sweep.infeasible = hold) at the gain {row.K_dtheta:.4g} of the "
                   f"nearest speed that meets the criterion; the criterion is exceeded there by "
                   f"{row.criterion_excess_db - s.tol:.3g} dB")
    elif row.status == "least-rise":
        out.append(f"{kmh}: the least-rise gain {row.K_dtheta:.4g} is in the table "
                   "(sweep.infeasible = least-rise)")
    elif row.status == "infeasible":
        why = ("no speed meets the criterion, so there is no gain to hold"
               if s.infeasible == "hold" else "sweep.infeasible = fail")
        out.append(f"{kmh}: left undecided ({why}); no table is written")
    return out


def apply_policy(config: Config, designed: list[tuple[ScheduleRow, GainChoice,
                                                        VehicleResponse]],
                 dtc: dict[float, VehicleResponse] | None = None) -> list[ScheduleRow]:
    """Decide the rows that do not meet the criterion by the ``sweep.infeasible`` policy.

    Parameters
    ----------
    config : Config
    designed : list of (ScheduleRow, GainChoice, VehicleResponse)
        The optimiser's rows (status ok or infeasible) in increasing speed, with their
        choices and responses.
    dtc : dict, optional
        The paper's DTC response (:func:`dtc_response`) by speed [m/s], where already computed.

    Returns
    -------
    list of ScheduleRow
        ``ok`` rows unchanged; the others ``held``, ``least-rise`` or ``infeasible``.
    """
    policy = config.sweep.infeasible
    ok_rows = [row for row, _, _ in designed if row.status == "ok"]
    out = []
    for row, _, response in designed:
        if row.status == "ok":
            out.append(row)
        elif policy == "least-rise":
            out.append(dataclasses.replace(row, status="least-rise"))
        elif policy == "hold" and ok_rows:
            # Nearest in speed; on a tie the higher speed (the smaller gain).
            anchor = min(ok_rows, key=lambda r: (abs(r.speed_ms - row.speed_ms), -r.speed_ms))
            s = config.sweep
            bounds = criterion_bounds(s.criterion, response.ay_dtc, response.ay_per_gain,
                                      response.ay_steady)
            rise, _ = worst_rise(bounds, anchor.K_dtheta)
            out.append(_measured_row(config, response, anchor.K_dtheta, "held", rise,
                                     None if dtc is None else dtc.get(response.speed)))
        else:
            out.append(row)             # "infeasible": fail, or nothing to hold
    return out


def sweep(config: Config, check_step_kmh: float = 1.0, refine: bool = False,
          max_rows: int = 64) -> Schedule:
    """Run the configured gain sweep, decide every row and check between breakpoints.

    Parameters
    ----------
    config : Config
        A validated vehicle file (see :func:`tiltgain.load_config`); its ``sweep`` section
        says which speeds, band, grid, criterion, tolerance, k_max and infeasible policy to
        use.
    check_step_kmh : float, optional
        Spacing of the speed grid of the check between breakpoints [km/h]; 0 skips it.
    refine : bool, optional
        Add breakpoints where the interpolated schedule fails the criterion between rows that
        are ok, until it passes (within tol + :data:`~.between.SLACK_DB`) or the table has
        ``max_rows`` rows.
    max_rows : int, optional
        Bound on the number of rows with ``refine``.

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
    designed: dict[float, tuple[ScheduleRow, GainChoice, VehicleResponse]] = {}
    dtcs: dict[float, VehicleResponse] = {}
    same_law = config.vehicle.controller.steer_demand == DTC_LAW

    def design(speeds_ms) -> None:
        for speed in speeds_ms:
            if speed not in designed:
                # The schedule's law and the paper's DTC share one plant evaluation.
                if same_law:
                    response = dtc = vehicle_response(config.vehicle, speed, freq)
                else:
                    response, dtc = vehicle_responses(config.vehicle, speed, freq,
                                                      (None, DTC_LAW))
                row, choice = evaluate_row(config, response, dtc)
                designed[speed] = (row, choice, response)
                dtcs[speed] = dtc

    design(s.speeds_ms)
    added: list[float] = []
    while True:
        ordered = [designed[v] for v in sorted(designed)]
        rows = apply_policy(config, ordered, dtcs)
        check = (between_check(config, rows, freq, check_step_kmh, added)
                 if check_step_kmh > 0 and len(rows) > 1 else None)
        if not refine or check is None or check.passes or len(rows) >= max_rows:
            break
        new = _refinement_speeds(check, rows, max_rows - len(rows))
        if not new:
            break
        added.extend(new)
        design([kmh_to_ms(v) for v in new])
    reports = []
    for row, (_, choice, _) in zip(rows, ordered, strict=True):
        reports.extend(_reports(config, row, choice, freq))
    if check is not None:
        reports.append(_check_report(config, check, refine, len(rows), max_rows))
    return Schedule(config=config, freq_hz=freq, rows=tuple(rows), reports=tuple(reports),
                    check=check)


def _refinement_speeds(check: BetweenCheck, rows: list[ScheduleRow], room: int) -> list[float]:
    """The worst failing dense speed [km/h] of each failing span between ok rows, worst first."""
    bp = np.array([r.speed_kmh for r in rows])
    bad = check.failing & check.in_ok_span
    worst: dict[int, tuple[float, float]] = {}
    for v, rise, is_bad in zip(check.speeds_kmh, check.rise_db, bad, strict=True):
        if not is_bad or np.any(np.abs(bp - v) <= 1e-9):
            continue
        span = int(np.searchsorted(bp, v))
        level = float(rise) if np.isfinite(rise) else np.inf
        if span not in worst or level > worst[span][1]:
            worst[span] = (float(v), level)
    ranked = sorted(worst.values(), key=lambda item: -item[1])
    return sorted(v for v, _ in ranked[:max(room, 0)])


def _check_report(config: Config, check: BetweenCheck, refine: bool, n_rows: int,
                  max_rows: int) -> str:
    s = config.sweep
    speed, rise = check.worst
    text = (f"between breakpoints (every {check.step_kmh:g} km/h, gains interpolated as the "
            f"controller does): ")
    if speed is None or rise is None:
        return text + "no finite level of the criterion"
    text += f"worst excess {rise - s.tol:.3g} dB over the {s.criterion} criterion at {speed:g} km/h"
    ok_speed, ok_rise = check.worst_in_ok_spans
    if ok_speed is not None and ok_rise is not None and (ok_speed != speed):
        text += f"; between rows that meet it, {ok_rise - s.tol:.3g} dB at {ok_speed:g} km/h"
    if check.passes:
        text += "; passes between rows that meet it"
    else:
        n = int(np.sum(check.failing & check.in_ok_span))
        text += f"; fails at {n} speeds between rows that meet it"
        text += (f" (refinement stopped at {n_rows} rows, --max-rows {max_rows})" if refine
                 else " (--refine adds breakpoints there)")
    if check.added_kmh:
        text += f"; --refine added {', '.join(f'{v:g}' for v in check.added_kmh)} km/h"
    lo, hi = float(np.min(check.steady_state)), float(np.max(check.steady_state))
    if hi > 1.05 or lo < 0.95:
        k = int(np.argmax(np.abs(check.steady_state - 1.0)))
        text += (f"; with the interpolated Kδd the steady-state ay/ayd spans {lo:.3g}-{hi:.3g} "
                 f"(furthest from 1 at {check.speeds_kmh[k]:g} km/h)")
    return text
