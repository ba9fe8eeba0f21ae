"""The tilt servo models of hydraulics.actuator (eqs 54-57 and 33) against independent
references: the non-linear model linearised by central differences, hand-built state-space
systems, and the brute-force python-control scan for the optimiser under ``coupled``."""

from __future__ import annotations

import numpy as np
import pytest

from tiltgain.design.brute_force import brute_force_gain, closed_loop_ay
from tiltgain.design.schedule import frequency_grid
from tiltgain.design.sweep import gain_choice, sweep
from tiltgain.linear.closed_loop import vehicle_response
from tiltgain.linear.controller import controller_gains
from tiltgain.linear.tilt_actuator import tilt_time_constant
from tiltgain.linear.vehicle_system import tilt_response, vehicle_blocks
from tiltgain.nonlinear.linearise import (
    closed_loop_of_plant,
    linearise,
    plant_frequency_response,
)
from tiltgain.nonlinear.vehicle import linear_equivalent

FREQ = np.logspace(-2, 1, 61)


@pytest.mark.parametrize("kmh", [30, 60, 120])
def test_coupled_equals_the_linearised_non_linear_model(clever, kmh):
    """Every input/output pair of the plant (ay, ΔFz, θ per δf, θd) of the coupled servo,
    with the non-linear model's gains at rest, equals the non-linear model linearised by
    central differences to 1e-4 relative at every frequency of 0.01-10 Hz."""
    v = clever.vehicle
    speed = kmh / 3.6
    lin = linearise(v, speed, FREQ)
    assert lin.step_check < 1e-8                     # the step is in its flat range
    reference = lin.system.response(FREQ)
    rest = linear_equivalent(v)
    assert rest.hydraulics.actuator == "coupled"
    model = plant_frequency_response(rest, speed, FREQ)
    rel = np.abs(model - reference) / np.abs(reference)
    assert np.max(rel) <= 1e-4
    # and so do the closed loops at a gain
    gains = controller_gains(rest, speed, 0.4)
    a, b = closed_loop_of_plant(model, gains), closed_loop_of_plant(reference, gains)
    assert np.max(np.abs(a - b) / np.abs(b)) <= 1e-4


def test_first_order_misses_the_linearisation_where_the_issue_says(clever, variant):
    """θ/θd at 2 Hz, 30 km/h: −91° for the loaded piston (the linearisation) against −73°
    for eq 57 (issue 15's figures); the oil-column mode at 4.97 Hz with ζ 0.39."""
    v = clever.vehicle
    lin = linearise(v, 30 / 3.6, np.array([2.0]))
    phase = np.degrees(np.angle(lin.system.response([2.0])[0, 2, 1]))
    assert phase == pytest.approx(-91.2, abs=0.3)
    paper = variant(**{"hydraulics.actuator": "first-order"}).vehicle
    first = plant_frequency_response(paper, 30 / 3.6, [2.0])[0, 2, 1]
    assert np.degrees(np.angle(first)) == pytest.approx(
        -np.degrees(np.arctan(2 * np.pi * 2.0 * tilt_time_constant(v.hydraulics))), abs=1e-9)
    poles = lin.system.poles()
    oil = poles[np.argmin(np.abs(np.abs(poles) / (2 * np.pi) - 4.97))]
    assert abs(oil) / (2 * np.pi) == pytest.approx(4.97, abs=0.01)
    assert -oil.real / abs(oil) == pytest.approx(0.39, abs=0.01)


def _servo_by_hand(h, mass, k_load=0.0):
    """θ/θd of the valve-piston loop as a state space (θ, θ', ΔPL), the piston of mass
    ``mass`` with a restoring load ``k_load``·θ on the tilt axis, evaluated on FREQ."""
    bt, ap = h.b_theta, h.A_p
    m_theta = mass / bt**2                          # inertia on the tilt axis
    c = 4 * h.beta_e / h.V_t
    A = np.array([[0, 1, 0],
                  [-k_load / m_theta, -h.B_p / bt**2 / m_theta, ap / bt / m_theta],
                  [-c * h.K_q * h.K_xv, -c * ap / bt, c * h.K_c]])
    B = np.array([0, 0, c * h.K_q * h.K_xv])
    s = 2j * np.pi * FREQ
    return np.array([np.linalg.solve(x * np.eye(3) - A, B)[0] for x in s])


