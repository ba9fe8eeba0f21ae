"""The schedule between its breakpoints: the criterion checked where the controller interpolates.

A controller reads its gains from the table by linear interpolation in speed, clamped at the
ends (:meth:`tiltgain.linear.controller.GainTable.at`, the same arithmetic as the C header's
``tiltgain_*_at``). The sweep meets the criterion at its design speeds only; in between, Kδθ,
Kδd and Kθd are all interpolated, and the response at an intermediate speed with interpolated
gains may exceed the criterion. :func:`between_check` evaluates the criterion at every speed of
a dense grid (default every 1 km/h) with the interpolated gains, from the table's values as
written (6 significant digits), in one numpy pass over all the speeds: the plant comes from the
same evaluation of the linear model as the sweep's rows (:class:`Plant`), combined with each
speed's interpolated demand gains (:meth:`~tiltgain.linear.response.OpenLoop.closed_loop`).

The same pass gives the steady-state ay/ayd with the interpolated gains. The compensated steer
demand law promises ay = ayd in a steady turn at every speed, but its Kδd is not linear in speed
(about L/V² plus the understeer term), so the interpolated Kδd can move the steady state far
from 1 between breakpoints (1.33 at 46 km/h on a 30 km/h grid) while the criterion, relative to
each speed's own steady state, still holds. With that law a speed also fails where
|ay/ayd − 1| exceeds ``sweep.steady_state_tol`` (:func:`steady_state_tol`); the kinematic law
makes no steady-state promise (its own rows leave 1), so it is not judged there.

Nothing here does I/O; :func:`tiltgain.design.sweep.sweep` runs the check after every sweep
and, with ``refine``, adds breakpoints where it fails.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from ..config import Config
from ..linear.controller import GainTable
from ..linear.param_set import FloatArray, ParamSet
from ..linear.rational import BoolArray
from ..linear.response import OpenLoop, check_open_loop, open_loop
from ..linear.vehicle_system import model_blocks
from ..units import kmh_to_ms, ms_to_kmh
from .between_result import SLACK_DB, STEADY_SLACK, BetweenCheck
from .optimiser import IntArray
from .rowsolve import Rows, optimise_rows
from .schedule import ScheduleRow
from .stretches import ranges_text

__all__ = ["SLACK_DB", "STEADY_SLACK", "BetweenCheck", "Plant", "steady_state_tol", "written",
           "table_as_written", "dense_speeds_kmh", "check_speeds_ms", "interpolated_rise",
           "in_ok_span", "between_check", "criterion_passes", "check_note"]

def steady_state_tol(config: Config) -> float | None:
    """The tolerance on |ay/ayd − 1| of the interpolated table: ``sweep.steady_state_tol`` with
    the compensated steer demand law, None (not judged) with the kinematic law, whose
    steady state is not 1 even at the breakpoints."""
    if config.vehicle.controller.steer_demand != "compensated":
        return None
    return float(config.sweep.steady_state_tol)


class Plant:
    """One vehicle's open loop (:func:`~tiltgain.linear.response.open_loop`) at every speed
    asked for: one evaluation of the linear model for all of them, and one more only when a
    speed outside them is asked for.

    Parameters
    ----------
    params : ParamSet
        One vehicle.
    freq_hz : ndarray
        The criterion grid [Hz].
    speeds : array_like
        Forward speeds [m/s] to evaluate at once.
    """

    def __init__(self, params: ParamSet, freq_hz: FloatArray, speeds: npt.ArrayLike):
        self.params, self.freq_hz = params, freq_hz
        self._speeds: FloatArray = np.zeros(0)
        self._evaluate(np.asarray(speeds, dtype=float))

    def _evaluate(self, speeds: FloatArray) -> None:
        self._speeds = np.unique(np.concatenate([self._speeds, speeds]))
        self._open = open_loop(model_blocks(self.params, self._speeds), self.freq_hz)

    def at(self, speeds: npt.ArrayLike) -> OpenLoop:
        """The open loop at ``speeds`` [m/s] (in the order given)."""
        v = np.asarray(speeds, dtype=float).reshape(-1)
        idx = np.searchsorted(self._speeds, v)
        near = np.minimum(idx, self._speeds.size - 1)
        if not np.all((idx < self._speeds.size) & (self._speeds[near] == v)):
            self._evaluate(v)
            idx = np.searchsorted(self._speeds, v)
        if idx.size == self._speeds.size and np.array_equal(idx, np.arange(idx.size)):
            return self._open
        return self._open.take(idx)


def written(x: float) -> float:
    """A value as the tables write it: 6 significant digits (see ``tiltgain.io.formats.text``)."""
    return float(f"{float(x):.6g}")


def table_as_written(rows: Sequence[ScheduleRow]) -> GainTable:
    """The GainTable a controller would load from these schedule rows (6-digit values).

    Parameters
    ----------
    rows : sequence of ScheduleRow
        In increasing speed.
    """
    return GainTable(speeds=kmh_to_ms(np.array([written(r.speed_kmh) for r in rows])),
                     K_dtheta=np.array([written(r.K_dtheta) for r in rows]),
                     K_delta_d=np.array([written(r.K_delta_d) for r in rows]),
                     K_theta_d=np.array([written(r.K_theta_d) for r in rows]),
                     status=tuple(r.status for r in rows))


def dense_speeds_kmh(breakpoints_kmh: Sequence[float] | FloatArray, step_kmh: float,
                     ) -> FloatArray:
    """Every ``step_kmh`` from the first to the last breakpoint [km/h], breakpoints included."""
    lo, hi = float(breakpoints_kmh[0]), float(breakpoints_kmh[-1])
    n = int(np.floor((hi - lo) / step_kmh + 1e-9)) + 1
    grid = {round(lo + k * step_kmh, 9) for k in range(n)}
    grid.update(round(float(v), 9) for v in breakpoints_kmh)
    return np.array(sorted(grid))


def check_speeds_ms(design_ms: FloatArray, step_kmh: float) -> FloatArray:
    """The dense speeds [m/s] the check will use for a table at ``design_ms`` [m/s]."""
    bp = np.array([written(round(ms_to_kmh(float(v)), 9)) for v in design_ms])
    return np.asarray(kmh_to_ms(dense_speeds_kmh(bp, step_kmh)))


def _levels(config: Config, table: GainTable, ol: OpenLoop, speeds_ms: FloatArray,
            ) -> tuple[FloatArray, FloatArray, Rows, FloatArray]:
    """The criterion's worst ratio [dB] and the steady-state ay/ayd at every speed, with the
    table's three gains interpolated there (eqs 58-63), from the open loop at those speeds;
    with the rows of ay/ayd (affine in Kδθ) and the interpolated Kδθ, for the causes."""
    kd = np.interp(speeds_ms, table.speeds, table.K_dtheta)
    kdd = np.interp(speeds_ms, table.speeds, table.K_delta_d)
    ktd = np.interp(speeds_ms, table.speeds, table.K_theta_d)
    with np.errstate(all="ignore"):
        cl = ol.closed_loop(kdd[None, :], ktd[None, :], with_dfz=False)
        if cl.den_per_gain is None:
            h = cl.ay_dtc[0] + kd[:, None] * cl.ay_per_gain[0]  # (S, F), at each speed's gain
            steady = cl.ay_steady[0]
        else:   # coupled servo: linear-fractional in Kδθ, the steady state moves with it
            h = cl.ay_at(kd[None, :])[0]
            steady = cl.ay_steady_at(kd[None, :])[0]
        mag = np.abs(h)
        criterion = config.sweep.criterion
        if criterion in ("no-rise", "below-demand"):
            num = mag
            den = (np.abs(steady) if criterion == "no-rise" else np.ones_like(steady))[:, None]
        elif criterion == "monotone":
            # Worst |H(f_j)|/|H(f_i)| over i < j: the smallest |H| below each f_j.
            num = mag[:, 1:]
            den = np.minimum.accumulate(mag, axis=1)[:, :-1]
        else:
            raise ValueError(f"unknown criterion {criterion!r}")
        ratio = np.where(den > 0, num / den, np.where(num > 0, np.inf, 1.0))  # as Bounds.ratio
        rise = 20.0 * np.log10(np.max(ratio, axis=1))
    rows = Rows.of(cl, ol.stable)
    if rows.c is not None:
        # coupled: the causes judge each speed against its steady state at the table's gain
        rows = dataclasses.replace(rows, steady=np.asarray(steady, dtype=float).reshape(-1),
                                   steady_varies=None)
    return rise, steady, rows, kd


def interpolated_rise(config: Config, table: GainTable, speed: float,
                      freq_hz: FloatArray) -> tuple[float, float]:
    """Worst ratio of the criterion [dB] and steady-state ay/ayd [1] with the table's gains.

    The closed loop of eq 58 with all three gains read from ``table`` at ``speed`` [m/s] (not
    the steer demand law's Kδd at that speed): ``δf/ayd = Kδd − Kδθ·Kθd·(1 − T)`` and
    ``ay/ayd = P11·δf/ayd + P12·Kθd`` (eqs 59-63), on the criterion's grid ``freq_hz`` [Hz].

    Raises
    ------
    ModelError
        If a block is unstable at ``speed``.
    """
    v = np.array([float(speed)])
    ol = Plant(ParamSet.single(config.vehicle), freq_hz, v).at(v)
    check_open_loop(ol)
    rise, steady, _, _ = _levels(config, table, ol, v)
    return float(rise[0]), float(steady[0])


def in_ok_span(breakpoints_kmh: FloatArray, ok: BoolArray, speeds_kmh: FloatArray,
               ) -> BoolArray:
    """True where a dense speed is an ok breakpoint or lies between two ok breakpoints.

    Parameters
    ----------
    breakpoints_kmh : ndarray
        Breakpoint speeds [km/h], increasing.
    ok : ndarray of bool
        Whether each breakpoint's status is ok.
    speeds_kmh : ndarray
        The dense speeds [km/h].
    """
    bp, ok, v = np.asarray(breakpoints_kmh), np.asarray(ok, dtype=bool), np.asarray(speeds_kmh)
    n = bp.size
    i = np.searchsorted(bp, v, side="left")
    at = (i < n) & (np.abs(bp[np.minimum(i, n - 1)] - v) <= 1e-9)
    inside = (i > 0) & (i < n)
    between = inside & ok[np.maximum(i - 1, 0)] & ok[np.minimum(i, n - 1)]
    return np.asarray(np.where(at, ok[np.minimum(i, n - 1)], between))


def between_check(config: Config, rows: Sequence[ScheduleRow], freq_hz: FloatArray,
                  step_kmh: float = 1.0, added_kmh: Sequence[float] = (),
                  plant: Plant | None = None) -> BetweenCheck:
    """Check the interpolated schedule against the criterion every ``step_kmh`` [km/h].

    Parameters
    ----------
    config : Config
        Criterion and tolerance from its ``sweep`` section.
    rows : sequence of ScheduleRow
        The schedule, in increasing speed.
    freq_hz : ndarray
        The criterion's frequency grid [Hz].
    step_kmh : float
        Grid spacing [km/h], > 0.
    added_kmh : sequence of float
        Breakpoints added by refinement, recorded in the result.
    plant : Plant, optional
        The vehicle's plant, already evaluated at the dense speeds (the sweep's); evaluated
        here when not given.

    Returns
    -------
    BetweenCheck

    Raises
    ------
    ModelError
        If the linear model is unstable (or not finite) at a dense speed.
    """
    table = table_as_written(rows)
    bp = np.array([written(r.speed_kmh) for r in rows])
    ok = np.array([r.status == "ok" for r in rows])
    speeds = dense_speeds_kmh(bp, step_kmh)
    speeds_ms = np.asarray(kmh_to_ms(speeds))
    if plant is None:
        plant = Plant(ParamSet.single(config.vehicle), freq_hz, speeds_ms)
    ol = plant.at(speeds_ms)
    check_open_loop(ol)
    rise, steady, rows_, kd = _levels(config, table, ol, speeds_ms)
    check = BetweenCheck(step_kmh=float(step_kmh), speeds_kmh=speeds, rise_db=rise,
                         steady_state=steady, in_ok_span=in_ok_span(bp, ok, speeds),
                         tol_db=config.sweep.tol,
                         added_kmh=tuple(float(v) for v in added_kmh),
                         steady_state_tol=steady_state_tol(config))
    return dataclasses.replace(check, cause=_causes(config, check, rows_, kd))


def _causes(config: Config, check: BetweenCheck, rows: Rows, kd: FloatArray) -> IntArray:
    """The cause of each failing speed (:data:`~.stretches.CAUSES`), -1 where it passes."""
    cause = np.full(len(check.speeds_kmh), -1)
    bad = np.flatnonzero(check.failing)
    if not bad.size:
        return cause
    sub = Rows(rows.a[bad], rows.b[bad], rows.steady[bad], rows.stable[bad], (1, bad.size),
               None if rows.c is None else rows.c[bad])
    d = optimise_rows(config, sub)
    finite = np.isfinite(check.rise_db[bad])
    code = np.where(d.feasible, np.where(kd[bad] < d.gain, 1, 2), 0)
    code = np.where(sub.steady <= 0, 3, code)
    code = np.where(criterion_passes(check)[bad], 5, code)
    cause[bad] = np.where(finite, code, 4)
    return cause


def criterion_passes(check: BetweenCheck) -> BoolArray:
    """Where a checked speed meets the criterion (finite level within tol + slack) with a
    positive steady state: a failing speed there fails on the steady state's tolerance alone
    (cause 5 of :data:`~.stretches.CAUSES`)."""
    finite = np.isfinite(check.rise_db)
    return np.asarray(finite & (np.where(finite, check.rise_db, np.inf)
                                <= check.tol_db + check.slack_db) & (check.steady_state > 0))


def check_note(config: Config, check: BetweenCheck, refine: bool, n_rows: int,
               max_rows: int) -> str:
    """The sweep's note on the check between breakpoints (one line): every speed range where
    the interpolated schedule misses the criterion, with its cause and worst excess, and the
    ranges where it passes (never "passes" over a range that fails)."""
    s = config.sweep
    stretches = check.stretches
    what = f"the {s.criterion} criterion"
    if any(x.worst_steady_state is not None for x in stretches):
        what += " and the steady state's tolerance"
    text = (f"between breakpoints (every {check.step_kmh:g} km/h, gains interpolated as the "
            f"controller does): {what} ")
    passes = ranges_text(check.speeds_kmh, ~check.failing)
    if stretches:
        text += "fails " + " and ".join(x.phrase() for x in stretches)
        text += ("; passes " + ", ".join(passes)) if passes else ""
    else:
        speed, rise = check.worst
        text += "passes " + ", ".join(passes)
        if speed is not None and rise is not None:
            text += f" (worst excess {rise - s.tol:.3g} dB at {speed:g} km/h)"
    if not check.passes:
        n = int(np.sum(check.failing & check.in_ok_span))
        text += f"; {n} failing speeds lie between rows that meet it"
        text += (f" (refinement stopped at {n_rows} rows, --max-rows {max_rows})" if refine
                 else " (--refine adds breakpoints there)")
    if check.added_kmh:
        text += f"; --refine added {', '.join(f'{v:g}' for v in check.added_kmh)} km/h"
    lo, hi = float(np.min(check.steady_state)), float(np.max(check.steady_state))
    k = int(np.argmax(np.abs(check.steady_state - 1.0)))
    spans = f"{lo:.3g}-{hi:.3g}"
    furthest = f"furthest from 1 at {check.speeds_kmh[k]:g} km/h"
    tol = check.steady_state_tol
    if tol is not None:     # judged (compensated law): the verdict, then the whole grid's span
        text += "; " + check.steady_text()
        if hi > 1 + tol or lo < 1 - tol:
            text += f"; over the whole grid it spans {spans} ({furthest})"
    elif hi > 1.05 or lo < 0.95:    # not judged: the kinematic law leaves 1 at its own rows
        text += (f"; with the interpolated Kδd the steady-state ay/ayd spans {spans} "
                 f"({furthest})")
    return text
