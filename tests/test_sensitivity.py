"""Elasticities of Kδθ: analytic identities, an independent difference, the command."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from tiltgain.config import Override
from tiltgain.design.sensitivity import sensitivity
from tiltgain.design.sweep import sweep
from tiltgain.io.inputs.vehicle_file import load_config

# On the paper's servo (eq 57): these tests hold the batched core to the scalar sweep bit for
# bit and to structural facts of eq 57 (Kq, Kxv only as a product; g only in the tilt demand).
# On the coupled servo the core agrees to a few ulps only (tests/test_batch.py).
CLEVER = Path(__file__).resolve().parent / "golden" / "clever-eq57.yaml"


@pytest.fixture(scope="module")
def clever():
    return load_config(CLEVER)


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


@pytest.mark.parametrize("policy", ["least-rise", "hold"])
def test_elasticity_equals_a_difference_of_two_scalar_sweeps(policy):
    # The scalar sweep run twice with --set, K_xv 0.1 % above and below: the same central
    # difference through the other path. Elasticities are of the table's gain under the
    # file's sweep.infeasible: least-rise rows the least-rise gain, held rows K* (each
    # perturbed vehicle's own V*).
    p = load_config(CLEVER).vehicle.hydraulics.K_xv
    chosen = Override("sweep.infeasible", policy)
    sens = sensitivity(load_config(CLEVER, [chosen]), keys=("hydraulics.K_xv",))
    hi = sweep(load_config(CLEVER, [chosen, Override("hydraulics.K_xv", repr(p * 1.001))]))
    lo = sweep(load_config(CLEVER, [chosen, Override("hydraulics.K_xv", repr(p * 0.999))]))
    nominal = sweep(load_config(CLEVER, [chosen]))
    assert list(sens.status) == [r.status for r in nominal.rows]
    k0 = nominal.column("K_dtheta")
    e = (hi.column("K_dtheta") - lo.column("K_dtheta")) / (0.002 * k0)
    ok = np.array([r.status == "ok" for r in nominal.rows])
    assert np.allclose(e[ok], row(sens, "hydraulics.K_xv")[ok], rtol=0, atol=2e-6)
    # Rows that miss the criterion: the least-rise gain's elasticity (the minimax gain agrees
    # to ~1e-8 between the two paths, test_batch.py), or K*'s (the same boundary search).
    assert (~ok).any()
    assert np.allclose(e[~ok], row(sens, "hydraulics.K_xv")[~ok], rtol=0,
                       atol=1e-3 if policy == "least-rise" else 2e-6)


def test_step_sizes_agree_on_feasible_smooth_rows(sens):
    k = sens.keys.index("lateral.sigma_r")
    ok = np.array([s == "ok" for s in sens.status])
    assert sens.agree[k][ok].all()
    # held rows: K* follows V*, found to 2^-12 km/h, which the 1e-4 step resolves coarsely
    # (up to ~0.06 %/%); the 1e-3 step reported is ten times finer
    held = ~ok
    assert held.any()
    assert np.all(np.abs(sens.elasticity[:, held] - sens.elasticity_check[:, held]) < 0.1)


@pytest.mark.slow
def test_command_writes_table_json_and_heat_map(tmp_path):
    out = tmp_path / "sens"
    result = run("sensitivity", str(CLEVER), "--out", str(out))
    assert result.exit_code == 0, result.output
    csv = (out / "sensitivity.csv").read_text()
    assert csv.splitlines()[0].startswith("parameter,symbol,unit,value,assumed,influence,e_010kmh")
    assert (out / "sensitivity.meta.json").is_file()
    cells = [c for line in csv.splitlines()[2:] for c in line.split(",")]
    assert not {"nan", "inf", "-inf"} & set(cells)
    doc = json.loads((out / "sensitivity.json").read_text())
    assert doc["parameters"][0]["key"] == "lateral.K_delta_r"
    assert (out / "sensitivity.png").stat().st_size > 1000
    again = tmp_path / "again"
    run("sensitivity", str(CLEVER), "--out", str(again), "--no-plots", "-q")
    assert (again / "sensitivity.csv").read_text() == csv


def test_unstable_nominal_vehicle_is_exit_3_naming_speed_and_block(tmp_path):
    # adversarial report 8: sensitivity ran (exit 0, every elasticity 0) on a model that
    # sweep and validate refuse as unstable
    out = tmp_path / "s"
    result = run("sensitivity", CLEVER, "--set", "lateral.sigma_r=5", "--out", out,
                 "--no-plots")
    assert result.exit_code == 3, result.output
    message = result.output.strip().splitlines()
    assert len(message) == 1
    assert "at 10 km/h the lateral dynamics is unstable" in message[0]
    assert str(CLEVER) in message[0]
    assert not out.exists()


# σr just below the value where the lateral dynamics turns unstable at 10 km/h (the golden
# clever_sigma_r_limit_10kmh_m): the nominal vehicle is stable, σr·(1 + 1e-3) is not.
EDGE_SIGMA_R = "2.3468 m"


def lateral_poles_by_hand(cfg, speed):
    """Eigenvalues of eqs 11-18 with both tyre lags, the matrix written out here."""
    lat = cfg.vehicle.lateral
    m, iz, a, b = lat.m, lat.I_z, lat.a, lat.b
    cf, cr, rf, rr = lat.C_alpha_f, 2 * lat.C_alpha_r, speed / lat.sigma_f, speed / lat.sigma_r
    # states v, r, α'f, α'r; αf = δf − (v + a·r)/V, αr = Kδr·θ − (v − b·r)/V, α' = α/(1 + σs/V)
    A = np.array([[0, -speed, cf / m, cr / m],
                  [0, 0, a * cf / iz, -b * cr / iz],
                  [-rf / speed, -rf * a / speed, -rf, 0],
                  [-rr / speed, rr * b / speed, 0, -rr]])
    return np.linalg.eigvals(A)


def test_the_sigma_r_limit_is_where_a_lateral_pole_crosses(golden):
    limit = golden["clever_sigma_r_limit_10kmh_m"]
    step = 2 * limit.tolerance
    for sigma, sign in ((limit.value - step, -1), (limit.value + step, 1)):
        cfg = load_config(CLEVER, [Override("lateral.sigma_r", repr(sigma))])
        assert np.sign(max(lateral_poles_by_hand(cfg, 10 / 3.6).real)) == sign
    assert float(EDGE_SIGMA_R.split()[0]) * (1 + 1e-3) > limit.value > float(
        EDGE_SIGMA_R.split()[0])


@pytest.mark.slow
def test_unstable_perturbed_vehicle_is_reported_not_counted_as_zero(tmp_path):
    cfg = load_config(CLEVER, [Override("lateral.sigma_r", EDGE_SIGMA_R, "--set")])
    s = sensitivity(cfg, keys=("lateral.sigma_r", "lateral.m"))
    p = s.keys.index("lateral.sigma_r")
    assert s.unstable is not None
    assert s.unstable[p, 0] and not s.unstable[p, 1:].any()
    assert not s.unstable[s.keys.index("lateral.m")].any()
    assert s.unstable_cells() == [("lateral.sigma_r", float(s.speeds[0]))]
    assert all(k != "lateral.sigma_r" or v != s.speeds[0] for k, v, _, _ in s.disagreements())
    from tiltgain.io.reports.sensitivity_tables import sensitivity_csv, sensitivity_json

    lines = sensitivity_csv(s).splitlines()
    cols = lines[0].split(",")
    cells = dict(zip(cols, next(x for x in lines if x.startswith("lateral.sigma_r,"))
                     .split(","), strict=True))
    assert cells["e_010kmh"] == ""
    assert cells["e_020kmh"] != ""
    assert "10" not in cells["disagree"].split(";")
    doc = json.loads(sensitivity_json(s))
    par = next(x for x in doc["parameters"] if x["key"] == "lateral.sigma_r")
    assert par["elasticity"][0] is None and par["elasticity_check"][0] is None
    assert par["unstable_kmh"] == [10]
    assert "unstable_kmh" not in next(x for x in doc["parameters"] if x["key"] == "lateral.m")
    result = run("sensitivity", CLEVER, "--set", f"lateral.sigma_r={EDGE_SIGMA_R}",
                 "--out", tmp_path / "e", "--no-plots")
    assert result.exit_code == 0, result.output
    note = next(x for x in result.output.splitlines() if "model is unstable for" in x)
    assert "lateral.sigma_r at 10 km/h" in note and "left empty" in note


def test_infeasible_is_an_option_of_sensitivity(tmp_path):
    """The elasticity is of the gain the table of the same file and options holds
    (docs/scale.md): --infeasible decides the rows that miss the criterion, as sweep's."""
    statuses = {"fail": "infeasible", "hold": "held", "least-rise": "least-rise"}
    for policy, status in statuses.items():
        out = tmp_path / policy
        result = run("sensitivity", CLEVER, "--infeasible", policy, "--speeds", "10,30",
                     "--no-plots", "--out", out, "-q")
        assert result.exit_code == 0, result.output
        doc = json.loads((out / "sensitivity.json").read_text())
        assert doc["status"] == [status, "ok"], policy
