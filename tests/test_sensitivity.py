"""Elasticities of Kδθ: analytic identities, an independent difference, the command."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from tiltgain.config import Override
from tiltgain.design.sensitivity import sensitivity
from tiltgain.design.sweep import sweep
from tiltgain.io.vehicle_file import load_config

CLEVER = Path(__file__).resolve().parents[1] / "configs" / "clever.yaml"


def run(*args):
    from typer.testing import CliRunner

    from tiltgain.cli import app

    return CliRunner().invoke(app, [str(a) for a in args])


@pytest.fixture(scope="module")
def sens(clever):
    return sensitivity(clever)


def row(sens, key):
    return sens.elasticity[sens.keys.index(key)]


def test_parameters_that_enter_only_as_a_product_have_equal_elasticities(sens):
    # K_q, K_xv and b_theta enter the linear model only through tau = (...)/(K_q K_xv A_p b_theta)
    # (eq 57): their elasticities are equal.
    kq = row(sens, "hydraulics.K_q")
    assert np.allclose(row(sens, "hydraulics.K_xv"), kq, atol=1e-6)
    assert np.allclose(row(sens, "hydraulics.b_theta"), kq, atol=1e-6)
    assert np.max(np.abs(kq)) > 0.5


def test_gravity_enters_ay_only_through_the_tilt_demand(sens):
    # ay/ayd depends on g only through K_theta_d = K_theta/g: E_g = -E_K_theta.
    assert np.allclose(row(sens, "model.g"), -row(sens, "controller.K_theta"), atol=2e-3)


def test_parameters_the_linear_model_does_not_read_have_no_effect(sens):
    for key in ("front_tyre.d4", "rear_tyre.mu0", "nonlinear.max_step", "hydraulics.P_s",
                "hydraulics.C_e", "suspension.K_s", "cabin.T"):
        assert np.all(row(sens, key) == 0), key


def test_sorted_by_influence_and_assumed_values_marked(sens, clever):
    assert np.all(np.diff(sens.influence) <= 0)
    for key, assumed in zip(sens.keys, sens.assumed, strict=True):
        assert assumed == (key in clever.assumptions)


def test_elasticity_equals_a_difference_of_two_scalar_sweeps(sens):
    # The scalar sweep run twice with --set, K_xv 0.1 % above and below: the same central
    # difference through the other path.
    # Elasticities are of the optimiser's gain (least-rise where none meets the criterion),
    # so the scalar sweeps run with sweep.infeasible = least-rise.
    p = load_config(CLEVER).vehicle.hydraulics.K_xv
    least = Override("sweep.infeasible", "least-rise")
    hi = sweep(load_config(CLEVER, [least, Override("hydraulics.K_xv", repr(p * 1.001))]))
    lo = sweep(load_config(CLEVER, [least, Override("hydraulics.K_xv", repr(p * 0.999))]))
    nominal = sweep(load_config(CLEVER, [least]))
    assert list(sens.status) == [r.status for r in nominal.rows]
    k0 = nominal.column("K_dtheta")
    e = (hi.column("K_dtheta") - lo.column("K_dtheta")) / (0.002 * k0)
    ok = np.array([r.status == "ok" for r in nominal.rows])
    assert np.allclose(e[ok], row(sens, "hydraulics.K_xv")[ok], rtol=0, atol=2e-6)
    # Rows that miss the criterion: the least-rise gain's elasticity, through both paths
    # (the minimax gain agrees to ~1e-8 between them, test_batch.py).
    assert (~ok).any()
    assert np.allclose(e[~ok], row(sens, "hydraulics.K_xv")[~ok], rtol=0, atol=1e-3)


def test_step_sizes_agree_on_feasible_smooth_rows(sens):
    k = sens.keys.index("lateral.sigma_r")
    assert sens.agree[k].all()


def test_command_writes_table_json_and_heat_map(tmp_path):
    out = tmp_path / "sens"
    result = run("sensitivity", str(CLEVER), "--out", str(out))
    assert result.exit_code == 0, result.output
    csv = (out / "sensitivity.csv").read_text()
    assert csv.splitlines()[1].startswith("parameter,symbol,unit,value,assumed,influence,e_010kmh")
    cells = [c for line in csv.splitlines()[2:] for c in line.split(",")]
    assert not {"nan", "inf", "-inf"} & set(cells)
    doc = json.loads((out / "sensitivity.json").read_text())
    assert doc["parameters"][0]["key"] == "lateral.K_delta_r"
    assert (out / "sensitivity.png").stat().st_size > 1000
    again = tmp_path / "again"
    run("sensitivity", str(CLEVER), "--out", str(again), "--no-plots", "-q")
    assert (again / "sensitivity.csv").read_text() == csv
