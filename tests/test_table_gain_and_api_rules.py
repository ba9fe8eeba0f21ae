"""Adversarial report 9, items 4, 5, 7, 10-12: the gain every command shows is the one the
schedule of the same file holds (sensitivity, bode, linearise), simulate records its schedule
by name and digest, and the Python API applies the command line's rules, raising only
ConfigError (the tiltgain family) that names the argument."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import tiltgain as t
from tiltgain.config import Override
from tiltgain.errors import ConfigError
from tiltgain.io.inputs.vehicle_file import load_config

ROOT = Path(__file__).resolve().parents[1]
CLEVER = ROOT / "configs" / "clever.yaml"
STEP = ROOT / "configs" / "manoeuvres" / "step-ayd.yaml"


# -- item 4: sensitivity differentiates the gain the table holds ------------------------------

def test_sensitivity_differentiates_the_held_gain_of_the_table(schedule):
    """Below V* the bundled file's table holds K* (status held, sweep.infeasible: hold); the
    elasticity is that of K* (before: of the least-rise gain pinned at k_max = 1, every
    parameter 0.00 at 10 km/h)."""
    from tiltgain.design.sensitivity import sensitivity

    cfg = load_config(CLEVER)
    keys = ("hydraulics.b_theta", "lateral.m")
    sens = sensitivity(cfg, keys=keys)
    assert list(sens.status) == [r.status for r in schedule.rows]
    assert np.array_equal(sens.gain, [r.K_dtheta for r in schedule.rows])
    held = [i for i, r in enumerate(schedule.rows) if r.status == "held"]
    assert held == [0, 1]
    # the same central difference through the scalar sweep, held rows included
    p = cfg.vehicle.hydraulics.b_theta
    hi = t.sweep(load_config(CLEVER, [Override("hydraulics.b_theta", repr(p * 1.001))]))
    lo = t.sweep(load_config(CLEVER, [Override("hydraulics.b_theta", repr(p * 0.999))]))
    e = (hi.column("K_dtheta") - lo.column("K_dtheta")) / (0.002 * schedule.column("K_dtheta"))
    got = sens.elasticity[sens.keys.index("hydraulics.b_theta")]
    assert np.allclose(got, e, rtol=0, atol=2e-6)
    assert got[0] == pytest.approx(-2.28, abs=0.01)   # not 0: K* moves with V*


def test_sensitivity_under_least_rise_is_that_of_the_least_rise_gain():
    from tiltgain.design.sensitivity import sensitivity

    least = load_config(CLEVER, [Override("sweep.infeasible", "least-rise")])
    sens = sensitivity(least, keys=("hydraulics.b_theta",))
    assert sens.status[:2] == ("least-rise", "least-rise")
    assert sens.gain[0] == pytest.approx(1.0)
    assert sens.elasticity[0, 0] == 0.0      # pinned at k_max


def test_sensitivity_takes_infeasible_and_says_what_it_differentiates(cli, tmp_path):
    out = tmp_path / "s"
    result = cli("sensitivity", CLEVER, "--speeds", "10,30", "--infeasible", "fail",
                 "--no-plots", "--out", out)
    assert result.exit_code == 0, result.output
    doc = json.loads((out / "sensitivity.json").read_text())
    assert doc["status"] == ["infeasible", "ok"]
    assert "no table holds a gain there" in result.output
    held = cli("sensitivity", CLEVER, "--speeds", "10,30", "--no-plots", "--out",
               tmp_path / "h")
    assert held.exit_code == 0, held.output
    assert json.loads((tmp_path / "h" / "sensitivity.json").read_text())["status"] == [
        "held", "ok"]
    assert "on the held rows (10 km/h)" in held.output
    help_text = cli("sensitivity", "--help").output
    assert "--infeasible" in help_text and "K*" in help_text


# -- item 5: bode and linearise default to the schedule's gain ----------------------------------

def test_bode_and_linearise_default_to_the_schedule_gain(cli, tmp_path, schedule):
    row = schedule.rows[0]
    assert (row.speed_kmh, row.status) == (10.0, "held")
    result = cli("bode", CLEVER, "--speed", "10", "--no-plots", "--out", tmp_path / "b")
    assert result.exit_code == 0, result.output
    assert f"(gains 0, {row.K_dtheta:.4g})" in result.output
    assert "note: default K_dtheta 0.556194, the schedule's: 10 km/h: held" in result.output
    bode = (tmp_path / "b" / "bode.csv").read_text().splitlines()
    assert {line.split(",")[1] for line in bode[1:]} == {"0.0", "0.556194"}
    from tiltgain.workflows.linearise import write_linearisation

    run = write_linearisation(CLEVER, [10 / 3.6], tmp_path / "l", plots=False)
    gains = run.runs[0].gains
    assert gains.K_dtheta == row.K_dtheta
    assert gains.K_delta_d == pytest.approx(row.K_delta_d, rel=1e-12)   # the table's Kδd
    assert run.notes and "held" in run.notes[0]


def test_the_default_gain_follows_sweep_infeasible(tmp_path):
    from tiltgain.design.bode import default_gains, scheduled_row

    least = load_config(CLEVER, [Override("sweep.infeasible", "least-rise")])
    assert default_gains(least, 10 / 3.6)[1] == pytest.approx(1.0)
    row, reports = scheduled_row(load_config(CLEVER, [Override("sweep.infeasible", "fail")]),
                                 10 / 3.6)
    assert row.status == "infeasible" and reports
    ok = scheduled_row(load_config(CLEVER), 60 / 3.6)
    assert ok[0].status == "ok"
    run = t.write_bode(CLEVER, 60 / 3.6, tmp_path / "b", plots=False)
    assert run.notes == ()


# -- item 7: simulate records the schedule by name and digest ----------------------------------

def test_simulate_records_the_schedule_by_name_and_digest(tmp_path, monkeypatch):
    sweep_out = tmp_path / "base"
    t.write_sweep(CLEVER, sweep_out, plots=False)
    monkeypatch.chdir(tmp_path)
    relative = t.write_simulation(CLEVER, STEP, 50 / 3.6, "s1", gains=[0.2],
                                  schedule="base/schedule.csv", plots=False)
    absolute = t.write_simulation(CLEVER, STEP, 50 / 3.6, "s2", gains=[0.2],
                                  schedule=sweep_out / "schedule.csv", plots=False)
    one = (relative.out / "metrics.json").read_bytes()
    assert one == (absolute.out / "metrics.json").read_bytes()
    recorded = json.loads(one)["schedule"]
    meta = json.loads((sweep_out / "schedule.meta.json").read_text())
    assert recorded["file"] == "schedule.csv"
    assert recorded["sha256"] == meta["table_sha256"]
    assert str(tmp_path) not in one.decode()


# -- item 10: GainTable.at under the one speed rule --------------------------------------------

@pytest.mark.parametrize(("speed", "match"), [
    (math.nan, "got nan"), (math.inf, "got inf"), ("8", "got '8'"), (-1.0, "got -1"),
    (np.array([8.0, 9.0]), "an array of 2")])
def test_gain_table_at_takes_one_speed(speed, match):
    table = t.read_schedule_csv(ROOT / "tables" / "clever" / "schedule.csv")
    with pytest.raises(ConfigError, match=match) as info:
        table.at(speed)
    assert str(info.value).startswith("speed: ")


def test_gain_table_at_takes_an_array_of_one():
    table = t.read_schedule_csv(ROOT / "tables" / "clever" / "schedule.csv")
    assert table.at(np.array([8.3333])) == table.at(8.3333)


# -- item 11: the API applies the CLI's rules ---------------------------------------------------

@pytest.fixture(scope="module")
def changed(tmp_path_factory):
    """A copy of the committed tables with one gain changed by 0.1."""
    import shutil

    out = tmp_path_factory.mktemp("mod") / "mod"
    shutil.copytree(ROOT / "tables" / "clever", out)
    for png in out.glob("*.png"):
        png.unlink()
    csv = out / "schedule.csv"
    csv.write_text(csv.read_text().replace("0.429538", "0.529538"))
    return out


@pytest.mark.parametrize("name", ["rtol", "atol"])
@pytest.mark.parametrize(("value", "shown"), [(math.inf, "inf"), (-1.0, "-1"),
                                              (math.nan, "nan")])
def test_check_tables_refuses_the_tolerances_the_cli_refuses(changed, name, value, shown):
    """Before: rtol=inf passed a changed table; negative or NaN failed every value, silently."""
    with pytest.raises(ConfigError) as info:
        t.check_tables(CLEVER, changed, tolerance=True, write=False, **{name: value})
    assert str(info.value) == f"{name}: must be a finite number >= 0, got {shown}"


def test_check_tables_refuses_unknown_or_bad_settings(changed):
    with pytest.raises(ConfigError, match="^settings: unknown settings"):
        t.check_tables(CLEVER, changed, settings={"colour": 1}, write=False)
    with pytest.raises(ConfigError, match="^--max-rows: must be a whole number"):
        t.check_tables(CLEVER, changed, settings={"max_rows": 2.5}, write=False)


def test_cli_check_keeps_its_tolerance_message(cli, changed):
    result = cli("check", CLEVER, "--against", changed, "--rtol", "inf")
    assert result.exit_code == 2
    assert result.output.strip().splitlines()[-1] == (
        "tiltgain: error: --rtol: must be a finite number >= 0, got inf")


@pytest.mark.parametrize(("call", "message"), [
    (lambda out: t.write_comparison(CLEVER, [], out),
     "variants: give at least one variant vehicle file"),
    (lambda out: t.write_sweep(CLEVER, out, max_rows=2.5),
     "--max-rows: must be a whole number between 2 and 10000, got '2.5'"),
    (lambda out: t.write_sweep(CLEVER, out, bode_plots=-1),
     "bode_plots: must be a whole number >= 0, got -1"),
    (lambda out: t.write_sweep(CLEVER, out, bode_plots=1.5),
     "bode_plots: must be a whole number >= 0, got '1.5'"),
    (lambda out: t.write_sweep(CLEVER, out, check_step_kmh="1"),
     "--check-step: must be 0 (no check) or 0.05-1000 km/h, got '1'"),
    (lambda out: t.write_sensitivity(CLEVER, out, top=-1),
     "top: must be a whole number >= 1, got -1"),
])
def test_workflows_refuse_what_the_cli_refuses(tmp_path, call, message):
    with pytest.raises(ConfigError) as info:
        call(tmp_path / "o")
    assert str(info.value) == message
    assert not (tmp_path / "o").exists()


def test_a_variant_given_as_one_path_is_one_file(tmp_path):
    from tiltgain.workflows.arguments import check_files_given

    assert check_files_given("a.yaml", "variants", "file") == ("a.yaml",)
    assert check_files_given(iter([Path("a")]), "variants", "file") == (Path("a"),)


def test_an_unknown_steer_demand_law_is_a_config_error(clever):
    with pytest.raises(ConfigError) as info:
        t.vehicle_response(clever.vehicle, 10.0, [1.0], law="foo")
    assert str(info.value) == "law: must be one of compensated, kinematic; got 'foo'"
    with pytest.raises(ConfigError, match="^law: "):
        t.bode_data(clever, 10.0, [0.4], law="foo")


@pytest.mark.parametrize(("band", "ppd", "message"), [
    ((2, 0.01), 100, "band: needs 0 < fmin < fmax, got 2 and 0.01 Hz"),
    ((0, 2), 100, "band: needs 0 < fmin < fmax, got 0 and 2 Hz"),
    ((math.nan, 2), 100, "band: needs 0 < fmin < fmax, got nan and 2 Hz"),
    ((1e-5, 2), 100, "band: must lie in [0.0001, 1000] Hz, got 1e-05 and 2 Hz"),
    ((0.01,), 100, "band: must be two frequencies (fmin, fmax) [Hz], got '(0.01,)'"),
    ((0.01, 2), 0, "points_per_decade: must be a whole number between 2 and 100000, got '0'"),
    ((0.01, 2), 2.5, "points_per_decade: must be a whole number between 2 and 100000, got "
                     "'2.5'"),
])
def test_frequency_grid_refuses_a_band_the_vehicle_file_refuses(band, ppd, message):
    """Before: a reversed band gave [2, 0.01], 0 a ZeroDivisionError, NaN a ValueError."""
    with pytest.raises(ConfigError) as info:
        t.frequency_grid(band, ppd)
    assert str(info.value) == message


def test_the_vehicle_file_keeps_its_band_message(cli):
    result = cli("bode", CLEVER, "--speed", "30", "--freq-range", "0.5", "0.5")
    assert result.exit_code == 2
    assert result.output.strip().splitlines()[-1] == (
        "tiltgain: error: --freq-range: sweep.plot_band: needs 0 < fmin < fmax, got 0.5 and "
        "0.5 Hz")


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"steer_amplitude": 0}, "steer_amplitude: must be in [0.00785398, 7.85398] rad, got 0"),
    ({"steer_amplitude": math.nan},
     "steer_amplitude: must be in [0.00785398, 7.85398] rad, got nan"),
    ({"tilt_amplitude": 0}, "tilt_amplitude: must be in [0.00174533, 1.74533] rad, got 0"),
    ({"length": 0}, "length: must be in [0.01, 600] s, got 0 s"),
    ({"f0": 0}, "f0: must be in [0.001, 50] Hz, got 0 Hz"),
    ({"time_limit": -1}, "time_limit: must be a number of seconds > 0, got -1"),
])
def test_compare_models_applies_the_rules_of_compare_models(clever, kwargs, message):
    """Before: amplitude 0 gave NaN nrms, length 0 a ZeroDivisionError, NaN amplitude a
    SolverError blaming the vehicle file."""
    with pytest.raises(ConfigError) as info:
        t.compare_models(clever, 8.33, **{"length": 0.5, **kwargs})
    assert str(info.value) == message


def test_compare_models_refuses_a_speed_write_model_comparison_refuses(clever):
    with pytest.raises(ConfigError, match=r"^speed: must be in \[0.277778, 111.111\] m/s"):
        t.compare_models(clever, 200.0, length=0.5)


def test_run_manoeuvre_refuses_a_bad_time_limit_and_a_speed_out_of_range(clever):
    from tiltgain.io.inputs.manoeuvre_file import load_manoeuvre

    man = load_manoeuvre(STEP)
    settings = t.controller_settings(clever, 10.0, gains=[0.2])
    with pytest.raises(ConfigError) as info:
        t.run_manoeuvre(clever, man, 10.0, settings, time_limit=-1)
    assert str(info.value) == "time_limit: must be a number of seconds > 0, got -1"
    with pytest.raises(ConfigError) as info:
        t.run_manoeuvre(clever, man, 200.0, settings)
    assert str(info.value) == ("speed: must be in [0.277778, 111.111] m/s ([1, 400] km/h), "
                               "got 200 m/s")


# -- item 12: a Bode grid bode.csv cannot tell apart is refused --------------------------------

def test_bode_refuses_a_freq_range_narrower_than_the_table_writes(cli, tmp_path):
    out = tmp_path / "b"
    result = cli("bode", CLEVER, "--speed", "30", "--freq-range", "0.5", "0.5000001",
                 "--no-plots", "--out", out)
    assert result.exit_code == 2, result.output
    line = result.output.strip().splitlines()[-1]
    assert line.startswith("tiltgain: error: --freq-range: sweep.plot_band: ")
    assert "both 0.5 Hz in bode.csv (6 significant digits)" in line
    assert not out.exists()
    narrow = cli("bode", CLEVER, "--speed", "30", "--freq-range", "0.5", "0.50001",
                 "--gain", "0.2", "--no-plots", "--out", out)
    assert narrow.exit_code == 0, narrow.output
    keys = [tuple(line.split(",")[:2]) for line in
            (out / "bode.csv").read_text().splitlines()[1:]]
    assert len(keys) == len(set(keys)) == 2
