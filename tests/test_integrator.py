"""The pure-Python Dormand-Prince integrator against scipy's RK45 and against exact solutions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tiltgain.nonlinear.integrator import IntegrationError, _step, dense_state, integrate


def _oscillator(omega: float):
    """y'' = -ω² y as a first-order system, with y itself as an extra output."""

    def fun(t, y):
        return [y[1], -omega * omega * y[0], y[0]]

    return fun


def _collect():
    rows: list[tuple[list[float], list[float]]] = []
    return rows, lambda y, f: rows.append((list(y), list(f)))


def test_one_step_and_its_continuous_extension_equal_scipy_rk45():
    """Same coefficients as scipy.integrate.RK45: one step of a given size, and the dense
    output inside it, agree to rounding (an independent implementation of the same method)."""
    from scipy.integrate import RK45

    def fun(t, y):
        return [y[1] + 0.3 * math.sin(t), -4.0 * y[0] - 0.1 * y[1] * abs(y[1]), y[0] * y[1]]

    y0, h = [0.7, -0.2, 0.1], 0.05
    solver = RK45(lambda t, y: np.array(fun(t, y)), 0.0, np.array(y0), 10.0, first_step=h,
                  max_step=h, rtol=1e-3, atol=1e-6)
    assert solver.step() is None and solver.t == pytest.approx(h, rel=1e-15)
    stages = _step(fun, 0.0, y0, fun(0.0, y0), h, h, [1e-6] * 3, 1e-3, range(3))
    y_new = stages[6]
    np.testing.assert_allclose(y_new, solver.y, rtol=1e-14, atol=1e-16)
    k = [fun(0.0, y0), *stages[:6]]
    dense = solver.dense_output()
    for x in (0.0, 0.13, 0.5, 0.91, 1.0):
        np.testing.assert_allclose(dense_state(y0, h, k, x), dense(x * h), rtol=1e-13,
                                   atol=1e-15)


def test_a_whole_run_and_its_samples_agree_with_scipy_rk45_to_the_tolerance():
    """Same method, step-size control and continuous extension: the run and its samples
    follow scipy's solve_ivp(RK45, t_eval=...) to within its tolerance."""
    from scipy.integrate import solve_ivp

    def fun(t, y):     # Van der Pol, mu = 1 (not stiff)
        return [y[1], (1 - y[0] ** 2) * y[1] - y[0]]

    samples = [k * 0.01 for k in range(1, 800)]
    rows, record = _collect()
    seg = integrate(fun, 0.0, [2.0, 0.0], 8.0, samples, record, 1e-8, [1e-10, 1e-10], 1.0)
    ref = solve_ivp(fun, (0.0, 8.0), [2.0, 0.0], method="RK45", rtol=1e-8, atol=1e-10,
                    max_step=1.0, t_eval=[*samples, 8.0])
    np.testing.assert_allclose(seg.y, ref.y[:, -1], rtol=0, atol=1e-6)
    np.testing.assert_allclose([y for y, _ in rows], ref.y[:, :-1].T, rtol=0, atol=1e-6)
    bare = solve_ivp(fun, (0.0, 8.0), [2.0, 0.0], method="RK45", rtol=1e-8, atol=1e-10,
                     max_step=1.0)
    assert abs(seg.steps - (bare.t.size - 1)) <= 2     # the same controller


@pytest.mark.parametrize("rtol", [1e-6, 1e-9])
def test_samples_match_the_exact_solution_and_carry_fun_at_the_sample(rtol):
    omega = 2 * math.pi * 1.3
    samples = [k * 0.005 for k in range(1, 400)]
    rows, record = _collect()
    seg = integrate(_oscillator(omega), 0.0, [1.0, 0.0], 2.0, samples, record, rtol,
                    [rtol * 1e-3] * 2, 0.05)
    assert len(rows) == len(samples) and seg.t == 2.0 and seg.event_at is None
    fun = _oscillator(omega)
    for t, (y, f) in zip(samples, rows, strict=True):
        assert f == fun(t, y)                # the outputs are fun at the sample itself
        assert y[0] == pytest.approx(math.cos(omega * t), abs=50 * rtol)
        assert y[1] == pytest.approx(-omega * math.sin(omega * t), abs=50 * omega * rtol)
    assert seg.y[0] == pytest.approx(math.cos(omega * 2.0), abs=50 * rtol)


