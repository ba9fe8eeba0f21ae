"""Linear against non-linear model, as in section 5 of the paper (figures 12 and 14-19).

Three chirps from rest at one speed, each through both models:

``steer``
    the steering wheel swept at ±45° (0.785 rad), so δf = Rw·δw, with no tilt demand
    (figures 14-15);
``tilt``
    the tilt demand swept at ±10° (0.175 rad) with the front wheel straight (figures 16-17);
    its tilt angle, full non-linear hydraulics against the linear tilt loop, is figure 12;
``combined``
    the steering-wheel sweep turned into ayd by eq 5 and into δf = Kδd·ayd and θd = Kθd·ayd by
    the kinematic law of eq 6, whatever the file's law: the paper's DTC, δf = Rw·δw with the
    tilt demand of eq 4 (figures 18-19, "normal operating conditions").

The sweep runs from f0 to f1 (default 0.1-2 Hz) over the chirp length (default 10 s, which ends
the sweep at a zero crossing). The fit of each output is the normalised RMS error
``rms(nonlinear − linear)/rms(linear)``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..argument_rules import check_chirps, check_speed, check_time_limit, chirp_amplitude, one_speed
from ..config import Config
from ..linear.controller import demand_gains, lateral_acceleration_demand
from ..linear.tilt_actuator import tilt_time_constant
from ..linear.time_response import LinearTimeResponse, linear_time_response, padded_length
from .manoeuvre import ChirpSignal
from .trajectory import Trajectory
from .vehicle import open_loop_command, simulate

__all__ = ["OUTPUTS", "FIT_RANGE", "PAPER_STEER_AMPLITUDE", "PAPER_TILT_AMPLITUDE",
           "ChirpComparison", "TiltFit", "ModelComparison", "compare_models", "first_order_fit",
           "lag_response", "nrms"]

PAPER_STEER_AMPLITUDE = math.radians(45.0)
"""The steering-wheel chirp's amplitude of the paper's section 5 [rad]: ``steer_amplitude``
may be 0.01-10 times it (:data:`tiltgain.argument_rules.CHIRP_SCALE`, ``--scale``)."""
PAPER_TILT_AMPLITUDE = math.radians(10.0)
"""The tilt-demand chirp's amplitude of section 5 [rad], likewise for ``tilt_amplitude``."""

DTC_LAW = "kinematic"
"""The paper's DTC steers by eq 6, δd = L·ayd/V², i.e. δf = Rw·δw (as design.sweep.DTC_LAW)."""

OUTPUTS = ("a_y", "dF_z", "theta")
"""Outputs compared: lateral acceleration [m/s²], load transfer [N], tilt [rad]."""


@dataclass(frozen=True)
class ChirpComparison:
    """One chirp through both models.

    Attributes
    ----------
    name : str
        ``"steer"``, ``"tilt"`` or ``"combined"``.
    title : str
        What was swept, in words, with the paper's figures.
    linear : LinearTimeResponse
    nonlinear : Trajectory
    delta_f, theta_d : ndarray
        The inputs both models saw [rad].
    nrms : dict
        Output name -> normalised RMS error [1].
    rolled_over_at : float or None
        When the non-linear vehicle rolled over [s], or None. The non-linear run ends there,
        and ``linear``, ``delta_f`` and ``theta_d`` are cut to the same time, so that every
        array and error covers only the time both runs exist.
    """

    name: str
    title: str
    linear: LinearTimeResponse
    nonlinear: Trajectory
    delta_f: np.ndarray
    theta_d: np.ndarray
    nrms: dict[str, float]
    rolled_over_at: float | None = None


@dataclass(frozen=True)
class TiltFit:
    """The non-linear tilt response to the tilt chirp against first-order lags (figure 12).

    Attributes
    ----------
    tau_eq57 : float
        The linear design's time constant, eq 57 [s].
    nrms_eq57 : float
        Normalised RMS error of eq 57's lag against the non-linear tilt [1], normalised as
        ``nrms_best`` (by the non-linear tilt), so the two compare; the design model's own
        tilt error is the tilt chirp's ``theta``.
    tau_best : float
        Time constant of the best-fitting lag 1/(1 + τs) [s].
    nrms_best : float
        Its normalised RMS error [1].
    fit : ndarray
        The best-fitting lag's response [rad].
    """

    tau_eq57: float
    nrms_eq57: float
    tau_best: float
    nrms_best: float
    fit: np.ndarray


