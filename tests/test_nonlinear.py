"""The non-linear time-domain model: small-amplitude consistency, physics, the paper's headline."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from tiltgain.io.inputs.vehicle_file import load_config
from tiltgain.linear.controller import controller_gains
from tiltgain.linear.lateral_dynamics import understeer_gradient
from tiltgain.linear.tilt_actuator import tilt_time_constant
from tiltgain.linear.time_response import linear_time_response
from tiltgain.nonlinear.compare import nrms
from tiltgain.nonlinear.hydraulics import null_flow_gain, valve_flows
from tiltgain.nonlinear.manoeuvre import ChirpSignal
from tiltgain.nonlinear.tyres import front_side_force, rear_cornering_stiffness
from tiltgain.nonlinear.vehicle import (
    NonlinearVehicle,
    linear_equivalent,
    open_loop_command,
    sdtc_command,
    simulate,
)

V30 = 30 / 3.6


# --------------------------------------------------------------------------------------------
# Small amplitude: the non-linear model becomes the linear one.

UNLOADED = (("nonlinear.actuator_load", "none"), ("nonlinear.rebound_ratio", "1"),
            ("nonlinear.rtol", "1e-9"), ("nonlinear.sample_rate", "1000"))
"""What the linear model assumes: an unloaded actuator and one damping rate both ways (the
piecewise-linear damper has no linearisation: it scales with the amplitude)."""


@pytest.fixture(scope="module")
def chirp_errors(variant):
    """NRMS error of the SDTC closed loop (Kδθ = 0.4) against the linear model with the
    non-linear model's own small-signal parameters, for a 0.1-2 Hz ayd chirp of 1, 0.1 and
    0.01 m/s² at 30 km/h, with the unloaded actuator and symmetric damping the linear model
    assumes."""
    cfg = variant(**dict(UNLOADED))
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


@pytest.mark.slow  # three 10 s runs at rtol 1e-9: about 3.5 s
@pytest.mark.parametrize("output", ["a_y", "dF_z", "theta"])
def test_error_falls_with_amplitude_to_the_linear_model(chirp_errors, output):
    e = {a: chirp_errors[a][output] for a in chirp_errors}
    # The non-linearity is of second order: the error shrinks with the amplitude.
    assert e[0.1] < 0.2 * e[1.0]
    assert e[0.01] < 0.2 * e[0.1]
    assert e[0.01] < 1e-3          # tolerance: 0.1% at 0.01 m/s²


def test_linear_equivalent_gives_table_1_from_the_tyre_and_valve_laws(clever):
    """At rest the non-linear tyres and valve have the small-signal gains of the paper's
    Table 1, worked out here from the tables and the laws, not from the code's linearisation.

    Front (eqs 65-71): d/dα of D·sin(C·atan(B·α)) at 0 is B·C·D = Cα·Fz (eq 68), and the
    camber slope is Cα·dSH/dγ + dSV/dγ = Cγ·Fz (eqs 69-71); Table 3 gives Table 1's
    Cαf = 13.6 kN/rad and Cθf = 1.2 kN/rad at the static front load m·g·b/L. Valve (eq 38):
    with the spool closed each metering edge sees Ps/2, so Kq = Ce·√(Ps/2) (less 0.6% for the
    1 bar laminar transition), about twice Table 1's Kq, which is Ce·√(Ps − ΔPL) at ΔPL of
    139 bar (docs/nonlinear.md).
    """
    v = clever.vehicle
    eq = linear_equivalent(v)
    front = 408.0 * 9.81 * 0.84 / 2.4                   # static front load [N], Table 1
    rear = 408.0 * 9.81 * 1.56 / 2.4 / 2                # per rear tyre [N]
    assert NonlinearVehicle(v, V30).front_load == pytest.approx(front, rel=1e-12)
    assert NonlinearVehicle(v, V30).rear_load == pytest.approx(rear, rel=1e-12)
    d = 1e-7  # slopes of the tyre laws by central differences
    slope_alpha = (front_side_force(v.front_tyre, d, 0, front)
                   - front_side_force(v.front_tyre, -d, 0, front)) / (2 * d)
    slope_gamma = (front_side_force(v.front_tyre, 0, d, front)
                   - front_side_force(v.front_tyre, 0, -d, front)) / (2 * d)
    assert slope_alpha == pytest.approx(9.74 * front, rel=1e-6)     # Table 3: Cα = 9.74·Fz
    assert slope_gamma == pytest.approx(0.86 * front, rel=1e-6)     # Table 3: Cγ = 0.86·Fz
    assert eq.lateral.C_alpha_f == pytest.approx(slope_alpha, rel=1e-6)
    assert eq.lateral.C_theta_f == pytest.approx(slope_gamma, rel=1e-6)
    assert eq.lateral.C_alpha_f == pytest.approx(13.6e3, rel=0.005)  # Table 1
    assert eq.lateral.C_theta_f == pytest.approx(1.2e3, rel=0.005)   # Table 1
    # The rear tyre (rear_tyre.stiffness: table-1) has Table 1's Cαr at its static load.
    assert eq.lateral.C_alpha_r == pytest.approx(15.7e3, rel=1e-9)
    # Valve: dQ1/dxv at the null, by differences of the flow law itself.
    p_half = 0.5 * 1.6e7                                             # Ps/2 [Pa], Table 1
    flow = valve_flows(v.hydraulics, 1e-6, p_half, p_half, 1e5)[0] / 1e-6
    assert flow == pytest.approx(3.771e-7 * math.sqrt(p_half), rel=0.007)   # Ce·√(Ps/2)
    assert eq.hydraulics.K_q == pytest.approx(flow, rel=1e-9)
    assert eq.hydraulics.K_q / 5.505e-4 == pytest.approx(1.93, abs=0.01)    # vs Table 1's Kq


@pytest.mark.slow
def test_eq_57_is_the_lag_of_the_non_linear_valve_and_piston(variant):
    """Eq 57's first-order lag against the non-linear hydraulics (orifice flows, compressible
    chambers, piston mass and damping; section 4) after a small tilt-demand step, with the
    unloaded actuator eq 57 assumes and the valve's flow gain at the null: the tilt reaches
    1 − 1/e of the step after τ. The laws are different code; only small-signal physics ties
    them."""
    cfg = variant(**{"nonlinear.actuator_load": "none", "nonlinear.rebound_ratio": "1",
                     "nonlinear.rtol": "1e-9", "nonlinear.sample_rate": "2000"})
    v = cfg.vehicle
    h = v.hydraulics
    tau = tilt_time_constant(dataclasses.replace(
        h, K_q=null_flow_gain(h, v.nonlinear.orifice_transition)))
    step = 0.01  # [rad]
    run = simulate(v, V30, open_loop_command(lambda t: 0.0, lambda t: step if t >= 0.1 else 0.0),
                   3.0, [0.1])                     # 3 s: 11 lags of 0.254 s, settled
    theta = run.theta / step
    i = int(np.argmax(theta >= 1 - math.exp(-1)))
    t63 = float(np.interp(1 - math.exp(-1), theta[i - 1:i + 1], run.t[i - 1:i + 1])) - 0.1
    assert t63 == pytest.approx(tau, rel=2e-3)        # tolerance: the 272 Hz pair of eq 56
    assert theta[-1] == pytest.approx(1.0, abs=1e-4)  # unit gain (the leak needs 2e-5)
    # With Table 1's Kq the lag is eq 57's 0.254 s.
    assert tilt_time_constant(h) == pytest.approx(0.2537, abs=1e-4)


def test_eq_75_as_printed_is_stiffer_than_table_1(variant):
    cfg = variant(**{"rear_tyre.stiffness": "c1"})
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

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
PAPER_PRESET = CONFIGS / "clever-paper.yaml"

FIGURE_OF_EIGHT_AMPLITUDE = 4.185
"""±a_yd [m/s²] of configs/manoeuvres/figure-of-eight.yaml's profile that brings the paper's
DTC (kinematic law, Kδθ = 0) to the brink of lift-off at 30 km/h: its smallest inner-wheel
load is 65 N, 5 % of the static 1301 N. Found once by bisection in
docs/scripts/paper_reproduction.py (scale 1.1957 of the file's ±3.5 m/s², with the paper
preset's calibrated σf and τ) and pinned here, so
that the test measures the model, not the search."""


@pytest.fixture(scope="module")
def figure_of_eight():
    """DTC and SDTC Kδθ = 0.4 on the pinned figure of eight, paper preset, 30 km/h."""
    from tiltgain.io.inputs.manoeuvre_file import load_manoeuvre

    cfg = load_config(PAPER_PRESET)
    v = cfg.vehicle
    man = load_manoeuvre(CONFIGS / "manoeuvres" / "figure-of-eight.yaml")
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
    # (docs/paper-reproduction.md row c15: not reproduced): the total peak 0.39, because the
    # steady cornering load transfer is the same for both controllers; the transient excess
    # (a metric chosen after the fact, shown, not claimed) 0.25. A regression pin of the
    # model, not an agreement with the paper.
    assert excess_ratio == pytest.approx(0.250, abs=0.03)
    assert peak_ratio == pytest.approx(0.392, abs=0.03)


def test_first_order_fit_finds_scipys_bounded_minimum():
    """The golden-section search of first_order_fit against scipy's bounded Brent method on
    the same error, for a lag and a lag with a resonance on top."""
    from scipy.optimize import minimize_scalar

    from tiltgain.nonlinear.compare import first_order_fit, lag_response

    t = np.linspace(0.0, 10.0, 2001)
    demand = ChirpSignal(0.17, 0.1, 2.0, 0.0, 10.0).value(t)
    for response in (lag_response(t, demand, 0.31),
                     lag_response(t, demand, 0.2) * (1 + 0.2 * np.sin(2 * np.pi * 5 * t))):
        tau, error, fit = first_order_fit(t, demand, response)
        res = minimize_scalar(lambda x, r=response: nrms(lag_response(t, demand, math.exp(x)),
                                                         r),
                              bounds=(math.log(0.005), math.log(5.0)), method="bounded",
                              options={"xatol": 1e-9})
        assert tau == pytest.approx(math.exp(res.x), rel=1e-5)
        assert error == pytest.approx(res.fun, rel=1e-6, abs=1e-6)
        np.testing.assert_array_equal(fit, lag_response(t, demand, tau))
