"""The linear model, block by block, against hand calculations and closed forms."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from tiltgain.linear.cabin_moment import cabin_moment, tilt_geometry
from tiltgain.linear.closed_loop import vehicle_response
from tiltgain.linear.controller import demand_gains
from tiltgain.linear.lateral_dynamics import lateral_dynamics, understeer_gradient
from tiltgain.linear.suspension import rear_suspension
from tiltgain.linear.tilt_actuator import tilt_servo, tilt_time_constant, valve_actuator

G = 9.81


@pytest.fixture(scope="module")
def variant(variant):
    """The bundled file on the paper's servo (eq 57) with some values replaced: these are the
    closed forms of the paper's linear model (the coupled servo's are in
    tests/test_tilt_servos.py)."""
    return lambda **values: variant(**{"hydraulics.actuator": "first-order", **values})


@pytest.fixture(scope="module")
def clever(variant):
    """The bundled file on the paper's servo (eq 57)."""
    return variant()


SPEEDS_KMH = (10, 20, 30, 57, 80, 120)


def table1_steady_state(v_ms: float, k_theta: float = 1.0) -> float:
    """The notes' closed form of ay/ayd for the kinematic law, DTC, s -> 0 (Table 1 numbers)."""
    L, m, a, b = 2.4, 408.0, 1.56, 0.84
    c_af, c_ar, c_tf, k_dr = 13.6e3, 15.7e3, 1.2e3, 0.181
    num = L / v_ms**2 - k_theta * (k_dr - c_tf / c_af) / G
    den = L / v_ms**2 + m * (b / c_af - a / (2 * c_ar)) / L
    return num / den


@pytest.mark.parametrize("kmh", SPEEDS_KMH)
def test_steady_state_matches_the_notes_closed_form(kinematic, kmh):
    v = kmh / 3.6
    r = vehicle_response(kinematic.vehicle, v, [0.1])
    assert r.ay_steady == pytest.approx(table1_steady_state(v), rel=1e-9, abs=1e-12)


def test_kinematic_law_turns_against_the_demand_above_about_57_kmh(kinematic):
    # The notes: the numerator changes sign near V = 16 m/s; 30 km/h gives about -3.3 dB.
    assert 20 * np.log10(table1_steady_state(30 / 3.6)) == pytest.approx(-3.27, abs=0.01)
    v_zero = np.sqrt(2.4 * G / (0.181 - 1.2 / 13.6))
    assert v_zero * 3.6 == pytest.approx(57.4, abs=0.1)
    for kmh, sign in ((50, 1), (60, -1)):
        r = vehicle_response(kinematic.vehicle, kmh / 3.6, [0.1])
        assert np.sign(r.ay_steady) == sign


@pytest.mark.parametrize("kmh", SPEEDS_KMH)
def test_compensated_law_makes_the_steady_state_exact(clever, kmh):
    v = kmh / 3.6
    lat = clever.vehicle.lateral
    gains = demand_gains(clever.vehicle, v)
    # Closed form: Kδd = L/V² + K_us + Kθd·(Kδr − Cθf/Cαf).
    expected = lat.L / v**2 + understeer_gradient(lat) + gains.K_theta_d * (
        lat.K_delta_r - lat.C_theta_f / lat.C_alpha_f)
    assert gains.K_delta_d == pytest.approx(expected, rel=1e-10)
    assert vehicle_response(clever.vehicle, v, [0.1]).ay_steady == pytest.approx(1, abs=1e-12)