def test_second_order_is_eq_56_with_the_cabin_on_the_piston(variant):
    cfg = variant(**{"hydraulics.actuator": "second-order"})
    v = cfg.vehicle
    t, ts = tilt_response(vehicle_blocks(v, 30 / 3.6), FREQ)
    assert not np.any(ts)
    h = v.hydraulics
    expected = _servo_by_hand(h, h.M_t + v.suspension.I_c * h.b_theta**2)
    np.testing.assert_allclose(t, expected, rtol=1e-9)


def test_full_is_eq_56_with_the_piston_alone(variant):
    v = variant(**{"hydraulics.actuator": "full"}).vehicle
    t, _ = tilt_response(vehicle_blocks(v, 30 / 3.6), FREQ)
    np.testing.assert_allclose(t, _servo_by_hand(v.hydraulics, v.hydraulics.M_t), rtol=1e-9)


@pytest.mark.parametrize("kmh", [30, 60, 120])
def test_compensated_law_holds_the_steady_state_at_every_gain(variant, kmh):
    """Under coupled the steady state moves with Kδθ for fixed demand gains (Kc droops the
    tilt), so the compensated law's Kδd is affine in Kδθ: ay/ayd(0) = 1 at every gain, from
    python-control's own algebra (the brute-force reference)."""
    cfg = variant(**{"hydraulics.actuator": "coupled"})
    speed = kmh / 3.6
    for k in (0.0, 0.2, 0.6):
        _, steady = closed_loop_ay(cfg, speed, k, [1.0])
        assert steady == pytest.approx(1.0, abs=1e-9)
    g0, g1 = controller_gains(cfg.vehicle, speed, 0.0), controller_gains(cfg.vehicle, speed, 0.6)
    assert g0.K_delta_d != g1.K_delta_d
    _, fixed = closed_loop_ay(cfg, speed, 0.6, [1.0], gains=g0)
    assert abs(fixed - 1.0) > 1e-4               # with Kδd fixed it would move


def _optimiser_and_scan(cfg, speed):
    """The exact optimiser's choice at ``speed`` [m/s] on the sweep's grid, and the
    python-control scan and bisection's gain and feasibility there."""
    s = cfg.sweep
    r = vehicle_response(cfg.vehicle, speed, frequency_grid(s.band, s.points_per_decade))
    brute, feasible = brute_force_gain(cfg, speed, step=0.01, xtol=1e-8)
    return gain_choice(cfg, r), brute, feasible


@pytest.mark.parametrize("kmh", [30, 50, 90])
@pytest.mark.parametrize("criterion", ["no-rise", "below-demand"])
@pytest.mark.slow
def test_coupled_optimiser_matches_a_brute_force_scan(variant, kmh, criterion):
    """The exact optimiser on the linear-fractional closed loop against a scan and bisection
    with python-control (tiltgain.design.brute_force), gain for gain."""
    cfg = variant(**{"hydraulics.actuator": "coupled", "sweep.criterion": criterion,
                     "sweep.points_per_decade": "40"})
    speed = kmh / 3.6
    choice, brute, feasible = _optimiser_and_scan(cfg, speed)
    assert choice.feasible == feasible
    assert choice.gain == pytest.approx(brute, abs=2e-6)


@pytest.mark.slow
def test_coupled_certificate_holds_at_the_chosen_gain(variant):
    """The worst ratio the optimiser reports is the one python-control measures there, and no
    scanned smaller gain meets the criterion."""
    cfg = variant(**{"hydraulics.actuator": "coupled", "sweep.points_per_decade": "40"})
    speed = 40 / 3.6
    s = cfg.sweep
    freq = frequency_grid(s.band, s.points_per_decade)
    choice = gain_choice(cfg, vehicle_response(cfg.vehicle, speed, freq))
    h, steady = closed_loop_ay(cfg, speed, choice.gain, freq)
    assert 20 * np.log10(np.max(np.abs(h)) / abs(steady)) == pytest.approx(choice.rise_db,
                                                                            abs=1e-9)
    assert choice.rise_db <= 1e-9
    for k in np.arange(0.0, choice.gain - 1e-4, 0.01):
        h, steady = closed_loop_ay(cfg, speed, k, freq)
        assert np.max(np.abs(h)) / abs(steady) > 1.0


