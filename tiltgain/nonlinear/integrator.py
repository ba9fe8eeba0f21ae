"""Adaptive explicit Runge-Kutta integration over plain floats (Dormand and Prince's 5(4) pair).

The non-linear model has twelve states of scalar arithmetic: numpy's per-call overhead would
cost more than the arithmetic, so the method is written over Python lists and floats. It is
the pair scipy calls ``RK45``, with the same coefficients, error norm, step-size controller and
first-step selection (E. Hairer, S. P. Nørsett, G. Wanner, *Solving Ordinary Differential
Equations I*, 2nd ed., section II.4-5). ``tests/test_integrator.py`` checks it step for step
against ``scipy.integrate.RK45`` and against analytic solutions.

Two differences from ``solve_ivp``:

- **Samples come from the continuous extension, with their outputs.** Steps are chosen by the
  error controller and ``max_step`` alone, never shortened to land on a sample (so the samples
  cost no steps: a run sampled at 200 Hz takes the steps of one sampled not at all). A sample
  inside a step is the method's 4th-order continuous extension there, as ``solve_ivp``'s
  ``t_eval`` gives it, and its outputs are one evaluation of ``fun`` at that state; a sample on
  a step's end is that end and its last stage (FSAL).
- **The right-hand side may carry outputs.** ``fun(t, y)`` returns a sequence whose first
  ``len(y)`` entries are dy/dt; any further entries (algebraic outputs of the model) are ignored
  by the method and handed back at the samples.

A segment is integrated on [t0, t_end): the two stages at the end of a step that ends on
``t_end`` (the method's sixth and seventh) are evaluated at the float just below it, so that an
input that jumps at ``t_end`` (a breakpoint of the manoeuvre, where the caller restarts) does
not leak into the segment.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

__all__ = ["Fun", "Record", "IntegrationError", "Segment", "integrate", "dense_state"]

Fun = Callable[[float, list[float]], Sequence[float]]
"""``fun(t [s], y) -> [dy/dt..., outputs...]``."""

# Dormand-Prince 5(4): nodes, stages, 5th-order weights, error weights (scipy's RK45.E), and
# the 4th-order continuous extension (scipy's RK45.P, by column).
_C2, _C3, _C4, _C5 = 1 / 5, 3 / 10, 4 / 5, 8 / 9
_A21 = 1 / 5
_A31, _A32 = 3 / 40, 9 / 40
_A41, _A42, _A43 = 44 / 45, -56 / 15, 32 / 9
_A51, _A52, _A53, _A54 = 19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729
_A61, _A62, _A63, _A64, _A65 = (9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176,
                                -5103 / 18656)
_B1, _B3, _B4, _B5, _B6 = 35 / 384, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84
_E1, _E3, _E4, _E5, _E6, _E7 = (-71 / 57600, 71 / 16695, -71 / 1920, 17253 / 339200,
                                -22 / 525, 1 / 40)
_P = ((1.0, -8048581381 / 2820520608, 8663915743 / 2820520608,
       -12715105075 / 11282082432),
      (0.0, 131558114200 / 32700410799, -68118460800 / 10900136933,
       87487479700 / 32700410799),
      (0.0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072),
      (0.0, 127303824393 / 49829197408, -318862633887 / 49829197408,
       701980252875 / 199316789632),
      (0.0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844),
      (0.0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423))
"""Rows: stages 1, 3, 4, 5, 6, 7 (stage 2 has none); columns: powers 1-4 of the fraction."""

_SAFETY, _MIN_FACTOR, _MAX_FACTOR, _EXPONENT = 0.9, 0.2, 10.0, -1 / 5
_STRETCH = 1 + 1e-9
"""A step may end on the segment's end this little (relatively) beyond the proposed or largest
step: a segment of a whole number of ``max_step`` differs from it by rounding."""
_CHECK_EVERY = 64
"""Steps between two looks at the wall clock."""


class IntegrationError(Exception):
    """The integration cannot go on.

    Attributes
    ----------
    reason : str
        ``"time"`` (past the deadline), ``"non-finite"`` (the right-hand side gives inf or NaN
        however small the step) or ``"step"`` (the step size fell below ten floats of t).
    t : float
        Where it stopped [s].
    """

    def __init__(self, reason: str, t: float):
        super().__init__(f"{reason} at t = {t:.6g}")
        self.reason = reason
        self.t = t


Record = Callable[[list[float], Sequence[float]], None]
"""``record(y, fun(t, y))`` at each sample time, in order."""


@dataclass
class Segment:
    """What :func:`integrate` gives.

    Attributes
    ----------
    t : float
        Where the integration ended [s]: ``t_end``, or the event.
    y : list of float
        The state there (at the step's end point when an event ended it).
    event_at : float or None
        When ``event`` changed sign [s], or None.
    steps, evaluations : int
        Accepted steps and calls of ``fun``.
    """

    t: float
    y: list[float]
    event_at: float | None
    steps: int
    evaluations: int


def _rms(values: Sequence[float]) -> float:
    return math.sqrt(math.fsum(x * x for x in values) / len(values))


def _first_step(fun: Fun, t0: float, y0: list[float], f0: Sequence[float], span: float,
                max_step: float, rtol: float, atol: Sequence[float]) -> float:
    """Hairer's starting step, as scipy's ``select_initial_step`` for order 4."""
    scale = [a + abs(y) * rtol for y, a in zip(y0, atol, strict=False)]
    d0 = _rms([y / s for y, s in zip(y0, scale, strict=False)])
    d1 = _rms([f / s for f, s in zip(f0, scale, strict=False)])
    h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
    h0 = min(h0, span)
    y1 = [y + h0 * f for y, f in zip(y0, f0, strict=False)]
    f1 = fun(t0 + h0, y1)
    d2 = _rms([(b - a) / s for a, b, s in zip(f0, f1, scale, strict=False)]) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1 / 5)
    return min(100 * h0, h1, span, max_step)


def dense_state(y: list[float], h: float, stages: Sequence[Sequence[float]], x: float,
                ) -> list[float]:
    """The continuous extension inside a step: the state at ``t + x·h`` (0 <= x <= 1).

    Parameters
    ----------
    y : list of float
        State at the step's start.
    h : float
        Step size [s].
    stages : sequence of 7 sequences
        The stage derivatives k1-k7 of the step.
    x : float
        Fraction of the step.
    """
    k1, _, k3, k4, k5, k6, k7 = stages
    hx = h * x
    w1, w3, w4, w5, w6, w7 = (hx * (p0 + x * (p1 + x * (p2 + x * p3)))   # Horner in x
                              for p0, p1, p2, p3 in _P)
    return [yi + w1 * a + w3 * b + w4 * c + w5 * d + w6 * e + w7 * f
            for yi, a, b, c, d, e, f in zip(y, k1, k3, k4, k5, k6, k7, strict=False)]


def _event_time(event: Callable[[list[float]], float], t: float, t_new: float, y: list[float],
                stages: Sequence[Sequence[float]], g_lo: float) -> float:
    """Where ``event`` changes sign in the step from ``t`` to ``t_new`` (bisection of the
    continuous extension down to a few floats of t) [s]."""
    h = t_new - t
    lo, hi = t, t_new
    while True:
        mid = lo + 0.5 * (hi - lo)
        if not lo < mid < hi or hi - lo <= 4 * 2.2e-16 * max(abs(hi), 1.0):
            return hi
        g_mid = event(dense_state(y, h, stages, (mid - t) / h))
        if (g_mid <= 0 <= g_lo) or (g_mid >= 0 >= g_lo):
            hi = mid
        else:
            lo, g_lo = mid, g_mid


def _step(fun: Fun, t: float, y: list[float], k1: Sequence[float], h: float, t_eval: float,
          atol: list[float], rtol: float, idx: range) -> tuple[Sequence[float], Sequence[float],
                                                              Sequence[float], Sequence[float],
                                                              Sequence[float], Sequence[float],
                                                              list[float], float]:
    """One Dormand-Prince step of size ``h``: the stages k2-k7, the new state and the RMS
    norm of the error estimate scaled by the tolerances (< 1: accept). The two stages at the
    step's end (k6 and k7) are evaluated at ``t_eval``; ``idx`` is ``range(len(y))``
    (indexing is cheaper than zipping here)."""
    a = h * _A21
    k2 = fun(t + _C2 * h, [y[i] + a * k1[i] for i in idx])
    a, b = h * _A31, h * _A32
    k3 = fun(t + _C3 * h, [y[i] + a * k1[i] + b * k2[i] for i in idx])
    a, b, c = h * _A41, h * _A42, h * _A43
    k4 = fun(t + _C4 * h, [y[i] + a * k1[i] + b * k2[i] + c * k3[i] for i in idx])
    a, b, c, d = h * _A51, h * _A52, h * _A53, h * _A54
    k5 = fun(t + _C5 * h, [y[i] + a * k1[i] + b * k2[i] + c * k3[i] + d * k4[i] for i in idx])
    a, b, c, d, e = h * _A61, h * _A62, h * _A63, h * _A64, h * _A65
    k6 = fun(t_eval, [y[i] + a * k1[i] + b * k2[i] + c * k3[i] + d * k4[i] + e * k5[i]
                      for i in idx])
    a, b, c, d, e = h * _B1, h * _B3, h * _B4, h * _B5, h * _B6
    y_new = [y[i] + a * k1[i] + b * k3[i] + c * k4[i] + d * k5[i] + e * k6[i] for i in idx]
    k7 = fun(t_eval, y_new)
    a, b, c, d, e, f = h * _E1, h * _E3, h * _E4, h * _E5, h * _E6, h * _E7
    total = 0.0
    for i in idx:
        big = abs(y[i])
        new = abs(y_new[i])
        err = ((a * k1[i] + b * k3[i] + c * k4[i] + d * k5[i] + e * k6[i] + f * k7[i])
               / (atol[i] + (big if big > new else new) * rtol))
        total += err * err
    return k2, k3, k4, k5, k6, k7, y_new, math.sqrt(total / len(idx))


def integrate(fun: Fun, t0: float, y0: Sequence[float], t_end: float,
              samples: Sequence[float], record: Record, rtol: float, atol: Sequence[float],
              max_step: float, event: Callable[[list[float]], float] | None = None,
              deadline: float | None = None, f0: Sequence[float] | None = None) -> Segment:
    """Integrate ``y' = fun(t, y)`` from ``t0`` to ``t_end``, recording every sample.

    Parameters
    ----------
    fun : callable
        ``fun(t, y)``; its first ``len(y0)`` entries are dy/dt, any further ones outputs.
    t0, t_end : float
        The segment [s], ``t0 < t_end``.
    y0 : sequence of float
        State at ``t0``.
    samples : sequence of float
        Sample times in (t0, t_end), increasing [s], taken from the continuous extension
        (they do not change the steps).
    record : callable
        ``record(y, f)`` is called at each sample, in order, with the state and ``fun``
        there; when an event ends the run, for the samples up to the event.
    rtol : float
        Relative tolerance of the local error.
    atol : sequence of float
        Absolute tolerance of each state.
    max_step : float
        Largest step [s].
    event : callable, optional
        ``event(y) -> float``; the integration ends where it changes sign (terminal), located
        by bisection of the continuous extension.
    deadline : float, optional
        ``time.monotonic()`` after which :class:`IntegrationError` ("time") is raised.
    f0 : sequence of float, optional
        ``fun(t0, y0)``, if the caller has it.

    Returns
    -------
    Segment

    Raises
    ------
    IntegrationError
        Past the deadline, a derivative that is not finite however small the step, or a step
        size below ten floats of t.
    """
    y = [float(v) for v in y0]
    n = len(y)
    idx = range(n)
    atol = [float(a) for a in atol]
    evaluations = 0
    k1 = fun(t0, y) if f0 is None else f0
    evaluations += f0 is None
    if not all(math.isfinite(v) for v in k1[:n]):
        raise IntegrationError("non-finite", t0)
    h_abs = _first_step(fun, t0, y, k1, t_end - t0, max_step, rtol, atol)
    evaluations += 1
    g_old = event(y) if event is not None else 0.0
    t_last = math.nextafter(t_end, t0)       # where the segment's end is evaluated
    pending = [float(s) for s in samples if t0 < s < t_end]
    k_sample, n_samples = 0, len(pending)
    steps = 0
    t = t0
    while t < t_end:
        if deadline is not None and steps % _CHECK_EVERY == 0 and time.monotonic() > deadline:
            raise IntegrationError("time", t)
        min_step = 10 * (math.nextafter(t, math.inf) - t)
        h_abs = max_step if h_abs > max_step else (min_step if h_abs < min_step else h_abs)
        rejected = False
        trials_finite = True
        while True:
            if h_abs < min_step:
                raise IntegrationError("step" if trials_finite else "non-finite", t)
            dist = t_end - t
            if dist <= h_abs * _STRETCH:      # the segment's end, give or take a float
                h, t_new = dist, t_end
            elif 2 * h_abs > dist:            # no sliver of a last step
                h = 0.5 * dist
                t_new = t + h
            else:
                h, t_new = h_abs, t + h_abs
            t_eval = t_last if t_new == t_end else t_new
            try:
                k2, k3, k4, k5, k6, k7, y_new, norm = _step(fun, t, y, k1, h, t_eval, atol,
                                                            rtol, idx)
            except (ValueError, ArithmeticError):   # math domain, overflow, 1/0
                norm = math.nan
            evaluations += 6
            if norm < 1.0:
                factor = _SAFETY * norm ** _EXPONENT if norm else _MAX_FACTOR
                if factor > _MAX_FACTOR:
                    factor = _MAX_FACTOR
                if rejected and factor > 1.0:
                    factor = 1.0
                h_next = h * factor
                # A step shortened to land on the segment's end says nothing against the
                # step the controller had proposed.
                h_abs = h_next if h == h_abs else max(h_next, h_abs)
                break
            if not norm < math.inf:  # NaN or inf: a trial state out of range, shrink
                norm, trials_finite = 1e10, False
            h_abs = h * max(_MIN_FACTOR, _SAFETY * norm ** _EXPONENT)
            rejected = True
        steps += 1
        stages = (k1, k2, k3, k4, k5, k6, k7)
        end, at = t_new, None
        if event is not None:
            g_new = event(y_new)
            if (g_old <= 0 <= g_new) or (g_old >= 0 >= g_new):
                at = _event_time(event, t, t_new, y, stages, g_old)
                end = at
            g_old = g_new
        while k_sample < n_samples and pending[k_sample] <= end:
            s = pending[k_sample]
            if s == t_new:
                record(y_new, k7)
            else:
                y_s = dense_state(y, h, stages, (s - t) / h)
                record(y_s, fun(s, y_s))
                evaluations += 1
            k_sample += 1
        if at is not None:
            return Segment(at, y_new, at, steps, evaluations)
        t, y, k1 = t_new, y_new, k7
    return Segment(t, y, None, steps, evaluations)
