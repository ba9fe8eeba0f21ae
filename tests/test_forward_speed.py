"""One rule for a forward speed, in the linear and the non-linear model
(:func:`tiltgain.params.forward_speed`): u > 0 and finite, else a ConfigError naming the speed.

At u = 0 the model divides by zero (the slip angles of eqs 9-10, τ = σ/u of eq 18, Kδd = L/u²
of eq 6): before the rule, ``controller_gains(v, 0.0, 0.4)`` returned NaN gains with a
RuntimeWarning. Every public entry point of both layers that takes a speed is tried here with
warnings turned into errors, so a NaN computed on the way fails the test too.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tiltgain.errors import ConfigError
from tiltgain.io.inputs.vehicle_file import load_config
from tiltgain.params import forward_speed

ROOT = Path(__file__).resolve().parents[1]
BAD = [0.0, -8.0, float("nan"), float("inf"), -0.0]


@pytest.fixture(scope="module")
def v():
    return load_config(ROOT / "configs" / "clever.yaml").vehicle


def _entry_points():
    from tiltgain.linear import (
        closed_loop,
        controller,
        lateral_dynamics,
        lti,
        state_space,
        time_response,
        vehicle_system,
    )
    from tiltgain.linear.param_set import ParamSet
    from tiltgain.nonlinear import commands, linearise, vehicle

    freq = [0.1, 1.0]
    gains = controller.ControllerGains(0.05, 0.1, 0.4)
    return {
        "controller_gains": lambda v, u: controller.controller_gains(v, u, 0.4),
        "demand_gains": lambda v, u: controller.demand_gains(v, u),
        "demand_gains kinematic": lambda v, u: controller.demand_gains(v, u, "kinematic"),
        "schedule_demand_gains": lambda v, u: controller.schedule_demand_gains(
            v, [8.0, u], [0.4, 0.4]),
        "steer_demand_gain": lambda v, u: controller.steer_demand_gain("kinematic", v, u),
        "lateral_acceleration_demand": lambda v, u: controller.lateral_acceleration_demand(
            1.0, u, v),
        "lateral_dynamics": lambda v, u: lateral_dynamics.lateral_dynamics(v.lateral, u),
        "model_blocks": lambda v, u: vehicle_system.model_blocks(v, u),
        "model_blocks of an array": lambda v, u: vehicle_system.model_blocks(
            ParamSet.single(v), np.array([5.0, u, 9.0])),
        "vehicle_blocks": lambda v, u: vehicle_system.vehicle_blocks(v, u),
        "closed_loop_response": lambda v, u: closed_loop.closed_loop_response(
            ParamSet.single(v), [8.0, u], freq),
        "vehicle_response": lambda v, u: closed_loop.vehicle_response(v, u, freq, 0.4),
        "lti.plant": lambda v, u: lti.plant(v, u),
        "lti.closed_loop": lambda v, u: lti.closed_loop(v, u, 0.4),
        "state_space.closed_loop": lambda v, u: state_space.closed_loop(v, u, gains),
        "linear_time_response": lambda v, u: time_response.linear_time_response(
            v, u, np.linspace(0.0, 1.0, 11), a_yd=np.ones(11)),
        "NonlinearVehicle": lambda v, u: vehicle.NonlinearVehicle(v, u),
        "sdtc_command": lambda v, u: commands.sdtc_command(v, u, gains, lambda t: 1.0, False),
        "linearise.state_space": lambda v, u: linearise.state_space(v, u),
    }


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("name", sorted(_entry_points()))
@pytest.mark.parametrize("u", BAD, ids=[repr(u) for u in BAD])
def test_every_model_entry_point_refuses_a_speed_the_model_cannot_hold(v, name, u):
    with pytest.raises(ConfigError) as info:
        _entry_points()[name](v, u)
    assert info.value.source == "speed"
    assert "forward speed > 0 m/s" in info.value.problem


@pytest.mark.filterwarnings("error")
def test_controller_gains_at_a_speed_are_finite_and_those_of_the_law(v):
    from tiltgain.linear.controller import controller_gains

    g = controller_gains(v, 8.0, 0.4)
    assert np.isfinite([g.K_delta_d, g.K_theta_d]).all() and g.K_dtheta == 0.4
    kinematic = controller_gains(v, 8.0, 0.4, "kinematic")
    assert kinematic.K_delta_d == pytest.approx(v.lateral.L / 8.0 ** 2, rel=1e-15)  # eq 6


def test_the_rule_is_array_native():
    assert forward_speed(8) == 8.0 and isinstance(forward_speed(8), float)
    assert isinstance(forward_speed(np.float64(8.0)), float)
    out = forward_speed(np.array([[1.0, 2.0], [3.0, 4.0]]))
    assert isinstance(out, np.ndarray) and out.shape == (2, 2)
    assert forward_speed([1.0, 2.0]).tolist() == [1.0, 2.0]
    with pytest.raises(ConfigError, match=r"got 0 \(speed 3 of 4\)"):
        forward_speed(np.array([[1.0, 2.0], [0.0, 4.0]]))
    with pytest.raises(ConfigError, match="^speeds: "):
        forward_speed([1.0, float("nan")], "speeds")
    with pytest.raises(ConfigError):
        forward_speed("fast")