def test_samples_cost_no_steps_and_max_step_is_respected():
    """The steps are the same with and without samples (only the evaluations for the
    samples' outputs are added), and none is longer than max_step."""
    fun = _oscillator(5.0)
    samples = [k * 0.001 for k in range(1, 1000)]
    rows, record = _collect()
    with_samples = integrate(fun, 0.0, [1.0, 0.0], 1.0, samples, record, 1e-6, [1e-9] * 2,
                             0.01)
    bare = integrate(fun, 0.0, [1.0, 0.0], 1.0, [], record, 1e-6, [1e-9] * 2, 0.01)
    assert with_samples.steps == bare.steps and with_samples.y == bare.y
    assert with_samples.evaluations - bare.evaluations <= len(samples)
    assert 100 <= bare.steps <= 100 + 6      # 1 s in steps of at most 0.01 s
    assert rows[-1][0][0] == pytest.approx(math.cos(5.0 * 0.999), abs=1e-5)


def test_samples_before_an_event_are_recorded_and_none_after_it():
    omega = 3.0
    samples = [k * 0.01 for k in range(1, 500)]
    rows, record = _collect()
    seg = integrate(_oscillator(omega), 0.0, [0.0, omega], 5.0, samples, record, 1e-9,
                    [1e-12, 1e-12], 0.1, event=lambda y: 0.5 - y[0])
    at = math.asin(0.5) / omega
    assert seg.event_at == pytest.approx(at, abs=1e-9)
    assert len(rows) == sum(1 for s in samples if s <= at)
    for s, (y, _) in zip(samples, rows, strict=False):
        assert y[0] == pytest.approx(math.sin(omega * s), abs=1e-7)


def test_the_segment_end_is_evaluated_from_the_left():
    """An input that jumps at the end of the segment (a breakpoint) does not enter it."""

    def fun(t, y):
        return [0.0 if t < 1.0 else 1e6]

    _, record = _collect()
    seg = integrate(fun, 0.0, [0.0], 1.0, [0.25, 0.5], record, 1e-6, [1e-9], 0.1)
    assert seg.y == [0.0]


def test_an_event_is_located_inside_a_step():
    omega = 3.0
    _, record = _collect()
    seg = integrate(_oscillator(omega), 0.0, [0.0, omega], 5.0, [], record, 1e-9,
                    [1e-12, 1e-12], 0.1, event=lambda y: 0.5 - y[0])
    assert seg.event_at == pytest.approx(math.asin(0.5) / omega, abs=1e-9)


def test_failures_are_named():
    _, record = _collect()
    with pytest.raises(IntegrationError) as info:
        integrate(lambda t, y: [math.inf], 0.0, [0.0], 1.0, [], record, 1e-6, [1e-9], 0.1)
    assert info.value.reason == "non-finite"
    with pytest.raises(IntegrationError) as info:    # blows up in finite time: y' = y²
        integrate(lambda t, y: [y[0] * y[0]], 0.0, [1.0], 2.0, [], record, 1e-6, [1e-9], 0.1)
    assert info.value.reason in ("non-finite", "step") and info.value.t == pytest.approx(1.0,
                                                                                      abs=1e-3)
    with pytest.raises(IntegrationError) as info:
        integrate(lambda t, y: [-y[0]], 0.0, [1.0], 100.0, [], record, 1e-6, [1e-9], 1e-3,
                  deadline=0.0)
    assert info.value.reason == "time"
