"""The non-linear time-domain model: small-amplitude consistency, physics, the paper's headline."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tiltgain.config import Override
from tiltgain.io.vehicle_file import load_config
from tiltgain.linear.controller import controller_gains
from tiltgain.linear.lateral_dynamics import understeer_gradient
from tiltgain.linear.time_response import linear_time_response
from tiltgain.nonlinear.compare import nrms
from tiltgain.nonlinear.hydraulics import null_flow_gain
from tiltgain.nonlinear.manoeuvre import ChirpSignal
from tiltgain.nonlinear.tyres import front_side_force, rear_cornering_stiffness, rear_side_force
from tiltgain.nonlinear.vehicle import (
    NonlinearVehicle,
    linear_equivalent,
    open_loop_command,
    sdtc_command,
    simulate,
)

from .conftest import CLEVER

V30 = 30 / 3.6


def config(*pairs):
    return load_config(CLEVER, [Override(k, v) for k, v in pairs])


# --------------------------------------------------------------------------------------------
# Small amplitude: the non-linear model becomes the linear one.

UNLOADED = (("nonlinear.actuator_load", "none"), ("nonlinear.rebound_ratio", "1"),
            ("nonlinear.rtol", "1e-9"), ("nonlinear.sample_rate", "1000"))
"""What the linear model assumes: an unloaded actuator and one damping rate both ways (the
piecewise-linear damper has no linearisation: it scales with the amplitude)."""


@pytest.fixture(scope="module")
def chirp_errors():
    """NRMS error of the SDTC closed loop (Kδθ = 0.4) against the linear model with the
    non-linear model's own small-signal parameters, for a 0.1-2 Hz ayd chirp of 1, 0.1 and
    0.01 m/s² at 30 km/h, with the unloaded actuator and symmetric damping the linear model
    assumes."""
    cfg = config(*UNLOADED)
    linear = linear_equivalent(cfg.vehicle)
    gains = controller_gains(linear, V30, 0.4)
    errors = {}
    for amplitude in (1.0, 0.1, 0.01):
        chirp = ChirpSignal(amplitude, 0.1, 2.0, 0.0, 10.0)
        run = simulate(cfg.vehicle, V30, sdtc_command(
            cfg.vehicle, V30, gains, lambda t, c=chirp: float(c.value(t)), False), 10.0,
            gains=gains)
        lin = linear_time_response(linear, V30, run.t, a_yd=run.a_yd, K_dtheta=0.4)
        errors[amplitude] = {k: nrms(getattr(run, k), getattr(lin, k))
                             for k in ("a_y", "dF_z", "theta")}
    return errors


@pytest.mark.parametrize("output", ["a_y", "dF_z", "theta"])
def test_error_falls_with_amplitude_to_the_linear_model(chirp_errors, output):
    e = {a: chirp_errors[a][output] for a in chirp_errors}
    # The non-linearity is of second order: the error shrinks with the amplitude.
    assert e[0.1] < 0.2 * e[1.0]
    assert e[0.01] < 0.2 * e[0.1]
    assert e[0.01] < 1e-3          # tolerance: 0.1% at 0.01 m/s²


def test_linear_equivalent_uses_the_tyres_and_valve_at_rest(clever):
    v = clever.vehicle
    eq = linear_equivalent(v)
    front = NonlinearVehicle(v, V30).front_load
    rear = NonlinearVehicle(v, V30).rear_load
    d = 1e-7  # slopes of the tyre models by central differences
    assert eq.lateral.C_alpha_f == pytest.approx(
        (front_side_force(v.front_tyre, d, 0, front) - front_side_force(
            v.front_tyre, -d, 0, front)) / (2 * d), rel=1e-6)
    assert eq.lateral.C_theta_f == pytest.approx(
        (front_side_force(v.front_tyre, 0, d, front) - front_side_force(
            v.front_tyre, 0, -d, front)) / (2 * d), rel=1e-6)
    scale = v.lateral.C_alpha_r / rear_cornering_stiffness(v.rear_tyre, rear)
    assert eq.lateral.C_alpha_r == pytest.approx(
        (rear_side_force(v.rear_tyre, d, 0, rear, scale) - rear_side_force(
            v.rear_tyre, -d, 0, rear, scale)) / (2 * d), rel=1e-6)
    assert eq.lateral.C_alpha_r == pytest.approx(v.lateral.C_alpha_r, rel=1e-12)  # table-1
    assert eq.hydraulics.K_q == pytest.approx(null_flow_gain(v.hydraulics, 1e5), rel=1e-12)
    # Table 3's front tyre gives Table 1's stiffnesses at the static front load.
    assert eq.lateral.C_alpha_f == pytest.approx(13.6e3, rel=0.005)
    assert eq.lateral.C_theta_f == pytest.approx(1.2e3, rel=0.005)


def test_eq_75_as_printed_is_stiffer_than_table_1():
    cfg = config(("rear_tyre.stiffness", "c1"))
    rear = NonlinearVehicle(cfg.vehicle, V30).rear_load
    c = rear_cornering_stiffness(cfg.vehicle.rear_tyre, rear)
    assert c == pytest.approx(8 * 1.33 * 3000 * math.sin(2 * math.atan(rear / 3000)), rel=1e-12)
    assert c / 15.7e3 == pytest.approx(1.48, abs=0.01)


# --------------------------------------------------------------------------------------------
# Physics.


def test_zero_input_stays_at_rest(clever):
    run = simulate(clever.vehicle, V30, open_loop_command(lambda t: 0.0, lambda t: 0.0), 2.0)
    for name in ("a_y", "theta", "phi", "delta_f", "dF_z", "x_v", "dP_L", "power"):
        assert np.max(np.abs(getattr(run, name))) < 1e-9, name


def test_static_wheel_loads_sum_to_the_weight(clever):
    v = clever.vehicle
    run = simulate(v, V30, open_loop_command(lambda t: 0.0, lambda t: 0.0), 0.1)
    total = run.F_z_front + run.F_z_left + run.F_z_right
    np.testing.assert_allclose(total, v.lateral.m * v.model.g, rtol=1e-12)
    assert run.F_z_left[0] == pytest.approx(v.lateral.a / v.lateral.L * v.lateral.m
                                            * v.model.g / 2, rel=1e-12)


@pytest.mark.parametrize("kmh", [30, 90])
def test_steady_cornering_matches_the_steady_state_formula(clever, kmh):
    """A small steady turn: ay·(L/V² + Kus) = δf − (Kδr − Cθf/Cαf)·θ (docs/model.md) with the
    non-linear model's own stiffnesses (the tyre slopes at the static loads)."""
    v = clever.vehicle
    speed = kmh / 3.6
    gains = controller_gains(v, speed, 0.0)
    ramp = lambda t: 0.2 * min(t / 1.0, 1.0)  # noqa: E731 - ayd [m/s²]
    run = simulate(v, speed, sdtc_command(v, speed, gains, ramp, False), 8.0, [1.0])
    eq = linear_equivalent(v).lateral
    expected = (run.delta_f[-1] - (eq.K_delta_r - eq.C_theta_f / eq.C_alpha_f) * run.theta[-1]
                ) / (eq.L / speed**2 + understeer_gradient(eq))
    assert run.a_y[-1] == pytest.approx(expected, rel=1e-3)
    # The valve's leakage (Kc) needs a small spool opening to hold the residual moment, so
    # the tilt settles 0.2% off its demand: xv = Kc·ΔPL/Kq, θ − θd = −xv/Kxv.
    assert run.theta[-1] == pytest.approx(gains.K_theta_d * 0.2, rel=5e-3)


