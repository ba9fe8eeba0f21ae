"""The non-linear model compiled with numba: the same equations, integrated in machine code.

Optional (``pip install 'tiltgain[fast]'``): without numba every run takes the Python path of
:mod:`tiltgain.nonlinear.integrator`, and nothing here is imported.

What is compiled, and from where:

* **The equations are not written again.** :func:`~tiltgain.nonlinear.equations.vehicle_rates`,
  the tyre, valve and chamber laws, the SDTC controller
  (:func:`~tiltgain.nonlinear.commands.sdtc_demands`) and the manoeuvre signals
  (:func:`~tiltgain.nonlinear.signal_values.step_at` ...) are plain functions of floats and
  tuples; :mod:`tiltgain.nonlinear.kernels` registers those very functions with numba
  (``register_jitable``), so the compiled right-hand side is their source, compiled.
* **The integrator is the Dormand-Prince 5(4) method of**
  :mod:`tiltgain.nonlinear.integrator`, **with its coefficients** (imported from there), in
  the same order of floating-point operations: its error norm, step-size controller, first
  step (``math.fsum`` as an exactly rounded sum), continuous extension, roll-over event and
  samples. Python's integrator is kept as the reference: ``tests/test_compiled.py`` runs both
  on every bundled manoeuvre and asserts the trajectories equal **bit for bit**, which they
  are because both evaluate the same IEEE-754 operations in the same order and call the same
  C library for sin, cos, atan, atan2, tan and pow (numba's default, without ``fastmath``;
  a chirp's ``x**2`` through glibc's ``powf64``, :data:`~tiltgain.nonlinear.kernels.EXACT_POW`).
* The wall-clock limit is looked at between bursts of 64 steps, as the Python integrator looks
  at it every 64 steps.

A compiled run needs an SDTC command driven by a manoeuvre's signal
(:class:`~tiltgain.nonlinear.commands.SdtcCommand`); open-loop commands (the section 5 chirps
of ``compare-models``) run in Python. The first use in a process loads the compiled code from
numba's cache (``cache=True``: compiled once per machine, 10-20 s; the cache's stamp carries a
digest of the model code, :func:`~tiltgain.nonlinear.kernels.mark_cache`), about 0.6 s,
which is why :func:`~tiltgain.nonlinear.engine.choose_engine` keeps short jobs in Python.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from functools import cache
from typing import Any

import numpy as np

from . import integrator as rk
from .integrator import IntegrationError, Segment

__all__ = ["available", "CompiledEquations", "SIGNAL_KINDS"]

SIGNAL_KINDS = {"step": 0, "piecewise": 1, "sine": 2, "chirp": 3}
"""The code of each manoeuvre signal type in the compiled right-hand side."""

_BURST = rk._CHECK_EVERY
"""Steps between two looks at the wall clock (as the Python integrator)."""


@cache
def available() -> bool:
    """Whether numba is installed (the ``fast`` extra); looked up, not imported."""
    import importlib.util

    return importlib.util.find_spec("numba") is not None


@cache
def _compile() -> Any:
    """The compiled kernels (imported, and loaded from numba's cache, once a process)."""
    from . import kernels

    return kernels


class CompiledEquations:
    """The equations of one vehicle at one speed under an SDTC command, compiled.

    Callable as ``f(t, y) -> tuple`` (the 12 derivatives, then the outputs), as
    :meth:`~tiltgain.nonlinear.vehicle.NonlinearVehicle.equations` gives them, and with
    :meth:`integrate` in place of :func:`tiltgain.nonlinear.integrator.integrate`.

    Parameters
    ----------
    model : NonlinearVehicle
    command : SdtcCommand
        Driven by a step, piecewise, sine or chirp signal.
    """

    def __init__(self, model: Any, command: Any):
        from .vehicle import N_STATES, OUTPUTS

        kernels = _compile()
        self._rhs, self._first_step, self._advance = (kernels.rhs, kernels.first_step,
                                                      kernels.advance)
        self._codes = kernels.PAUSED, kernels.STEP, kernels.NON_FINITE, kernels.EVENT
        k, front, rear, valve_law, chamber_law = model.constants()
        signal = command.signal
        kind = SIGNAL_KINDS[signal.type]
        sig = [0.0] * 5
        times = values = np.zeros(1)
        if signal.type == "step":
            sig[:3] = signal.amplitude, signal.start, signal.rise
        elif signal.type == "piecewise":
            times = np.array([float(p[0]) for p in signal.points])
            values = np.array([float(p[1]) for p in signal.points])
        elif signal.type == "sine":
            sig[:3] = signal.amplitude, signal.frequency, signal.start
        else:
            sig[:] = signal.amplitude, signal.f0, signal.f1, signal.start, signal.length
        gains = (command.to_ayd, 1.0 if command.demand_is_steering_wheel else 0.0,
                 command.K_delta_d, command.K_theta_d, command.K_dtheta)
        self._model = (tuple(float(x) for x in k), tuple(float(x) for x in front),
                       tuple(float(x) for x in rear), tuple(float(x) for x in valve_law),
                       tuple(float(x) for x in chamber_law), tuple(float(x) for x in gains),
                       kind, tuple(float(x) for x in sig), times, values)
        self.level = float(model.roll_over_angle)
        self._n_states = N_STATES
        self._n_rates = N_STATES + len(OUTPUTS)

    def __call__(self, t: float, y: Sequence[float]) -> tuple[float, ...]:
        out = np.empty(self._n_rates)
        self._rhs(float(t), np.asarray(y, dtype=float), self._model, out)
        return tuple(out.tolist())

    def integrate(self, t0: float, y0: Sequence[float], t_end: float,
                  samples: Sequence[float], record: Any, rtol: float, atol: Sequence[float],
                  max_step: float, deadline: float | None = None,
                  f0: Sequence[float] | None = None) -> Segment:
        """:func:`tiltgain.nonlinear.integrator.integrate` with the roll-over event
        (``|φ|`` reaching the roll-over angle), compiled; ``record.extend(states, rates)``
        receives the samples."""
        n = self._n_states
        y = np.array([float(v) for v in y0])
        evaluations = 0
        if f0 is None:
            k1: np.ndarray = np.array(self(t0, y.tolist()), dtype=float)
            evaluations += 1
        else:
            k1 = np.array([float(v) for v in f0])
        if not np.all(np.isfinite(k1[:n])):
            raise IntegrationError("non-finite", t0)
        atol_a = np.array([float(a) for a in atol])
        h_abs = self._first_step(float(t0), y, k1, float(t_end - t0), float(max_step),
                                 float(rtol), atol_a, self._model)
        evaluations += 1
        g_old = self.level - abs(float(y[8]))
        pending = np.asarray(samples, dtype=float).reshape(-1)
        pending = pending[(pending > t0) & (pending < t_end)]
        states = np.empty((pending.size, n))
        rates = np.empty((pending.size, self._n_rates))
        state = np.array([float(t0), h_abs, g_old, 0.0, 0.0, float(evaluations), math.nan])
        t_last = math.nextafter(t_end, t0)
        paused, too_small, non_finite, event = self._codes
        while True:
            if deadline is not None and time.monotonic() > deadline:
                raise IntegrationError("time", float(state[0]))
            code = self._advance(state, y, k1, float(t_end), t_last, pending, states, rates,
                                 float(rtol), atol_a, float(max_step), self.level,
                                 self._model, _BURST)
            if code != paused:
                break
        taken = int(state[3])
        if taken:
            record.extend(states[:taken], rates[:taken])
        if code == too_small:
            raise IntegrationError("step", float(state[0]))
        if code == non_finite:
            raise IntegrationError("non-finite", float(state[0]))
        steps, evaluations = int(state[4]), int(state[5])
        if code == event:
            at = float(state[6])
            return Segment(at, y.tolist(), at, steps, evaluations)
        return Segment(float(state[0]), y.tolist(), None, steps, evaluations)
