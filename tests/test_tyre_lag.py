"""``lateral.tyre_lag``: the paper's "third order G1 and G2" as a reading of the vehicle file,
and the calibration of the paper preset's unpublished parameters (docs/scripts/
calibrate_preset.py).

The readings are checked against a state-space bicycle model with relaxation states written out
here from eqs 11-18 (not from the closed form of lateral_dynamics), and the non-linear model
against the same vehicle with the dropped σ set to 0. The calibration is checked on a small grid
and at the committed preset, whose numbers are recomputed through the scalar paths (one
vehicle's Bode data and the sweep), not through the scan's batched code.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tiltgain import Override, load_config
from tiltgain.linear.lateral_dynamics import lateral_dynamics, relaxation_lengths
from tiltgain.linear.param_set import ParamSet

ROOT = Path(__file__).resolve().parents[1]
PRESET = ROOT / "configs" / "clever-paper.yaml"
SCRIPT = ROOT / "docs" / "scripts" / "calibrate_preset.py"


def _state_space_g(lat, V: float, lag_f: bool, lag_r: bool, omega: np.ndarray) -> np.ndarray:
    """G1, G2 (ay per δf and per θ) of eqs 11-18 as a state-space model, shape (2, F)."""
    cf, cr, ct, k = lat.C_alpha_f, 2 * lat.C_alpha_r, lat.C_theta_f, lat.K_delta_r
    a, b, m, iz = lat.a, lat.b, lat.m, lat.I_z
    # states v, r, then α'f and α'r where lagged; inputs δf, θ
    n = 2 + lag_f + lag_r
    A, B = np.zeros((n, n)), np.zeros((n, 2))
    # slip angles αf = δf − (v + a r)/V, αr = kθ − (v − b r)/V as rows over (states, inputs)
    af_x, af_u = np.zeros(n), np.array([1.0, 0.0])
    af_x[0], af_x[1] = -1 / V, -a / V
    ar_x, ar_u = np.zeros(n), np.array([0.0, k])
    ar_x[0], ar_x[1] = -1 / V, b / V
    # the force-producing slip: the lag state where lagged, else the slip itself
    i = 2
    if lag_f:
        Ff_x, Ff_u = np.eye(n)[i], np.zeros(2)
        A[i], B[i] = V / lat.sigma_f * (af_x - np.eye(n)[i]), V / lat.sigma_f * af_u
        i += 1
    else:
        Ff_x, Ff_u = af_x, af_u
    if lag_r:
        Fr_x, Fr_u = np.eye(n)[i], np.zeros(2)
        A[i], B[i] = V / lat.sigma_r * (ar_x - np.eye(n)[i]), V / lat.sigma_r * ar_u
    else:
        Fr_x, Fr_u = ar_x, ar_u
    fy_x = cf * Ff_x + cr * Fr_x                               # m·(v' + V r) = Fyf + Fyr
    fy_u = cf * Ff_u + cr * Fr_u + np.array([0.0, ct])
    mz_x = a * cf * Ff_x - b * cr * Fr_x                       # Iz r' = a Fyf − b Fyr
    mz_u = a * cf * Ff_u - b * cr * Fr_u + np.array([0.0, a * ct])
    A[0], B[0] = fy_x / m, fy_u / m
    A[0, 1] -= V
    A[1], B[1] = mz_x / iz, mz_u / iz
    C, D = fy_x / m, fy_u / m                                  # ay = v' + V r = Fy/m
    out = np.empty((2, omega.size), complex)
    for j, w in enumerate(omega):
        x = np.linalg.solve(1j * w * np.eye(n) - A, B)
        out[:, j] = C @ x + D
    return out


@pytest.mark.parametrize("reading, lag_f, lag_r", [("both-axles", True, True),
                                                   ("front-only", True, False),
                                                   ("rear-only", False, True)])
@pytest.mark.parametrize("kmh", [10.0, 30.0, 120.0])
def test_each_reading_is_the_state_space_model_it_names(variant, reading, lag_f, lag_r, kmh):
    lat = variant(**{"lateral.tyre_lag": reading}).vehicle.lateral
    V = kmh / 3.6
    omega = 2 * np.pi * np.logspace(-2, 1, 31)
    got = lateral_dynamics(lat, V).at(omega)
    want = _state_space_g(lat, V, lag_f, lag_r, omega)
    np.testing.assert_allclose(got, want, rtol=1e-10)
    # the order: the denominator's degree is 2 + the number of lagged axles
    den = np.trim_zeros(np.asarray(lateral_dynamics(lat, V).den), "f")
    assert den.size - 1 == 2 + lag_f + lag_r


def test_a_one_axle_reading_equals_that_sigma_set_to_zero_and_arrays_follow_the_base(variant):
    front = variant(**{"lateral.tyre_lag": "front-only"}).vehicle
    zero = variant(**{"lateral.sigma_r": "0 m"}).vehicle
    a, b = lateral_dynamics(front.lateral, 8.0), lateral_dynamics(zero.lateral, 8.0)
    np.testing.assert_array_equal(a.nums, b.nums)
    np.testing.assert_array_equal(a.den, b.den)
    assert relaxation_lengths(front.lateral) == (front.lateral.sigma_f, 0.0)
    # a ParamSet takes the reading of its base vehicle for every vehicle
    ps = ParamSet.from_values(front, {"lateral.sigma_r": [0.1, 0.5]})
    sf, sr = relaxation_lengths(ps.lateral)
    assert np.all(sr == 0) and np.all(sf == front.lateral.sigma_f)
    rear = variant(**{"lateral.tyre_lag": "rear-only"}).vehicle
    assert relaxation_lengths(rear.lateral) == (0.0, rear.lateral.sigma_r)


def test_the_nonlinear_model_follows_the_reading(variant):
    from tiltgain.nonlinear.commands import open_loop_command
    from tiltgain.nonlinear.vehicle import NonlinearVehicle

    front = variant(**{"lateral.tyre_lag": "front-only"}).vehicle
    zero = variant(**{"lateral.sigma_r": "0 m"}).vehicle
    y = np.zeros(12)
    y[0], y[1], y[2], y[3], y[4] = 0.3, 0.2, 0.01, 0.02, 0.05
    cmd = open_loop_command(lambda t: 0.03, lambda t: 0.05)
    fa = NonlinearVehicle(front, 8.0).equations(cmd)(0.1, list(y))
    fz = NonlinearVehicle(zero, 8.0).equations(cmd)(0.1, list(y))
    assert fa == fz
    both = variant().vehicle
    fb = NonlinearVehicle(both, 8.0).equations(cmd)(0.1, list(y))
    assert fb[3] != 0.0 and fa[3] == 0.0          # the rear lag state moves only when lagged


@pytest.mark.slow
def test_a_bad_reading_is_exit_2_on_one_line(edited_file):
    path = edited_file(("tyre_lag: both-axles", "tyre_lag: third-order"))
    proc = subprocess.run([sys.executable, "-m", "tiltgain", "show", str(path)],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "lateral.tyre_lag" in lines[0] and str(path) in lines[0]
    assert "both-axles, front-only, rear-only" in lines[0]
    missing = edited_file(("  tyre_lag: both-axles", "  "), name="missing.yaml")
    proc = subprocess.run([sys.executable, "-m", "tiltgain", "show", str(missing)],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and "lateral.tyre_lag" in proc.stderr
    assert "Traceback" not in proc.stderr


# --------------------------------------------------------------------------------------------
# The calibration


def _script():
    spec = importlib.util.spec_from_file_location("calibrate_preset", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def cal():
    return _script()


@pytest.fixture(scope="module")
def small(cal):
    """A 4 x 2 x 3 grid around the preset's point."""
    return cal.scan(sigma_f=(0.0, 0.15, 0.175, 0.2), sigma_r=(0.0, 0.4), tau=(0.22, 0.23, 0.254))


