"""Slow, obvious implementations that the fast code is checked against (tests, benchmarks).

Nothing here exploits the affine structure of the closed loop: every gain gets its own
python-control system (:func:`tiltgain.linear.vehicle_system.closed_loop`) and its own
``control.frequency_response``; the gain is found by scanning and then bisecting.
"""

from __future__ import annotations

import numpy as np

from ..config import Config
from ..linear.vehicle_system import closed_loop
from .sweep import frequency_grid


def closed_loop_ay(config: Config, speed: float, gain: float, freq_hz: np.ndarray):
    """ay/ayd on ``freq_hz`` and at s = 0 from python-control, for one gain.

    Returns
    -------
    response : ndarray
        Complex ay/ayd at ``freq_hz``.
    steady : float
        ay/ayd at s = 0.
    """
    import control

    sys = closed_loop(config.vehicle, speed, gain)
    resp = control.frequency_response(sys, 2 * np.pi * np.asarray(freq_hz)).complex
    return resp[0, 0], float(np.real(sys.dcgain()[0, 0]))


def criterion_excess_db(criterion: str, h: np.ndarray, steady: float, tol_db: float) -> float:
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
    return 20.0 * np.log10(worst) - tol_db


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
