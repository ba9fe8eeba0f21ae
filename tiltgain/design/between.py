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
from ..linear.controller import ControllerGains, GainTable, front_steer_per_demand
from ..linear.vehicle_system import plant_response, vehicle_blocks
from ..units import kmh_to_ms
from .optimiser import criterion_bounds, worst_rise

__all__ = ["SLACK_DB", "BetweenCheck", "written", "table_as_written", "dense_speeds_kmh",
           "interpolated_rise", "between_check"]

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
    ``ay/ayd = P11·δf/ayd + P12·Kθd`` (eqs 59-63).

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
    g = table.at(speed)
    blocks = vehicle_blocks(config.vehicle, speed)
    s = np.concatenate([[0.0], 2j * np.pi * np.asarray(freq_hz, dtype=float)])
    p = plant_response(blocks, s)
    t = blocks.tilt.response(s)
    steer_per_gain = front_steer_per_demand(ControllerGains(0.0, g.K_theta_d, 1.0), t)
    ay_dtc = p[:, 0, 0] * g.K_delta_d + p[:, 0, 1] * g.K_theta_d
    ay_per_gain = p[:, 0, 0] * steer_per_gain
    steady = float(ay_dtc[0].real)
    bounds = criterion_bounds(config.sweep.criterion, ay_dtc[1:], ay_per_gain[1:], steady)
    rise, _ = worst_rise(bounds, g.K_dtheta)
    return rise, steady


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
    """
    table = table_as_written(rows)
    bp = np.array([written(r.speed_kmh) for r in rows])
    ok = np.array([r.status == "ok" for r in rows])
    speeds = dense_speeds_kmh(bp, step_kmh)
    rise = np.empty(len(speeds))
    steady = np.empty(len(speeds))
    in_ok = np.empty(len(speeds), dtype=bool)
    for k, v in enumerate(speeds):
        with np.errstate(divide="ignore", invalid="ignore"):
            rise[k], steady[k] = interpolated_rise(config, table, float(kmh_to_ms(v)), freq_hz)
        i = int(np.searchsorted(bp, v, side="left"))
        if i < len(bp) and abs(bp[i] - v) <= 1e-9:
            in_ok[k] = bool(ok[i])
        else:
            in_ok[k] = bool(0 < i < len(bp) and ok[i - 1] and ok[i])
    return BetweenCheck(step_kmh=float(step_kmh), speeds_kmh=speeds, rise_db=rise,
                        steady_state=steady, in_ok_span=in_ok, tol_db=config.sweep.tol,
                        added_kmh=tuple(float(v) for v in added_kmh))
