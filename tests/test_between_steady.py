"""The steady state of the interpolated table: ``sweep.steady_state_tol`` (compensated law).

The controller interpolates Kδd linearly in speed; the compensated law's Kδd is not linear in
speed, so between breakpoints the steady-state ay/ayd leaves 1 while the no-rise criterion,
relative to each speed's own steady state, still holds. Reference for the steady state:
:func:`tiltgain.design.brute_force.interpolated_rise_per_speed` (python-control's closed loop
at s = 0 with the table's interpolated gains, one speed at a time), within 1e-9 relative.
"""

from __future__ import annotations

import numpy as np
import pytest

from tiltgain.cli.report import strict_failure
from tiltgain.design.between import table_as_written
from tiltgain.design.brute_force import interpolated_rise_per_speed
from tiltgain.design.sweep import sweep
from tiltgain.units import kmh_to_ms

COARSE = {"sweep.speeds": "30:120:30"}
SLACK = 1e-5   # between.STEADY_SLACK: the 6-digit rounding of the written Kδd


def steady_by_definition(cfg, schedule, kmh):
    """ay/ayd in a steady turn at ``kmh`` with the table's interpolated gains (python-control)."""
    table = table_as_written(schedule.rows)
    return interpolated_rise_per_speed(cfg, table, float(kmh_to_ms(kmh)), schedule.freq_hz)[1]


def test_a_coarse_grid_fails_on_its_steady_state_alone(variant):
    cfg = variant(**COARSE)
    s = sweep(cfg)
    c = s.check
    assert all(r.status == "ok" for r in s.rows)
    assert not c.passes
    assert strict_failure(s) is not None
    # the criterion holds at every checked speed: only the steady state fails
    assert np.all(c.rise_db <= c.tol_db + c.slack_db)
    k = int(np.flatnonzero(c.speeds_kmh == 46.0)[0])
    assert c.steady_state[k] == pytest.approx(steady_by_definition(cfg, s, 46.0), rel=1e-9)
    assert c.steady_state[k] > 1.3
    assert c.steady_state_tol == 0.15
    assert not c.passes
    (stretch,) = c.stretches
    assert stretch.cause == "the steady state is off the demand"
    assert (stretch.from_kmh, stretch.to_kmh, stretch.worst_kmh) == (35.0, 56.0, 46.0)
    assert stretch.worst_excess_db is None
    assert stretch.worst_steady_state == pytest.approx(c.steady_state[k], rel=1e-12)
    # every speed outside 35-56 km/h is within the tolerance, every one inside is not
    inside = (c.speeds_kmh >= 35) & (c.speeds_kmh <= 56)
    assert np.all(np.abs(c.steady_state[inside] - 1) > 0.15)
    assert np.all(np.abs(c.steady_state[~inside] - 1) <= 0.15)
    assert c.to_dict()["steady_state_failing_speeds_between_ok_rows"] == 22
    assert "off 1 by more than 0.15" in c.summary()
    failure = strict_failure(s)
    assert failure is not None and "1.33 at 46 km/h" in failure


def test_refine_adds_breakpoints_until_the_steady_state_is_within_tolerance(variant):
    cfg = variant(**COARSE, **{"sweep.steady_state_tol": "0.05"})
    s = sweep(cfg, refine=True)
    c = s.check
    assert c.passes
    assert c.added_kmh and 46.0 in c.added_kmh
    ok = c.in_ok_span
    assert np.max(np.abs(c.steady_state[ok] - 1)) <= 0.05 + SLACK
    speed, worst = c.worst_steady_state()
    assert worst == pytest.approx(steady_by_definition(cfg, s, speed), rel=1e-9)


def test_the_bundled_grid_passes_within_the_default_tolerance(schedule):
    c = schedule.check
    assert c.passes
    speed, worst = c.worst_steady_state()
    assert speed == 35.0 and 1.05 < worst < 1.06     # docs/outputs.md: 1.0543 at 35 km/h
    assert worst == pytest.approx(steady_by_definition(schedule.config, schedule, 35.0),
                                  rel=1e-9)
    # between the held rows it is far off (1.39 at 15 km/h), but those spans are not ok
    assert np.max(c.steady_state) > 1.38


def test_a_tighter_tolerance_fails_the_bundled_grid(variant):
    s = sweep(variant(**{"sweep.steady_state_tol": "0.03"}))
    c = s.check
    assert not c.passes
    assert all(x.cause == "the steady state is off the demand"
               for x in c.stretches if x.from_kmh >= 30)
    assert strict_failure(s) is not None


def test_the_kinematic_law_is_not_judged(variant):
    cfg = variant(**COARSE, **{"controller.steer_demand": "kinematic"})
    c = sweep(cfg).check
    assert c.steady_state_tol is None
    assert not np.any(c.steady_off)
    assert c.to_dict()["steady_state_tol"] is None


def test_sweep_strict_exits_1_and_names_the_steady_state(cli, clever_path, tmp_path):
    r = cli("sweep", clever_path, "--speeds", "30:120:30", "--strict", "--no-plots",
            "--out", tmp_path / "out")
    assert r.exit_code == 1, r.output
    assert "steady-state ay/ayd off 1 by more than 0.15" in r.output
    r = cli("sweep", clever_path, "--speeds", "30:120:30", "--refine", "--strict",
            "--no-plots", "--out", tmp_path / "refined")
    assert r.exit_code == 0, r.output
    text = (tmp_path / "refined" / "schedule.csv").read_text(encoding="utf-8")
    assert "\n46.0," in text


def test_a_vehicle_file_written_before_the_steady_state_key_gets_its_default(tmp_path):
    """sweep.steady_state_tol is newer than the vehicle files teams already keep: a file
    without it reads as if it set the documented default (same values, same digest), and the
    default is recorded as an assumption, not passed off as the file's."""
    import re
    from pathlib import Path

    from tiltgain import load_config

    src = Path(__file__).resolve().parents[1] / "configs" / "clever.yaml"
    text = src.read_text(encoding="utf-8")
    start = text.index("  steady_state_tol:")
    end = re.compile(r"\n  [a-z_]+:").search(text, start + 5).start() + 1
    old = tmp_path / "old.yaml"
    old.write_text(text[:start] + text[end:], encoding="utf-8")
    new, before = load_config(src), load_config(old)
    assert before.sweep.steady_state_tol == new.sweep.steady_state_tol == 0.15
    assert before.digest() == new.digest()
    assert "default" in before.assumptions["sweep.steady_state_tol"]