def test_coupled_sweep_rows_are_the_definitions(variant):
    """The table's Kδd is the law's at the chosen gain, and its figures are those of the
    linear-fractional closed loop at that gain."""
    cfg = variant(**{"hydraulics.actuator": "coupled"})
    result = sweep(cfg)
    row = next(r for r in result.rows if r.speed_kmh == 60)
    g = controller_gains(cfg.vehicle, row.speed_ms, row.K_dtheta)
    assert row.K_delta_d == pytest.approx(g.K_delta_d, rel=1e-12)
    assert row.ay_steady_state == pytest.approx(1.0, abs=1e-9)


@pytest.mark.parametrize("kmh,tol", [(30, "2"), (40, "2"), (70, "3")])
@pytest.mark.slow
def test_coupled_kinematic_quartic_matches_a_brute_force_scan(variant, kmh, tol):
    """With fixed demand gains (the kinematic law) the steady state moves with Kδθ under
    coupled: no-rise is then one quartic per frequency, solved exactly from its roots; against
    the python-control scan, whose steady state is the system's own DC gain at each K."""
    cfg = variant(**{"hydraulics.actuator": "coupled", "controller.steer_demand": "kinematic",
                     "sweep.tol": f"{tol} dB", "sweep.points_per_decade": "40"})
    speed = kmh / 3.6
    s = cfg.sweep
    r = vehicle_response(cfg.vehicle, speed, frequency_grid(s.band, s.points_per_decade))
    assert r.loop is not None and abs(r.steady(0.5)[0] - r.steady(0.0)[0]) > 1e-3
    choice = gain_choice(cfg, r)
    brute, feasible = brute_force_gain(cfg, speed, step=0.01, xtol=1e-8)
    assert choice.feasible == feasible
    assert choice.gain == pytest.approx(brute, abs=2e-6)


@pytest.mark.parametrize("kmh,law", [(30, "compensated"), (40, "compensated"),
                                     (90, "compensated"), (110, "compensated"),
                                     (60, "kinematic")])
@pytest.mark.slow
def test_coupled_monotone_matches_a_brute_force_scan(variant, kmh, law):
    """``monotone`` on the linear-fractional closed loop: every pair bound is a quartic in
    Kδθ, solved exactly on subsets of pairs; against the python-control scan and bisection
    (feasible rows) or bounded minimisation of the worst excess (30 and 110 km/h, where no
    gain meets it), each pair straight from its definition."""
    cfg = variant(**{"hydraulics.actuator": "coupled", "sweep.criterion": "monotone",
                     "controller.steer_demand": law, "sweep.points_per_decade": "40"})
    speed = kmh / 3.6
    choice, brute, feasible = _optimiser_and_scan(cfg, speed)
    assert choice.feasible == feasible
    if feasible:
        assert choice.gain == pytest.approx(brute, abs=2e-6)
    else:   # the least-rise gain: its worst excess is the scan's minimum, to its tolerance
        freq = frequency_grid(cfg.sweep.band, cfg.sweep.points_per_decade)
        excess = [_monotone_excess_db(cfg, speed, k, freq) for k in (choice.gain, brute)]
        assert excess[0] <= excess[1] + 1e-7
        assert choice.rise_db == pytest.approx(excess[0], abs=1e-9)
        assert choice.gain == pytest.approx(brute, abs=1e-4)


def _monotone_excess_db(cfg, speed, gain, freq):
    """The worst |H(f_j)|/|H(f_i)|, i < j, from python-control at one gain [dB]."""
    h, _ = closed_loop_ay(cfg, speed, gain, freq)
    mag = np.abs(h)
    return float(20 * np.log10(max(mag[j] / mag[:j].min() for j in range(1, mag.size))))


