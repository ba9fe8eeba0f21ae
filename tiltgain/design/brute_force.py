"""Slow, obvious implementations that the fast code is checked against (tests, benchmarks).

Nothing here exploits the affine structure of the closed loop or uses the fast core (the
Horner evaluator of :mod:`tiltgain.linear.rational`, the closed loop of
:mod:`tiltgain.linear.response`, the optimisers of :mod:`tiltgain.design`): every gain gets its
own python-control system (:func:`tiltgain.linear.lti.closed_loop`, built from the blocks'
coefficients with python-control's own algebra) and its own ``control.frequency_response``;
the gain is found by scanning and then bisecting, and each criterion is evaluated straight
from its definition.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from ..config import Config
from ..linear.controller import ControllerGains, GainTable
from ..linear.lti import closed_loop
from ..linear.param_set import FloatArray
from ..linear.rational import ComplexArray
from ..units import kmh_to_ms
from .between import (
    SLACK_DB,
    BetweenCheck,
    dense_speeds_kmh,
    in_ok_span,
    steady_state_tol,
    table_as_written,
    written,
)
from .optimiser import Bounds, criterion_bounds, smallest_admissible_gain
from .schedule import ScheduleRow, frequency_grid

__all__ = ["closed_loop_ay", "criterion_excess_db", "brute_force_gain", "response_bounds",
           "interpolated_rise_per_speed", "between_check_per_speed", "boundary_by_bisection"]


def closed_loop_ay(config: Config, speed: float, gain: float, freq_hz: npt.ArrayLike,
                   gains: ControllerGains | None = None) -> tuple[ComplexArray, float]:
    """ay/ayd on ``freq_hz`` and at s = 0 from python-control, for one gain.

    Returns
    -------
    response : ndarray
        Complex ay/ayd at ``freq_hz``.
    steady : float
        ay/ayd at s = 0.
    """
    import control

    sys = closed_loop(config.vehicle, speed, gain, gains=gains, with_dfz=False)
    resp = control.frequency_response(sys, 2 * np.pi * np.asarray(freq_hz), squeeze=False)
    return (np.asarray(resp.complex).reshape(-1),
            float(np.real(np.asarray(sys.dcgain())).reshape(-1)[0]))


def criterion_excess_db(criterion: str, h: ComplexArray, steady: float, tol_db: float,
                        ) -> float:
    """How far a response exceeds a criterion [dB], straight from the definition."""
    mag = np.abs(h)
    if criterion == "no-rise":
        worst = mag.max() / abs(steady)
    elif criterion == "below-demand":
        worst = mag.max()
    elif criterion == "monotone":
        worst = max(float((mag[j] / mag[:j]).max()) for j in range(1, len(mag)))
    else:
        raise ValueError(criterion)
    return float(20.0 * np.log10(worst) - tol_db)


def brute_force_gain(config: Config, speed: float, step: float = 0.01,
                     xtol: float = 1e-7) -> tuple[float, bool]:
    """Minimum gain by a scan over [0, k_max] then bisection, all with python-control.

    Where no scanned gain meets the criterion, the worst excess is minimised instead
    (scan, then a bounded scalar minimisation around the best scanned gain).

    Parameters
    ----------
    config : Config
    speed : float
        Forward speed [m/s].
    step : float
        Scan step [rad/rad].
    xtol : float
        Bisection / minimisation tolerance on the gain [rad/rad].

    Returns
    -------
    gain : float
    feasible : bool
    """
    from scipy.optimize import minimize_scalar

    s = config.sweep
    freq = frequency_grid(s.band, s.points_per_decade)

    def excess(k: float) -> float:
        h, steady = closed_loop_ay(config, speed, k, freq)
        return criterion_excess_db(s.criterion, h, steady, s.tol)

    gains = np.arange(0.0, s.k_max + step / 2, step)
    values = [excess(k) for k in gains]
    ok = [k for k, e in zip(gains, values, strict=True) if e <= 0]
    if ok:
        hi = float(ok[0])
        if hi == 0.0:
            return 0.0, True
        lo = hi - step
        while hi - lo > xtol:
            mid = 0.5 * (lo + hi)
            if excess(mid) <= 0:
                hi = mid
            else:
                lo = mid
        return hi, True
    best = int(np.argmin(values))
    lo, hi = gains[max(best - 1, 0)], gains[min(best + 1, len(gains) - 1)]
    res = minimize_scalar(excess, bounds=(lo, hi), method="bounded",
                          options={"xatol": xtol})
    return float(res.x), False


def interpolated_rise_per_speed(config: Config, table: GainTable, speed: float,
                                freq_hz: FloatArray) -> tuple[float, float]:
    """The between-breakpoints level at one speed from python-control.

    The closed loop of eqs 58-64 with the table's three gains interpolated at ``speed`` [m/s]
    (:meth:`~tiltgain.linear.controller.GainTable.at`), as a python-control system; the
    criterion's worst ratio [dB] straight from its definition and the steady-state ay/ayd [1]
    from ``dcgain``. Raises ModelError where a block is unstable.
    """
    g = table.at(speed)
    h, steady = closed_loop_ay(config, speed, g.K_dtheta, freq_hz, gains=g)
    return criterion_excess_db(config.sweep.criterion, h, steady, 0.0), steady


def between_check_per_speed(config: Config, rows: Sequence[ScheduleRow], freq_hz: FloatArray,
                            step_kmh: float = 1.0, added_kmh: Sequence[float] = (),
                            ) -> BetweenCheck:
    """:func:`tiltgain.design.between.between_check` one speed at a time with python-control.

    The fast check must give the same levels within rounding and the same reported figures.
    """
    table = table_as_written(rows)
    bp = np.array([written(r.speed_kmh) for r in rows])
    ok = np.array([r.status == "ok" for r in rows])
    speeds = dense_speeds_kmh(bp, step_kmh)
    rise = np.empty(len(speeds))
    steady = np.empty(len(speeds))
    for k, v in enumerate(speeds):
        with np.errstate(divide="ignore", invalid="ignore"):
            rise[k], steady[k] = interpolated_rise_per_speed(config, table,
                                                             float(kmh_to_ms(v)), freq_hz)
    check = BetweenCheck(step_kmh=float(step_kmh), speeds_kmh=speeds, rise_db=rise,
                         steady_state=steady, in_ok_span=in_ok_span(bp, ok, speeds),
                         tol_db=config.sweep.tol, added_kmh=tuple(float(v) for v in added_kmh),
                         steady_state_tol=steady_state_tol(config))
    cause = np.full(len(speeds), -1, dtype=np.intp)
    for j in np.flatnonzero(check.failing):
        cause[j] = _cause(config, table, float(kmh_to_ms(speeds[j])), freq_hz, rise[j],
                          steady[j])
    return dataclasses.replace(check, cause=cause)


def response_bounds(config: Config, speed: float, freq_hz: FloatArray,
                    gains: ControllerGains | None = None, steady: float | None = None,
                    ) -> tuple[Bounds, float]:
    """The criterion's bounds at ``speed`` [m/s] from python-control's closed loop, and
    ay/ayd at s = 0 at Kδθ = 0.

    The loop is affine in Kδθ on the cascade servos (two evaluations, K = 0 and 1) and
    linear-fractional, (A + K·B)/(1 + K·C), on ``coupled`` (three, K = 0, 1, 2). ``steady``:
    the reference of ``no-rise`` (default: the steady state at K = 0, which the law's gains
    hold at every K).
    """
    s = config.sweep
    h0, st0 = closed_loop_ay(config, speed, 0.0, freq_hz, gains=gains)
    h1, _ = closed_loop_ay(config, speed, 1.0, freq_hz, gains=gains)
    ref_steady = st0 if steady is None else steady
    if config.vehicle.hydraulics.actuator != "coupled":
        return criterion_bounds(s.criterion, h0, h1 - h0, ref_steady), st0
    h2, _ = closed_loop_ay(config, speed, 2.0, freq_hz, gains=gains)
    c = (2.0 * h1 - h0 - h2) / (2.0 * (h2 - h1))
    b = h1 * (1.0 + c) - h0
    if s.criterion == "monotone":   # |H_j|·|1 + K·c_i| <= level·|H_i|·|1 + K·c_j|, i < j
        i, j = np.triu_indices(len(h0), k=1)
        return Bounds(h0[j], b[j], h0[i], b[i], j, e_b=c[i], f_b=c[j]), st0
    ref = abs(ref_steady) if s.criterion == "no-rise" else 1.0
    n = len(h0)
    return Bounds(h0, b, np.full(n, ref, dtype=complex), ref * c, np.arange(n)), st0


def _cause(config: Config, table: GainTable, speed: float, freq_hz: FloatArray, rise: float,
           steady: float) -> int:
    """Why the interpolated schedule fails at ``speed`` (an index into ``stretches.CAUSES``):
    python-control's closed loop with the table's demand gains at Kδθ = 0 and 1 (the loop is
    affine in Kδθ, which ``tests/test_vehicle_system.py`` checks), all the criterion's bounds,
    and the exact solver's definition on them (itself checked against fine scans)."""
    if not np.isfinite(rise):
        return 4
    if steady <= 0:
        return 3
    s = config.sweep
    if rise <= s.tol + SLACK_DB:    # the criterion holds: failing on the steady state alone
        return 5
    g = table.at(speed)
    # the reference is the steady state at the table's gain (frozen: on coupled it moves)
    bounds, _ = response_bounds(config, speed, freq_hz, gains=g, steady=steady)
    least = smallest_admissible_gain(bounds, 10.0 ** (s.tol / 20.0), s.k_max)
    if least is None:
        return 0
    return 1 if g.K_dtheta < least else 2


