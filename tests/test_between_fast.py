"""The batched check between breakpoints against an independent per-speed computation.

Reference: :func:`tiltgain.design.brute_force.between_check_per_speed`, python-control's
closed loop with the table's interpolated gains at every dense speed, the criterion from its
definition. Tolerances: the levels agree within 1e-9 dB (measured: below 1e-11 dB), the steady
states within 1e-12 relative, pass or fail at every speed exactly, and every reported figure
(``to_dict``, what the JSON files hold) within the same tolerances.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tiltgain import load_config, sweep
from tiltgain.config import Override
from tiltgain.design.between import between_check, interpolated_rise, table_as_written
from tiltgain.design.brute_force import between_check_per_speed, interpolated_rise_per_speed
from tiltgain.units import kmh_to_ms

CLEVER = Path(__file__).resolve().parents[1] / "configs" / "clever.yaml"

EQ57 = Override("hydraulics.actuator", "first-order")
CASES = {
    "default": ([], 1.0),
    # on the coupled servo the reference's causes solve all F²/2 pairs as quartics: 20 points
    # per decade (1,081 pairs)
    "monotone": ([Override("sweep.criterion", "monotone"),
                  Override("sweep.points_per_decade", "20")], 2.0),
    "monotone eq57": ([Override("sweep.criterion", "monotone"), EQ57], 1.0),
    "below-demand": ([Override("sweep.criterion", "below-demand")], 1.0),
    "full actuator": ([Override("hydraulics.actuator", "full")], 1.0),
    "kinematic law": ([Override("controller.steer_demand", "kinematic")], 1.0),
    "half-km/h step": ([Override("sweep.speeds", "30,60,120")], 0.5),
    "monotone two rows": ([Override("sweep.criterion", "monotone"),
                           Override("sweep.speeds", "30,120"), EQ57], 1.0),
    "eq 57": ([EQ57], 1.0),
    # fails on the compensated law's steady state alone (sweep.steady_state_tol), 35-56 km/h
    "coarse grid": ([Override("sweep.speeds", "30:120:30")], 1.0),
}


@pytest.mark.parametrize("name", list(CASES))
@pytest.mark.slow
def test_batched_check_equals_the_per_speed_check(name):
    overrides, step = CASES[name]
    cfg = load_config(CLEVER, overrides)
    schedule = sweep(cfg, check_step_kmh=0)
    fast = between_check(cfg, schedule.rows, schedule.freq_hz, step)
    slow = between_check_per_speed(cfg, schedule.rows, schedule.freq_hz, step)
    np.testing.assert_array_equal(fast.speeds_kmh, slow.speeds_kmh)
    np.testing.assert_array_equal(fast.in_ok_span, slow.in_ok_span)
    finite = np.isfinite(slow.rise_db)
    np.testing.assert_array_equal(np.isfinite(fast.rise_db), finite)
    assert np.max(np.abs(fast.rise_db[finite] - slow.rise_db[finite])) <= 1e-9
    np.testing.assert_allclose(fast.steady_state, slow.steady_state, rtol=1e-12, atol=0)
    np.testing.assert_array_equal(fast.failing, slow.failing)
    assert_same_report(fast.to_dict(), slow.to_dict())


def assert_same_report(fast, slow, where="check"):
    """Equal reports: the same keys, texts and flags, floats within the levels' tolerance."""
    if isinstance(slow, dict):
        assert fast.keys() == slow.keys(), where
        for key, want in slow.items():
            assert_same_report(fast[key], want, f"{where}.{key}")
    elif isinstance(slow, list):
        assert len(fast) == len(slow), where
        for k, (a, b) in enumerate(zip(fast, slow, strict=True)):
            assert_same_report(a, b, f"{where}[{k}]")
    elif isinstance(slow, float):
        assert fast == pytest.approx(slow, rel=1e-12, abs=1e-9), where
    else:
        assert fast == slow, where


@pytest.mark.slow
def test_one_speed_is_the_batched_level():
    cfg = load_config(CLEVER)
    schedule = sweep(cfg, check_step_kmh=0)
    table = table_as_written(schedule.rows)
    freq = schedule.freq_hz
    check = between_check(cfg, schedule.rows, freq, 0.5)
    for kmh in (10.0, 16.0, 23.5, 50.0, 70.0, 119.0):
        k = int(np.flatnonzero(check.speeds_kmh == kmh)[0])
        v = float(kmh_to_ms(kmh))
        got = interpolated_rise(cfg, table, v, freq)
        assert got == (check.rise_db[k], check.steady_state[k])   # a speed alone = in the batch
        ref = interpolated_rise_per_speed(cfg, table, v, freq)
        assert got == pytest.approx(ref, rel=1e-12, abs=1e-9)


@pytest.mark.slow
def test_sweep_reports_the_same_check_as_the_per_speed_one():
    cfg = load_config(CLEVER)
    schedule = sweep(cfg)
    slow = between_check_per_speed(cfg, schedule.rows, schedule.freq_hz, 1.0)
    assert schedule.check is not None
    assert_same_report(schedule.check.to_dict(), slow.to_dict())


@pytest.mark.slow
def test_a_speed_that_turns_against_the_demand_fails_the_check():
    """Under the kinematic law on the coupled servo the steady state turns negative at high
    speed (the rows are infeasible there, not ok): the check between breakpoints fails those
    speeds too, whatever their rise (python-control's steady state, per speed)."""
    cfg = load_config(CLEVER, [Override("controller.steer_demand", "kinematic"),
                               Override("sweep.infeasible", "least-rise")])
    schedule = sweep(cfg, check_step_kmh=0)
    slow = between_check_per_speed(cfg, schedule.rows, schedule.freq_hz, 5.0)
    against = ~(slow.steady_state > 0)
    assert against.any()
    assert slow.failing[against].all()
    fast = between_check(cfg, schedule.rows, schedule.freq_hz, 5.0)
    np.testing.assert_array_equal(fast.failing, slow.failing)