@pytest.mark.slow
def test_coupled_monotone_sweep_holds_below_its_boundary(variant):
    """A whole ``monotone`` sweep on the coupled servo: the rows that meet it are ok, those
    below the feasibility boundary are held at K*, whose row just meets it (python-control)."""
    cfg = variant(**{"hydraulics.actuator": "coupled", "sweep.criterion": "monotone",
                     "sweep.points_per_decade": "40"})
    result = sweep(cfg, check_step_kmh=0)
    status = {r.speed_kmh: r.status for r in result.rows}
    assert status[10] == "held" and status[60] == "ok"
    low = result.boundaries[0]
    assert low.infeasible_side == "below" and 20 < low.speed_kmh < 60
    freq = result.freq_hz
    at_boundary = _monotone_excess_db(cfg, low.speed_kmh / 3.6, low.gain, freq)
    assert at_boundary <= 1e-6
    assert all(r.K_dtheta == low.gain for r in result.rows if r.speed_kmh < low.speed_kmh)


def test_linearise_command_writes_its_outputs(cli, clever_path, tmp_path):
    import json

    out = tmp_path / "lin"
    result = cli("linearise", str(clever_path), "--speed", "30", "--speed", "60", "--out",
                 str(out), "--no-plots")
    assert result.exit_code == 0, result.output
    assert "4.97 Hz" in result.output
    doc = json.loads((out / "linearise.json").read_text())
    assert [s["speed_kmh"] for s in doc["speeds"]] == [30, 60]
    assert all(s["plant_error_at_rest"] < 1e-6 for s in doc["speeds"])
    assert (out / "linearise.csv").read_text().startswith("speed_kmh,freq_hz,response,model")


@pytest.mark.parametrize("kmh", [10, 30, 120])
@pytest.mark.parametrize("law", ["compensated", "kinematic"])
def test_coupled_closed_loop_equals_the_linearised_vehicle_under_sdtc(clever, kmh, law):
    """ay/ayd and ΔFz/ayd of the linear-fractional closed loop (tiltgain.linear.response) at
    several gains against the SDTC loop closed around the linearised non-linear plant."""
    rest = linear_equivalent(clever.vehicle)
    speed = kmh / 3.6
    reference = linearise(rest, speed, FREQ).system.response(FREQ)
    r = vehicle_response(rest, speed, FREQ, law)
    for k in (0.0, 0.37, 2.0):
        loop = closed_loop_of_plant(reference, controller_gains(rest, speed, k, law))
        np.testing.assert_allclose(r.ay(k), loop[:, 0], rtol=1e-7)
        np.testing.assert_allclose(r.dfz(k), loop[:, 1], rtol=1e-7)


@pytest.mark.parametrize("kmh", [30, 110, 120])
def test_steering_loop_stability_is_python_controls(clever, kmh):
    """The Routh-Hurwitz test of the coupled servo's steering loop (den − Kδθ·num(Tδ)) at
    each gain against the poles of python-control's closed loop at that gain: every pole in
    Re s < 0 exactly where the loop is called stable (the 110-120 km/h loop goes unstable
    near Kδθ = 10 and is stable again at 30)."""
    from tiltgain.linear.lti import closed_loop
    from tiltgain.linear.param_set import ParamSet
    from tiltgain.linear.vehicle_system import model_blocks, steering_loop

    speed = kmh / 3.6
    blocks = model_blocks(ParamSet.single(clever.vehicle), np.array([speed]))
    gains = np.array([0.0, 0.43, 3.0, 10.0, 30.0])
    seen = []
    for k in gains:
        ok, _ = steering_loop(blocks, np.array([k]))
        poles = closed_loop(clever.vehicle, speed, float(k), with_dfz=False).poles()
        assert bool(ok[0]) == bool(np.all(poles.real < 0)), (k, poles)
        seen.append(bool(ok[0]))
    if kmh >= 110:
        assert seen == [True, True, True, False, True]


@pytest.mark.parametrize("amplitude_deg, targets", [
    (10.0, {"steer": (0.087, 0.171, None), "tilt": (0.2, 0.15, 0.1)}),
    (1.0, {"tilt": (0.05, 0.05, 0.05)})])
