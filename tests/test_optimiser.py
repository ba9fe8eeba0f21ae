"""The exact minimum-gain optimiser against slow, obvious computations."""

from __future__ import annotations

import numpy as np
import pytest

from tiltgain.config import Override
from tiltgain.design.brute_force import brute_force_gain, criterion_excess_db
from tiltgain.design.optimiser import (
    Bounds,
    criterion_bounds,
    minimum_gain,
    smallest_admissible_gain,
    worst_rise,
)
from tiltgain.design.sweep import frequency_grid, sweep
from tiltgain.io.inputs.vehicle_file import load_config
from tiltgain.linear.closed_loop import vehicle_response


def scan_smallest(b: Bounds, level: float, k_max: float, n: int = 200001) -> float | None:
    """The smallest gain on a fine grid whose ratios are all <= level."""
    gains = np.linspace(0, k_max, n)
    for chunk in np.array_split(gains, n // 2000):
        num = np.abs(b.n_a[None, :] + chunk[:, None] * b.n_b[None, :])
        den = np.abs(b.d_a[None, :] + chunk[:, None] * b.d_b[None, :])
        ok = np.all(num <= level * den, axis=1)
        if np.any(ok):
            return float(chunk[np.argmax(ok)])
    return None


def random_bounds(variant, rng, n: int, kind: str) -> Bounds:
    """The ay/ayd bounds of a randomly perturbed CLEVER (made by the ``variant`` fixture) at a
    random speed on n frequencies."""
    cfg = variant(**{
        "lateral.sigma_f": str(rng.uniform(0.1, 0.3)),
        "lateral.sigma_r": str(rng.uniform(0.3, 0.5)),
        "hydraulics.K_xv": str(rng.uniform(0.6, 1.0)),
        "controller.steer_demand": str(rng.choice(["kinematic", "compensated"]))})
    r = vehicle_response(cfg.vehicle, rng.uniform(25, 50) / 3.6, np.logspace(-2, 0.3, n))
    return criterion_bounds("no-rise" if kind == "reference" else "monotone", r.ay_dtc,
                            r.ay_per_gain, r.ay_steady)


@pytest.mark.slow  # 16 fine scans: about 16 s
@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize("kind", ["reference", "pairs"])
def test_exact_gain_equals_a_fine_scan(variant, seed, kind):
    rng = np.random.default_rng(seed)
    b = random_bounds(variant, rng, 40, kind)
    level = 10 ** (rng.uniform(0, 0.5) / 20)
    k_max = 3.0
    exact = smallest_admissible_gain(b, level, k_max)
    scanned = scan_smallest(b, level, k_max)
    if scanned is None:
        assert exact is None
        return
    step = k_max / 200000
    assert exact is not None
    assert exact <= scanned + 1e-12
    assert exact >= scanned - step - 1e-12
    # Certificate: the exact gain meets every bound, anything a little lower does not.
    assert np.max(b.ratio(exact)) <= level * (1 + 1e-9)
    if exact > 1e-6:
        assert np.max(b.ratio(exact - 1e-6)) > level


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.slow
def test_infeasible_gain_minimises_the_worst_rise(variant, seed):
    rng = np.random.default_rng(100 + seed)
    b = random_bounds(variant, rng, 30, "reference")
    k_max = 2.0
    choice = minimum_gain(b, -20.0, k_max)   # a level no gain can reach
    assert not choice.feasible
    gains = np.linspace(0, k_max, 20001)
    best = min(worst_rise(b, k)[0] for k in gains)
    assert choice.rise_db <= best + 1e-9
    assert choice.rise_db == pytest.approx(worst_rise(b, choice.gain)[0], abs=1e-12)


# These tests check the optimiser's own answer, so rows that miss the criterion keep it.
LEAST = [Override("sweep.infeasible", "least-rise")]


@pytest.fixture(scope="module")
def least_rise_schedule(clever_path):
    """The default sweep with rows that miss the criterion keeping the optimiser's gain."""
    return sweep(load_config(clever_path, LEAST))


@pytest.mark.parametrize("kmh", [10, 30, 80])
@pytest.mark.slow  # python-control scans: about 3 s for the three speeds
def test_sweep_agrees_with_a_python_control_scan(least_rise_schedule, kmh):
    """Scan + bisection on python-control's frequency response, no affine structure used."""
    schedule = least_rise_schedule
    row = next(r for r in schedule.rows if r.speed_kmh == kmh)
    gain, feasible = brute_force_gain(schedule.config, row.speed_ms)
    assert feasible == (row.status == "ok")
    assert gain == pytest.approx(row.K_dtheta, abs=1e-4)


def test_certificate_on_a_ten_times_denser_grid(least_rise_schedule):
    """The gain meets the criterion on a 10x denser grid and fails 1e-3 below it."""
    schedule = least_rise_schedule
    s = schedule.config.sweep
    dense = frequency_grid(s.band, 10 * s.points_per_decade)
    checked = 0
    for row in schedule.rows:
        r = vehicle_response(schedule.config.vehicle, row.speed_ms, dense)
        at = criterion_excess_db(s.criterion, r.ay(row.K_dtheta), r.ay_steady, s.tol)
        if row.status != "ok":
            assert at > 0
            continue
        assert at <= 1e-3, row.speed_kmh                    # [dB]
        if row.K_dtheta > 1e-3:
            below = criterion_excess_db(s.criterion, r.ay(row.K_dtheta - 1e-3), r.ay_steady,
                                        s.tol)
            assert below > 0, row.speed_kmh
            checked += 1
    assert checked >= 8


def test_more_tolerance_never_needs_more_gain(clever_path):
    base = sweep(load_config(clever_path, LEAST)).column("K_dtheta")
    loose = sweep(load_config(clever_path, [*LEAST, Override("sweep.tol", "0.5")])).column(
        "K_dtheta")
    assert np.all(loose <= base + 1e-12)
    assert np.any(loose < base - 1e-3)


@pytest.mark.parametrize("criterion", ["monotone", "below-demand"])
@pytest.mark.slow
def test_other_criteria_hold_on_the_grid(clever_path, criterion):
    cfg = load_config(clever_path, [Override("sweep.criterion", criterion),
                                    Override("sweep.speeds", "30:90:30")])
    sched = sweep(cfg)
    for row in sched.rows:
        r = vehicle_response(cfg.vehicle, row.speed_ms, sched.freq_hz)
        excess = criterion_excess_db(criterion, r.ay(row.K_dtheta), r.ay_steady, 0.0)
        assert (excess <= 1e-9) == (row.status == "ok")
        assert row.criterion_excess_db == pytest.approx(excess, abs=1e-6)


def test_below_demand_is_no_rise_when_the_steady_state_is_exact(clever_path):
    """Under the compensated law |ay/ayd|(0) = 1, so both criteria are the same bounds."""
    a = sweep(load_config(clever_path, LEAST)).column("K_dtheta")
    below = [*LEAST, Override("sweep.criterion", "below-demand")]
    b = sweep(load_config(clever_path, below)).column("K_dtheta")
    np.testing.assert_allclose(a, b, atol=1e-9)


def _bounds(rows):
    """Bounds from real rows (n_a, n_b, d_a, d_b)."""
    arr = np.array(rows, dtype=complex)
    return Bounds(arr[:, 0], arr[:, 1], arr[:, 2], arr[:, 3], np.arange(len(rows)))


def test_excluded_intervals_are_jumped_by_hand():
    # |1| <= |K − 2|: K <= 1 or K >= 3;  |K − 2.5| <= 1.4: 1.1 <= K <= 3.9.
    b = _bounds([(1, 0, -2, 1), (-2.5, 1, 1.4, 0)])
    assert smallest_admissible_gain(b, 1.0, 10.0) == pytest.approx(3.0, abs=1e-12)
    # A second excluded interval overlapping the first: |0.35| <= |K − 2.85| -> (2.5, 3.2).
    b2 = _bounds([(1, 0, -2, 1), (0.35, 0, -2.85, 1), (-2.5, 1, 1.4, 0)])
    assert smallest_admissible_gain(b2, 1.0, 10.0) == pytest.approx(3.2, abs=1e-12)
    # Nothing left below k_max.
    assert smallest_admissible_gain(b2, 1.0, 3.1) is None
    # A half-line (α = 0): |K + 1| <= |K − 3| means K <= 1.
    b3 = _bounds([(1, 1, -3, 1)])
    assert smallest_admissible_gain(b3, 1.0, 10.0) == 0.0
    b4 = _bounds([(1, 1, -3, 1), (-2, 1, 1.5, 0)])   # and 0.5 <= K <= 3.5
    assert smallest_admissible_gain(b4, 1.0, 10.0) == pytest.approx(0.5, abs=1e-12)


@pytest.mark.parametrize("depth", [2, 3, 5])
def test_bisection_by_trees_takes_the_steps_of_one_level_per_call(depth):
    """bisect_levels with ``depth`` levels per call against one level per call, bit for bit:
    random brackets and thresholds (the least admissible level of each row), rows that stop
    inside a tree (brackets near the tolerance) and rows not searched (non-finite top)."""
    from tiltgain.design.optimiser import LEVEL_RTOL, bisect_levels

    rng = np.random.default_rng(depth)
    n = 300
    lo = 10.0 ** rng.uniform(-10, -1, n)
    hi = lo * 10.0 ** rng.uniform(1e-14, 9, n)
    hi[:20] = lo[:20] * (1.0 + LEVEL_RTOL * rng.uniform(1, 8, 20))   # stop within a tree
    hi[20:25] = np.inf
    threshold = lo * (hi / lo) ** rng.uniform(0, 1, n)
    calls = []

    def admissible(rows, levels):
        calls.append(rows.size)
        return levels >= threshold[rows]

    one = bisect_levels(lo, hi, admissible)
    one_calls = len(calls)
    calls.clear()
    tree = bisect_levels(lo, hi, admissible, depth=depth)
    np.testing.assert_array_equal(tree, one)
    assert len(calls) < one_calls
    assert np.all(tree[np.isfinite(hi)] >= threshold[np.isfinite(hi)])
    assert np.all(tree[20:25] == np.inf)
