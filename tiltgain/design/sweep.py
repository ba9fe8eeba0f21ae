"""The gain sweep: at each speed, the minimum Kδθ that meets the criterion (section 7, fig 32).

:func:`sweep` takes a validated :class:`~tiltgain.config.Config` and returns a
:class:`~tiltgain.design.schedule.Schedule`: one row per speed plus plain-language reports of
the speeds where the steer demand law fails in a steady turn. It does no I/O; the writers and
plots take a Schedule.

It is the batched core of :mod:`.batch` with one vehicle: the linear model is evaluated once
for the table's speeds and the dense speeds of the check between breakpoints together, every
row is optimised from that one pass, and the check (:mod:`.between`) reuses it.

Every row is a decision. Where no gain in 0..k_max meets the criterion (or the steady state
is wrong), the vehicle file's ``sweep.infeasible`` policy decides (:data:`STATUSES`):

``hold`` (default)
    the gain at the feasibility boundary on the row's side (:mod:`.boundary`: K*, the
    least-rise gain at V*, the lowest speed where some gain meets the criterion) — the paper's
    schedule levels off towards low speed (figure 32), and this level is set by the vehicle
    and the criterion, not by the table's speeds — status ``held``; the excess that remains
    at that gain is in ``criterion_excess_db``;
``least-rise``
    the gain that minimises the worst rise (often k_max), status ``least-rise``;
``fail``
    the row is ``infeasible`` and the command writes no table (exit 1).

A row is also ``infeasible`` under ``hold`` when no speed meets the criterion. The Schedule
carries the boundaries found (V* and K* as :attr:`~.schedule.Schedule.boundary`, and with the
'none' cases as :attr:`~.schedule.Schedule.feasible_from`, what every output writes). After the
rows, the interpolated schedule is checked on a dense speed grid (:mod:`.between`), which
names every stretch that fails; with ``refine`` a breakpoint is put at V* and more are added
where the check fails between ok rows.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from ..config import Config
from ..linear.closed_loop import VehicleResponse, vehicle_response
from ..linear.param_set import FloatArray, ParamSet
from ..linear.response import check_closed_loop, check_open_loop
from ..linear.vehicle_system import check_finite, check_steering_loop
from ..units import kmh_to_ms, ms_to_kmh
from .batch import decide, hold_gains
from .between import (
    BetweenCheck,
    Plant,
    between_check,
    check_note,
    check_speeds_ms,
    criterion_passes,
)
from .boundary import find_boundaries
from .feasibility import Boundary
from .intervals import batch_minimum_gain
from .monotone import monotone_gain
from .optimiser import GainChoice, minimum_gain
from .rows import schedule_rows
from .rowsolve import (
    OK,
    Decided,
    Rows,
    closed_loops,
    optimise_rows,
    search_least_rise,
    search_reference,
)
from .schedule import (
    COLUMN_UNITS,
    COLUMNS,
    DTC_DESCRIPTION,
    DTC_LAW,
    STATUS_CODES,
    STATUSES,
    Schedule,
    ScheduleRow,
    frequency_grid,
)

__all__ = ["ScheduleRow", "Schedule", "COLUMNS", "COLUMN_UNITS", "STATUSES", "STATUS_CODES",
           "DTC_LAW", "DTC_DESCRIPTION", "frequency_grid", "gain_choice", "dtc_response",
           "sweep"]


def gain_choice(config: Config, response: VehicleResponse) -> GainChoice:
    """The minimum gain of the configured criterion for one speed's response (section 7).

    Parameters
    ----------
    config : Config
        Its ``sweep`` section gives the criterion, tolerance [dB] and k_max [rad/rad].
    response : VehicleResponse
        The closed-loop response on the criterion grid at one speed.

    Returns
    -------
    GainChoice
        Where no gain meets the criterion, the gain of least worst excess, not feasible.
    """
    s = config.sweep
    if response.coupled and response.loop is not None:
        rows = Rows.of(response.loop, np.ones((1, 1), dtype=bool))
    else:
        rows = Rows(a=response.ay_dtc[None], b=response.ay_per_gain[None],
                    steady=np.array([response.ay_steady]), stable=np.ones(1, dtype=bool),
                    shape=(1, 1))
    d = optimise_rows(config, rows)
    if d.feasible[0]:
        return GainChoice(float(d.gain[0]), True, float(d.rise_db[0]), int(d.rise_index[0]))
    if s.criterion == "monotone":
        m = monotone_gain(rows.a, rows.b, s.tol, s.k_max, e=rows.c)
        return GainChoice(m.gain, False, m.rise_db, m.rise_index)
    if rows.c is not None:
        return minimum_gain(rows.bounds(s.criterion, 0), s.tol, s.k_max)
    g, _, rise, index = batch_minimum_gain(rows.a, rows.b, rows.reference(s.criterion, [0]),
                                           s.tol, s.k_max)
    return GainChoice(float(g[0]), False, float(rise[0]), int(index[0]))


def dtc_response(config: Config, speed: float, freq_hz: npt.ArrayLike) -> VehicleResponse:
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


def _boundary_for(row: ScheduleRow, boundaries: tuple[Boundary, ...]) -> Boundary | None:
    """The nearest boundary whose infeasible side holds the row (the one ``hold`` uses)."""
    near = [(abs(b.speed_kmh - row.speed_kmh), -b.speed_kmh, k) for k, b in enumerate(boundaries)
            if (b.infeasible_side == "below") == (row.speed_kmh < b.speed_kmh)]
    return boundaries[min(near)[2]] if near else None


def _side(b: Boundary) -> str:
    v = f"{b.speed_kmh:.6g} km/h"
    return (f"below the feasibility boundary V* = {v}" if b.infeasible_side == "below"
            else f"above the feasibility boundary at {v}")


def _reports(config: Config, row: ScheduleRow, d: Decided, j: int, freq: FloatArray,
             boundaries: tuple[Boundary, ...]) -> list[str]:
    s, law = config.sweep, config.vehicle.controller.steer_demand
    kmh = f"{row.speed_kmh:g} km/h"
    out = []
    ratio = row.ay_steady_state
    b = _boundary_for(row, boundaries)
    if ratio <= 0:
        out.append(f"{kmh}: in a steady turn the vehicle turns against the demand (steady-state "
                   f"ay/ayd = {ratio:+.3f}) with the {law} steer demand law; no steering gain "
                   "can fix that, so no gain meets the criterion here (the compensated law "
                   "corrects it: --steer-demand compensated)")
    elif ratio < s.warn_steady_state:
        out.append(f"{kmh}: in a steady turn the vehicle reaches only {100 * ratio:.0f}% of the "
                   f"demanded lateral acceleration (ay/ayd = {ratio:.3f}, "
                   f"{20 * np.log10(ratio):.1f} dB) with the {law} steer demand law")
    if not d.feasible[j] and ratio > 0:
        text = (f"{kmh}: no steering gain in 0..{s.k_max:g} meets the {s.criterion} criterion "
                f"within {s.tol:g} dB")
        if b is not None:
            text += f" ({_side(b)})"
        if d.searched[j]:
            gain = float(d.opt_gain[j])
            best = (f"the least-rise gain is the limit k_max = {s.k_max:g}, which"
                    if gain >= s.k_max * (1 - 1e-9) else f"the least-rise gain, {gain:.4g},")
            text += (f"; {best} still exceeds it by {float(d.opt_rise_db[j]) - s.tol:.3g} dB at "
                     f"{freq[d.opt_index[j]]:.3g} Hz")
        out.append(text)
    if row.status == "held" and b is not None:
        level = float(d.rise_db[j]) if np.isfinite(d.rise_db[j]) else 0.0   # as measured
        where = "V* =" if b.infeasible_side == "below" else "the feasibility boundary at"
        out.append(f"{kmh}: held (sweep.infeasible = hold) at {b.gain:.4g}, the gain at {where} "
                   f"{b.speed_kmh:.6g} km/h (the least-rise gain there, where it just meets "
                   "the criterion); " + (
                       f"the criterion is exceeded at {kmh} by "
                       f"{row.criterion_excess_db - s.tol:.3g} dB"
                       if level > s.tol else
                       f"at {kmh} that gain meets the ratio bound, with "
                       f"{s.tol - level:.3g} dB to spare, but the row cannot "
                       "be ok (its steady state)"))
    elif row.status == "least-rise":
        out.append(f"{kmh}: the least-rise gain {row.K_dtheta:.4g} is in the table "
                   "(sweep.infeasible = least-rise)")
    elif row.status == "infeasible":
        why = "sweep.infeasible = fail"
        if s.infeasible == "hold":
            why = ("no speed meets the criterion (the table's, or 5, 10, ... 400 km/h), so "
                   "there is no gain to hold")
        out.append(f"{kmh}: left undecided ({why}); no table is written")
    return out


def _design(config: Config, plant: Plant, speeds: FloatArray,
            ) -> tuple[list[ScheduleRow], list[str], tuple[Boundary, ...]]:
    """The rows at ``speeds`` [m/s] (increasing), their reports and the feasibility
    boundaries next to them, from the plant."""
    s = config.sweep
    ol = plant.at(speeds)
    cl, dtc = closed_loops(config, ol, plant.params)
    for part in (cl, dtc):
        check_finite("steer demand law", np.stack([part.K_delta_d[0], part.K_theta_d[0]], -1),
                     speeds)
        check_closed_loop(part, speeds)
    rows = Rows.of(cl, ol.stable)
    d = optimise_rows(config, rows)
    kmh = [round(float(ms_to_kmh(v)), 9) for v in speeds]
    status = d.status.reshape(rows.shape)
    boundaries = find_boundaries(config, plant.params, kmh, status == OK,
                                 below_table=True)[0]
    held = hold_gains(kmh, status, [boundaries]) if s.infeasible == "hold" else None
    need = decide(config, rows, d, s.infeasible, held)
    if s.criterion == "monotone":
        search_least_rise(config, rows, d, need)
    else:
        search_reference(config, [(rows, d, np.flatnonzero(need))])
    check_steering_loop(ol.blocks, d.gain)
    statuses = [STATUSES[c] for c in d.status]
    out = schedule_rows(speeds, plant.freq_hz, cl, dtc, d.gain, statuses, d.rise_db, s.tol)
    reports = []
    for j, row in enumerate(out):
        reports.extend(_reports(config, row, d, j, plant.freq_hz, boundaries))
    return out, reports, boundaries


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
        Put a breakpoint at V* (when it lies between the table's speeds), then add
        breakpoints where the interpolated schedule fails between rows that are ok (the
        criterion, or with the compensated law the steady state's ``sweep.steady_state_tol``),
        until it passes (within tol + :data:`~.between.SLACK_DB`) or the table has
        ``max_rows`` rows.
    max_rows : int, optional
        Bound on the number of rows with ``refine``.

    Returns
    -------
    Schedule

    Raises
    ------
    ModelError
        If the linear model is unstable at a requested speed (or between breakpoints).
    """
    s = config.sweep
    freq = frequency_grid(s.band, s.points_per_decade)
    given = np.asarray(s.speeds_ms, dtype=float)
    design = np.unique(given)
    checking = check_step_kmh > 0 and design.size > 1
    dense = check_speeds_ms(design, check_step_kmh) if checking else np.zeros(0)
    plant = Plant(ParamSet.single(config.vehicle), freq, np.concatenate([design, dense]))
    # Stability in the order the speeds were given, then between the breakpoints.
    check_open_loop(plant.at(given))
    added: list[float] = []
    rows, reports, boundaries = _design(config, plant, design)
    star = boundaries[0] if boundaries and boundaries[0].infeasible_side == "below" else None
    printed: list[str] = []
    if refine and star is not None:
        at = _written_up(star.speed_kmh)
        if rows[0].speed_kmh < at < rows[-1].speed_kmh and all(
                _written(r.speed_kmh) != at for r in rows):
            if len(rows) < max_rows:
                added.append(at)
                design = np.unique(np.concatenate([design, kmh_to_ms(np.array([at]))]))
                rows, reports, boundaries = _design(config, plant, design)
            else:
                printed.append(f"--refine added no breakpoint at V* = {star.speed_kmh:g} km/h: "
                               f"the table already has {len(rows)} rows (--max-rows "
                               f"{max_rows})")
    while True:
        check = (between_check(config, rows, freq, check_step_kmh, added, plant)
                 if checking else None)
        if not refine or check is None or check.passes or len(rows) >= max_rows:
            break
        new = _refinement_speeds(check, rows, max_rows - len(rows))
        if not new:
            break
        added.extend(new)
        design = np.unique(np.concatenate([design, kmh_to_ms(np.array(new))]))
        rows, reports, boundaries = _design(config, plant, design)
    if check is not None:
        reports.append(check_note(config, check, refine, len(rows), max_rows))
    return Schedule(config=config, freq_hz=freq, rows=tuple(rows), reports=tuple(reports),
                    check=check, boundaries=boundaries, boundaries_searched=True,
                    printed=tuple(printed))