@pytest.mark.parametrize("kmh", (10, 30, 120))
def test_steering_gain_does_not_change_the_low_frequency_level(clever, kmh):
    r = vehicle_response(clever.vehicle, kmh / 3.6, [1e-6, 1e-5, 1e-4])
    for k in (0.0, 0.4, 5.0):
        # The gain enters at first order in s, and in quadrature: the level moves at O(s²).
        assert abs(abs(r.ay(k)[0]) - abs(r.ay_steady)) < 1e-7
        assert abs(abs(r.dfz(k)[0]) - abs(r.dfz_steady)) < 1e-7 * abs(r.dfz_steady)
    # The gain's term vanishes like s: ten times the frequency, ten times the size.
    ratio = np.abs(r.ay_per_gain[1:] / r.ay_per_gain[:-1])
    assert ratio == pytest.approx([10, 10], rel=1e-3)


@pytest.mark.parametrize("kmh", (10, 30, 90))
def test_zero_gain_is_direct_tilt_control_through_a_bicycle_model_by_hand(variant, kmh):
    """Kδθ = 0 (DTC): δf = Kδd·ayd and θ = Kθd·ayd/(1 + τs) (eq 57) drive a two-state bicycle
    model written out here from the forces of eqs 7-15, with the kinematic law's gains of eq 6
    worked by hand and no tyre lag. Nothing of the package's block algebra is used."""
    cfg = variant(**{"lateral.sigma_f": "0", "lateral.sigma_r": "0",
                     "controller.steer_demand": "kinematic"})
    v = cfg.vehicle
    speed = kmh / 3.6
    m, iz, a, b, L = 408.0, 235.5, 1.56, 0.84, 2.4                # Table 1
    cf, cr, ct, kdr = 13.6e3, 2 * 15.7e3, 1.2e3, 0.181          # Table 1 (cr: both tyres)
    # States vy, r; Fyf = Cαf·(δf − (vy + a·r)/V) + Cθf·θ, Fyr = 2Cαr·(Kδr·θ − (vy − b·r)/V);
    # m·(vy' + V·r) = Fyf + Fyr, Iz·r' = a·Fyf − b·Fyr, ay = (Fyf + Fyr)/m.
    A = np.array([[-(cf + cr) / (m * speed), -speed - (a * cf - b * cr) / (m * speed)],
                  [-(a * cf - b * cr) / (iz * speed), -(a * a * cf + b * b * cr) / (iz * speed)]])
    B = np.array([[cf / m, (ct + cr * kdr) / m], [a * cf / iz, (a * ct - b * cr * kdr) / iz]])
    C = np.array([-(cf + cr) / (m * speed), -(a * cf - b * cr) / (m * speed)])
    D = np.array([cf / m, (ct + cr * kdr) / m])
    f = np.logspace(-2, 1, 50)
    s = 2j * np.pi * f
    h = np.array([C @ np.linalg.solve(si * np.eye(2) - A, B) + D for si in s])
    k_delta_d, k_theta_d = L / speed**2, v.controller.K_theta / G        # eq 6
    tau = tilt_time_constant(v.hydraulics)
    expected = k_delta_d * h[:, 0] + k_theta_d * h[:, 1] / (1 + tau * s)
    np.testing.assert_allclose(vehicle_response(v, speed, f).ay(0.0), expected, rtol=1e-9)


def test_lateral_dc_gains_match_the_steady_bicycle(clever):
    lat = clever.vehicle.lateral
    for kmh in SPEEDS_KMH:
        v = kmh / 3.6
        g1, g2 = lateral_dynamics(lat, v).dc_gain()
        den = lat.L / v**2 + understeer_gradient(lat)
        assert g1 == pytest.approx(1 / den, rel=1e-10)
        assert g2 == pytest.approx(-(lat.K_delta_r - lat.C_theta_f / lat.C_alpha_f) / den,
                                   rel=1e-10)