@dataclass(frozen=True)
class ModelComparison:
    """The three chirps of section 5 through both models at one speed.

    Attributes
    ----------
    speed : float
        Forward speed [m/s].
    f0, f1 : float
        Start and end frequency of the sweep [Hz].
    length : float
        Duration of the sweep [s].
    cases : tuple of ChirpComparison
        ``steer``, ``tilt`` and ``combined``.
    tilt_fit : TiltFit
    """

    speed: float
    f0: float
    f1: float
    length: float
    cases: tuple[ChirpComparison, ...]
    tilt_fit: TiltFit

    @property
    def rolled_over(self) -> dict[str, float]:
        """Chirp name -> when the non-linear vehicle rolled over [s], for those that did."""
        return {c.name: c.rolled_over_at for c in self.cases if c.rolled_over_at is not None}

    def case(self, name: str) -> ChirpComparison:
        """The chirp called ``name``."""
        return next(c for c in self.cases if c.name == name)


def lag_response(t: np.ndarray, demand: np.ndarray, tau: float) -> np.ndarray:
    """Response of 1/(1 + τs) from rest to a uniformly sampled ``demand`` (by FFT)."""
    size = padded_length(t.size)
    s = 2j * np.pi * np.fft.rfftfreq(size, t[1] - t[0])
    return np.fft.irfft(np.fft.rfft(demand, size) / (1.0 + tau * s), size)[: t.size]


FIT_RANGE = (0.005, 5.0)
"""Time constants searched by :func:`first_order_fit` [s]."""


def first_order_fit(t: np.ndarray, demand: np.ndarray, response: np.ndarray,
                    ) -> tuple[float, float, np.ndarray]:
    """The lag 1/(1 + τs) that best fits ``response`` to ``demand`` (least squares).

    The error is taken on 41 time constants spaced evenly in log τ over :data:`FIT_RANGE`,
    and the best of them refined by golden-section search in log τ to 1e-6 (no scipy: its
    optimiser's import would cost more than the search).

    Returns
    -------
    tau : float
        Best time constant [s], searched in 0.005-5 s.
    error : float
        Its normalised RMS error [1].
    fit : ndarray
        The fitted response.
    """
    def error(log_tau: float) -> float:
        return nrms(lag_response(t, demand, math.exp(log_tau)), response)

    lo, hi = math.log(FIT_RANGE[0]), math.log(FIT_RANGE[1])
    grid = [lo + (hi - lo) * k / 40 for k in range(41)]
    errors = [error(x) for x in grid]
    best = min(range(41), key=lambda k: (not errors[k] < math.inf, errors[k]))
    a, b = grid[max(best - 1, 0)], grid[min(best + 1, 40)]
    ratio = (math.sqrt(5.0) - 1.0) / 2.0
    c, d = b - ratio * (b - a), a + ratio * (b - a)
    e_c, e_d = error(c), error(d)
    while b - a > 1e-6:
        if e_c < e_d:
            b, d, e_d = d, c, e_c
            c = b - ratio * (b - a)
            e_c = error(c)
        else:
            a, c, e_c = c, d, e_d
            d = a + ratio * (b - a)
            e_d = error(d)
    tau = float(math.exp(0.5 * (a + b)))
    fit = lag_response(t, demand, tau)
    return tau, nrms(fit, response), fit


def _scaled(at: Callable[[float], float], factor: float) -> Callable[[float], float]:
    """``factor·at(t)``, or 0 when the factor is 0."""
    if not factor:
        return lambda t: 0.0
    return lambda t: factor * at(t)


def nrms(nonlinear: np.ndarray, linear: np.ndarray) -> float:
    """rms(nonlinear − linear)/rms(linear) [1]."""
    scale = math.sqrt(float(np.mean(np.square(linear))))
    if scale == 0.0:
        return math.nan    # nothing to compare with (e.g. the tilt under a steer-only input)
    return math.sqrt(float(np.mean(np.square(nonlinear - linear)))) / scale


