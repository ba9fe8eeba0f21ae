"""The one linear model against python-control: systems built from the same coefficients, with
python-control's own algebra and its own frequency-response evaluation (independent of the
Horner evaluator of :mod:`tiltgain.linear.rational`)."""

from __future__ import annotations

import numpy as np
import pytest

from tiltgain.linear.closed_loop import vehicle_response
from tiltgain.linear.lti import closed_loop, plant
from tiltgain.linear.vehicle_system import plant_response, vehicle_blocks

# On the servos whose closed loop is a cascade (eq 57 and eq 56): python-control's
# transfer-function algebra multiplies the coupled servo's degree-7 polynomials into closed
# loops of order ~40 and evaluates them only to about 1e-2 near the 5 Hz oil-column mode, so
# the coupled servo is checked against the linearised non-linear model instead
# (tests/test_tilt_servos.py, to 1e-10).
EQ57 = {"hydraulics.actuator": "first-order"}
VARIANTS = {
    "bundled": EQ57,
    "full hydraulics": {"hydraulics.actuator": "full"},
    "kinematic, third order": {**EQ57, "controller.steer_demand": "kinematic",
                               "lateral.sigma_r": "0"},
    "roll bar": {**EQ57, "suspension.K_r_phi": "3000"},
}


def assert_equals_python_control(vehicle, speed, freq, gains, law=None):
    import control

    fast = vehicle_response(vehicle, speed, freq, law)
    assert not fast.coupled
    rtol = 1e-9
    for gain in gains:
        sys = closed_loop(vehicle, speed, gain, law)
        slow = control.frequency_response(sys, 2 * np.pi * freq).complex[:, 0, :]
        np.testing.assert_allclose(fast.ay(gain), slow[0], rtol=rtol)
        np.testing.assert_allclose(fast.dfz(gain), slow[1], rtol=rtol)
        dc = np.real(sys.dcgain()).ravel()
        ay0, dfz0 = fast.steady(gain)
        assert ay0 == pytest.approx(dc[0], rel=1e-9)
        assert dfz0 == pytest.approx(dc[1], rel=1e-9)


@pytest.mark.parametrize("law", ["compensated", "kinematic"])
@pytest.mark.slow
def test_closed_loop_equals_python_control_at_every_bundled_speed(variant, law):
    cfg = variant(**EQ57)
    f = np.logspace(-2, 1, 60)
    for speed in cfg.sweep.speeds_ms:
        assert_equals_python_control(cfg.vehicle, speed, f, (0.0, 0.37), law)


@pytest.mark.parametrize("name", list(VARIANTS))
@pytest.mark.parametrize("kmh", [10, 45, 120])
def test_variants_equal_python_control(variant, name, kmh):
    cfg = variant(**VARIANTS[name])
    assert_equals_python_control(cfg.vehicle, kmh / 3.6, np.logspace(-2, 1, 80), (0.0, 2.0))


def test_plant_matches_the_numpy_plant(variant):
    import control

    cfg = variant()
    v = 30 / 3.6
    f = np.logspace(-2, 1, 40)
    slow = control.frequency_response(plant(cfg.vehicle, v), 2 * np.pi * f).complex
    fast = plant_response(vehicle_blocks(cfg.vehicle, v), f)
    np.testing.assert_allclose(np.moveaxis(fast, 0, -1), slow, rtol=1e-9)
    sys = plant(cfg.vehicle, v)
    assert list(sys.input_labels) == ["delta_f", "theta_d"]
    assert list(sys.output_labels) == ["a_y", "dF_z"]
