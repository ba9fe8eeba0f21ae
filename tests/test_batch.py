"""The one batched core (issue 14): N vehicles × S speeds in one pass, against references that
share none of its code: python-control's evaluation of the same model, the single-row exact
solver on all bounds (:func:`tiltgain.design.optimiser.minimum_gain`), the policy rules written
out here, and the roots of the denominators."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from tiltgain.config import Override
from tiltgain.design.batch import batch_sweep
from tiltgain.design.brute_force import closed_loop_ay
from tiltgain.design.feasibility import TOLERANCE_KMH
from tiltgain.design.monotone import _Cached, monotone_gain
from tiltgain.design.optimiser import (
    Bounds,
    criterion_bounds,
    minimum_gain,
    smallest_admissible_gain,
)
from tiltgain.design.sweep import frequency_grid, sweep
from tiltgain.io.inputs.vehicle_file import load_config
from tiltgain.linear.closed_loop import closed_loop_response, vehicle_response
from tiltgain.linear.param_set import ParamSet
from tiltgain.linear.rational import hurwitz, poly_at_jw

CLEVER = Path(__file__).resolve().parents[1] / "configs" / "clever.yaml"

GAIN_TOL = 1e-9


def with_choices(cfg, actuator=None, law=None):
    v = cfg.vehicle
    if actuator:
        v = dataclasses.replace(v, hydraulics=dataclasses.replace(v.hydraulics,
                                                                  actuator=actuator))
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
        padded = np.concatenate([np.zeros((3, 2)), c], axis=1)   # leading zeros change nothing
        assert np.array_equal(poly_at_jw(padded, omega), poly_at_jw(c, omega))


def random_polynomial(rng, d):
    """Real polynomial of degree d from random roots (pairs of complex ones), scaled."""
    roots = []
    while len(roots) < d:
        if d - len(roots) >= 2 and rng.random() < 0.5:
            z = complex(rng.normal(-0.5, 1.0), rng.uniform(0.1, 3.0))
            roots += [z, z.conjugate()]
        else:
            roots.append(rng.normal(-0.5, 1.0))
    return rng.uniform(0.5, 3.0) * np.real(np.poly(roots)), max(np.real(roots))


def test_routh_hurwitz_agrees_with_the_roots():
    rng = np.random.default_rng(5)
    for d in range(1, 8):
        polys, worst = zip(*(random_polynomial(rng, d) for _ in range(300)), strict=True)
        stable = np.array(worst) < 0
        assert stable.any() and (~stable).any()
        np.testing.assert_array_equal(hurwitz(np.array(polys)), stable)
        np.testing.assert_array_equal(hurwitz(-np.array(polys)), stable)  # sign of the lead
    assert not hurwitz([1.0, 0.0, 1.0])          # poles on the imaginary axis
    assert not hurwitz([1.0, 1.0, 0.0])          # a pole at 0
    assert hurwitz([0.0, 0.0, 2.0, 1.0])         # padding is skipped
    assert not hurwitz([1.0, np.nan, 1.0])


@pytest.mark.parametrize("actuator", ["first-order", "full"])
@pytest.mark.parametrize("law", ["compensated", "kinematic"])
def test_vehicles_in_one_pass_equal_each_vehicle_alone(clever, actuator, law):
    """A ParamSet of vehicles with different lag patterns, every speed at once, against the
    one-vehicle, one-speed view (:func:`vehicle_response`) of each."""
    cfg = with_choices(clever, actuator, law)
    freq = frequency_grid(cfg.sweep.band, 50)
    p = ParamSet.from_values(cfg.vehicle, {"lateral.sigma_f": [0.2, 0.0, 0.15],
                                           "lateral.sigma_r": [0.4, 0.3, 0.0],
                                           "lateral.m": [408, 400, 420]})
    r = closed_loop_response(p, cfg.sweep.speeds_ms, freq)
    assert r.stable.all()
    for i in range(p.size):
        for j, speed in enumerate(cfg.sweep.speeds_ms):
            ref = vehicle_response(p.vehicle(i), speed, freq)
            for name in ("ay_dtc", "ay_per_gain", "dfz_dtc", "dfz_per_gain"):
                want = getattr(ref, name)
                got = getattr(r, name)[i, j]
                assert np.max(np.abs(got - want)) <= 1e-12 * np.max(np.abs(want)), name
            assert r.ay_steady[i, j] == pytest.approx(ref.ay_steady, rel=1e-12)
            assert r.dfz_steady[i, j] == pytest.approx(ref.dfz_steady, rel=1e-12)
            assert r.K_delta_d[i, j] == pytest.approx(ref.gains.K_delta_d, rel=1e-12)


# The least-rise gain of a row that misses the criterion sits at a flat minimax, where
# different arithmetic (python-control's evaluation here) moves it by up to ~1e-7 (no-rise) and
# ~1.3e-6 (monotone: the level bisection stops at a relative 1e-13, and near a smooth minimum
# the gain moves as the square root of the level); so does the gain held at a feasibility
# boundary (the least-rise gain there, the middle of the admissible gains at the least level
# for a reference criterion: checked against a golden-section search of the worst ratio,
# which is convex in K for them).
LEAST_RISE_GAIN_TOL = 1e-5


def golden_section_minimax(bounds, k_max):
    """The gain in [0, k_max] of least worst ratio of reference bounds, by golden-section
    search (the worst ratio is a maximum of convex functions of K)."""
    worst = lambda k: float(np.max(bounds.ratio(k)))  # noqa: E731
    lo, hi = 0.0, float(k_max)
    g = (5 ** 0.5 - 1) / 2
    for _ in range(120):
        a, b = hi - g * (hi - lo), lo + g * (hi - lo)
        if worst(a) <= worst(b):
            hi = b
        else:
            lo = a
    return 0.5 * (lo + hi)


def reference_rows(cfg, boundaries):
    """Every row by the definitions: ay/ayd from python-control at Kδθ = 0 and 1 (the response
    is affine in Kδθ), the single-row exact solver on all the criterion's bounds, the status
    and the policy as the vehicle file's docs state them: a held row takes the least-rise gain
    at the nearest feasibility boundary on its side. The boundaries are the core's, each
    checked here by the definitions: ok at its feasible end, not ok two tolerances beyond."""
    s = cfg.sweep
    freq = frequency_grid(s.band, s.points_per_decade)

    def bounds(speed):
        h0, steady = closed_loop_ay(cfg, speed, 0.0, freq)
        h1, _ = closed_loop_ay(cfg, speed, 1.0, freq)
        if cfg.vehicle.hydraulics.actuator != "coupled":
            return criterion_bounds(s.criterion, h0, h1 - h0, steady), steady
        # coupled: H(K) = (A + K·B)/(1 + K·C), found from python-control at K = 0, 1, 2; the
        # compensated law holds the steady state at every K (asserted at K = 2)
        h2, steady2 = closed_loop_ay(cfg, speed, 2.0, freq)
        assert steady2 == pytest.approx(steady, rel=1e-9)
        c = (2 * h1 - h0 - h2) / (2 * (h2 - h1))
        b = h1 * (1 + c) - h0
        n = len(h0)
        if s.criterion == "monotone":   # |H_j|·|1 + K·c_i| <= level·|H_i|·|1 + K·c_j|, i < j
            i, j = np.triu_indices(n, k=1)
            return Bounds(h0[j], b[j], h0[i], b[i], j, e_b=c[i], f_b=c[j]), steady
        ref = abs(steady) if s.criterion == "no-rise" else 1.0
        return Bounds(h0, b, np.full(n, ref, dtype=complex), ref * c, np.arange(n)), steady

    def definition(speed, tol_db):
        bnd, steady = bounds(speed)
        return minimum_gain(bnd, tol_db, s.k_max), steady

    def minimax(speed):
        if s.criterion == "monotone":
            return definition(speed, -200.0)[0].gain
        return golden_section_minimax(bounds(speed)[0], s.k_max)

    for b in boundaries:
        beyond = b.speed_kmh + (-2 if b.infeasible_side == "below" else 2) * TOLERANCE_KMH
        at, steady = definition(b.speed_kmh / 3.6, s.tol)
        assert at.feasible and steady > 0
        past, steady_past = definition(beyond / 3.6, s.tol)
        assert not (past.feasible and steady_past > 0)
        assert minimax(b.speed_kmh / 3.6) == pytest.approx(b.gain, abs=LEAST_RISE_GAIN_TOL)
    rows = []
    for speed in s.speeds_ms:
        choice, steady = definition(speed, s.tol)
        rows.append([speed, choice.gain, "ok" if choice.feasible and steady > 0 else "infeasible",
                     choice.feasible])
    for row in rows:
        if row[2] == "ok":
            continue
        kmh = row[0] * 3.6
        near = [(abs(b.speed_kmh - kmh), b.gain) for b in boundaries
                if (b.infeasible_side == "below") == (kmh < b.speed_kmh)]
        if s.infeasible == "least-rise":
            row[2] = "least-rise"
        elif s.infeasible == "hold" and near:
            row[1], row[2] = min(near)[1], "held"
    return rows


def assert_rows_are_the_definitions(cfg, b=None, i=0):
    b = b or batch_sweep(cfg)
    rows = reference_rows(cfg, sweep(cfg, check_step_kmh=0).boundaries)
    assert list(b.status_text()[i]) == [r[2] for r in rows]
    for j, (_, gain, status, feasible) in enumerate(rows):
        tol = GAIN_TOL if feasible and status != "held" else LEAST_RISE_GAIN_TOL
        assert b.K_dtheta[i, j] == pytest.approx(gain, abs=tol), (j, status)


@pytest.mark.parametrize("criterion, extra", [
    ("no-rise", []), ("below-demand", []),
    # every pair of a coupled row is a quartic: all F²/2 of them in the reference, on a
    # coarser grid (20 points per decade, 1,081 pairs)
    ("monotone", [Override("sweep.points_per_decade", "20")]),
    ("monotone", [Override("hydraulics.actuator", "first-order")])])
@pytest.mark.slow
def test_bundled_file_rows_are_the_definitions(criterion, extra):
    # the bundled file's coupled servo, and monotone also on the paper's eq 57
    cfg = load_config(CLEVER, [Override("sweep.criterion", criterion), *extra])
    assert_rows_are_the_definitions(cfg)


@pytest.mark.parametrize("criterion", ["no-rise", "monotone",
                                       pytest.param("monotone coupled",
                                                    marks=pytest.mark.slow)])
@pytest.mark.parametrize("policy", ["least-rise", "fail"])
@pytest.mark.slow
def test_every_infeasible_policy_gives_the_defined_rows(criterion, policy):
    # hold is the bundled file's policy (tested above); fail leaves the optimiser's
    # least-rise gain with status infeasible, least-rise marks it. Monotone on eq 57, and on
    # the coupled servo on 20 points per decade (its reference solves all pairs as quartics).
    extra = {"no-rise": [], "monotone": [Override("hydraulics.actuator", "first-order")],
             "monotone coupled": [Override("sweep.points_per_decade", "20")]}[criterion]
    cfg = load_config(CLEVER, [Override("sweep.criterion", criterion.split()[0]),
                               Override("sweep.infeasible", policy), *extra])
    b = batch_sweep(cfg)
    assert_rows_are_the_definitions(cfg, b)
    assert (b.status_text()[0] != "ok").any()


@pytest.mark.slow
def test_kinematic_law_and_full_actuator(kinematic):
    assert_rows_are_the_definitions(with_choices(kinematic, actuator="full"))


def test_sweep_rows_carry_the_batch_results(clever):
    """``sweep`` is the batch with one vehicle: the same gains, statuses, excesses, peaks."""
    sc, b = sweep(clever, check_step_kmh=0), batch_sweep(clever)
    assert [r.status for r in sc.rows] == list(b.status_text()[0])
    for name in ("K_dtheta", "criterion_excess_db", "dfz_peak", "dfz_peak_dtc", "K_delta_d"):
        np.testing.assert_array_equal(sc.column(name), getattr(b, name)[0], err_msg=name)


@pytest.mark.slow
def test_dtc_figures_are_the_kinematic_law_at_zero_gain(clever):
    # The bundled file uses the compensated law; its DTC columns are the kinematic law's.
    assert clever.vehicle.controller.steer_demand == "compensated"
    b = batch_sweep(clever)
    kin = batch_sweep(with_choices(clever, law="kinematic"))
    assert np.allclose(b.dfz_peak_dtc, kin.dfz_peak_dtc, rtol=1e-12)


RANGES = {"lateral.sigma_f": (0.0, 0.3), "lateral.sigma_r": (0.0, 0.6),
          "hydraulics.K_xv": (0.5, 1.2), "lateral.m": (380, 440), "lateral.I_z": (200, 270),
          "controller.K_theta": (0.8, 1.1), "suspension.C_s": (1500, 2300),
          "lateral.C_alpha_f": (11000, 16000), "cabin.h_c": (0.5, 0.65)}


def random_params(cfg, rng, n):
    values = {k: rng.uniform(lo, hi, n) for k, (lo, hi) in RANGES.items()}
    values["lateral.sigma_f"][::4] = 0.0  # some vehicles without front tyre lag
    values["lateral.sigma_r"][1::5] = 0.0
    return ParamSet.from_values(cfg.vehicle, values)


@pytest.mark.slow  # 12 random variants through python-control: about 10 s
@pytest.mark.parametrize("criterion", ["no-rise", "monotone"])
def test_random_variants_rows_are_the_definitions(criterion):
    extra = ([Override("hydraulics.actuator", "first-order")] if criterion == "monotone"
             else [])
    cfg = load_config(CLEVER, [Override("sweep.criterion", criterion),
                               Override("sweep.speeds", "10:120:22"), *extra])
    rng = np.random.default_rng(11)
    p = random_params(cfg, rng, 12)
    b = batch_sweep(cfg, p, block=5)
    for i in range(p.size):
        one = dataclasses.replace(cfg, vehicle=p.vehicle(i))
        assert_rows_are_the_definitions(one, b, i)
        alone = batch_sweep(one)   # batching changes no row (bit for bit on eq 57)
        np.testing.assert_allclose(b.K_dtheta[i], alone.K_dtheta[0], rtol=1e-13, atol=1e-12)


@pytest.mark.parametrize("actuator", ["first-order", "coupled"])
def test_results_do_not_depend_on_the_block_size(clever, actuator):
    """Bit for bit on the affine closed loop; on the coupled servo (linear-fractional, its
    servo polynomials of degree 7) to a few ulps: measured up to 2 ulps of Kδθ."""
    cfg = with_choices(clever, actuator=actuator)
    p = random_params(cfg, np.random.default_rng(3), 40)
    a, b = batch_sweep(cfg, p, block=7), batch_sweep(cfg, p, block=40)
    assert np.array_equal(a.status, b.status)
    for name in ("K_dtheta", "criterion_excess_db", "dfz_peak"):
        if actuator == "first-order":
            assert np.array_equal(getattr(a, name), getattr(b, name)), name
        else:
            np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=1e-13,
                                       atol=1e-12, err_msg=name)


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
def test_cached_pair_solver_is_bit_identical_to_the_single_row_one(seed):
    rng = np.random.default_rng(70 + seed)
    cfg = load_config(CLEVER, [Override("lateral.sigma_f", str(rng.uniform(0.1, 0.3)))])
    r = vehicle_response(cfg.vehicle, rng.uniform(8, 60) / 3.6, np.logspace(-2, 0.3, 40))
    for criterion in ("monotone", "no-rise"):
        b = criterion_bounds(criterion, r.ay_dtc, r.ay_per_gain, r.ay_steady)
        cached = _Cached(b)
        for level in (1.0, 1.001, 1.05, 1.3, 3.0):
            assert cached.smallest(level, 1.0) == smallest_admissible_gain(b, level, 1.0)


@pytest.mark.slow
def test_least_rise_search_in_python_floats_is_the_numpy_one(monkeypatch):
    """The few-bounds level test of the least-rise search (Python floats) gives the numpy
    path's answer bit for bit."""
    import tiltgain.design.intervals as intervals

    cfg = load_config(CLEVER, [Override("sweep.speeds", "5:30:5")])
    p = random_params(cfg, np.random.default_rng(8), 6)
    fast = batch_sweep(cfg, p, policy="least-rise")
    monkeypatch.setattr(intervals, "_SMALL", -1)
    slow = batch_sweep(cfg, p, policy="least-rise")
    assert (fast.status_text() == "least-rise").sum() >= 6
    np.testing.assert_array_equal(fast.K_dtheta, slow.K_dtheta)
    np.testing.assert_array_equal(fast.criterion_excess_db, slow.criterion_excess_db)