def test_a_wheel_lifts_only_when_its_load_would_go_negative(clever):
    v = clever.vehicle
    gains = controller_gains(v, V30, 0.0)
    step = lambda t: 8.0 * min(max((t - 0.5) / 0.2, 0.0), 1.0)  # noqa: E731 - severe step
    run = simulate(v, V30, sdtc_command(v, V30, gains, step, False), 3.0, [0.5, 0.7])
    for load, free in ((run.F_z_left, run.F_z_left_free), (run.F_z_right, run.F_z_right_free)):
        assert np.all(load >= 0)
        np.testing.assert_array_equal(load == 0, free < 0)
        np.testing.assert_allclose(load[free >= 0], free[free >= 0], rtol=0, atol=0)
    assert np.any(run.lifted_right)     # the manoeuvre must test something: the inner wheel
    assert not np.any(run.lifted_left)  # in a right turn lifts, the outer one does not


def test_valve_saturates_and_pressure_stays_within_supply(clever):
    v = clever.vehicle
    gains = controller_gains(v, V30, 0.0)
    run = simulate(v, V30, sdtc_command(v, V30, gains, lambda t: 8.0 if t >= 0.5 else 0.0,
                                        False), 2.0, [0.5])
    assert np.max(np.abs(run.x_v)) <= 1.0
    assert np.max(np.abs(run.dP_L)) < 1.05 * v.hydraulics.P_s