def test_lateral_poles_without_tyre_lag_are_the_bicycle_poles(variant):
    cfg = variant(**{"lateral.sigma_f": "0", "lateral.sigma_r": "0"})
    lat = cfg.vehicle.lateral
    cf, cr, a, b, m, iz = lat.C_alpha_f, 2 * lat.C_alpha_r, lat.a, lat.b, lat.m, lat.I_z
    for kmh in (20, 60, 120):
        v = kmh / 3.6
        sys = lateral_dynamics(lat, v)
        assert np.count_nonzero(np.trim_zeros(sys.den, "f")) == 3    # two states
        # Characteristic polynomial of the two-state bicycle model (eqs 11-12).
        c1 = (cf + cr) / (m * v) + (a * a * cf + b * b * cr) / (iz * v)
        c0 = cf * cr * lat.L**2 / (m * iz * v * v) + (b * cr - a * cf) / iz
        expected = np.sort_complex(np.roots([1, c1, c0]))
        np.testing.assert_allclose(np.sort_complex(sys.poles()), expected, rtol=1e-10)


def test_tyre_lag_adds_one_state_per_axle_and_tends_to_no_lag(variant, clever):
    def order(lat):
        return np.trim_zeros(lateral_dynamics(lat, 10.0).den, "f").size - 1

    assert order(clever.vehicle.lateral) == 4
    assert order(variant(**{"lateral.sigma_r": "0"}).vehicle.lateral) == 3  # "third order"
    omega = 2 * np.pi * np.array([0.1, 1.0, 3.0])
    no_lag = variant(**{"lateral.sigma_f": "0", "lateral.sigma_r": "0"}).vehicle.lateral
    # below the file's bound (0 or >= 1 mm), so built directly: the model tends to no lag
    tiny = dataclasses.replace(clever.vehicle.lateral, sigma_f=1e-7, sigma_r=1e-7)
    np.testing.assert_allclose(lateral_dynamics(tiny, 10.0).at(omega),
                               lateral_dynamics(no_lag, 10.0).at(omega), rtol=1e-5)


def test_lateral_high_frequency_limit_is_the_camber_thrust(clever):
    """Far above the tyre lag the slip force only integrates: ay/δf -> (V/σf)·(Cαf/m)/s,
    while the unlagged camber thrust stays: ay/θ -> Cθf/m."""
    lat = clever.vehicle.lateral
    omega = 2 * np.pi * 1e5
    h = lateral_dynamics(lat, 10.0).at(np.array([omega]))[:, 0]
    assert h[0] * 1j * omega == pytest.approx(10.0 / lat.sigma_f * lat.C_alpha_f / lat.m,
                                              rel=1e-3)
    assert h[1] == pytest.approx(lat.C_theta_f / lat.m, rel=1e-3)


def test_cabin_moment_by_hand(variant):
    """Eqs 26-32 with Table 1 numbers worked by hand, mc for the printed 'mf'."""
    cfg = variant()
    v = cfg.vehicle
    xi = 0.0872665
    y_f = 0.271 + xi * 1.97                 # eq 26
    y_c = 0.59 - 0.271 - 0.904 * xi         # eq 27
    bm = 0.84 * 408.0
    g3_static = -(bm * (y_f + y_c) + (250 * 2.4 - bm) * y_c) * G / 2.4        # eq 31, s = 0
    g4 = ((250 * 2.4 - bm) * (0.59 - 0.271) + bm * 0.59) / 2.4                  # eq 32
    geo = tilt_geometry(v)
    assert (geo.y_f, geo.y_c, geo.z_c, geo.z_theta) == pytest.approx((y_f, y_c, 0.59, 0.271),
                                                                     rel=1e-12)
    g3, g4_block = cabin_moment(v)
    assert g3.num == pytest.approx([100.0, 0.0, g3_static], rel=1e-12)   # Ic·s² term
    assert g4_block.dc_gain() == pytest.approx(g4, rel=1e-12)
    # Near balance: Kθ = 1 tilts to ay/g, where gravity nearly cancels the ay moment.
    assert g4 / (-g3_static / G) == pytest.approx(0.961, abs=0.001)


