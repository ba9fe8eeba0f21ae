"""The batched check between breakpoints against the per-speed computation it replaced.

Reference: :func:`tiltgain.design.brute_force.between_check_per_speed`, the check as it was
before batching (blocks, plant and closed loop built at every dense speed). Tolerances: the
levels agree within 1e-9 dB (measured: below 2e-12 dB), the steady states within 1e-12
relative, and every reported figure (``to_dict``, what the JSON files hold) exactly.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tiltgain import load_config, sweep
from tiltgain.config import Override
from tiltgain.design.between import (
    _exact_rise,
    _s_grid,
    between_check,
    interpolated_rise,
    table_as_written,
)
from tiltgain.design.brute_force import between_check_per_speed, interpolated_rise_per_speed
from tiltgain.linear.tilt_actuator import tilt_actuator
from tiltgain.units import kmh_to_ms

CLEVER = Path(__file__).resolve().parents[1] / "configs" / "clever.yaml"

CASES = {
    "default": ([], 1.0),
    "monotone": ([Override("sweep.criterion", "monotone")], 1.0),
    "below-demand": ([Override("sweep.criterion", "below-demand")], 1.0),
    "full actuator": ([Override("model.actuator", "full")], 1.0),
    "kinematic law": ([Override("controller.steer_demand", "kinematic")], 1.0),
    "half-km/h step": ([Override("sweep.speeds", "30,60,120")], 0.5),
    "monotone two rows": ([Override("sweep.criterion", "monotone"),
                           Override("sweep.speeds", "30,120")], 1.0),
}


@pytest.mark.parametrize("name", list(CASES))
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
    assert fast.to_dict() == slow.to_dict()


def test_the_recomputed_speeds_are_the_per_speed_levels_bit_for_bit():
    cfg = load_config(CLEVER)
    schedule = sweep(cfg, check_step_kmh=0)
    table = table_as_written(schedule.rows)
    freq = schedule.freq_hz
    t = tilt_actuator(cfg.vehicle.hydraulics, cfg.vehicle.model).response(_s_grid(freq))
    for kmh in (10.0, 16.0, 23.5, 50.0, 70.0, 119.0):
        v = float(kmh_to_ms(kmh))
        ref = interpolated_rise_per_speed(cfg, table, v, freq)
        assert interpolated_rise(cfg, table, v, freq) == ref
        assert _exact_rise(cfg, table, v, freq, t) == ref


def test_sweep_reports_the_same_check_as_the_per_speed_one():
    cfg = load_config(CLEVER)
    schedule = sweep(cfg)
    slow = between_check_per_speed(cfg, schedule.rows, schedule.freq_hz, 1.0)
    assert schedule.check is not None and schedule.check.to_dict() == slow.to_dict()