# --------------------------------------------------------------------------------------------
# The paper's headline: SDTC cuts the transient load transfer (section 7, figures 24-25, and
# the conclusions' "approximately 15% of the original value").

PAPER_PRESET = CLEVER.parent / "clever-paper.yaml"

FIGURE_OF_EIGHT_AMPLITUDE = 3.867
"""±a_yd [m/s²] of configs/manoeuvres/figure-of-eight.yaml's profile that brings the paper's
DTC (kinematic law, Kδθ = 0) to the brink of lift-off at 30 km/h: its smallest inner-wheel
load is 65 N, 5 % of the static 1301 N. Found once by bisection in
docs/scripts/paper_reproduction.py (scale 1.1049 of the file's ±3.5 m/s²) and pinned here, so
that the test measures the model, not the search."""


@pytest.fixture(scope="module")
def figure_of_eight():
    """DTC and SDTC Kδθ = 0.4 on the pinned figure of eight, paper preset, 30 km/h."""
    from tiltgain.io.manoeuvre_file import load_manoeuvre

    cfg = load_config(PAPER_PRESET)
    v = cfg.vehicle
    man = load_manoeuvre(CLEVER.parent / "manoeuvres" / "figure-of-eight.yaml")
    man = man.scaled(FIGURE_OF_EIGHT_AMPLITUDE / 3.5)
    out = {"static": NonlinearVehicle(v, V30).rear_load}
    for name, k in (("dtc", 0.0), ("sdtc", 0.4)):
        gains = controller_gains(v, V30, k, "kinematic")
        run = simulate(v, V30, sdtc_command(v, V30, gains, man.value_at, False),
                       man.duration, man.breakpoints())
        windows = ((3.25, 3.5), (6.75, 7.0))        # the last 0.25 s of each held corner
        steady = max(abs(float(np.mean(run.dF_z[(run.t > a) & (run.t <= b)])))
                     for a, b in windows)
        peak = float(np.max(np.abs(run.dF_z)))
        out[name] = {"run": run, "peak": peak, "excess": peak - steady,
                     "min_inner": float(np.min(np.minimum(run.F_z_left, run.F_z_right)))}
    return out


@pytest.mark.slow
def test_sdtc_cuts_the_load_transfer_of_the_figure_of_eight_at_the_brink(figure_of_eight):
    h = figure_of_eight
    dtc, sdtc = h["dtc"], h["sdtc"]
    peak_ratio = sdtc["peak"] / dtc["peak"]
    excess_ratio = sdtc["excess"] / dtc["excess"]
    print(f"\nheadline at 30 km/h, figure of eight ±{FIGURE_OF_EIGHT_AMPLITUDE} m/s²: DTC min "
          f"inner load {dtc['min_inner']:.0f} N; SDTC 0.4 {sdtc['min_inner']:.0f} N; peak "
          f"|ΔFz| ratio {peak_ratio:.3f}, transient-excess ratio {excess_ratio:.3f} "
          "(paper: about 0.15)")
    # DTC at the brink of lift-off: 65 N, within ±40 N (3 % of the static load).
    assert dtc["min_inner"] == pytest.approx(65.0, abs=40.0)
    # SDTC keeps the inner wheel well loaded (the paper: "still in a safe range").
    assert sdtc["min_inner"] > 0.5 * h["static"]
    # The ratios the paper's ≈15 % can mean, each within ±0.03 of what this model gives
    # (docs/paper-reproduction.md rows c15_peak and c15_excess): the transient excess is
    # 0.20, near the paper's 0.15; the total peak 0.34, because the steady cornering load
    # transfer is the same for both controllers.
    assert excess_ratio == pytest.approx(0.200, abs=0.03)
    assert peak_ratio == pytest.approx(0.340, abs=0.03)
