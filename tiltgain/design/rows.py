"""The table rows of one vehicle from its closed loop: gains, statuses and the figures.

At each speed a :class:`~tiltgain.design.schedule.ScheduleRow` holds the chosen gain, the
demand gains, the status, and the peaks of |ay/ayd| and |ΔFz/ayd| over the criterion grid at
that gain and for the paper's DTC (kinematic law, Kδθ = 0), with the frequencies where they
occur. All speeds are measured in one numpy pass. No I/O.

A row's ``criterion_excess_db`` is one truth with its status (:func:`row_excess_db`): ≤ tol
only when the row is ``ok`` (negative there is a margin), and for a row that fails on
something no ratio measures (the vehicle turns against the demand in a steady turn, or the
model is unusable) tol + :data:`NOT_MET_DB`, since the level measured there would read as
meeting the criterion.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from ..linear.param_set import FloatArray
from ..linear.rational import ComplexArray
from ..linear.response import ClosedLoop
from ..units import ms_to_kmh
from .schedule import ScheduleRow, check_row, level_db

__all__ = ["NOT_MET_DB", "row_excess_db", "schedule_rows"]

NOT_MET_DB = 1e-3
"""What a failing row's ``criterion_excess_db`` is at least above the tolerance [dB].

A choice (the paper has no such rows), the size of the check between breakpoints' slack
(:data:`~tiltgain.design.between.SLACK_DB`): a row that is not ``ok`` must read as failing to
anyone filtering ``criterion_excess_db <= tol``. It is written only where the measured level
does not exceed the tolerance, which happens where it is not an excess: a steady state <= 0
(the no-rise reference |ay/ayd at 0 Hz| is then the size of a turn the wrong way) or an
unusable model; a measured excess above the tolerance, however small, is written as it is."""


def row_excess_db(level_db: npt.ArrayLike, ok: npt.ArrayLike, tol_db: float) -> FloatArray:
    """The ``criterion_excess_db`` a row writes: its criterion level [dB] (rounded to 1e-6 dB,
    non-finite read as 0); a row that is not ``ok`` whose level is <= ``tol_db`` (it would read
    as meeting the criterion) writes ``tol_db + NOT_MET_DB`` instead, one that exceeds it keeps
    its measured excess. An ``ok`` row keeps its level, negative where it meets the criterion
    with a margin (``below-demand`` with |ay/ayd| below 1 everywhere, or K = 0 rows whose
    |ay/ayd| stays below its steady state).

    Parameters
    ----------
    level_db : array_like
        The criterion's worst ratio at the row's gain [dB].
    ok : array_like of bool
        Whether each row's status is ``ok``.
    tol_db : float
        ``sweep.tol`` [dB].
    """
    level = np.asarray(level_db, dtype=float)
    level = np.round(np.where(np.isfinite(level), level, 0.0), 6)
    floor = round(float(tol_db) + NOT_MET_DB, 6)
    keep = np.asarray(ok, dtype=bool) | (level > tol_db)
    return np.asarray(np.where(keep, level, floor) + 0.0, dtype=float)


def _peaks(values: FloatArray, freq: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The largest value of each row over the grid and its frequency [Hz]."""
    k = np.argmax(values, axis=-1)
    return np.take_along_axis(values, k[..., None], axis=-1)[..., 0], freq[k]


def _rise_db(h: ComplexArray, steady: FloatArray) -> FloatArray:
    """20·log10|h| above 20·log10|steady| [dB], per frequency."""
    with np.errstate(divide="ignore"):
        return np.asarray(20.0 * np.log10(np.abs(h)) - 20.0 * np.log10(np.abs(steady))[..., None])


def schedule_rows(speeds: FloatArray, freq: FloatArray, cl: ClosedLoop, dtc: ClosedLoop,
                  gains: npt.ArrayLike, statuses: Sequence[str],
                  excess_db: npt.ArrayLike, tol_db: float) -> list[ScheduleRow]:
    """One row per speed of one vehicle.

    Parameters
    ----------
    speeds : ndarray
        [m/s], shape (S,).
    freq : ndarray
        The criterion grid [Hz], shape (F,).
    cl, dtc : ClosedLoop
        The schedule's closed loop and the paper's DTC, leading shape (1, S) or (S,), with ΔFz.
    gains : array_like
        Chosen Kδθ [rad/rad], shape (S,).
    statuses : sequence of str
    excess_db : array_like
        The criterion's worst ratio at the chosen gain [dB], shape (S,); written as
        :func:`row_excess_db` makes it.
    tol_db : float
        ``sweep.tol`` [dB].

    Raises
    ------
    ModelError
        If a row holds a non-finite number (naming the speed and the column).
    """
    S = speeds.size
    assert cl.dfz_dtc is not None and cl.dfz_per_gain is not None and dtc.dfz_dtc is not None
    k = np.asarray(gains, dtype=float).reshape(S)
    if cl.den_per_gain is None:
        a, b = cl.ay_dtc.reshape(S, -1), cl.ay_per_gain.reshape(S, -1)
        steady = cl.ay_steady.reshape(S)
        h = a + k[:, None] * b
        dfz_h = cl.dfz_dtc.reshape(S, -1) + k[:, None] * cl.dfz_per_gain.reshape(S, -1)
        kdd = cl.K_delta_d.reshape(S)
    else:   # coupled servo: linear-fractional in K, Kδd and the steady state at each gain
        kk = k.reshape(np.shape(cl.ay_steady))
        h, dfz_h = cl.ay_at(kk).reshape(S, -1), cl.dfz_at(kk).reshape(S, -1)
        steady = cl.ay_steady_at(kk).reshape(S)
        kdd = np.broadcast_to(cl.delta_d_at(kk), np.shape(cl.ay_steady)).reshape(S)
    rise, f_rise = _peaks(_rise_db(h, steady), freq)
    rise_dtc, f_rise_dtc = _peaks(_rise_db(dtc.ay_dtc.reshape(S, -1), dtc.ay_steady.reshape(S)),
                                  freq)
    dfz, f_dfz = _peaks(np.abs(dfz_h), freq)
    dfz_dtc, f_dfz_dtc = _peaks(np.abs(dtc.dfz_dtc.reshape(S, -1)), freq)
    ktd = cl.K_theta_d.reshape(S)
    excess = row_excess_db(np.asarray(excess_db, dtype=float).reshape(S),
                           [st == "ok" for st in statuses], tol_db)
    out = []
    for j in range(S):
        row = ScheduleRow(
            speed_kmh=round(ms_to_kmh(float(speeds[j])), 9), speed_ms=float(speeds[j]),
            K_dtheta=float(k[j]), K_delta_d=float(kdd[j]), K_theta_d=float(ktd[j]),
            status=statuses[j], ay_steady_state=float(steady[j]),
            ay_peak_rise_dtc_db=level_db(rise_dtc[j]), ay_peak_freq_dtc_hz=float(f_rise_dtc[j]),
            ay_peak_rise_db=level_db(rise[j]), ay_peak_freq_hz=float(f_rise[j]),
            criterion_excess_db=level_db(excess[j]),
            dfz_peak_dtc=float(dfz_dtc[j]), dfz_peak_freq_dtc_hz=float(f_dfz_dtc[j]),
            dfz_peak=float(dfz[j]), dfz_peak_freq_hz=float(f_dfz[j]))
        check_row(row)
        out.append(row)
    return out