def _ok_by_definition(config: Config, speed: float) -> bool:
    """Some gain in 0..k_max meets the criterion at ``speed`` [m/s] and the steady state is
    positive: python-control's responses at Kδθ = 0 and 1, the exact solver's definition on
    all the criterion's bounds."""
    s = config.sweep
    freq = frequency_grid(s.band, s.points_per_decade)
    bounds, steady = response_bounds(config, speed, freq)
    found = smallest_admissible_gain(bounds, 10.0 ** (s.tol / 20.0), s.k_max)
    return found is not None and steady > 0


def boundary_by_bisection(config: Config, ok_kmh: float, toward_kmh: float,
                          tol_kmh: float = 1e-5) -> tuple[float, float]:
    """The feasibility boundary next to an ok speed, by plain bisection with python-control.

    From the ok speed ``ok_kmh`` towards ``toward_kmh`` [km/h], whole km/h are tested until one
    is not ok; that step is halved until narrower than ``tol_kmh``. Returns the feasible end
    [km/h] and the least-rise (minimax) gain there [rad/rad] (the exact solver's definition on
    python-control's responses). The reference of :mod:`tiltgain.design.boundary`.
    """
    import math

    from .optimiser import minimum_gain

    step = -1.0 if toward_kmh < ok_kmh else 1.0
    good = float(math.ceil(ok_kmh) if step < 0 else math.floor(ok_kmh))
    bad = good + step
    while _ok_by_definition(config, float(kmh_to_ms(bad))):
        good, bad = bad, bad + step
    while abs(good - bad) > tol_kmh:
        mid = 0.5 * (good + bad)
        if _ok_by_definition(config, float(kmh_to_ms(mid))):
            good = mid
        else:
            bad = mid
    s = config.sweep
    freq = frequency_grid(s.band, s.points_per_decade)
    speed = float(kmh_to_ms(good))
    choice = minimum_gain(response_bounds(config, speed, freq)[0], -200.0, s.k_max)
    return good, choice.gain