@pytest.mark.slow
def test_default_file_meets_issue_15s_compare_models_targets(clever, amplitude_deg, targets):
    """Issue 15's targets for the bundled file (its servo the coupled one the check stands
    for): the tilt chirp's NRMS of ay / ΔFz / θ at ±10° and at ±1° of tilt demand, and the
    steer chirp no worse than on eq 57 before (0.087 / 0.171)."""
    import math

    from tiltgain import compare_models

    cmp = compare_models(clever, 30 / 3.6, tilt_amplitude=math.radians(amplitude_deg))
    for case in cmp.cases:
        if case.name not in targets:
            continue
        for key, bound in zip(("a_y", "dF_z", "theta"), targets[case.name], strict=True):
            if bound is not None:
                assert case.nrms[key] <= bound, (case.name, key, case.nrms[key])


@pytest.mark.parametrize("law", ["compensated", "kinematic"])
@pytest.mark.parametrize("criterion", ["no-rise", "below-demand"])
def test_batched_coupled_ratios_equal_each_rows_bounds(variant, law, criterion):
    """Rows.ratios and Rows.worst (all rows at once) against Bounds.ratio and worst_rise of
    each row's own bounds (the per-row form they replaced), bit for bit; the kinematic law on
    the coupled servo has rows whose steady state moves with Kδθ (the quartic form)."""
    from tiltgain.design.boundary import _rows
    from tiltgain.design.optimiser import worst_rise
    from tiltgain.linear.param_set import ParamSet

    v = variant(**{"controller.steer_demand": law}).vehicle
    assert v.hydraulics.actuator == "coupled"
    speeds = np.array([[10.0, 30.0, 60.0, 90.0, 120.0]])
    rows = _rows(ParamSet(v, {}, 1), speeds, frequency_grid((0.01, 2.0), 50))
    assert rows.c is not None
    if law == "kinematic" and criterion == "no-rise":
        assert rows.steady_varies is not None and rows.steady_varies.any()
    idx = np.arange(speeds.size)
    gains = np.array([0.0, 0.13, 0.42, 0.7, 1.0])
    batched = rows.ratios(criterion, idx, gains)
    rise, index = rows.worst(criterion, idx, gains)
    for k in idx:
        bounds = rows.bounds(criterion, int(k))
        np.testing.assert_array_equal(batched[k], bounds.ratio(float(gains[k])))
        assert (rise[k], index[k]) == worst_rise(bounds, float(gains[k]))


@pytest.mark.parametrize("seeds", ["binding at 0 dB", "binding at -2 dB", "column 0"])
def test_coupled_least_levels_on_few_columns_equal_the_whole_grids(variant, seeds):
    """CoupledBounds.least_levels (the bisection on a few columns of each row, checked on the
    whole grid) against the bisection on the whole grid, bit for bit, for rows of perturbed
    vehicles over the speed range; from seeds that decide the rows (as the boundary's K*
    gives them) and from seeds that do not (more rounds)."""
    from tiltgain.design.boundary import _rows
    from tiltgain.design.coupled_bounds import CoupledBounds
    from tiltgain.design.optimiser import bisect_levels
    from tiltgain.linear.param_set import ParamSet

    rng = np.random.default_rng(7)
    cfg = variant()
    n = 40
    params = ParamSet.from_values(cfg.vehicle, {
        "lateral.sigma_f": rng.uniform(0.1, 0.25, n), "lateral.sigma_r": rng.uniform(0.3, 0.6, n),
        "hydraulics.K_xv": rng.uniform(0.3, 1.0, n), "lateral.m": rng.uniform(388, 428, n)})
    speeds = np.tile(np.linspace(15.0, 120.0, 6), (n, 1))
    rows = _rows(params, speeds, frequency_grid((0.01, 2.0), 100))
    idx = np.flatnonzero(rows.stable & (rows.steady > 0))
    form = CoupledBounds(rows, idx, "no-rise")
    lo, hi, single, _ = form.at(1.0, 1.0)
    ok = (lo <= hi) & ~single
    assert ok.sum() > 100
    low = np.full(idx.size, 1e-10)
    high = np.where(ok, 1.0, np.inf)

    def whole(active, mid):
        a, b, _, _ = form.at(mid, 1.0, active)
        return a <= b

    if seeds == "column 0":
        seed = np.zeros((idx.size, 1), dtype=np.intp)
    else:
        seed = form.at(1.0 if seeds.endswith("at 0 dB") else 10.0 ** (-2 / 20), 1.0)[3]
    np.testing.assert_array_equal(form.least_levels(low, high, 1.0, seed),
                                  bisect_levels(low, high, whole))
