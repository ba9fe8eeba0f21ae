"""The fast numpy closed loop against the python-control systems built from the blocks."""

from __future__ import annotations

import numpy as np
import pytest

from tiltgain.linear.vehicle_system import (
    closed_loop,
    plant,
    plant_response,
    vehicle_blocks,
    vehicle_response,
)

VARIANTS = {
    "bundled": {},
    "full hydraulics": {"model.actuator": "full"},
    "kinematic, third order": {"controller.steer_demand": "kinematic", "lateral.sigma_r": "0"},
    "roll bar": {"suspension.K_r_phi": "3000"},
}


@pytest.mark.parametrize("name", list(VARIANTS))
@pytest.mark.parametrize("kmh", [10, 45, 120])
def test_numpy_response_equals_python_control(variant, name, kmh):
    import control

    cfg = variant(**VARIANTS[name])
    v = kmh / 3.6
    f = np.logspace(-2, 1, 80)
    fast = vehicle_response(cfg.vehicle, v, f)
    for gain in (0.0, 0.37, 2.0):
        sys = closed_loop(cfg.vehicle, v, gain)
        slow = control.frequency_response(sys, 2 * np.pi * f).complex[:, 0, :]
        np.testing.assert_allclose(fast.ay(gain), slow[0], rtol=1e-9)
        np.testing.assert_allclose(fast.dfz(gain), slow[1], rtol=1e-9)
        dc = np.real(sys.dcgain()).ravel()
        assert fast.ay_steady == pytest.approx(dc[0], rel=1e-9)
        assert fast.dfz_steady == pytest.approx(dc[1], rel=1e-9)


def test_plant_matches_the_numpy_plant(variant):
    import control

    cfg = variant()
    v = 30 / 3.6
    f = np.logspace(-2, 1, 40)
    slow = control.frequency_response(plant(cfg.vehicle, v), 2 * np.pi * f).complex
    fast = plant_response(vehicle_blocks(cfg.vehicle, v), 2j * np.pi * f)
    np.testing.assert_allclose(np.moveaxis(fast, 0, -1), slow, rtol=1e-9)
    sys = plant(cfg.vehicle, v)
    assert list(sys.input_labels) == ["delta_f", "theta_d"]
    assert list(sys.output_labels) == ["a_y", "dF_z"]