def compare_models(config: Config, speed: float, f0: float = 0.1, f1: float = 2.0,
                   length: float = 10.0, steer_amplitude: float = PAPER_STEER_AMPLITUDE,
                   tilt_amplitude: float = PAPER_TILT_AMPLITUDE,
                   time_limit: float | None = None,
                   on_case: Callable[[ChirpComparison], None] | None = None,
                   progress: Callable[[int, int, str], None] | None = None,
                   ) -> ModelComparison:
    """Run the three chirps of section 5 through the linear and the non-linear model.

    Parameters
    ----------
    config : Config
    speed : float
        Forward speed [m/s].
    f0, f1 : float
        Start and end frequency of the sweep [Hz].
    length : float
        Duration of the sweep [s].
    steer_amplitude : float
        Steering-wheel amplitude [rad] (paper: 45°).
    tilt_amplitude : float
        Tilt-demand amplitude [rad] (paper: 10°).
    time_limit : float, optional
        Longest wall-clock time of each integration [s].
    on_case : callable, optional
        Called with each chirp as soon as both models have run it (``steer``, ``tilt``,
        ``combined``), e.g. to start drawing it while the next one computes.
    progress : callable, optional
        Called as ``progress(i, 3, "<name> chirp")`` before each chirp.

    Returns
    -------
    ModelComparison

    Raises
    ------
    ConfigError
        Naming the argument, under the rules of ``tiltgain compare-models``
        (:mod:`tiltgain.argument_rules`): ``speed`` outside
        :data:`tiltgain.params.SPEED_RANGE_KMH`, ``f0``/``f1``/``length`` outside a manoeuvre
        file's ranges, an amplitude outside 0.01-10 times the paper's, ``time_limit`` not a
        number of seconds > 0.
    """
    speed = check_speed(one_speed(speed), "speed")
    check_chirps(f0, f1, length, 1.0, ("f0", "f1", "length", "scale"))
    steer_amplitude = chirp_amplitude(steer_amplitude, PAPER_STEER_AMPLITUDE, "steer_amplitude")
    tilt_amplitude = chirp_amplitude(tilt_amplitude, PAPER_TILT_AMPLITUDE, "tilt_amplitude")
    check_time_limit(time_limit, "time_limit")
    v = config.vehicle
    rate = v.nonlinear.sample_rate
    t = np.linspace(0.0, length, int(round(length * rate)) + 1)
    gains = demand_gains(v, speed, DTC_LAW)
    to_ayd = float(lateral_acceleration_demand(1.0, speed, v))

    wheel = ChirpSignal(steer_amplitude, f0, f1, 0.0, length)
    tilt = ChirpSignal(tilt_amplitude, f0, f1, 0.0, length)
    # Each chirp drives δf and θd in proportion to one signal: (signal, δf/signal, θd/signal).
    cases = (
        ("steer", f"steering wheel ±{math.degrees(steer_amplitude):.3g}° (δf = Rw·δw), no "
                  "tilt demand (figures 14-15)", wheel, v.controller.R_w, 0.0),
        ("tilt", f"tilt demand ±{math.degrees(tilt_amplitude):.3g}°, front wheel straight "
                 "(figures 12, 16-17)", tilt, 0.0, 1.0),
        ("combined", f"steering wheel ±{math.degrees(steer_amplitude):.3g}° through eq 5 and "
                     "the kinematic law of eq 6: DTC, δf = Rw·δw (figures 18-19)",
         wheel, gains.K_delta_d * to_ayd, gains.K_theta_d * to_ayd),
    )
    out = []
    for step, (name, title, signal, to_steer, to_tilt) in enumerate(cases, start=1):
        if progress is not None:
            progress(step, len(cases), f"{name} chirp, both models")
        x = signal.value(t)
        delta_f = to_steer * x if to_steer else np.zeros(t.size)
        theta_d = to_tilt * x if to_tilt else np.zeros(t.size)
        lin = linear_time_response(v, speed, t, delta_f=delta_f, theta_d=theta_d)
        command = open_loop_command(_scaled(signal.at, to_steer), _scaled(signal.at, to_tilt))
        traj = simulate(v, speed, command, length, label=name,
                        context=f"compare-models, {name} chirp", time_limit=time_limit)
        n = len(traj.t)          # shorter than t when the vehicle rolled over
        lin = LinearTimeResponse(t=lin.t[:n], a_y=lin.a_y[:n], dF_z=lin.dF_z[:n],
                                 theta=lin.theta[:n])
        delta_f, theta_d = delta_f[:n], theta_d[:n]
        errors = {k: nrms(getattr(traj, k), getattr(lin, k)) for k in OUTPUTS}
        out.append(ChirpComparison(name=name, title=title, linear=lin, nonlinear=traj,
                                   delta_f=delta_f, theta_d=theta_d, nrms=errors,
                                   rolled_over_at=traj.rolled_over_at))
        if on_case is not None:
            on_case(out[-1])
    tilt_case = out[1]
    if len(tilt_case.linear.t) >= 3:
        tau_best, nrms_best, fit = first_order_fit(tilt_case.linear.t, tilt_case.theta_d,
                                                   tilt_case.nonlinear.theta)
    else:                        # rolled over at once: nothing to fit
        tau_best, nrms_best, fit = math.nan, math.nan, np.zeros(len(tilt_case.linear.t))
    tau57 = tilt_time_constant(v.hydraulics)
    # eq 57's lag itself, as the best lag is measured (the design's tilt is the tilt case's)
    nrms57 = (nrms(lag_response(tilt_case.linear.t, tilt_case.theta_d, tau57),
                   tilt_case.nonlinear.theta) if len(tilt_case.linear.t) >= 3 else math.nan)
    tilt_fit = TiltFit(tau_eq57=tau57, nrms_eq57=nrms57, tau_best=tau_best,
                       nrms_best=nrms_best, fit=fit)
    return ModelComparison(speed=float(speed), f0=f0, f1=f1, length=length, cases=tuple(out),
                           tilt_fit=tilt_fit)
