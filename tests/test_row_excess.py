"""A row's ``criterion_excess_db`` and its status tell one truth (docs/outputs.md).

Rows that are not ``ok`` must read as failing to a consumer filtering
``criterion_excess_db <= tol`` (study statistics, CI scripts), so never negative either. The
kinematic law turns the vehicle against the demand above ~57 km/h: there the measured level
of |ay/ayd| against its (wrong-signed) steady state is ~0 dB or below, and the row writes
tol + 0.001 dB (``rows.NOT_MET_DB``). The batched core (study, compare, sensitivity) and
``sweep()`` write the same figure, row for row.
"""

from __future__ import annotations

import numpy as np
import pytest

from tiltgain.design.batch import batch_sweep
from tiltgain.design.sweep import sweep


@pytest.mark.parametrize("policy", ["least-rise", "hold"])
@pytest.mark.parametrize("tol", ["0", "0.5"])
def test_rows_that_turn_against_the_demand_read_as_failing(variant, policy, tol):
    cfg = variant(**{"controller.steer_demand": "kinematic", "sweep.infeasible": policy,
                     "sweep.tol": tol})
    s = sweep(cfg, check_step_kmh=0)
    t = cfg.sweep.tol
    excess = np.array([r.criterion_excess_db for r in s.rows])
    ok = np.array([r.status == "ok" for r in s.rows])
    assert np.all(excess[~ok] > 0)           # never negative where it fails
    assert np.all(excess[ok] <= t)
    assert np.all(excess[~ok] > t)
    against = np.array([r.ay_steady_state <= 0 for r in s.rows])
    assert against.sum() >= 4               # 80-120 km/h at least
    assert not np.any(ok & against)
    floor = round(t + 0.001, 6)
    assert np.all(excess[against] >= floor)
    assert np.sum(excess[against] == floor) >= 4     # measured ~0 dB or below: not an excess
    b = batch_sweep(cfg)
    np.testing.assert_array_equal(b.criterion_excess_db[0], excess)
    assert list(b.status_text()[0]) == [r.status for r in s.rows]


def test_the_measured_excess_is_kept_where_it_is_one(clever):
    # the bundled file's held rows: 13.7 and 3.61 dB, measured at K*
    rows = sweep(clever, check_step_kmh=0).rows
    assert [r.criterion_excess_db for r in rows[:2]] == pytest.approx([13.7195, 3.61408], abs=1e-5)
    assert all(r.criterion_excess_db == 0.0 for r in rows[2:])