def test_the_small_grid_has_a_feasible_front_only_point_and_the_chosen_one_meets_all(cal, small):
    feas = small.feasible & small.reading("front-only")
    assert np.count_nonzero(feas) >= 1
    i = cal.choose(small)
    assert small.feasible[i] and small.sigma_r[i] == 0 and small.sigma_f[i] > 0
    beyond = set()
    for c, reachable in zip(cal.CONSTRAINTS, small.reachable, strict=True):
        v = float(c.value(small.metrics)[i])
        if reachable:
            assert c.lo <= v <= c.hi, (c.key, v)
        else:                      # no point of the grid meets it: reported, not fitted
            beyond.add(c.key)
            assert not np.any(small.meets[:, list(cal.CONSTRAINTS).index(c)])
    # figures 15 and 17's load-transfer axes are beyond σf, σr and τ (docs/presets.md)
    assert beyond == {"f15_amp", "f17_amp"}
    # the fourth-order reading with the default file's σr = 0.4 m and τ = 0.254 s is not
    # feasible: figure 20's resonance leaves its axis (the issue's finding)
    j = np.flatnonzero((small.sigma_f == 0.2) & (small.sigma_r == 0.4) & (small.tau == 0.254))
    assert j.size == 1 and not small.feasible[j[0]]
    assert small.metrics["dtc_ay_max_db"][j[0]] > 4.0


