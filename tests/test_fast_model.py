"""The fast non-linear model against the reference implementation it replaced.

``tiltgain.nonlinear.reference`` is the code of the model before the fast path (the equations
through the parameter dataclasses, integrated by scipy's LSODA): an independent slow
implementation of the same physics. The right-hand sides must agree to rounding at any state,
and the trajectories to within the integrators' accuracy (docs/nonlinear.md, "Integration").
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tiltgain import load_manoeuvre
from tiltgain.linear.controller import controller_gains
from tiltgain.nonlinear.commands import open_loop_command, sdtc_command
from tiltgain.nonlinear.reference import ReferenceVehicle, reference_simulate
from tiltgain.nonlinear.vehicle import N_STATES, OUTPUTS, NonlinearVehicle, simulate

MANOEUVRES = Path(__file__).resolve().parents[1] / "configs" / "manoeuvres"
V30 = 30 / 3.6

TOLERANCE = 5e-5
"""Largest difference of a trajectory (ay, θ, φ, ΔFz, loads, spool, steer) from the
reference's, relative to its peak: against a tight integration the new runs are within 4e-5
on every bundled manoeuvre (the sines and chirps; 1e-6 on the steps), the old within 2e-6
(docs/nonlinear.md)."""

SCALE = np.array([0.5, 0.5, 0.05, 0.05, 0.3, 2.0, 2e6, 2e6, 0.2, 1.0, 0.02, 0.2])
"""Spread of the random states: beyond the bundled runs (saturating tyres, a lifted wheel, a
saturated spool, pressures past the supply)."""


def _reference_row(model, t, y, command):
    dy, out = model.evaluate(t, y, command)
    dem = out.pop("demands")
    values = {**out, **{k: getattr(dem, k) for k in ("delta_w", "a_yd", "delta_d", "delta_f",
                                                     "theta_d")}}
    return np.array(dy + [values[k] for k in OUTPUTS])


@pytest.mark.parametrize("load, steering", [("cabin", False), ("none", True)])
@pytest.mark.parametrize("speed", [V30, 100 / 3.6])
def test_the_right_hand_side_equals_the_reference_at_random_states(variant, load, steering,
                                                                     speed):
    cfg = variant(**{"nonlinear.actuator_load": load, "rear_tyre.C_gamma": "0.8",
                     "lateral.sigma_r": "0" if steering else "0.4"})
    v = cfg.vehicle
    gains = controller_gains(v, speed, 0.3)
    man = load_manoeuvre(MANOEUVRES / ("step-steering.yaml" if steering else "sine-ayd.yaml"))
    command = sdtc_command(v, speed, gains, man.signal.at, steering)
    fast = NonlinearVehicle(v, speed).equations(command)
    ref = ReferenceVehicle(v, speed)
    rng = np.random.default_rng(7)
    rest = np.array(ref.initial_state())
    for _ in range(300):
        y = rest + SCALE * rng.standard_normal(N_STATES)
        t = float(rng.uniform(0.0, man.duration))
        got = np.array(fast(t, y.tolist()))
        want = _reference_row(ref, t, y, command)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-300)


def _worst(run, ref, names=("a_y", "theta", "dF_z", "phi", "F_z_left", "x_v", "delta_f")):
    n = min(len(run.t), len(ref.t))
    return {k: float(np.max(np.abs(getattr(run, k)[:n] - getattr(ref, k)[:n]))
                     / max(np.max(np.abs(getattr(ref, k)[:n])), 1e-300)) for k in names}


@pytest.mark.slow
@pytest.mark.parametrize("name, gain", [("step-ayd", 0.4), ("step-ayd", 0.0),
                                        ("severe-step", 0.4), ("sine-ayd", 0.4),
                                        ("sine-ayd", 0.0), ("chirp-steering", 0.4),
                                        ("figure-of-eight", 0.2), ("step-steering", 0.4)])
def test_trajectories_agree_with_the_reference_within_the_integrators_accuracy(clever, name,
                                                                                 gain):
    v = clever.vehicle
    man = load_manoeuvre(MANOEUVRES / f"{name}.yaml")
    gains = controller_gains(v, V30, gain)
    command = sdtc_command(v, V30, gains, man.signal.at, man.input == "steering_wheel")
    run = simulate(v, V30, command, man.duration, man.breakpoints(), gains=gains,
                   rest_until=man.start())
    ref = reference_simulate(v, V30, command, man.duration, man.breakpoints(), gains=gains)
    assert (run.rolled_over_at is None) == (ref.rolled_over_at is None)
    if ref.rolled_over_at is not None:
        assert run.rolled_over_at == pytest.approx(ref.rolled_over_at, abs=1e-4)
    assert abs(len(run.t) - len(ref.t)) <= 1
    np.testing.assert_array_equal(run.t[: len(ref.t)], ref.t[: len(run.t)])
    worst = _worst(run, ref)
    assert max(worst.values()) < TOLERANCE, worst


@pytest.mark.slow
def test_the_stiff_unloaded_actuator_is_integrated_as_accurately(variant):
    """The unloaded piston has a 270 Hz hydraulic mode, stiff for an explicit method: it is
    held to small steps there, and is closer to a tight reference than LSODA."""
    cfg = variant(**{"nonlinear.actuator_load": "none"})
    v = cfg.vehicle
    command = open_loop_command(lambda t: 0.0, lambda t: 0.01 if t >= 0.1 else 0.0)
    run = simulate(v, V30, command, 0.6, [0.1])
    lsoda = reference_simulate(v, V30, command, 0.6, [0.1])
    tight = reference_simulate(v, V30, command, 0.6, [0.1], method="DOP853",
                               tolerances=(1e-11, 1e-12))
    names = ("theta", "x_v", "dP_L")
    fast, before = _worst(run, tight, names), _worst(lsoda, tight, names)
    assert max(fast.values()) < TOLERANCE, fast
    assert all(fast[k] <= before[k] for k in names), (fast, before)


@pytest.mark.parametrize("name", ["step-ayd", "sine-ayd", "step-steering"])
def test_the_vehicle_at_rest_before_the_manoeuvre_is_not_integrated_but_the_same(clever, name):
    """rest_until fills in the time before the manoeuvre starts: bit for bit what integrating
    it gives (every stage derivative is zero there)."""
    v = clever.vehicle
    man = load_manoeuvre(MANOEUVRES / f"{name}.yaml")
    assert man.start() == 0.5
    gains = controller_gains(v, V30, 0.4)
    command = sdtc_command(v, V30, gains, man.signal.at, man.input == "steering_wheel")
    a = simulate(v, V30, command, man.duration, man.breakpoints())
    b = simulate(v, V30, command, man.duration, man.breakpoints(), rest_until=man.start())
    for k in a.series_names():
        np.testing.assert_array_equal(getattr(a, k), getattr(b, k), err_msg=k)
