"""The one linear model against python-control: systems built from the same coefficients, with
python-control's own algebra and its own frequency-response evaluation (independent of the
Horner evaluator of :mod:`tiltgain.linear.rational`)."""

from __future__ import annotations

import numpy as np
import pytest

from tiltgain.linear.lti import closed_loop, plant
from tiltgain.linear.response import vehicle_response
from tiltgain.linear.vehicle_system import plant_response, vehicle_blocks

VARIANTS = {
    "bundled": {},
    "full hydraulics": {"hydraulics.actuator": "full"},
    "kinematic, third order": {"controller.steer_demand": "kinematic", "lateral.sigma_r": "0"},
    "roll bar": {"suspension.K_r_phi": "3000"},
}


def assert_equals_python_control(vehicle, speed, freq, gains, law=None):
    import control

    fast = vehicle_response(vehicle, speed, freq, law)
    for gain in gains:
        sys = closed_loop(vehicle, speed, gain, law)
        slow = control.frequency_response(sys, 2 * np.pi * freq).complex[:, 0, :]
        np.testing.assert_allclose(fast.ay(gain), slow[0], rtol=1e-9)
        np.testing.assert_allclose(fast.dfz(gain), slow[1], rtol=1e-9)
        dc = np.real(sys.dcgain()).ravel()
        assert fast.ay_steady == pytest.approx(dc[0], rel=1e-9)
        assert fast.dfz_steady == pytest.approx(dc[1], rel=1e-9)


@pytest.mark.parametrize("law", ["compensated", "kinematic"])
def test_closed_loop_equals_python_control_at_every_bundled_speed(clever, law):
    f = np.logspace(-2, 1, 60)
    for speed in clever.sweep.speeds_ms:
        assert_equals_python_control(clever.vehicle, speed, f, (0.0, 0.37), law)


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
