"""The schedule between its breakpoints: the criterion checked where the controller interpolates.

A controller reads its gains from the table by linear interpolation in speed, clamped at the
ends (:meth:`tiltgain.linear.controller.GainTable.at`, the same arithmetic as the C header's
``tiltgain_*_at``). The sweep meets the criterion at its design speeds only; in between, Kδθ,
Kδd and Kθd are all interpolated, and the response at an intermediate speed with interpolated
gains may exceed the criterion. :func:`between_check` evaluates the criterion at every speed of
a dense grid (default every 1 km/h) with the interpolated gains, from the table's values as
written (6 significant digits).

Nothing here does I/O; :func:`tiltgain.design.sweep.sweep` runs the check after every sweep
and, with ``refine``, adds breakpoints where it fails.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..config import Config
from ..linear.batch import ParamSet, batch_response
from ..linear.controller import ControllerGains, GainTable, front_steer_per_demand
from ..linear.lateral_dynamics import lateral_dynamics
from ..linear.tilt_actuator import tilt_actuator
from ..linear.vehicle_system import plant_response, vehicle_blocks
from ..units import kmh_to_ms
from .optimiser import criterion_bounds, worst_rise

__all__ = ["SLACK_DB", "BetweenCheck", "written", "table_as_written", "dense_speeds_kmh",
           "interpolated_rise", "in_ok_span", "POLISH_DB", "between_check"]

SLACK_DB = 1e-3
"""How far above the tolerance [dB] the interpolated schedule may be and still pass.