def test_suspension_poles_and_static_gains_by_hand(clever):
    s = rear_suspension(clever.vehicle)
    inertia = 13.3 + 100.0
    xi = 0.0872665
    bm = 0.84 * 408.0
    y_f, y_c = 0.271 + xi * 1.97, 0.59 - 0.271 - 0.904 * xi
    gravity = (bm * (y_f + y_c) + (250 * 2.4 - bm) * y_c) * G / 2.4
    h_rt = 0.54 - 0.271
    stiffness = 0.84**2 / 2 * 21e3 + (250 - bm / 2.4) * G * h_rt - gravity   # eq 34, Krφ = 0
    damping = 0.84**2 / 2 * 1890.0
    expected = np.roots([inertia, damping, stiffness])
    np.testing.assert_allclose(np.sort_complex(s.poles()), np.sort_complex(expected), rtol=1e-10)
    wn = np.sqrt(stiffness / inertia) / (2 * np.pi)
    assert 1.0 < wn < 1.3   # the roll mode behind the paper's 1-2 Hz load-transfer peak
    # Static: φ = (ay·b_ay − Mx/I)/(stiffness/I); ΔFz = −Ks·T/2·φ.
    b_ay = (250 - bm / 2.4) * h_rt - 1.56 / 2.4 * 408 * 0.54
    g5, g6 = s.dc_gain()
    assert g5 == pytest.approx(-0.84 / 2 * 21e3 * b_ay / stiffness, rel=1e-10)
    assert g6 == pytest.approx(0.84 / 2 * 21e3 / stiffness, rel=1e-10)


def test_roll_bar_changes_load_transfer_but_not_lateral_acceleration(variant):
    soft, stiff = variant(), variant(**{"suspension.K_r_phi": "5000"})
    f = np.logspace(-2, 0.3, 30)
    a = vehicle_response(soft.vehicle, 30 / 3.6, f)
    b = vehicle_response(stiff.vehicle, 30 / 3.6, f)
    np.testing.assert_allclose(a.ay(0.4), b.ay(0.4), rtol=1e-12)
    assert np.max(np.abs(a.dfz(0.4) - b.dfz(0.4)) / np.abs(a.dfz(0.4))) > 0.05


def test_full_hydraulics_eq_54_56(variant, clever):
    h = clever.vehicle.hydraulics
    full = variant(**{"hydraulics.actuator": "full"}).vehicle.hydraulics
    # Open loop G9: a free integrator and the pair of eq 56.
    ap2 = h.A_p**2
    wn = np.sqrt(4 * h.beta_e * (ap2 - h.B_p * h.K_c) / (h.V_t * h.M_t))
    zeta = wn / 2 * (h.V_t * h.B_p / (4 * h.beta_e * ap2) - h.K_c * h.M_t / ap2) / (
        1 - h.B_p * h.K_c / ap2)
    pair = np.roots([1 / wn**2, 2 * zeta / wn, 1])
    poles = np.sort_complex(valve_actuator(h).poles())
    np.testing.assert_allclose(poles, np.sort_complex(np.concatenate([[0.0], pair])),
                               rtol=1e-9, atol=1e-9)
    # Closed loop: unit gain, a dominant pole close to −1/τ, the resonance far above.
    t = tilt_servo(dataclasses.replace(clever.vehicle, hydraulics=full))
    assert t.dc_gain() == pytest.approx(1.0, rel=1e-12)
    dominant = max(t.poles(), key=lambda p: p.real)
    assert dominant.real == pytest.approx(-1 / tilt_time_constant(h), rel=0.01)
    assert min(abs(p) for p in t.poles() if p != dominant) > 50 * abs(dominant)


def test_full_hydraulics_barely_change_the_frequency_response(variant, clever):
    full = variant(**{"hydraulics.actuator": "full"})
    f = np.logspace(-2, np.log10(2), 40)
    a = vehicle_response(clever.vehicle, 30 / 3.6, f).ay(0.4)
    b = vehicle_response(full.vehicle, 30 / 3.6, f).ay(0.4)
    assert np.max(np.abs(b - a) / np.abs(a)) < 0.01
