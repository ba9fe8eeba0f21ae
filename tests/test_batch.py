"""The batched core against the scalar path (issue 11): same responses, same gains."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from tiltgain.config import Override
from tiltgain.design.batch import batch_sweep, monotone_gain
from tiltgain.design.optimiser import criterion_bounds, minimum_gain
from tiltgain.design.sweep import frequency_grid, sweep
from tiltgain.io.inputs.vehicle_file import load_config
from tiltgain.linear.batch import ParamSet, batch_response, poly_at_jw
from tiltgain.linear.vehicle_system import vehicle_response

CLEVER = Path(__file__).resolve().parents[1] / "configs" / "clever.yaml"

GAIN_TOL = 1e-9


def with_choices(cfg, actuator=None, law=None):
    v = cfg.vehicle
    if actuator:
        v = dataclasses.replace(v, model=dataclasses.replace(v.model, actuator=actuator))
    if law:
        v = dataclasses.replace(v, controller=dataclasses.replace(v.controller,
                                                                  steer_demand=law))
    return dataclasses.replace(cfg, vehicle=v)


def test_poly_at_jw_is_polyval():
    rng = np.random.default_rng(0)
    omega = np.linspace(0, 20, 7)
    for d in range(6):
        c = rng.normal(size=(3, d + 1))
        want = np.array([np.polyval(row, 1j * omega) for row in c])
        assert np.allclose(poly_at_jw(c, omega), want, rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize("actuator", ["first-order", "full"])
@pytest.mark.parametrize("law", ["compensated", "kinematic"])
def test_responses_equal_the_scalar_model(clever, actuator, law):
    cfg = with_choices(clever, actuator, law)
    freq = frequency_grid(cfg.sweep.band, 50)
    r = batch_response(ParamSet.single(cfg.vehicle), cfg.sweep.speeds_ms, freq)
    assert r.stable.all()
    for j, speed in enumerate(cfg.sweep.speeds_ms):
        ref = vehicle_response(cfg.vehicle, speed, freq)
        for name in ("ay_dtc", "ay_per_gain", "dfz_dtc", "dfz_per_gain"):
            want = getattr(ref, name)
            got = getattr(r, name)[0, j]
            assert np.max(np.abs(got - want)) <= 1e-12 * np.max(np.abs(want)), name
        assert r.ay_steady[0, j] == pytest.approx(ref.ay_steady, rel=1e-12)
        assert r.dfz_steady[0, j] == pytest.approx(ref.dfz_steady, rel=1e-12)
        assert r.K_delta_d[0, j] == pytest.approx(ref.gains.K_delta_d, rel=1e-12)


# The least-rise gain of a row that misses the criterion sits at a flat minimax: the level
# bisection stops at a relative 1e-13 and the last interval is solved with different
# rounding (interval roots vs the scalar quadratic), which moves that gain by up to ~2e-9.
LEAST_RISE_GAIN_TOL = 1e-8


def assert_same_as_scalar(cfg, b, i=0):
    sc = sweep(cfg)
    status = [row.status for row in sc.rows]
    assert list(b.status_text()[i]) == status
    decided = np.array([st in ("ok", "held") for st in status])
    diff = np.abs(b.K_dtheta[i] - sc.column("K_dtheta"))
    assert np.max(diff[decided], initial=0.0) <= GAIN_TOL
    assert np.max(diff[~decided], initial=0.0) <= LEAST_RISE_GAIN_TOL
    assert np.max(np.abs(b.criterion_excess_db[i] - sc.column("criterion_excess_db"))) <= 2e-6
    dfz, want = b.dfz_peak[i], sc.column("dfz_peak")
    assert np.allclose(dfz[decided], want[decided], rtol=1e-9)
    assert np.allclose(dfz[~decided], want[~decided], rtol=LEAST_RISE_GAIN_TOL)
    assert np.allclose(b.dfz_peak_dtc[i], sc.column("dfz_peak_dtc"), rtol=1e-9)
    assert np.allclose(b.K_delta_d[i], sc.column("K_delta_d"), rtol=1e-12)


@pytest.mark.parametrize("criterion", ["no-rise", "below-demand", "monotone"])
def test_bundled_file_same_gains_as_the_scalar_sweep(criterion):
    cfg = load_config(CLEVER, [Override("sweep.criterion", criterion)])
    assert_same_as_scalar(cfg, batch_sweep(cfg))


@pytest.mark.parametrize("criterion", ["no-rise", "monotone"])
@pytest.mark.parametrize("policy", ["least-rise", "fail"])
def test_every_infeasible_policy_same_rows_as_the_scalar_sweep(criterion, policy):
    # hold is the bundled file's policy (tested above); fail leaves the optimiser's
    # least-rise gain with status infeasible, least-rise marks it.
    cfg = load_config(CLEVER, [Override("sweep.criterion", criterion),
                               Override("sweep.infeasible", policy)])
    b = batch_sweep(cfg)
    assert_same_as_scalar(cfg, b)
    assert (b.status_text()[0] != "ok").any()


def test_dtc_figures_are_the_kinematic_law_at_zero_gain(clever):
    # The bundled file uses the compensated law; its DTC columns are the kinematic law's.
    assert clever.vehicle.controller.steer_demand == "compensated"
    b = batch_sweep(clever)
    kin = batch_sweep(with_choices(clever, law="kinematic"))
    assert np.allclose(b.dfz_peak_dtc, kin.dfz_peak_dtc, rtol=1e-12)


def test_kinematic_law_and_full_actuator(kinematic):
    cfg = with_choices(kinematic, actuator="full")
    assert_same_as_scalar(cfg, batch_sweep(cfg))


RANGES = {"lateral.sigma_f": (0.0, 0.3), "lateral.sigma_r": (0.0, 0.6),
          "hydraulics.K_xv": (0.5, 1.2), "lateral.m": (380, 440), "lateral.I_z": (200, 270),
          "controller.K_theta": (0.8, 1.1), "suspension.C_s": (1500, 2300),
          "lateral.C_alpha_f": (11000, 16000), "cabin.h_c": (0.5, 0.65)}


def random_params(cfg, rng, n):
    values = {k: rng.uniform(lo, hi, n) for k, (lo, hi) in RANGES.items()}
    values["lateral.sigma_f"][::4] = 0.0  # some vehicles without front tyre lag
    values["lateral.sigma_r"][1::5] = 0.0
    return ParamSet.from_values(cfg.vehicle, values)


@pytest.mark.slow  # 12 random variants through both paths: about 6 s
@pytest.mark.parametrize("criterion", ["no-rise", "monotone"])
def test_random_variants_same_gains_as_the_scalar_sweep(criterion):
    cfg = load_config(CLEVER, [Override("sweep.criterion", criterion),
                               Override("sweep.speeds", "10:120:22")])
    rng = np.random.default_rng(11)
    p = random_params(cfg, rng, 12)
    b = batch_sweep(cfg, p, block=5)
    for i in range(p.size):
        one = dataclasses.replace(cfg, vehicle=p.vehicle(i))
        assert_same_as_scalar(one, b, i)


def test_results_do_not_depend_on_the_block_size(clever):
    p = random_params(clever, np.random.default_rng(3), 40)
    a, b = batch_sweep(clever, p, block=7), batch_sweep(clever, p, block=40)
    for name in ("K_dtheta", "status", "criterion_excess_db", "dfz_peak"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name


def test_unstable_vehicle_is_marked_not_raised(clever):
    # A soft rear module: gravity beats the springs (the scalar path raises ModelError).
    p = ParamSet.from_values(clever.vehicle, {"suspension.K_s": [21000.0, 100.0]})
    b = batch_sweep(clever, p)
    assert (b.status_text()[0] != "unstable").all()
    assert (b.status_text()[1] == "unstable").all()
    assert np.all(np.isfinite(b.K_dtheta)) and np.all(b.K_dtheta[1] == 0)


@pytest.mark.parametrize("seed", range(6))
def test_monotone_subset_solver_equals_all_pairs(seed):
    rng = np.random.default_rng(40 + seed)
    cfg = load_config(CLEVER, [Override("lateral.sigma_f", str(rng.uniform(0.1, 0.3))),
                               Override("hydraulics.K_xv", str(rng.uniform(0.6, 1.0)))])
    r = vehicle_response(cfg.vehicle, rng.uniform(8, 60) / 3.6, np.logspace(-2, 0.3, 80))
    tol = float(rng.choice([0.0, 0.2, -3.0]))  # -3 dB: infeasible, minimax
    full = minimum_gain(criterion_bounds("monotone", r.ay_dtc, r.ay_per_gain, r.ay_steady),
                        tol, 1.0)
    lean = monotone_gain(r.ay_dtc, r.ay_per_gain, tol, 1.0)
    assert lean.feasible == full.feasible
    assert lean.gain == pytest.approx(full.gain, abs=GAIN_TOL)
    assert lean.rise_db == pytest.approx(full.rise_db, abs=1e-9)


@pytest.mark.parametrize("seed", range(4))
def test_cached_pair_solver_is_bit_identical_to_the_scalar_one(seed):
    from tiltgain.design.batch import _Cached
    from tiltgain.design.optimiser import smallest_admissible_gain

    rng = np.random.default_rng(70 + seed)
    cfg = load_config(CLEVER, [Override("lateral.sigma_f", str(rng.uniform(0.1, 0.3)))])
    r = vehicle_response(cfg.vehicle, rng.uniform(8, 60) / 3.6, np.logspace(-2, 0.3, 40))
    for criterion in ("monotone", "no-rise"):
        b = criterion_bounds(criterion, r.ay_dtc, r.ay_per_gain, r.ay_steady)
        cached = _Cached(b)
        for level in (1.0, 1.001, 1.05, 1.3, 3.0):
            assert cached.smallest(level, 1.0) == smallest_admissible_gain(b, level, 1.0)
