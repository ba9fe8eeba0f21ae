"""K* where the least-rise gain at a feasibility boundary is K = 0: exactly 0, not the
bisection's tolerance (docs/optimiser.md, "K* at a feasibility boundary, and a held gain of 0").

The analytic cases: a bound |1 + K| <= c whose minimax over K >= 0 is K = 0 (level 1), and a
bound |K - 0.5 + 0.1j| whose minimax is K = 0.5 inside the range. The vehicle case: CLEVER
with little rear steer, whose upper boundary near 104 km/h has a worst excess that rises from
K = 0 (checked on the model), so its K* and the rows held at it are 0.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tiltgain.config import Override
from tiltgain.design import boundary as boundary_module
from tiltgain.design.intervals import centre_gain, interval_range, least_rise_gains, level_free
from tiltgain.design.schedule import frequency_grid
from tiltgain.design.sweep import sweep
from tiltgain.io.inputs.vehicle_file import load_config
from tiltgain.linear.param_set import ParamSet

ROOT = Path(__file__).resolve().parents[1]

LITTLE_REAR_STEER = {
    "lateral.sigma_f": "0.292269", "lateral.sigma_r": "0.86591", "hydraulics.K_xv": "1.13093",
    "controller.K_theta": "0.624488", "lateral.m": "454.168", "lateral.I_z": "198.856",
    "lateral.K_delta_r": "0.0102184", "lateral.C_alpha_r": "16362.5"}
"""A vehicle sampled around CLEVER whose upper feasibility boundary has K* = 0 (its held gain
was written as 8.0e-10 before)."""


def _k_star(a: complex, b: complex, level: float, k_max: float = 1.0) -> float:
    """K* as the boundary search computes it, for one row of one bound with reference 1: the
    admissible gains at ``level`` known, the least level searched from below."""
    na, nb = np.array([[a]]), np.array([[b]])
    al, be, n2 = level_free(na, nb)
    ref = np.ones(1)
    lo, hi = interval_range(al, be, n2, ref ** 2, np.full(1, level), k_max)
    assert lo[0] <= hi[0]
    return float(least_rise_gains(na, nb, ref, al, be, n2, 1e-10, k_max,
                                  known=(level, lo, hi), centre=True)[0])


def test_k_star_is_zero_where_the_worst_ratio_rises_from_zero():
    assert _k_star(1.0, 1.0, 1.01) == 0.0          # |1 + K| on K >= 0: least at K = 0


def test_k_star_inside_the_range_is_the_middle_of_the_least_level():
    k = _k_star(-0.5 + 0.1j, 1.0, 0.2)             # |K - 0.5 + 0.1j|: least at K = 0.5
    assert 0.0 < k and k == pytest.approx(0.5, abs=1e-6)


def test_centre_gain_rule():
    lo = np.array([0.0, 0.2, 0.9, 0.5])
    hi = np.array([1e-13, 0.3, 1.0, 0.4])          # the last one empty: its lower end
    assert centre_gain(lo, hi).tolist() == [0.0, 0.25, 0.95, 0.5]


@pytest.fixture(scope="module")
def little_rear_steer():
    config = load_config(ROOT / "configs" / "clever.yaml",
                         [Override(k, v) for k, v in LITTLE_REAR_STEER.items()])
    return config, sweep(config)


def test_the_upper_boundary_of_a_vehicle_with_little_rear_steer_holds_at_zero(
        little_rear_steer):
    config, schedule = little_rear_steer
    (upper,) = [b for b in schedule.boundaries if b.infeasible_side == "above"]
    assert 100.0 < upper.speed_kmh < 110.0
    # the model: at the boundary the worst excess rises from K = 0, so 0 is the minimax gain
    s = config.sweep
    rows = boundary_module._rows(ParamSet.single(config.vehicle),
                                 np.array([[upper.speed_kmh]]),
                                 frequency_grid(s.band, s.points_per_decade))
    gains = np.array([0.0, 1e-9, 1e-8, 1e-6, 1e-4, 1e-2])
    worst = [float(rows.worst(s.criterion, np.array([0]), np.array([k]))[0][0]) for k in gains]
    assert worst == sorted(worst) and worst[-1] > worst[0]
    assert upper.gain == 0.0
    held = [r for r in schedule.rows if r.status == "held" and r.speed_kmh > upper.speed_kmh]
    assert [r.speed_kmh for r in held] == [110.0, 120.0]
    assert all(r.K_dtheta == 0.0 for r in held)