def _written(kmh: float) -> float:
    """A speed [km/h] as the tables write it (6 significant digits): two breakpoints must
    differ there."""
    return float(f"{kmh:.6g}")


def _written_up(kmh: float) -> float:
    """The smallest speed the tables write (6 significant digits) that is >= ``kmh``."""
    x = _written(kmh)
    if x >= kmh:
        return x
    step = 10.0 ** (math.floor(math.log10(abs(kmh))) - 5)
    return _written(x + step)


def _refinement_speeds(check: BetweenCheck, rows: list[ScheduleRow], room: int) -> list[float]:
    """The worst failing dense speed [km/h] of each failing span between ok rows, worst first:
    a speed that misses the criterion (by its level [dB]) before one that misses only the
    steady state's tolerance (by |ay/ayd − 1|)."""
    bp = np.array([r.speed_kmh for r in rows])
    written = {_written(float(v)) for v in bp}
    bad = check.failing & check.in_ok_span
    steady_only = criterion_passes(check)
    worst: dict[int, tuple[float, tuple[int, float]]] = {}
    for v, rise, ss, is_bad, only in zip(check.speeds_kmh, check.rise_db, check.steady_state,
                                         bad, steady_only, strict=True):
        if not is_bad or _written(float(v)) in written:
            continue
        span = int(np.searchsorted(bp, v))
        level = ((0, abs(float(ss) - 1.0)) if only
                 else (1, float(rise) if np.isfinite(rise) else np.inf))
        if span not in worst or level > worst[span][1]:
            worst[span] = (float(v), level)
    ranked = sorted(worst.values(), key=lambda item: (-item[1][0], -item[1][1]))
    return sorted(v for v, _ in ranked[:max(room, 0)])