def test_the_scan_marks_a_point_infeasible_when_one_constraint_fails(cal, small):
    for j, c in enumerate(cal.CONSTRAINTS):
        v = c.value(small.metrics)
        inside = (v >= c.lo) & (v <= c.hi)
        np.testing.assert_array_equal(small.meets[:, j], inside)
    assert np.all(small.reachable == small.meets.any(axis=0))
    assert np.all(small.feasible == small.meets[:, small.reachable].all(axis=1))
    assert np.all(small.margin()[~small.feasible] < 0)
    assert np.all(small.margin()[small.feasible] >= 0)


def test_the_committed_preset_meets_every_constraint_through_the_scalar_paths(cal):
    """Independent of the scan's batched code: the preset as written, one vehicle."""
    from tiltgain.design.schedule import frequency_grid
    from tiltgain.design.sweep import dtc_response, sweep
    from tiltgain.linear.closed_loop import vehicle_response
    from tiltgain.linear.tilt_actuator import tilt_time_constant

    cfg = load_config(PRESET, [Override("sweep.speeds", "30 km/h")])
    v = cfg.vehicle
    assert v.lateral.tyre_lag == cal.READING
    assert math.isclose(tilt_time_constant(v.hydraulics), 0.23, rel_tol=1e-5)
    k30 = sweep(cfg).rows[0].K_dtheta
    assert 0.38 <= k30 <= 0.42
    f = frequency_grid(cfg.sweep.plot_band, cfg.sweep.points_per_decade)
    dtc = dtc_response(cfg, 30 / 3.6, f)
    resp = vehicle_response(v, 30 / 3.6, f)
    ay = 20 * np.log10(np.abs(dtc.ay(0.0)))
    assert 0.0 <= ay.max() <= 4.0 and ay.min() >= -4.0
    assert 1.0 <= f[np.argmax(ay)] <= 2.0
    for k in (0.2, 0.3, 0.4):
        assert 20 * np.log10(np.abs(resp.ay(k))).max() <= 0.0, k
    phase = np.degrees(np.unwrap(np.angle(dtc.ay(0.0))))
    assert -100 <= phase.min() and phase.max() <= 50
    dfz = 20 * np.log10(np.abs(dtc.dfz(0.0)))
    assert 30 <= dfz.min() and dfz.max() <= 60 and 1.0 <= f[np.argmax(dfz)] <= 2.0


def test_writing_the_preset_replaces_only_its_block(cal, small, tmp_path):
    path = tmp_path / "preset.yaml"
    path.write_text("name: x\n", encoding="utf-8")
    i = cal.choose(small)
    block = cal.preset_block(small, i)
    assert cal.write_preset(block, path)
    assert not cal.write_preset(block, path)              # idempotent
    text = path.read_text(encoding="utf-8")
    assert text.startswith("name: x\n") and text.count(cal.BEGIN) == 1
    other = block.replace(f"value: {small.sigma_f[i]:g} m", "value: 0.123 m")
    assert cal.write_preset(other, path)
    assert "0.123 m" in path.read_text(encoding="utf-8")
    assert path.read_text(encoding="utf-8").count(cal.BEGIN) == 1


@pytest.mark.slow
def test_the_committed_preset_is_the_full_calibrations_result():
    proc = subprocess.run([sys.executable, str(SCRIPT), "--check"], capture_output=True,
                          text=True, cwd=ROOT)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert "front-only" in proc.stdout


def test_the_default_file_keeps_both_axles(clever):
    assert clever.vehicle.lateral.tyre_lag == "both-axles"
    assert dataclasses.replace(clever.vehicle.lateral).sigma_r == 0.4


@pytest.mark.slow
def test_the_scans_chirp_amplitudes_match_the_linear_time_response(cal):
    """Figures 14-19 enter the scan as steady-state amplitudes (peak gain over 0.1-2 Hz times the
    input); the linear model's own time response to compare-models' chirps peaks within 5 %."""
    from tiltgain import compare_models

    cfg = load_config(PRESET)
    m = cal.linear_metrics(cal.preset_config(), ParamSet.single(cfg.vehicle))
    cmp = compare_models(cfg, 30 / 3.6)
    for case in cmp.cases:
        for out, attr in (("ay", "a_y"), ("dfz", "dF_z")):
            peak = float(np.max(np.abs(getattr(case.linear, attr))))
            assert float(m[f"chirp_{case.name}_{out}"][0]) == pytest.approx(peak, rel=0.05), \
                (case.name, out)
