"""Bode data of ay/ayd and ΔFz/ayd at one speed for several gains (figures 20-23).

Computing only; :mod:`tiltgain.plots` draws it and :mod:`tiltgain.io.reports.bode_table`
tabulates it.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from ..argument_rules import one_speed, steering_gains
from ..config import Config
from ..errors import ModelError
from ..units import ms_to_kmh

if TYPE_CHECKING:
    from .schedule import ScheduleRow

# The model is imported where it is used: unpickling BodeData (a drawing process that is sent
# a figure's data, tiltgain.plots.worker) imports only this module and the configuration.

__all__ = ["BodeData", "bode_data", "default_gain_note", "default_gains", "line_label",
           "scheduled_row", "with_dtc"]


def line_label(gain: float, law: str) -> str:
    """What a Bode line is, naming the steer demand law.

    Kδθ = 0 under the kinematic law is the paper's DTC (mechanical steering δf = Rw·δw); under
    the compensated law it is steer-by-wire without tilt-error feedback, not DTC.
    """
    from .sweep import DTC_LAW

    if gain == 0:
        if law == DTC_LAW:
            return "DTC: δf = Rw·δw (kinematic law), Kδθ = 0"
        return f"{law} law, Kδθ = 0 (steer-by-wire, no tilt-error feedback)"
    return f"SDTC, {law} law, Kδθ = {gain:.3g}"


@dataclass(frozen=True)
class BodeData:
    """Frequency responses at one speed.

    Attributes
    ----------
    speed : float
        Forward speed [m/s].
    freq_hz : ndarray
        Frequencies [Hz], shape (n,).
    gains : tuple of float
        Steering gains Kδθ [rad/rad], one per row of ``ay`` and ``dfz``.
    ay : ndarray
        Complex ay/ayd [1], shape (len(gains), n).
    dfz : ndarray
        Complex ΔFz/ayd [N/(m/s²)], shape (len(gains), n).
    band : tuple of float
        The criterion band [Hz], for shading.
    labels : tuple of str
        One legend label per gain, naming the steer demand law (:func:`line_label`).
    """

    speed: float
    freq_hz: np.ndarray
    gains: tuple[float, ...]
    ay: np.ndarray
    dfz: np.ndarray
    band: tuple[float, float]
    labels: tuple[str, ...] = ()

    @staticmethod
    def magnitude_db(h: np.ndarray) -> np.ndarray:
        """20·log10|h| [dB]."""
        return np.asarray(20.0 * np.log10(np.abs(h)), dtype=float)

    @staticmethod
    def phase_deg(h: np.ndarray) -> np.ndarray:
        """Phase unwrapped along frequency, starting in (−180, 180] [deg]."""
        return np.asarray(np.degrees(np.unwrap(np.angle(h), axis=-1)), dtype=float)


def bode_data(config: Config, speed: float, gains: Iterable[float],
              freq_hz: npt.ArrayLike | None = None, law: str | None = None) -> BodeData:
    """ay/ayd and ΔFz/ayd at one speed for each gain, under one steer demand law.

    Parameters
    ----------
    config : Config
    speed : float
        Forward speed [m/s].
    gains : sequence of float
        Steering gains Kδθ [rad/rad].
    freq_hz : array_like, optional
        Frequencies [Hz]; default: the config's plot band at its grid density.
    law : {"kinematic", "compensated"}, optional
        Steer demand law; default the vehicle file's.

    Returns
    -------
    BodeData
    """
    from ..linear.closed_loop import vehicle_response
    from ..linear.vehicle_system import check_steering_loop, model_blocks
    from .sweep import frequency_grid

    s = config.sweep
    law = law or config.vehicle.controller.steer_demand
    if freq_hz is None:
        freq_hz = frequency_grid(s.plot_band, s.points_per_decade)
    speed, gains = one_speed(speed), steering_gains(gains, "gains")
    response = vehicle_response(config.vehicle, speed, freq_hz, law)
    blocks = model_blocks(config.vehicle, np.array([float(speed)]))
    for k in gains:   # a closed loop whose steering loop is unstable has no response to draw
        check_steering_loop(blocks, [k], "give a smaller --gain")
    with np.errstate(all="ignore"):
        ay = np.array([response.ay(k) for k in gains])
        dfz = np.array([response.dfz(k) for k in gains])
        finite = [bool(np.all(np.isfinite(a)) and np.all(np.isfinite(d))
                       and np.all(np.abs(a) > 0) and np.all(np.abs(d) > 0))
                  for a, d in zip(ay, dfz, strict=True)]
    for k, ok in zip(gains, finite, strict=True):
        if not ok:
            raise ModelError(f"at {ms_to_kmh(speed):g} km/h with K_dtheta = {k:g} the closed "
                             "loop gives a zero or non-finite ay/ayd or dFz/ayd, which has no "
                             "level in dB; no Bode data was written")
    return BodeData(speed=float(speed), freq_hz=response.freq_hz, gains=gains, ay=ay, dfz=dfz,
                    band=s.band, labels=tuple(line_label(k, law) for k in gains))


def with_dtc(config: Config, data: BodeData) -> BodeData:
    """``data`` with the paper's DTC (kinematic law, Kδθ = 0) as its first line.

    Nothing is added when ``data`` already has that line.
    """
    from .sweep import DTC_LAW

    dtc = bode_data(config, data.speed, (0.0,), data.freq_hz, DTC_LAW)
    if dtc.labels[0] in data.labels:
        return data
    return BodeData(speed=data.speed, freq_hz=data.freq_hz, gains=(0.0, *data.gains),
                    ay=np.concatenate([dtc.ay, data.ay]), dfz=np.concatenate([dtc.dfz, data.dfz]),
                    band=data.band, labels=(dtc.labels[0], *data.labels))


def scheduled_row(config: Config, speed: float) -> tuple[ScheduleRow, tuple[str, ...]]:
    """The row a schedule of ``config`` has at ``speed``: the sweep of that one speed, so the
    gain the table holds there (under ``sweep.infeasible``: held rows K*, the gain at the
    feasibility boundary V*, with its Kδd; least-rise rows the least-rise gain; under
    ``fail`` the row is ``infeasible``, with the least-rise gain, which no table holds).

    Parameters
    ----------
    config : Config
    speed : float
        Forward speed [m/s].

    Returns
    -------
    (ScheduleRow, tuple of str)
        The row, and the sweep's reports (its notes on the row).

    Raises
    ------
    ModelError
        If the linear model is unstable at ``speed`` (as the sweep raises).
    """
    import dataclasses

    from .sweep import sweep

    kmh = float(ms_to_kmh(one_speed(speed)))
    one = dataclasses.replace(config, sweep=dataclasses.replace(config.sweep, speeds=(kmh,)))
    schedule = sweep(one, check_step_kmh=0.0)
    return schedule.rows[0], schedule.reports


def default_gains(config: Config, speed: float) -> tuple[float, float]:
    """The gains a Bode plot shows when none are asked for: 0 and the schedule's gain at this
    speed (:func:`scheduled_row`: the gain the table of the same file holds, K* on a held
    row).

    Kδθ = 0 is the paper's DTC only under the kinematic law (:func:`line_label`). Parameters
    and errors as :func:`scheduled_row`; returns ``(0, K)`` [rad/rad].
    """
    return 0.0, scheduled_row(config, speed)[0].K_dtheta


def default_gain_note(row: ScheduleRow, reports: tuple[str, ...]) -> str | None:
    """What a command that shows :func:`scheduled_row`'s gain says of it when the row is not
    ``ok`` (None when it is): the gain, its status and why (the sweep's report of the
    row)."""
    if row.status == "ok":
        return None
    mine = [r for r in reports if r.startswith(f"{row.speed_kmh:g} km/h: ")]
    why = mine[-1] if mine else f"{row.speed_kmh:g} km/h: {row.status}"
    if row.status == "infeasible":
        return (f"default K_dtheta {row.K_dtheta:.6g}, the least-rise gain, which no schedule "
                f"holds: {why}")
    return f"default K_dtheta {row.K_dtheta:.6g}, the schedule's: {why}"