Assumption (numerical): the table's values are written with 6 significant digits, so even at
a breakpoint the written gain may sit up to ~1e-6 dB on the wrong side of the exact minimum;
1e-3 dB is far below anything measurable and far above that rounding."""


def written(x: float) -> float:
    """A value as the tables write it: 6 significant digits (see ``tiltgain.io.tables``)."""
    return float(f"{float(x):.6g}")


def table_as_written(rows: Sequence) -> GainTable:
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


def dense_speeds_kmh(breakpoints_kmh: Sequence[float] | np.ndarray, step_kmh: float) -> np.ndarray:
    """Every ``step_kmh`` from the first to the last breakpoint [km/h], breakpoints included."""
    lo, hi = float(breakpoints_kmh[0]), float(breakpoints_kmh[-1])
    n = int(np.floor((hi - lo) / step_kmh + 1e-9)) + 1
    grid = {round(lo + k * step_kmh, 9) for k in range(n)}
    grid.update(round(float(v), 9) for v in breakpoints_kmh)
    return np.array(sorted(grid))


def interpolated_rise(config: Config, table: GainTable, speed: float,
                      freq_hz: np.ndarray) -> tuple[float, float]:
    """Worst ratio of the criterion [dB] and steady-state ay/ayd [1] with the table's gains.

    The closed loop of eq 58 with all three gains read from ``table`` at ``speed`` (not the
    steer demand law's Kδd at that speed): ``δf/ayd = Kδd − Kδθ·Kθd·(1 − T)`` and
    ``ay/ayd = P11·δf/ayd + P12·Kθd`` (eqs 59-63). One speed at a time: the blocks are built
    and checked (ModelError where one is unstable), then the plant is evaluated.

    Parameters
    ----------
    config : Config
    table : GainTable
    speed : float
        Forward speed [m/s].
    freq_hz : ndarray
        The criterion's frequency grid [Hz].

    Returns
    -------
    rise_db : float
        Worst ratio over the criterion's bounds [dB] (as ``criterion_excess_db`` of a row);
        the criterion holds within ``tol`` when it is <= tol.
    steady : float
        Steady-state ay/ayd [1].
    """
    blocks = vehicle_blocks(config.vehicle, speed)
    s = _s_grid(freq_hz)
    p = plant_response(blocks, s)
    return _rise_from_plant(config, table, speed, p[:, 0, 0], p[:, 0, 1],
                            blocks.tilt.response(s))


def _s_grid(freq_hz: np.ndarray) -> np.ndarray:
    """s = 0 followed by jω on the grid [1/s]."""
    return np.concatenate([[0.0], 2j * np.pi * np.asarray(freq_hz, dtype=float)])


def _rise_from_plant(config: Config, table: GainTable, speed: float, p11: np.ndarray,
                     p12: np.ndarray, t: np.ndarray) -> tuple[float, float]:
    """:func:`interpolated_rise` from P11, P12 and T on :func:`_s_grid` (s = 0 first)."""
    g = table.at(speed)
    steer_per_gain = front_steer_per_demand(ControllerGains(0.0, g.K_theta_d, 1.0), t)
    ay_dtc = p11 * g.K_delta_d + p12 * g.K_theta_d
    ay_per_gain = p11 * steer_per_gain
    steady = float(ay_dtc[0].real)
    bounds = criterion_bounds(config.sweep.criterion, ay_dtc[1:], ay_per_gain[1:], steady)
    rise, _ = worst_rise(bounds, g.K_dtheta)
    return rise, steady


def _exact_rise(config: Config, table: GainTable, speed: float, freq_hz: np.ndarray,
                t: np.ndarray) -> tuple[float, float]:
    """:func:`interpolated_rise` bit for bit, at a speed already known to be stable.

    Only the lateral dynamics depend on speed; P11 = G1 and P12 = T·G2 are computed as
    :func:`~tiltgain.linear.vehicle_system.plant_response` computes them, with T (``t``, on
    :func:`_s_grid`) evaluated once for all speeds. The pole checks and the blocks that do not
    reach ay are skipped.
    """
    with np.errstate(all="ignore"):
        lat = lateral_dynamics(config.vehicle.lateral, speed).response(_s_grid(freq_hz))[:, 0, :]
    return _rise_from_plant(config, table, speed, lat[:, 0], t * lat[:, 1], t)


@dataclass(frozen=True)
class BetweenCheck:
    """The criterion on a dense speed grid with the interpolated schedule.

    Attributes
    ----------
    step_kmh : float
        Spacing of the grid [km/h].
    speeds_kmh : ndarray
        Speeds checked [km/h], the breakpoints included.
    rise_db : ndarray
        Worst ratio of the criterion at each speed [dB] (non-finite where the steady state
        is 0).
    steady_state : ndarray
        Steady-state ay/ayd at each speed with the interpolated gains [1].
    in_ok_span : ndarray of bool
        True where both neighbouring breakpoints (or the breakpoint itself) have status ok:
        the spans ``refine`` can fix.
    tol_db, slack_db : float
        The criterion's tolerance and the numerical slack [dB]: a speed passes when
        rise_db <= tol_db + slack_db.
    added_kmh : tuple of float
        Breakpoints ``refine`` added [km/h].
    """

    step_kmh: float
    speeds_kmh: np.ndarray
    rise_db: np.ndarray
    steady_state: np.ndarray
    in_ok_span: np.ndarray
    tol_db: float
    slack_db: float = SLACK_DB
    added_kmh: tuple[float, ...] = ()

    def _worst(self, mask: np.ndarray) -> tuple[float | None, float | None]:
        values = np.where(mask & np.isfinite(self.rise_db), self.rise_db, -np.inf)
        if not np.any(np.isfinite(values)):
            return None, None
        k = int(np.argmax(values))
        return float(self.speeds_kmh[k]), float(values[k])

    @property
    def worst(self) -> tuple[float | None, float | None]:
        """(speed [km/h], rise [dB]) of the worst speed of the whole grid."""
        return self._worst(np.ones(len(self.speeds_kmh), dtype=bool))

    @property
    def worst_in_ok_spans(self) -> tuple[float | None, float | None]:
        """(speed [km/h], rise [dB]) of the worst speed between breakpoints that are ok."""
        return self._worst(self.in_ok_span)

    @property
    def failing(self) -> np.ndarray:
        """Where the criterion fails (rise above tol + slack, or not finite)."""
        finite = np.isfinite(self.rise_db)
        return ~finite | (np.where(finite, self.rise_db, 0.0) > self.tol_db + self.slack_db)

    @property
    def passes(self) -> bool:
        """True when the criterion holds at every checked speed between ok breakpoints."""
        return not bool(np.any(self.failing & self.in_ok_span))

    def to_dict(self) -> dict:
        """Plain data for the JSON outputs (speeds [km/h], levels [dB])."""
        speed, rise = self.worst
        ok_speed, ok_rise = self.worst_in_ok_spans
        return {"step_kmh": self.step_kmh, "speeds_checked": len(self.speeds_kmh),
                "tol_db": self.tol_db, "slack_db": self.slack_db,
                "worst_speed_kmh": speed, "worst_excess_db": rise,
                "worst_speed_between_ok_rows_kmh": ok_speed,
                "worst_excess_between_ok_rows_db": ok_rise,
                "failing_speeds": int(np.sum(self.failing)),
                "failing_speeds_between_ok_rows": int(np.sum(self.failing & self.in_ok_span)),
                "min_steady_state": float(np.min(self.steady_state)),
                "max_steady_state": float(np.max(self.steady_state)),
                "passes": self.passes, "refined_rows_kmh": list(self.added_kmh)}


def in_ok_span(breakpoints_kmh: np.ndarray, ok: np.ndarray, speeds_kmh: np.ndarray) -> np.ndarray:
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
    out = np.empty(len(speeds_kmh), dtype=bool)
    for k, v in enumerate(speeds_kmh):
        i = int(np.searchsorted(breakpoints_kmh, v, side="left"))
        if i < len(breakpoints_kmh) and abs(breakpoints_kmh[i] - v) <= 1e-9:
            out[k] = bool(ok[i])
        else:
            out[k] = bool(0 < i < len(breakpoints_kmh) and ok[i - 1] and ok[i])
    return out


def _dense_levels(config: Config, table: GainTable, speeds_ms: np.ndarray,
                  freq_hz: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The criterion's worst ratio [dB] and steady-state ay/ayd at every speed in one pass.

    The same closed loop as :func:`interpolated_rise` (eqs 58-63 with the table's three gains),
    evaluated for all speeds at once by :func:`tiltgain.linear.batch.batch_response` with the
    interpolated Kδd, Kθd as fixed demand gains. It agrees with :func:`interpolated_rise` to
    rounding (the polynomial evaluation of the batch against the scalar path's linear solves).

    Returns
    -------
    rise_db, steady : ndarray
        Shape (S,).
    good : ndarray of bool
        Where the batch says every block is stable and the values are finite; elsewhere the
        caller uses :func:`interpolated_rise` (which raises ModelError for an unstable block).
    """
    kd = np.interp(speeds_ms, table.speeds, table.K_dtheta)
    kdd = np.interp(speeds_ms, table.speeds, table.K_delta_d)
    ktd = np.interp(speeds_ms, table.speeds, table.K_theta_d)
    with np.errstate(all="ignore"):
        r = batch_response(ParamSet.single(config.vehicle), speeds_ms, freq_hz,
                           demand=(kdd, ktd), with_dfz=False)
        h = r.ay_dtc[0] + kd[:, None] * r.ay_per_gain[0]  # (S, F), ay/ayd at each speed's gain
        steady = r.ay_steady[0]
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
    good = r.stable[0] & np.all(np.isfinite(h), axis=1) & np.isfinite(steady)
    return rise, steady, good


POLISH_DB = 1e-9
"""Band [dB] around the reported extremes and the pass threshold inside which the dense grid's
levels are recomputed by :func:`interpolated_rise` (per speed).

Numerical: the one-pass levels of :func:`_dense_levels` differ from the per-speed ones by
rounding (below 1e-11 dB on the bundled file, ``tests/test_schedule_outputs.py``); recomputing
the few candidates makes every reported figure (worst speeds and levels, steady-state range,
pass or fail) exactly what the per-speed computation gives."""


def _candidates(rise: np.ndarray, steady: np.ndarray, in_ok: np.ndarray,
                threshold: float) -> np.ndarray:
    """Speeds whose level could decide a reported figure, as a boolean mask."""
    finite = np.isfinite(rise)
    pick = ~finite | (np.abs(np.where(finite, rise, 0.0) - threshold) <= POLISH_DB)
    for mask in (finite, finite & in_ok):
        if np.any(mask):
            top = np.max(rise[mask])
            pick |= mask & (rise >= top - POLISH_DB)
    scale = POLISH_DB * max(1.0, float(np.max(np.abs(steady))))
    pick |= np.abs(steady - np.min(steady)) <= scale
    pick |= np.abs(steady - np.max(steady)) <= scale
    return pick


def between_check(config: Config, rows: Sequence, freq_hz: np.ndarray, step_kmh: float = 1.0,
                  added_kmh: Sequence[float] = ()) -> BetweenCheck:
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

    Returns
    -------
    BetweenCheck

    Notes
    -----
    The levels of all speeds come from one batched evaluation (:func:`_dense_levels`); the
    speeds near a reported extreme or the pass threshold (:data:`POLISH_DB`) are recomputed
    with the per-speed arithmetic of :func:`interpolated_rise` (and any speed the batch calls
    unstable or non-finite with :func:`interpolated_rise` itself, which raises ModelError where
    a block is unstable), so the reported figures
    equal those of the per-speed computation
    (:func:`tiltgain.design.brute_force.between_check_per_speed`).
    """
    table = table_as_written(rows)
    bp = np.array([written(r.speed_kmh) for r in rows])
    ok = np.array([r.status == "ok" for r in rows])
    speeds = dense_speeds_kmh(bp, step_kmh)
    in_ok = in_ok_span(bp, ok, speeds)
    speeds_ms = kmh_to_ms(speeds)
    rise, steady, good = _dense_levels(config, table, speeds_ms, freq_hz)
    redo = ~good
    if np.any(good):
        redo |= _candidates(np.where(good, rise, -np.inf), np.where(good, steady, steady[good][0]),
                            in_ok & good, config.sweep.tol + SLACK_DB)
    t = None
    for k in np.flatnonzero(redo):
        speed = float(speeds_ms[k])
        with np.errstate(divide="ignore", invalid="ignore"):
            if good[k]:
                if t is None:
                    t = tilt_actuator(config.vehicle.hydraulics,
                                      config.vehicle.model).response(_s_grid(freq_hz))
                rise[k], steady[k] = _exact_rise(config, table, speed, freq_hz, t)
            else:
                rise[k], steady[k] = interpolated_rise(config, table, speed, freq_hz)
    return BetweenCheck(step_kmh=float(step_kmh), speeds_kmh=speeds, rise_db=rise,
                        steady_state=steady, in_ok_span=in_ok, tol_db=config.sweep.tol,
                        added_kmh=tuple(float(v) for v in added_kmh))
